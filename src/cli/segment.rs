//! `spair segment`: segment demonstrations with the sticky HDP-VAR-HMM.

use crate::cli::hmm_args::SegmentationHmmArgs;
use anyhow::{bail, Context};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use spair::hmm::HdpVarHmmValidParams;
use spair::model_file;
use spair::plot::{plot_segmentation, SegmentationPanel};
use spair::segment::{score_against_truth, segment, KeyBoundary, SegmentOptions, TruthScores};
use spair::signal::CsvSpec;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `spair segment`.
#[derive(Debug, Args)]
pub struct SegmentArgs {
    /// Input CSV files (one sequence each; all share one model).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Topic mappings for `.bag` inputs.
    #[command(flatten)]
    pub bag: crate::cli::bag::BagInput,
    /// Signal columns, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub columns: Vec<String>,
    /// Time column.
    #[arg(long, default_value = "time")]
    pub time_column: String,
    /// Model and sampler options.
    #[command(flatten)]
    pub hmm: SegmentationHmmArgs,
    /// Standardise each column on the training data.
    #[arg(long)]
    pub standardize: bool,
    /// Average blocks of this many samples before fitting (see `spair::segment`).
    #[arg(long, default_value_t = 1)]
    pub downsample: usize,
    /// Minimum segment duration in seconds (0 = the plain sticky HDP-VAR-HMM).
    #[arg(long, default_value_t = 0.0)]
    pub min_duration: f64,
    /// Initial κ (self-transition mass).
    #[arg(long, default_value_t = HdpVarHmmValidParams::segmentation().kappa_init())]
    pub kappa: f64,
    /// Column precision of the matrix-normal prior on A: K = k_scale · I
    /// (larger = dynamics shrunk harder toward M = 0).
    #[arg(long, default_value_t = HdpVarHmmValidParams::segmentation().k_scale())]
    pub k_scale: f64,
    /// No affine term in the VAR dynamics.
    #[arg(long)]
    pub no_affine: bool,
    /// Ground-truth label column to score against.
    #[arg(long)]
    pub truth_column: Option<String>,
    /// Rewrite truth labels before scoring, e.g. `2=1` merges phase 2 into 1.
    #[arg(long, value_delimiter = ',')]
    pub truth_map: Vec<String>,
    /// Key truth boundaries scored separately: `FROM>TO`, `FROM>` or `>TO`.
    #[arg(long, value_delimiter = ',')]
    pub key_boundaries: Vec<KeyBoundary>,
    /// Boundary matching tolerance (s).
    #[arg(long, default_value_t = 0.25)]
    pub boundary_tolerance: f64,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_map(items: &[String]) -> anyhow::Result<Vec<(i64, i64)>> {
    items
        .iter()
        .map(|s| {
            let (a, b) = s
                .split_once('=')
                .with_context(|| format!("--truth-map `{s}`: expected FROM=TO"))?;
            Ok((a.trim().parse()?, b.trim().parse()?))
        })
        .collect()
}

/// Run `spair segment`.
pub fn run(args: SegmentArgs) -> anyhow::Result<std::process::ExitCode> {
    let truth_map = parse_map(&args.truth_map)?;
    let spec = CsvSpec {
        columns: Some(args.columns.clone()),
        time_column: args.time_column.clone(),
        label_columns: args.truth_column.iter().cloned().collect(),
        text_columns: vec![],
    };
    let recordings = args
        .files
        .iter()
        .map(|f| crate::cli::bag::read_input(f, &spec, &args.bag))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut stems = std::collections::HashSet::new();
    for f in &args.files {
        let stem = file_stem(f);
        if !stems.insert(stem.clone()) {
            bail!("two inputs share the file stem `{stem}`: their label files would collide");
        }
    }
    let params = args
        .hmm
        .params()
        .kappa_init(args.kappa)
        .k_scale(args.k_scale)
        .affine(!args.no_affine)
        .check()?;
    let opts = SegmentOptions {
        standardize: args.standardize,
        downsample: args.downsample.max(1),
        min_duration_s: args.min_duration,
    };
    if !(args.min_duration.is_finite() && args.min_duration >= 0.0) {
        bail!(
            "--min-duration must be a finite number ≥ 0, got {}",
            args.min_duration
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;

    let total = (params.iterations() * params.chains()) as u64;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} sampling [{bar:40}] {pos}/{len} sweeps, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let seg = segment(
        &recordings,
        &args.time_column,
        &params.clone().into(),
        &opts,
        || bar.inc(1),
    )?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();

    model_file::save(&args.out.join("model.json"), &seg.model)?;
    for (rec, lab) in recordings.iter().zip(&seg.labelled) {
        let path = args
            .out
            .join(format!("{}.labels.csv", file_stem(&rec.path)));
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(["time", "state"])?;
        for (t, s) in lab.time.iter().zip(&lab.states) {
            w.write_record([format!("{t}"), s.to_string()])?;
        }
        let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
        model_file::write_atomic(&path, &bytes)?;
    }

    let mut scores: Vec<TruthScores> = Vec::new();
    if args.truth_column.is_some() {
        for (rec, lab) in recordings.iter().zip(&seg.labelled) {
            scores.push(score_against_truth(
                &file_stem(&rec.path),
                lab,
                &rec.labels[0],
                &truth_map,
                args.boundary_tolerance,
                &args.key_boundaries,
            ));
        }
    }
    let overall = overall_scores(&recordings, &seg, &truth_map, &args, &scores);

    let panels: Vec<SegmentationPanel<'_>> = recordings
        .iter()
        .zip(&seg.labelled)
        .map(|(r, l)| SegmentationPanel {
            title: file_stem(&r.path),
            series: &r.series,
            states: &l.states,
            truth: r.labels.first().map(|v| v.as_slice()),
        })
        .collect();
    plot_segmentation(&args.out.join("segmentation.svg"), &panels)?;

    let summary = json!({
        "spair_version": env!("CARGO_PKG_VERSION"),
        "command": "segment",
        "files": args.files,
        "columns": args.columns,
        "seed": args.hmm.seed,
        "params": seg.model.hmm.params,
        "options": opts,
        "iterations": params.iterations(),
        "chains": params.chains(),
        "wall_seconds": wall,
        "states_used": seg.states_used,
        "best_chain": seg.fit.best_chain,
        "best_iteration": seg.fit.best_iteration,
        "best_log_joint": seg.fit.best_log_joint,
        "traces": seg.fit.traces,
        "truth": args.truth_column.as_ref().map(|c| json!({
            "column": c,
            "truth_map": truth_map,
            "key_boundaries": args.key_boundaries,
            "boundary_tolerance_s": args.boundary_tolerance,
            "per_file": scores,
            "overall": overall,
        })),
    });
    model_file::write_atomic(
        &args.out.join("summary.json"),
        &serde_json::to_vec_pretty(&summary)?,
    )?;

    println!(
        "segmented {} sequences ({} rows) in {:.1} s: {} states used, best log joint {:.1} (chain {}, iteration {})",
        recordings.len(),
        recordings.iter().map(|r| r.series.len()).sum::<usize>(),
        wall,
        seg.states_used,
        seg.fit.best_log_joint,
        seg.fit.best_chain,
        seg.fit.best_iteration
    );
    if let Some(o) = &overall {
        println!(
            "{:<34} {:>8} {:>6} {:>6} {:>9} {:>8} {:>9}",
            "file", "accuracy", "m2o", "NMI", "bound.F1", "key F1", "segments"
        );
        for s in scores.iter().chain(std::iter::once(o)) {
            println!(
                "{:<34} {:>8.3} {:>6.3} {:>6.3} {:>9.3} {:>8} {:>9.1}",
                s.file,
                s.accuracy,
                s.many_to_one,
                s.nmi,
                s.boundaries.f1,
                s.key_boundaries
                    .map(|k| format!("{:.3}", k.f1))
                    .unwrap_or_else(|| "-".into()),
                s.segments
            );
        }
        if let Some(k) = o.key_boundaries {
            println!(
                "key boundaries: recall {:.3} ({} of {} within ±{} s), mean segment {:.2} s",
                k.recall, k.matched, k.truth, args.boundary_tolerance, o.mean_segment_s
            );
        }
    }
    println!("wrote {}", args.out.display());
    Ok(std::process::ExitCode::SUCCESS)
}

fn file_stem(p: &std::path::Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "input".into())
}

/// Pool all recordings: frame metrics on the concatenation (states are shared
/// across files), boundary counts summed over files.
fn overall_scores(
    recordings: &[spair::signal::Recording],
    seg: &spair::segment::Segmentation,
    truth_map: &[(i64, i64)],
    args: &SegmentArgs,
    scores: &[TruthScores],
) -> Option<TruthScores> {
    args.truth_column.as_ref()?;
    let mut time = Vec::new();
    let mut states = Vec::new();
    let mut truth = Vec::new();
    let mut offset = 0.0;
    for (r, l) in recordings.iter().zip(&seg.labelled) {
        // Shift each file's clock so the pooled series stays increasing.
        let t0 = l.time[0];
        time.extend(l.time.iter().map(|t| t - t0 + offset));
        offset = time.last().copied().unwrap_or(0.0) + 1e6;
        states.extend_from_slice(&l.states);
        truth.extend_from_slice(&r.labels[0]);
    }
    let pooled = spair::segment::Labelled { time, states };
    let mut o = score_against_truth(
        "overall",
        &pooled,
        &truth,
        truth_map,
        args.boundary_tolerance,
        &[],
    );
    let sum = |f: &dyn Fn(&TruthScores) -> Option<spair::hmm::metrics::BoundaryScore>| {
        let (mut p, mut t, mut m) = (0, 0, 0);
        for s in scores {
            if let Some(b) = f(s) {
                p += b.predicted;
                t += b.truth;
                m += b.matched;
            }
        }
        let precision = if p > 0 { m as f64 / p as f64 } else { 0.0 };
        let recall = if t > 0 { m as f64 / t as f64 } else { 0.0 };
        spair::hmm::metrics::BoundaryScore {
            precision,
            recall,
            f1: if precision + recall > 0.0 {
                2.0 * precision * recall / (precision + recall)
            } else {
                0.0
            },
            predicted: p,
            truth: t,
            matched: m,
        }
    };
    o.boundaries = sum(&|s| Some(s.boundaries));
    o.key_boundaries = (!args.key_boundaries.is_empty()).then(|| sum(&|s| s.key_boundaries));
    o.segments = scores.iter().map(|s| s.segments).sum::<f64>() / scores.len().max(1) as f64;
    o.mean_segment_s =
        scores.iter().map(|s| s.mean_segment_s).sum::<f64>() / scores.len().max(1) as f64;
    Some(o)
}
