//! `spair report render`: any spair JSON report, plus the SVG plots beside it, as
//! one self-contained HTML page.

use clap::{Args, Subcommand};
use spair::report::from_json;
use std::path::PathBuf;

/// `spair report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: ReportCommand,
}

/// Report subcommands.
#[derive(Debug, Subcommand)]
pub enum ReportCommand {
    /// Render REPORT.json (tables from its objects and arrays) and every `*.svg`
    /// in its folder as one HTML page.
    Render {
        /// A JSON report written by a spair command.
        report: PathBuf,
        /// Output HTML page.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Run `spair report`.
pub fn run(args: ReportArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.command {
        ReportCommand::Render { report, out } => {
            let page = from_json(&report)?;
            page.write(&out)?;
            println!("wrote {}", out.display());
            Ok(std::process::ExitCode::SUCCESS)
        }
    }
}
