//! `spair ms2l`: MS2L self-supervised navigation (see `spair::ms2l` and
//! `spair::experiments::ms2l`) — DAgger
//! iterations, β ablation and the sensor / human / learned comparison, written
//! to `DIR/report.json` with SVG figures.

use anyhow::Context;
use clap::Args;
use spair::experiments::ms2l::diagnose::diagnose;
use spair::experiments::ms2l::plot::{plot_histograms, plot_paths};
use spair::experiments::ms2l::{run_baselines, run_experiment, Ms2lParams, Report};
use spair::model_file::write_atomic;
use spair::sim::ms2l::{Ms2lWorld, WorldKind};
use std::path::PathBuf;

/// Arguments of `spair ms2l`.
#[derive(Debug, Args)]
pub struct Ms2lArgs {
    /// Training world.
    #[arg(long, value_enum, default_value_t = WorldKind::Hallway)]
    pub world: WorldKind,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// DAgger iterations (1 human pre-training + self-supervised ones; default 5).
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Seconds of driving per iteration (at the 10 Hz control rate; default 250).
    #[arg(long)]
    pub iteration_seconds: Option<f64>,
    /// Seconds per test run (default: the iteration length).
    #[arg(long)]
    pub test_seconds: Option<f64>,
    /// Test runs per policy and world (default 3).
    #[arg(long)]
    pub test_runs: Option<usize>,
    /// γ of Eq. 3 (default 0.8).
    #[arg(long)]
    pub gamma: Option<f64>,
    /// τ of Eq. 4 (default 0.00025).
    #[arg(long)]
    pub tau: Option<f64>,
    /// Recording threshold β (default 0.99).
    #[arg(long)]
    pub beta: Option<f64>,
    /// Training epochs of π_p and π_r per DAgger iteration (default: the networks').
    #[arg(long)]
    pub epochs: Option<usize>,
    /// A JSON file of parameters (any subset of `report.json`'s `params`,
    /// e.g. `{"human": {"delay": 6}}`); the other flags override it.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Run only the baselines (sensor policy and human in every world) and
    /// write `DIR/baselines.json`.
    #[arg(long)]
    pub baselines_only: bool,
    /// Run only the behaviour-cloning diagnostics (π_p trained on the sensor
    /// policy's and on the human's own collection run, driving alone) in the
    /// training world and write `DIR/diagnose.json`.
    #[arg(long)]
    pub diagnose: bool,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `spair ms2l`.
pub fn run(a: Ms2lArgs) -> anyhow::Result<std::process::ExitCode> {
    let d: Ms2lParams = match &a.params {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            serde_json::from_str(&text).with_context(|| format!("parsing {}", f.display()))?
        }
        None => Ms2lParams::default(),
    };
    let iteration_seconds = a.iteration_seconds.unwrap_or(d.iteration_seconds);
    let mut p = Ms2lParams {
        seed: a.seed.unwrap_or(d.seed),
        iterations: a.iterations.unwrap_or(d.iterations),
        iteration_seconds,
        test_seconds: a.test_seconds.unwrap_or(iteration_seconds),
        test_runs: a.test_runs.unwrap_or(d.test_runs),
        gamma: a.gamma.unwrap_or(d.gamma),
        tau: a.tau.unwrap_or(d.tau),
        beta: a.beta.unwrap_or(d.beta),
        ..d
    };
    p.net.epochs = a.epochs.unwrap_or(p.net.epochs);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let wall = std::time::Instant::now();
    if a.baselines_only {
        return baselines(&a, &p);
    }
    if a.diagnose {
        let rows = diagnose(a.world, &p, &mut |line| eprintln!("[ms2l] {line}"))?;
        let rp = a.out.join("diagnose.json");
        write_atomic(&rp, &serde_json::to_vec_pretty(&rows)?)
            .with_context(|| format!("writing {}", rp.display()))?;
        return Ok(std::process::ExitCode::SUCCESS);
    }
    let report = run_experiment(a.world, &p, &mut |line| eprintln!("[ms2l] {line}"))?;
    let json = serde_json::to_vec_pretty(&report)?;
    let rp = a.out.join("report.json");
    write_atomic(&rp, &json).with_context(|| format!("writing {}", rp.display()))?;
    plot_histograms(&a.out.join("recorded_velocities.svg"), &report.iterations)?;
    plot_paths(
        &a.out.join("test_paths.svg"),
        &Ms2lWorld::new(a.world).maps,
        &report.paths,
    )?;

    println!(
        "MS2L, training world {}, seed {} ({:.0} s wall)",
        a.world.name(),
        p.seed,
        wall.elapsed().as_secs_f64()
    );
    print_iterations(&report, &p);
    print_comparison(&report, &p);
    println!("wrote {}", a.out.display());
    Ok(std::process::ExitCode::SUCCESS)
}

/// `--baselines-only`: the sensor policy and the human in every world.
fn baselines(a: &Ms2lArgs, p: &Ms2lParams) -> anyhow::Result<std::process::ExitCode> {
    let rows = run_baselines(p, &mut |line| eprintln!("[ms2l] {line}"))?;
    let rp = a.out.join("baselines.json");
    write_atomic(&rp, &serde_json::to_vec_pretty(&rows)?)
        .with_context(|| format!("writing {}", rp.display()))?;
    println!(
        "seed {}, {} test runs of {} s:",
        p.seed, p.test_runs, p.test_seconds
    );
    for r in &rows {
        println!(
            "{:<13} {:<6} mean distance {:>6.1} m, runs {:?}",
            r.world.name(),
            r.policy,
            r.mean_distance,
            r.distances
                .iter()
                .map(|d| (d * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
    }
    Ok(std::process::ExitCode::SUCCESS)
}

/// Table I and Table II on the terminal.
fn print_iterations(report: &Report, p: &Ms2lParams) {
    println!(
        "iteration | driver  | distance (m) | time (s) | end        | recorded / seen | ratio"
    );
    for r in &report.iterations {
        println!(
            "{:>9} | {:<7} | {:>12.1} | {:>8.1} | {:<10} | {:>7} / {:<6} | {:>5.1} %",
            r.iteration,
            r.driver,
            r.distance,
            r.time,
            format!("{:?}", r.end),
            r.recorded,
            r.seen,
            100.0 * r.ratio
        );
    }
    if !report.beta_ablation.is_empty() {
        println!("β ablation (after iteration {}):", p.ablation_after);
        for b in &report.beta_ablation {
            println!(
                "  β = {:<4}: recorded {:>5} / {:<5} ({:>5.1} %), retrained test distance {:.1} m",
                b.beta,
                b.recorded,
                b.seen,
                100.0 * b.ratio,
                b.test_distance
            );
        }
    }
}

/// Table III and the target checks on the terminal.
fn print_comparison(report: &Report, p: &Ms2lParams) {
    println!(
        "mean distance before collision (m), {} test runs:",
        p.test_runs
    );
    println!("world         | sensor | human | learned");
    for wk in WorldKind::ALL {
        let d = |pol: &str| {
            report
                .comparison
                .iter()
                .find(|c| c.world == wk && c.policy == pol)
                .map(|c| c.mean_distance)
                .unwrap_or(f64::NAN)
        };
        println!(
            "{:<13} | {:>6.1} | {:>5.1} | {:>7.1}",
            wk.name(),
            d("sensor"),
            d("human"),
            d("learned")
        );
    }
    let t = &report.targets;
    println!(
        "targets: hallway learned/sensor = {:.2} (≥ 2.5), noisy learned/human = {:.2} (≥ 1), classroom learned/sensor = {:.2} (≥ 1), max recorded ratio = {:.1} % (≤ 11 %)",
        t.hallway_learned_over_sensor,
        t.noisy_learned_over_human,
        t.classroom_learned_over_sensor,
        100.0 * t.max_recorded_ratio
    );
}
