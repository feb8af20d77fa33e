//! `spair diagnose`: train, run and evaluate the anomaly diagnoser
//! ([`spair::introspect::diagnoser`]).
//!
//! Every window is one CSV file. Its anomaly type comes from exactly one of
//! `--label-column` (an integer column, constant over the window), `--labels`
//! (a CSV file with columns `file,label`), `--label-match SUBSTRING=LABEL`
//! (the first substring found in the file name wins) or `--label-from-dir`
//! (the name of the file's directory).

use crate::cli::hmm_args::DiagnosisHmmArgs;
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use serde_json::json;
use spair::hmm::HdpVarHmmParams;
use spair::introspect::diagnoser::{DiagnoserOptions, HmmDiagnoser, LabelledWindow};
use spair::model_file;
use spair::signal::CsvSpec;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `spair diagnose`.
#[derive(Debug, Args)]
pub struct DiagnoseArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: DiagnoseAction,
}

/// `spair diagnose` subcommands.
#[derive(Debug, Subcommand)]
pub enum DiagnoseAction {
    /// Fit one sticky HDP-VAR-HMM per anomaly type on labelled windows.
    Train(TrainArgs),
    /// Diagnose windows with a trained diagnoser: one JSON object per window with
    /// `file`, `label` (`unknown` when the best model rejects the window),
    /// `best_class`, `confidence` (calibrated probability of `best_class` among the
    /// known types), `samples`, and per class `log_likelihood_per_sample` and
    /// `probabilities`.
    Run(RunArgs),
    /// Stratified k-fold evaluation of the diagnoser beside linfa baselines.
    Eval(EvalArgs),
}

/// Where the label of each window comes from (exactly one).
#[derive(Debug, Args)]
#[group(required = true, multiple = false)]
pub struct LabelSource {
    /// Integer label column in each file (must be constant over the window).
    #[arg(long)]
    pub label_column: Option<String>,
    /// CSV file with columns `file,label`; `file` is the path as given on the
    /// command line or just the file name.
    #[arg(long)]
    pub labels: Option<PathBuf>,
    /// `SUBSTRING=LABEL` rules on the file name, comma separated or repeated; the
    /// first rule whose substring occurs wins.
    #[arg(long, value_delimiter = ',')]
    pub label_match: Vec<String>,
    /// Use the name of each file's directory as its label.
    #[arg(long)]
    pub label_from_dir: bool,
}

/// Data and model options shared by `train` and `eval`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// Window CSV files (one window each).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Topic mappings for `.bag` inputs.
    #[command(flatten)]
    pub bag: crate::cli::bag::BagInput,
    /// How each window is labelled.
    #[command(flatten)]
    pub labels: LabelSource,
    /// Signal columns, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub columns: Vec<String>,
    /// Time column.
    #[arg(long, default_value = "time")]
    pub time_column: String,
    /// Average blocks of this many samples before fitting and scoring.
    #[arg(long, default_value_t = 1)]
    pub downsample: usize,
    /// Model and sampler of every class model (L = 10 as in the IMP papers);
    /// the seed also drives the calibration and CV folds.
    #[command(flatten)]
    pub hmm: DiagnosisHmmArgs,
    /// Do not standardise the columns.
    #[arg(long)]
    pub no_standardize: bool,
    /// Unknown rule: margin below a class's lowest calibration score, in units of
    /// max(sd, --unknown-sd-floor) of those scores.
    #[arg(long, default_value_t = 3.0)]
    pub unknown_margin: f64,
    /// Unknown rule: floor of the score spread (nats per sample).
    #[arg(long, default_value_t = 0.5)]
    pub unknown_sd_floor: f64,
    /// Subtract each column's mean over the first SECONDS of every window (sensor
    /// tare; 0 = off). Removes constant biases such as the simulated HIRO trials'
    /// free-space force offset.
    #[arg(long, default_value_t = 0.0, value_name = "SECONDS")]
    pub tare: f64,
    /// Folds for the out-of-fold calibration scores.
    #[arg(long, default_value_t = 3)]
    pub calibration_folds: usize,
}

/// Arguments of `spair diagnose train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Data and model options.
    #[command(flatten)]
    pub fit: FitArgs,
    /// Output model file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `spair diagnose run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The diagnoser model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Window CSV files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Topic mappings for `.bag` inputs.
    #[command(flatten)]
    pub bag: crate::cli::bag::BagInput,
    /// Write the JSON lines here instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `spair diagnose eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Data and model options.
    #[command(flatten)]
    pub fit: FitArgs,
    /// Number of stratified folds.
    #[arg(long)]
    pub cv: usize,
    /// Repeat the whole cross-validation with seeds SEED, SEED+1, … and report
    /// mean, sd, min and max of the scores (small data sets swing by whole windows
    /// from one fold split to the next). The tables show the first repeat.
    #[arg(long, default_value_t = 1)]
    pub repeats: usize,
    /// Write the full report (JSON) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `spair diagnose`.
pub fn run(args: DiagnoseArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.action {
        DiagnoseAction::Train(a) => train(a),
        DiagnoseAction::Run(a) => run_model(a),
        DiagnoseAction::Eval(a) => super::diagnose_eval::eval(a),
    }
}

pub(super) fn params_and_options(
    a: &FitArgs,
) -> anyhow::Result<(HdpVarHmmParams, DiagnoserOptions)> {
    let params = a.hmm.params();
    params.checked()?;
    let options = DiagnoserOptions {
        standardize: !a.no_standardize,
        downsample: a.downsample,
        calibration_folds: a.calibration_folds,
        unknown_margin: a.unknown_margin,
        unknown_sd_floor: a.unknown_sd_floor,
        tare_s: a.tare,
    };
    options.check()?;
    Ok((params, options))
}

pub(super) fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// Read the `file,label` table.
fn read_label_table(path: &Path) -> anyhow::Result<Vec<(String, String)>> {
    let mut rdr = csv::Reader::from_path(path)
        .with_context(|| format!("reading labels {}", path.display()))?;
    let header = rdr.headers()?.clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.trim() == name)
            .with_context(|| {
                format!(
                    "{}: line 1: needs columns `file` and `label`, has {:?}",
                    path.display(),
                    header.iter().collect::<Vec<_>>()
                )
            })
    };
    let (fi, li) = (col("file")?, col("label")?);
    let mut out = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: line {}", path.display(), i + 2))?;
        let (Some(f), Some(l)) = (rec.get(fi), rec.get(li)) else {
            bail!("{}: line {}: missing field", path.display(), i + 2);
        };
        out.push((f.trim().to_string(), l.trim().to_string()));
    }
    Ok(out)
}

/// Read every file and label it.
pub(super) fn read_windows(a: &FitArgs) -> anyhow::Result<Vec<LabelledWindow>> {
    let src = &a.labels;
    let spec = CsvSpec {
        columns: Some(a.columns.clone()),
        time_column: a.time_column.clone(),
        label_columns: src.label_column.iter().cloned().collect(),
        text_columns: vec![],
    };
    let table = match &src.labels {
        Some(p) => Some(read_label_table(p)?),
        None => None,
    };
    let rules: Vec<(String, String)> = src
        .label_match
        .iter()
        .map(|r| {
            r.split_once('=')
                .map(|(s, l)| (s.to_string(), l.trim().to_string()))
                .filter(|(s, l)| !s.is_empty() && !l.is_empty())
                .with_context(|| format!("--label-match `{r}`: expected SUBSTRING=LABEL"))
        })
        .collect::<Result<_, _>>()?;
    let mut windows = Vec::with_capacity(a.files.len());
    for f in &a.files {
        let rec = crate::cli::bag::read_input(f, &spec, &a.bag)?;
        let name = f.display().to_string();
        let label = if let Some(col) = &src.label_column {
            let v = &rec.labels[0];
            let first = v[0];
            if let Some(other) = v.iter().find(|&&x| x != first) {
                bail!(
                    "{name}: label column `{col}` holds {first} and {other}; a window has one label"
                );
            }
            first.to_string()
        } else if let Some(t) = &table {
            let by_path: Vec<&(String, String)> = t.iter().filter(|(p, _)| *p == name).collect();
            let hits = if by_path.is_empty() {
                t.iter().filter(|(p, _)| *p == file_name(f)).collect()
            } else {
                by_path
            };
            match hits.as_slice() {
                [one] => one.1.clone(),
                [] => bail!(
                    "{name}: no row for this file in {} (match by path or file name)",
                    src.labels.as_deref().unwrap_or(Path::new("")).display()
                ),
                _ => bail!("{name}: several rows match this file in the labels table"),
            }
        } else if !rules.is_empty() {
            let n = file_name(f);
            match rules.iter().find(|(s, _)| n.contains(s.as_str())) {
                Some((_, l)) => l.clone(),
                None => bail!("{name}: no --label-match rule matches the file name"),
            }
        } else {
            f.parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .with_context(|| format!("{name}: no directory name to use as label"))?
        };
        windows.push(LabelledWindow {
            name,
            series: rec.series,
            label,
        });
    }
    Ok(windows)
}

pub(super) fn class_counts(windows: &[LabelledWindow]) -> String {
    let mut names: Vec<&str> = windows.iter().map(|w| w.label.as_str()).collect();
    names.sort();
    names.dedup();
    names
        .iter()
        .map(|n| format!("{n} ({})", windows.iter().filter(|w| w.label == *n).count()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn train(a: TrainArgs) -> anyhow::Result<std::process::ExitCode> {
    let (params, options) = params_and_options(&a.fit)?;
    let windows = read_windows(&a.fit)?;
    let start = Instant::now();
    let model = HmmDiagnoser::train(&windows, &a.fit.time_column, &params, &options)?;
    model_file::save(&a.out, &model)?;
    println!(
        "trained {} classes on {} windows in {:.1} s: {}",
        model.classes.len(),
        windows.len(),
        start.elapsed().as_secs_f64(),
        class_counts(&windows)
    );
    println!(
        "calibration: {} ({} folds), λ = {:.3}, log loss {:.3}, accuracy {:.3}",
        model.calibration.method,
        model.calibration.folds,
        model.calibration.exponent,
        model.calibration.log_loss,
        model.calibration.accuracy
    );
    for c in &model.classes {
        println!(
            "  {:<24} {:>3} windows, scores min {:.3} mean {:.3} sd {:.3}, unknown below {:.3}",
            c.label, c.windows, c.score_min, c.score_mean, c.score_sd, c.unknown_threshold
        );
    }
    println!("wrote {}", a.out.display());
    Ok(std::process::ExitCode::SUCCESS)
}

fn run_model(a: RunArgs) -> anyhow::Result<std::process::ExitCode> {
    let model: HmmDiagnoser = model_file::load(&a.model)?;
    model.validate()?;
    let spec = CsvSpec {
        columns: Some(model.columns.clone()),
        time_column: model.time_column.clone(),
        label_columns: Vec::new(),
        text_columns: vec![],
    };
    let names = model.class_names();
    let mut out = String::new();
    for f in &a.files {
        let rec = crate::cli::bag::read_input(f, &spec, &a.bag)?;
        let name = f.display().to_string();
        let d = model.diagnose(&name, &rec.series)?;
        let ll: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .zip(&d.scores)
            .map(|(n, s)| (n.clone(), json!(s)))
            .collect();
        let pr: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .zip(&d.probabilities)
            .map(|(n, p)| (n.clone(), json!(p)))
            .collect();
        let line = json!({
            "file": name,
            "label": d.label.as_deref().unwrap_or("unknown"),
            "best_class": d.best_class,
            "confidence": d.confidence,
            "samples": d.samples,
            "log_likelihood_per_sample": ll,
            "probabilities": pr,
        });
        out.push_str(&serde_json::to_string(&line)?);
        out.push('\n');
    }
    match &a.out {
        Some(p) => model_file::write_atomic(p, out.as_bytes())?,
        None => print!("{out}"),
    }
    Ok(std::process::ExitCode::SUCCESS)
}
