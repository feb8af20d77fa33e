//! The `spair` command line: one file per subcommand; `main.rs` only calls [`run`].

pub mod primitives;

use clap::{Parser, Subcommand};

mod bag;
mod demo;
mod diagnose;
mod diagnose_eval;
mod hmm_args;
mod kitting;
mod kitting_plot;
mod kitting_run;
mod monitor;
mod monitor_eval;
mod monitor_train;
mod ms2l;
mod navigate;
mod report;
mod robot;
mod segment;

/// spair: robots that notice when a skill goes wrong, say what went wrong, and recover.
#[derive(Debug, Parser)]
#[command(name = "spair", version, about)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// Every subcommand of `spair`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the spair version.
    Version,
    /// Segment demonstrations with the sticky HDP-VAR-HMM.
    Segment(segment::SegmentArgs),
    /// Generate demonstration data.
    Demo(demo::DemoArgs),
    /// Log-likelihood anomaly monitor: train, run on a stream, evaluate.
    Monitor(monitor::MonitorArgs),
    /// Robot models and kinematics: fk, ik, info, ik-eval.
    Robot(robot::RobotArgs),
    /// Learn movement primitives and the task graph; roll out; draw the graph.
    Primitives(primitives::PrimitivesArgs),
    /// Anomaly diagnosis: one sticky HDP-VAR-HMM per anomaly type.
    Diagnose(diagnose::DiagnoseArgs),
    /// Simulated Baxter kitting world: record demonstrations with injected anomalies.
    Kitting(kitting::KittingArgs),
    /// Simulated Scitos G5: navigation recovery learned from demonstrations.
    Navigate(navigate::NavigateArgs),
    /// MS2L self-supervised navigation: DAgger with a sensor policy and a recording policy.
    Ms2l(ms2l::Ms2lArgs),
    /// ROS1 bags: list topics, export topics to spair's CSV layout.
    Bag(bag::BagArgs),
    /// Render a spair JSON report (and the SVG plots beside it) as one HTML page.
    Report(report::ReportArgs),
}

/// Parse the command line and run the chosen subcommand.
pub fn run() -> anyhow::Result<std::process::ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Command::Version => {
            println!("spair {}", env!("CARGO_PKG_VERSION"));
            Ok(std::process::ExitCode::SUCCESS)
        }
        Command::Segment(args) => segment::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Monitor(args) => monitor::run(args),
        Command::Robot(args) => robot::run(args),
        Command::Primitives(args) => primitives::run(args),
        Command::Diagnose(args) => diagnose::run(args),
        Command::Kitting(args) => kitting::run(args),
        Command::Navigate(args) => navigate::run(args),
        Command::Ms2l(args) => ms2l::run(args),
        Command::Bag(args) => bag::run(args),
        Command::Report(args) => report::run(args),
    }
}
