//! `spair navigate`: navigation recovery learned from demonstrations on the
//! simulated Scitos G5 (Del Duchetto et al., RA-L 2018; see
//! `spair::sim::scitos` and `spair::recovery::nav_gp`).
//!
//! * `experiment --scenario door|corner` — the paper's detection and recovery
//!   curves per waypoint pair → `DIR/report.json` and SVG figures.
//! * `run --route w1,w2,...` — drive a route repeatedly with online learning:
//!   GP detector, GP recovery asking the operator for demonstrations.

use crate::model_file::write_atomic;
use crate::nav::plot::{plot_curves, plot_trajectories, Curve, PathLayer};
use crate::nav::{OccupancyGrid, TopoMap};
use crate::sim::scitos::experiment::{run_pair, ExperimentConfig, PairReport, Scenario};
use crate::sim::scitos::online::learn_online;
use crate::sim::scitos::{Driver, NavEnv, NavLimits, ScitosBase, ScitosConfig};
use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};

/// Arguments of `spair navigate`.
#[derive(Debug, Args)]
pub struct NavigateArgs {
    /// What to do.
    #[command(subcommand)]
    pub what: NavigateCommand,
}

/// The scenario on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ScenarioArg {
    /// Narrow doors (w1↔w2, w3↔w4).
    Door,
    /// Goal close to a corner (w5↔w6).
    Corner,
}

/// Files of the world.
#[derive(Debug, Args)]
pub struct WorldFiles {
    /// Map (ROS map_server YAML).
    #[arg(long, default_value = "demos/maps/lab.yaml")]
    pub map: PathBuf,
    /// Topological map (YAML).
    #[arg(long, default_value = "demos/maps/lab_topo.yaml")]
    pub topo: PathBuf,
    /// Robot URDF.
    #[arg(long, default_value = "robots/scitos.urdf")]
    pub urdf: PathBuf,
}

/// Navigation commands.
#[derive(Debug, Subcommand)]
pub enum NavigateCommand {
    /// Detection and recovery experiments of the paper on one scenario.
    Experiment {
        /// Scenario.
        #[arg(long, value_enum)]
        scenario: ScenarioArg,
        /// Test failure runs per waypoint pair (half per direction).
        #[arg(long, default_value_t = 20)]
        runs: usize,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Detector training sizes (failure observations).
        #[arg(long, value_delimiter = ',', default_value = "5,10,20,30,40")]
        train_sizes: Vec<usize>,
        /// Recovery training sizes (demonstrations).
        #[arg(long, value_delimiter = ',', default_value = "5,10,15,20,25,30,35")]
        demo_sizes: Vec<usize>,
        /// Skip the nominal-stack baseline.
        #[arg(long)]
        no_baseline: bool,
        #[command(flatten)]
        files: WorldFiles,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Drive a route repeatedly with the learned recoveries on (online learning).
    Run {
        /// Route as waypoint names (consecutive ones joined by an edge).
        #[arg(long, value_delimiter = ',', default_value = "w5,w6,w5,w1,w2,w3,w4")]
        route: Vec<String>,
        /// Times the route is driven (learning carries over).
        #[arg(long, default_value_t = 4)]
        laps: usize,
        /// Scan window of the detector and the regressor.
        #[arg(long, default_value_t = 10)]
        window: usize,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[command(flatten)]
        files: WorldFiles,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

fn load_env(files: &WorldFiles) -> anyhow::Result<NavEnv> {
    let grid = OccupancyGrid::load(&files.map)?;
    let topo = TopoMap::load(&files.topo)?;
    let base = ScitosBase::from_urdf(&files.urdf, NavLimits::default())?;
    Ok(NavEnv::new(grid, topo, base, ScitosConfig::default())?)
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    let bytes = serde_json::to_vec_pretty(value)?;
    write_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Bounding box of the pair's waypoints, grown by `margin`.
fn region(env: &NavEnv, names: &[&str], margin: f64) -> [f64; 4] {
    let mut r = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for n in names {
        if let Ok(n) = env.topo.node(n) {
            r = [r[0].min(n.x), r[1].max(n.x), r[2].min(n.y), r[3].max(n.y)];
        }
    }
    let g = env.grid.geometry;
    let (w, h) = (
        g.width as f64 * g.resolution,
        g.height as f64 * g.resolution,
    );
    [
        (r[0] - margin).max(g.origin[0]),
        (r[1] + margin).min(g.origin[0] + w),
        (r[2] - margin).max(g.origin[1]),
        (r[3] + margin).min(g.origin[1] + h),
    ]
}

fn print_pair(p: &PairReport) {
    println!("pair {} (window {})", p.pair, p.window);
    for f in &p.frequency {
        println!(
            "  failures of the nominal stack on {}: {}/{} runs",
            f.edge, f.failures, f.runs
        );
    }
    println!(
        "  training failures {}, test failure runs {}, test runs without failure {}",
        p.train_failures, p.test_failures, p.test_nominal
    );
    println!("  detection: failures_learned  pos/neg  sensitivity  precision  (tp fp missed)  lead_s  fit_s");
    for d in &p.detection {
        println!(
            "    {:>3}  {:>4}/{:<4}  {:.3}  {:.3}  ({} {} {})  {:.2}  {:.3}",
            d.train_failures,
            d.positives,
            d.negatives,
            d.sensitivity,
            d.precision,
            d.tp,
            d.fp,
            d.missed,
            d.mean_lead,
            d.fit_seconds
        );
    }
    println!(
        "  demonstrations: {} given, {} reached the goal",
        p.demonstrations_given, p.demonstrations_reached
    );
    println!("  recovery: demonstrations  points  success  (ok/runs)  fit_s  length_scale  noise");
    for r in &p.recovery {
        println!(
            "    {:>3}  {:>4}  {:.3}  ({}/{})  {:.3}  {:.2}  {:.3}",
            r.demonstrations,
            r.training_points,
            r.success,
            r.successes,
            r.runs,
            r.fit_seconds,
            r.length_scale,
            r.noise_std
        );
    }
    if let Some(b) = p.baseline_success {
        println!("  baseline (nominal stack left alone from the failure states): success {b:.3}");
    }
}

/// Run `spair navigate`.
pub fn run(args: NavigateArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.what {
        NavigateCommand::Experiment {
            scenario,
            runs,
            seed,
            train_sizes,
            demo_sizes,
            no_baseline,
            files,
            out,
        } => {
            anyhow::ensure!(runs >= 2, "--runs must be at least 2 (one per direction)");
            let env = load_env(&files)?;
            let scenario = match scenario {
                ScenarioArg::Door => Scenario::Door,
                ScenarioArg::Corner => Scenario::Corner,
            };
            let cfg = ExperimentConfig {
                runs,
                train_sizes,
                demo_sizes,
                baseline: !no_baseline,
                ..ExperimentConfig::paper(scenario, seed)
            };
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let wall = std::time::Instant::now();
            let mut pairs = Vec::new();
            for (i, pair) in scenario.pairs().iter().enumerate() {
                let rep = run_pair(&env, &cfg, pair, i)?;
                print_pair(&rep);
                let names = [pair.0.as_str(), pair.1.as_str()];
                let file = out.join(format!("trajectories-{}.svg", rep.pair));
                plot_trajectories(
                    &file,
                    &format!(
                        "{}: nominal until the failure, demonstrations, GP recoveries",
                        rep.pair
                    ),
                    &env.grid,
                    region(&env, &names, 1.0),
                    &[
                        PathLayer {
                            label: "nominal (test failures)".into(),
                            colour: 7,
                            paths: rep.failure_paths.clone(),
                        },
                        PathLayer {
                            label: "demonstrated".into(),
                            colour: 0,
                            paths: rep.demo_paths.clone(),
                        },
                        PathLayer {
                            label: "recovered (GP)".into(),
                            colour: 2,
                            paths: rep.recovered_paths.clone(),
                        },
                    ],
                    &names
                        .iter()
                        .filter_map(|n| env.topo.node(n).ok().map(|t| (t.name.clone(), t.x, t.y)))
                        .collect::<Vec<_>>(),
                )?;
                pairs.push(rep);
            }
            let det_curves: Vec<Curve> = pairs
                .iter()
                .flat_map(|p| {
                    [
                        Curve {
                            label: format!("{} sensitivity", p.pair),
                            points: p
                                .detection
                                .iter()
                                .map(|d| (d.train_failures as f64, d.sensitivity))
                                .collect(),
                        },
                        Curve {
                            label: format!("{} precision", p.pair),
                            points: p
                                .detection
                                .iter()
                                .map(|d| (d.train_failures as f64, d.precision))
                                .collect(),
                        },
                    ]
                })
                .collect();
            plot_curves(
                &out.join("detection.svg"),
                "GP failure detection",
                "failure observations",
                &det_curves,
            )?;
            let rec_curves: Vec<Curve> = pairs
                .iter()
                .map(|p| Curve {
                    label: format!("{} success", p.pair),
                    points: p
                        .recovery
                        .iter()
                        .map(|r| (r.demonstrations as f64, r.success))
                        .collect(),
                })
                .collect();
            plot_curves(
                &out.join("recovery.svg"),
                "GP recovery",
                "demonstrations",
                &rec_curves,
            )?;
            let report = serde_json::json!({
                "scenario": scenario,
                "config": cfg,
                "pairs": pairs,
                "wall_seconds": wall.elapsed().as_secs_f64(),
            });
            write_json(&out.join("report.json"), &report)?;
            // The self-contained page: the tables of report.json and the SVGs beside it.
            crate::report::from_json(&out.join("report.json"))?.write(&out.join("report.html"))?;
            println!(
                "wrote {} ({:.1} s)",
                out.join("report.json").display(),
                wall.elapsed().as_secs_f64()
            );
            Ok(std::process::ExitCode::SUCCESS)
        }
        NavigateCommand::Run {
            route,
            laps,
            window,
            seed,
            files,
            out,
        } => {
            anyhow::ensure!(laps >= 1, "--laps must be at least 1");
            let env = load_env(&files)?;
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let (reports, last) = learn_online(&env, &route, laps, window, seed)?;
            println!("lap  succeeded  time_s  anomalies  operator_signalled  detected(confirmed/rejected)  demonstrations  gp_recoveries");
            for r in &reports {
                println!(
                    "{:>3}  {:<9}  {:>6.1}  {:>9}  {:>18}  {:>13}/{:<13}  {:>14}  {:>13}",
                    r.lap,
                    r.succeeded,
                    r.time,
                    r.anomalies,
                    r.noticed_by_operator,
                    r.detected_confirmed,
                    r.detected_rejected,
                    r.demonstrations,
                    r.gp_recoveries
                );
            }
            let seg = |d: Driver| -> Vec<Vec<(f64, f64)>> {
                let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
                let mut prev = None;
                for t in &last.trace {
                    if t.driver == d {
                        if prev != Some(d) {
                            out.push(Vec::new());
                        }
                        if let Some(p) = out.last_mut() {
                            p.push((t.x, t.y));
                        }
                    }
                    prev = Some(t.driver);
                }
                out
            };
            let names: Vec<&str> = route.iter().map(String::as_str).collect();
            plot_trajectories(
                &out.join("last-lap.svg"),
                &format!("lap {}: nominal, teleoperated, GP recovery", laps - 1),
                &env.grid,
                region(&env, &names, 1.0),
                &[
                    PathLayer {
                        label: "nominal".into(),
                        colour: 7,
                        paths: seg(Driver::Nominal),
                    },
                    PathLayer {
                        label: "teleoperated".into(),
                        colour: 0,
                        paths: seg(Driver::Teleop),
                    },
                    PathLayer {
                        label: "recovered (GP)".into(),
                        colour: 2,
                        paths: seg(Driver::Recovery),
                    },
                ],
                &names
                    .iter()
                    .filter_map(|n| env.topo.node(n).ok().map(|t| (t.name.clone(), t.x, t.y)))
                    .collect::<Vec<_>>(),
            )?;
            write_json(
                &out.join("run.json"),
                &serde_json::json!({ "route": route, "seed": seed, "window": window, "laps": reports }),
            )?;
            println!("wrote {}", out.join("run.json").display());
            Ok(std::process::ExitCode::SUCCESS)
        }
    }
}
