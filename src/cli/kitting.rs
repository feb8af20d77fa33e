//! `spair kitting record`: record demonstrations in the simulated Baxter kitting
//! world (see `spair::sim::baxter`).

use anyhow::Context;
use clap::{Args, Subcommand};
use spair::model_file::write_atomic;
use spair::plot::{plot_segmentation, SegmentationPanel};
use spair::signal::{TimeSeries, IMP_FEATURE_NAMES};
use spair::sim::baxter::record::csv_columns;
use spair::sim::baxter::{record_run, AnomalyRates, RunParams, Skill};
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
    Record {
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
    },
    /// The whole IMP/SPAIR pipeline: demonstrate → segment → learn IMPs →
    /// train monitor and diagnoser → evaluation trials with injected anomalies,
    /// detection, diagnosis and recovery → `DIR/report.json`, SVG plots.
    Run(super::kitting_run::KittingRunArgs),
    /// Draw recorded end-effector trajectories: top (x–y) and side (x–z) views, SVG.
    Plot(super::kitting_plot::PlotArgs),
}

/// Run `spair kitting`.
pub fn run(args: KittingArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.what {
        KittingCommand::Run(a) => super::kitting_run::run(a),
        KittingCommand::Plot(p) => super::kitting_plot::run(p),
        what => record(what),
    }
}

/// `spair kitting record`.
fn record(what: KittingCommand) -> anyhow::Result<std::process::ExitCode> {
    let KittingCommand::Record {
        demos,
        anomalies,
        seed,
        rate,
        substeps,
        objects,
        urdf,
        out,
    } = what
    else {
        anyhow::bail!("not a `kitting record` command");
    };
    let rates = AnomalyRates::parse(&anomalies)?;
    anyhow::ensure!(
        (1..=6).contains(&objects),
        "--objects must be 1..6, got {objects}"
    );
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut runs = Vec::new();
    for k in 0..demos {
        let mut p = RunParams::new(urdf.clone(), seed + k as u64);
        p.rate = rate;
        p.substeps = substeps;
        p.objects = objects;
        p.anomalies = rates.clone();
        let wall = std::time::Instant::now();
        let run = record_run(&p)?;
        let secs = wall.elapsed().as_secs_f64();
        let stem = format!("run_{k:03}");
        let csv_path = out.join(format!("{stem}.csv"));
        write_atomic(&csv_path, run.csv.as_bytes())?;
        let data: Vec<f64> = run.features.iter().flatten().copied().collect();
        let cols = IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
        let series = TimeSeries::new(run.time.clone(), cols, data).map_err(anyhow::Error::msg)?;
        let truth: Vec<i64> = run
            .anomalies
            .iter()
            .fold(vec![0; run.time.len()], |mut v, a| {
                let end = a.start_time + a.duration.unwrap_or(f64::INFINITY);
                for (i, t) in run.time.iter().enumerate() {
                    if *t >= a.start_time && *t < end.max(a.start_time + 0.5) {
                        v[i] = 1;
                    }
                }
                v
            });
        plot_segmentation(
            &out.join(format!("{stem}.svg")),
            &[SegmentationPanel {
                title: format!("{stem}: IMP features, bands = skills, strip = anomaly"),
                series: &series,
                states: &run.skill_ids,
                truth: Some(&truth),
            }],
        )?;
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
    let skills: Vec<_> = Skill::ALL
        .iter()
        .map(|s| serde_json::json!({"id": s.id(), "name": s.name()}))
        .collect();
    let manifest = serde_json::json!({
        "spair_version": env!("CARGO_PKG_VERSION"),
        "seed": seed,
        "parameters": {
            "rate_hz": rate, "substeps": substeps, "objects": objects,
            "anomalies": anomalies, "urdf": urdf,
            "noise": spair::sim::baxter::sensors::SensorNoise::default(),
        },
        "objects": spair::sim::baxter::world::kitting_objects(),
        "skills": skills,
        "columns": csv_columns(),
        "units": "time s; fx..fz N and mx..mz N m (wrench on the hand side of the wrist F/T sensor, right_hand frame, with bias and noise); taxel_* N (pad l / r, row-major r*4+c, 7 rows along the finger, 4 columns, 4 mm pitch); ee_* right_gripper pose in base (m, quaternion x y z w) and twist (m/s, rad/s, base frame); q_* rad, qd_* rad/s, effort_* N m (PD law, clamped at URDF limits); gripper_l/r finger positions m; gripper_closed and grasped 0/1; anomaly 1 while an injected anomaly is active (natural failures — nature \"natural\", e.g. fingers that knock the object over on the descent — are logged in the manifest only); f_norm..tactile_r_std the IMP features",
        "camera": "replaced by the ground-truth object pose plus Gaussian noise",
        "runs": runs,
    });
    write_atomic(
        &out.join("manifest.json"),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    Ok(std::process::ExitCode::SUCCESS)
}
