//! `spair report render`: any spair JSON report, plus the SVG plots beside it, as
//! one self-contained HTML page; `spair report check`: figures of a report
//! against bounds.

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
    /// Check figures of a JSON report against bounds (a regression guard):
    /// exit status 1 if any figure is missing, not a number or out of bounds.
    Check {
        /// A JSON report written by a spair command.
        report: PathBuf,
        /// `PATH=VALUE`: the number at PATH (keys joined by `.`, e.g.
        /// `summary.detection_rate`) must be ≥ VALUE. Repeatable.
        #[arg(long = "at-least", value_name = "PATH=VALUE")]
        at_least: Vec<String>,
        /// `PATH=VALUE`: the number at PATH must be ≤ VALUE. Repeatable.
        #[arg(long = "at-most", value_name = "PATH=VALUE")]
        at_most: Vec<String>,
    },
}

/// One bound of `spair report check`, parsed from `PATH=VALUE`.
fn parse_bound(spec: &str) -> anyhow::Result<(&str, f64)> {
    let (path, value) = spec
        .split_once('=')
        .ok_or_else(|| anyhow::anyhow!("bound `{spec}` is not PATH=VALUE"))?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("bound `{spec}`: `{value}` is not a number"))?;
    Ok((path.trim(), value))
}

/// Check every bound; print one line each; whether all held.
fn check(
    report: &std::path::Path,
    at_least: &[String],
    at_most: &[String],
) -> anyhow::Result<bool> {
    let text = std::fs::read_to_string(report)
        .map_err(|e| anyhow::anyhow!("{}: {e}", report.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", report.display(), e.line()))?;
    let mut ok = true;
    let bounds = at_least
        .iter()
        .map(|b| (b, true))
        .chain(at_most.iter().map(|b| (b, false)));
    for (spec, lower) in bounds {
        let (path, bound) = parse_bound(spec)?;
        let found = path
            .split('.')
            .try_fold(&json, |v, k| v.get(k))
            .and_then(|v| v.as_f64());
        let (held, shown) = match found {
            Some(x) => (
                if lower { x >= bound } else { x <= bound },
                format!("{x:.4}"),
            ),
            None => (false, "missing or not a number".to_string()),
        };
        let op = if lower { "≥" } else { "≤" };
        let verdict = if held { "ok" } else { "FAILED" };
        println!("{verdict:>6}  {path} = {shown} (bound {op} {bound})");
        ok &= held;
    }
    Ok(ok)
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
        ReportCommand::Check {
            report,
            at_least,
            at_most,
        } => Ok(if check(&report, &at_least, &at_most)? {
            std::process::ExitCode::SUCCESS
        } else {
            std::process::ExitCode::FAILURE
        }),
    }
}
