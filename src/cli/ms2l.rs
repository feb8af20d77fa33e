//! `spair ms2l`: MS2L self-supervised navigation (see `spair::ms2l` and
//! `spair::experiments::ms2l`) — DAgger
//! iterations, β ablation and the sensor / human / learned comparison, written
//! to `DIR/report.json` with SVG figures.

use anyhow::Context;
use clap::Args;
use spair::experiments::ms2l::plot::{plot_histograms, plot_paths};
use spair::experiments::ms2l::{run_experiment, Ms2lParams, Report};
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
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// DAgger iterations (1 human pre-training + self-supervised ones).
    #[arg(long, default_value_t = 5)]
    pub iterations: usize,
    /// Seconds of driving per iteration (at the 10 Hz control rate).
    #[arg(long, default_value_t = 250.0)]
    pub iteration_seconds: f64,
    /// Seconds per test run (default: the iteration length).
    #[arg(long)]
    pub test_seconds: Option<f64>,
    /// Test runs per policy and world.
    #[arg(long, default_value_t = 3)]
    pub test_runs: usize,
    /// γ of Eq. 3.
    #[arg(long, default_value_t = 0.8)]
    pub gamma: f64,
    /// τ of Eq. 4.
    #[arg(long, default_value_t = 0.00025)]
    pub tau: f64,
    /// Recording threshold β.
    #[arg(long, default_value_t = 0.99)]
    pub beta: f64,
    /// Training epochs of π_p and π_r.
    #[arg(long, default_value_t = 100)]
    pub epochs: usize,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `spair ms2l`.
pub fn run(a: Ms2lArgs) -> anyhow::Result<std::process::ExitCode> {
    let mut p = Ms2lParams {
        seed: a.seed,
        iterations: a.iterations,
        iteration_seconds: a.iteration_seconds,
        test_seconds: a.test_seconds.unwrap_or(a.iteration_seconds),
        test_runs: a.test_runs,
        gamma: a.gamma,
        tau: a.tau,
        beta: a.beta,
        ..Ms2lParams::default()
    };
    p.net.epochs = a.epochs;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let wall = std::time::Instant::now();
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
        a.seed,
        wall.elapsed().as_secs_f64()
    );
    print_iterations(&report, &p);
    print_comparison(&report, &p);
    println!("wrote {}", a.out.display());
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
        "targets: hallway learned/sensor = {:.2} (≥ 3), noisy learned/human = {:.2} (≥ 1), max recorded ratio = {:.1} %",
        t.hallway_learned_over_sensor,
        t.noisy_learned_over_human,
        100.0 * t.max_recorded_ratio
    );
}
