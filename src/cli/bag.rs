//! `spair bag info|export` (ROS 1 `.bag` and ROS 2 `.mcap` files), and the `--topic` options of every command that reads
//! recordings ([`BagInput`], passed to [`spair::signal::load`]).

use anyhow::Context;
use clap::{Args, Subcommand};
use spair::signal::bag::export::{export, Exported, Interp, TopicSelection};
use spair::signal::bag::{Bag, TopicInfo};
use spair::signal::load::{self, BagOptions};
use spair::signal::ros2::{is_mcap, McapRecording};
use spair::signal::{CsvSpec, Recording};
use std::path::{Path, PathBuf};

/// `spair bag`.
#[derive(Debug, Args)]
pub struct BagArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: BagCommand,
}

/// Bag subcommands.
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Topics, types, message counts, rates and time span of a ROS 1 bag or a ROS 2 MCAP file.
    Info {
        /// The `.bag` or `.mcap` file.
        file: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Align topics on one clock and write spair's CSV layout (`time` + columns).
    Export {
        /// The `.bag` or `.mcap` file.
        file: PathBuf,
        /// TOPIC[:FIELD[=NAME],...], repeatable; fields are dotted paths
        /// (`wrench.force.x`, `position.0` or `position.<joint name>`); no fields:
        /// every numeric field but the header's.
        #[arg(
            long = "topic",
            required = true,
            value_name = "TOPIC[:FIELD[=NAME],...]"
        )]
        topics: Vec<TopicSelection>,
        /// Resample at this rate (Hz); default: at the stamps of the first topic.
        #[arg(long)]
        rate: Option<f64>,
        /// Numeric resampling: `linear` or `nearest` (text fields hold the last value).
        #[arg(long, default_value = "linear")]
        interp: Interp,
        /// Output CSV.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Bag options of the commands that read recordings (ignored for CSV files).
#[derive(Debug, Clone, Default, Args)]
pub struct BagInput {
    /// For `.bag`/`.mcap` inputs: TOPIC[:FIELD[=NAME],...] to read, repeatable (see
    /// `spair bag export --help`); the columns are then named as given.
    #[arg(long = "topic", value_name = "TOPIC[:FIELD[=NAME],...]")]
    pub topics: Vec<TopicSelection>,
    /// For `.bag`/`.mcap` inputs: resample at this rate (Hz); default: at the stamps of
    /// the first topic.
    #[arg(long)]
    pub bag_rate: Option<f64>,
    /// For `.bag`/`.mcap` inputs: `linear` or `nearest` resampling of numeric fields.
    #[arg(long, default_value = "linear")]
    pub bag_interp: Interp,
}

impl BagInput {
    /// The library's bag options.
    pub fn options(&self) -> BagOptions {
        BagOptions {
            topics: self.topics.clone(),
            rate: self.bag_rate,
            interp: self.bag_interp,
        }
    }
}

/// Print a problem met reading a bag.
pub fn warn(problem: &str) {
    eprintln!("warning: {problem}");
}

/// Read one recording, a CSV file, a `.bag` or a `.mcap` ([`spair::signal::load::read_input`]).
pub fn read_input(path: &Path, spec: &CsvSpec, bag: &BagInput) -> anyhow::Result<Recording> {
    Ok(load::read_input(path, spec, &bag.options(), &mut warn)?)
}

/// A recording opened by `spair bag`: a ROS 1 bag or an MCAP file.
enum Opened {
    Ros1(Bag),
    Ros2(McapRecording),
}

impl Opened {
    fn open(path: &Path) -> anyhow::Result<Self> {
        Ok(if is_mcap(path) {
            Opened::Ros2(McapRecording::open(path)?)
        } else {
            Opened::Ros1(Bag::open(path)?)
        })
    }

    fn info(&self) -> Vec<TopicInfo> {
        match self {
            Opened::Ros1(b) => b.info(),
            Opened::Ros2(m) => m.info(),
        }
    }

    fn messages(&self) -> usize {
        match self {
            Opened::Ros1(b) => b.messages.len(),
            Opened::Ros2(m) => m.messages.len(),
        }
    }

    fn orphans(&self) -> usize {
        match self {
            Opened::Ros1(b) => b.orphan_messages(),
            Opened::Ros2(m) => m.orphan_messages(),
        }
    }

    fn problems(&self) -> &[String] {
        match self {
            Opened::Ros1(b) => &b.problems,
            Opened::Ros2(m) => &m.problems,
        }
    }

    fn export(
        &self,
        t: &[TopicSelection],
        rate: Option<f64>,
        i: Interp,
    ) -> anyhow::Result<Exported> {
        Ok(match self {
            Opened::Ros1(b) => export(b, t, rate, i)?,
            Opened::Ros2(m) => export(m, t, rate, i)?,
        })
    }
}

/// Run `spair bag`.
pub fn run(args: BagArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.command {
        BagCommand::Info { file, json } => info(&file, json)?,
        BagCommand::Export {
            file,
            topics,
            rate,
            interp,
            out,
        } => export_to(&file, &topics, rate, interp, &out)?,
    }
    Ok(std::process::ExitCode::SUCCESS)
}

/// `spair bag info`.
fn info(file: &Path, json: bool) -> anyhow::Result<()> {
    let bag = Opened::open(file)?;
    let info = bag.info();
    if json {
        let v = serde_json::json!({
            "file": file.display().to_string(),
            "messages": bag.messages(),
            "topics": info,
            "problems": bag.problems(),
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let (t0, t1) = info
        .iter()
        .filter(|t| t.count > 0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t.first), b.max(t.last))
        });
    println!("file:     {}", file.display());
    println!("messages: {}", bag.messages());
    if t1 >= t0 {
        println!(
            "span:     {:.3} s ({:.6} .. {:.6} s since the epoch)",
            t1 - t0,
            t0,
            t1
        );
    }
    println!(
        "{:<32} {:<34} {:>8} {:>10} {:>10}",
        "topic", "type", "count", "rate (Hz)", "span (s)"
    );
    for t in &info {
        println!(
            "{:<32} {:<34} {:>8} {:>10.2} {:>10.3}{}",
            t.topic,
            t.msg_type,
            t.count,
            t.rate_hz,
            t.last - t.first,
            t.undecodable
                .as_ref()
                .map(|e| format!("  (cannot decode: {e})"))
                .unwrap_or_default()
        );
    }
    let orphans = bag.orphans();
    if orphans > 0 {
        println!("{orphans} message(s) without a connection record");
    }
    for p in bag.problems() {
        println!("problem: {p}");
    }
    Ok(())
}

/// `spair bag export`.
fn export_to(
    file: &Path,
    topics: &[TopicSelection],
    rate: Option<f64>,
    interp: Interp,
    out: &Path,
) -> anyhow::Result<()> {
    let bag = Opened::open(file)?;
    for p in bag.problems() {
        eprintln!("warning: {}: {p}", file.display());
    }
    let table = bag.export(topics, rate, interp)?;
    let csv = table
        .to_csv()
        .map_err(|e| anyhow::anyhow!("writing CSV: {e}"))?;
    spair::model_file::write_atomic(out, &csv)
        .with_context(|| format!("writing {}", out.display()))?;
    let dropped: usize = table.dropped.iter().map(|d| d.1).sum();
    println!(
        "wrote {}: {} rows x {} columns from {} topic(s), t0 = {:.6} s, {} ({}){}",
        out.display(),
        table.time.len(),
        table.columns.len(),
        topics.len(),
        table.t0,
        match rate {
            Some(r) => format!("{r} Hz clock"),
            None => "clock of the first topic".into(),
        },
        match interp {
            Interp::Linear => "linear interpolation",
            Interp::Nearest => "nearest message",
        },
        if dropped > 0 {
            format!(", {dropped} message(s) with repeated stamps dropped")
        } else {
            String::new()
        }
    );
    Ok(())
}
