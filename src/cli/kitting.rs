//! `spair kitting record`: record demonstrations in the simulated Baxter kitting
//! world (see `spair::sim::baxter`).

use anyhow::Context;
use clap::{Args, Subcommand};
use spair::model_file::write_atomic;
use spair::plot::{plot_segmentation, SegmentationPanel};
use spair::signal::{TimeSeries, IMP_FEATURE_NAMES};
use spair::sim::baxter::record::csv_columns;
use spair::sim::baxter::{record_run, AnomalyRates, RunOutput, RunParams, Skill};
use std::path::PathBuf;

/// Arguments of `spair kitting`.
#[derive(Debug, Args)]
pub struct KittingArgs {
    /// What to do.
    #[command(subcommand)]
    pub what: KittingCommand,
}

/// Kitting-world commands.
#[derive(Debug, Subcommand)]
pub enum KittingCommand {
    /// Record runs (six objects each): one CSV and one feature SVG per run and a
    /// `manifest.json` with the injected anomalies (ground truth).
    Record(RecordArgs),
    /// The whole IMP/SPAIR pipeline: demonstrate → segment → learn IMPs →
    /// train monitor and diagnoser → evaluation trials with injected anomalies,
    /// detection, diagnosis and recovery → `DIR/report.json`, SVG plots.
    Run(super::kitting_run::KittingRunArgs),
    /// Draw recorded end-effector trajectories: top (x–y) and side (x–z) views, SVG.
    Plot(super::kitting_plot::PlotArgs),
}

/// Arguments of `spair kitting record`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// Number of runs.
    #[arg(long, default_value_t = 1)]
    demos: usize,
    /// Anomalies as `TYPE:RATE,...` (per-object probability; types:
    /// human_collision, slip, tool_collision, wall_collision, missed_grasp).
    #[arg(long, default_value = "")]
    anomalies: String,
    /// Seed (run k uses seed + k).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Sensor rate, Hz (physics runs at rate × substeps).
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Physics steps per sensor sample.
    #[arg(long, default_value_t = 2)]
    substeps: usize,
    /// Objects per run (1–6).
    #[arg(long, default_value_t = 6)]
    objects: usize,
    /// Robot URDF.
    #[arg(long, default_value = "robots/baxter.urdf")]
    urdf: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// Run `spair kitting`.
pub fn run(args: KittingArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.what {
        KittingCommand::Run(a) => super::kitting_run::run(a),
        KittingCommand::Plot(p) => super::kitting_plot::run(p),
        KittingCommand::Record(a) => record(a),
    }
}

/// `spair kitting record`.
fn record(a: RecordArgs) -> anyhow::Result<std::process::ExitCode> {
    let rates = AnomalyRates::parse(&a.anomalies)?;
    anyhow::ensure!(
        (1..=6).contains(&a.objects),
        "--objects must be 1..6, got {}",
        a.objects
    );
    let out = &a.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut runs = Vec::new();
    for k in 0..a.demos {
        let mut p = RunParams::new(a.urdf.clone(), a.seed + k as u64);
        p.rate = a.rate;
        p.substeps = a.substeps;
        p.objects = a.objects;
        p.anomalies = rates.clone();
        let wall = std::time::Instant::now();
        let run = record_run(&p)?;
        let secs = wall.elapsed().as_secs_f64();
        let stem = format!("run_{k:03}");
        write_atomic(&out.join(format!("{stem}.csv")), run.csv.as_bytes())?;
        plot_run(&out.join(format!("{stem}.svg")), &stem, &run)?;
        eprintln!(
            "{stem}: {:.1} s simulated in {secs:.2} s (real-time factor {:.1}), {} anomalies",
            run.sim_time,
            run.sim_time / secs.max(1e-9),
            run.anomalies.len()
        );
        runs.push(serde_json::json!({
            "file": format!("{stem}.csv"),
            "seed": p.seed,
            "rows": run.time.len(),
            "sim_time_s": run.sim_time,
            "anomalies": run.anomalies,
            "arrivals": run.arrivals,
        }));
    }
    write_atomic(
        &out.join("manifest.json"),
        serde_json::to_string_pretty(&manifest(&a, runs))?.as_bytes(),
    )?;
    Ok(std::process::ExitCode::SUCCESS)
}

/// 1 on the samples where an injected anomaly is active (shown for at least 0.5 s).
fn anomaly_strip(run: &RunOutput) -> Vec<i64> {
    let mut strip = vec![0; run.time.len()];
    for a in &run.anomalies {
        let end = a.start_time + a.duration.unwrap_or(f64::INFINITY);
        for (i, t) in run.time.iter().enumerate() {
            if *t >= a.start_time && *t < end.max(a.start_time + 0.5) {
                strip[i] = 1;
            }
        }
    }
    strip
}

/// The run's IMP features with skill bands and the anomaly strip, as an SVG.
fn plot_run(path: &std::path::Path, stem: &str, run: &RunOutput) -> anyhow::Result<()> {
    let data: Vec<f64> = run.features.iter().flatten().copied().collect();
    let cols = IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
    let series = TimeSeries::new(run.time.clone(), cols, data)?;
    plot_segmentation(
        path,
        &[SegmentationPanel {
            title: format!("{stem}: IMP features, bands = skills, strip = anomaly"),
            series: &series,
            states: &run.skill_ids,
            truth: Some(&anomaly_strip(run)),
        }],
    )?;
    Ok(())
}

/// `manifest.json`: the recording parameters, the world's objects and skills, the
/// columns with their units, and per run its seed and injected anomalies.
fn manifest(a: &RecordArgs, runs: Vec<serde_json::Value>) -> serde_json::Value {
    let skills: Vec<_> = Skill::ALL
        .iter()
        .map(|s| serde_json::json!({"id": s.id(), "name": s.name()}))
        .collect();
    serde_json::json!({
        "spair_version": env!("CARGO_PKG_VERSION"),
        "seed": a.seed,
        "parameters": {
            "rate_hz": a.rate, "substeps": a.substeps, "objects": a.objects,
            "anomalies": a.anomalies, "urdf": a.urdf,
            "noise": spair::sim::baxter::sensors::SensorNoise::default(),
        },
        "objects": spair::sim::baxter::world::kitting_objects(),
        "skills": skills,
        "columns": csv_columns(),
        "units": UNITS,
        "camera": "replaced by the ground-truth object pose plus Gaussian noise",
        "runs": runs,
    })
}

/// What the recorded columns are, and in which units.
const UNITS: &str = "time s; fx..fz N and mx..mz N m (wrench on the hand side of the wrist F/T sensor, right_hand frame, with bias and noise); taxel_* N (pad l / r, row-major r*4+c, 7 rows along the finger, 4 columns, 4 mm pitch); ee_* right_gripper pose in base (m, quaternion x y z w) and twist (m/s, rad/s, base frame); q_* rad, qd_* rad/s, effort_* N m (PD law, clamped at URDF limits); gripper_l/r finger positions m; gripper_closed and grasped 0/1; anomaly 1 while an injected anomaly is active (natural failures — nature \"natural\", e.g. fingers that knock the object over on the descent — are logged in the manifest only); f_norm..tactile_r_std the IMP features";
