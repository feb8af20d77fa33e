//! Train a per-skill anomaly monitor on your own CSV runs, then monitor a CSV
//! stream with it through the [`Detector`] trait and print every alarm.
//!
//! ```sh
//! cargo run --example monitor_csv_stream                 # the shipped demo data
//! cargo run --example monitor_csv_stream -- live.csv     # your stream, from a file
//! my_logger | cargo run --example monitor_csv_stream -- -   # ... or from stdin
//! ```
//!
//! To adapt it, change the four constants below: the nominal training runs, the
//! signal columns, the time column and the column naming each row's skill. A
//! training CSV has a header line and one row per sample; the stream has the same
//! header (any order, extra columns ignored).
//!
//! Without an argument the stream is `demos/kitting/run_002.csv` (a run of the
//! simulated Baxter without injected anomalies, not used for training) with a
//! simulated push added to the force norm `f_norm` (+8 N from t = 20 s to 21 s),
//! so that there is something to detect. The monitor also flags the start of the
//! third Reset (t ≈ 16.7 s): after the third placement the right finger pad stays
//! in contact with something while the gripper is open, which no training run shows.

use spair::anomaly::{Anomaly, Detector, Observation};
use spair::introspect::{train, MonitorModel, MonitorParams, MonitorRunner, Run};
use spair::signal::{read_csv, CsvSpec, StreamParser};
use std::error::Error;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

/// Nominal runs to train on (paths relative to the crate root).
const TRAINING_RUNS: &[&str] = &["demos/kitting/run_000.csv", "demos/kitting/run_001.csv"];
/// Signal columns the monitor models (here the six IMP features: force and torque
/// norms, linear and angular speed, spread of each tactile pad).
const COLUMNS: &[&str] = &[
    "f_norm",
    "m_norm",
    "v_lin",
    "v_ang",
    "tactile_l_std",
    "tactile_r_std",
];
/// Time column (seconds, strictly increasing).
const TIME_COLUMN: &str = "time";
/// Column naming the skill each row belongs to (one monitor per skill).
const SKILL_COLUMN: &str = "skill";

/// Band width c of the threshold μ − c·σ (spair's default is 3). Two training
/// runs give only 12 executions per skill; on this demo stream c = 3 raises 9
/// alarms, most in the first second of a skill, c = 5 the two below.
const C: f64 = 5.0;
/// Seconds the score must stay below the threshold before an alarm (debounce).
const PERSISTENCE: f64 = 0.1;

/// A simulated push added to the demo stream.
#[derive(Clone, Copy)]
struct Push {
    /// Column it is added to.
    column: &'static str,
    /// Start and end (s).
    from: f64,
    to: f64,
    /// Added force (N).
    newtons: f64,
}

/// The push of the demo stream.
const DEMO_PUSH: Push = Push {
    column: "f_norm",
    from: 20.0,
    to: 21.0,
    newtons: 8.0,
};

fn crate_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Read one labelled training run.
fn read_run(path: &Path) -> Result<Run, Box<dyn Error>> {
    let spec = CsvSpec {
        columns: Some(COLUMNS.iter().map(|c| c.to_string()).collect()),
        time_column: TIME_COLUMN.into(),
        label_columns: Vec::new(),
        text_columns: vec![SKILL_COLUMN.into()],
    };
    let rec = read_csv(path, &spec)?;
    let skills = rec.texts.into_iter().next().unwrap_or_default();
    Ok(Run {
        name: path.display().to_string(),
        series: rec.series,
        skills,
    })
}

fn print_alarm(a: &Anomaly) {
    println!(
        "ALARM t = {:.2} s  skill {} ({:.2} s in)  score {:.1} < threshold {:.1}",
        a.time, a.skill, a.skill_time, a.score, a.threshold
    );
}

/// Train: one sticky HDP-VAR-HMM per skill, thresholds μ − c·σ calibrated on
/// held-out folds (L = 5, 3 folds by default).
fn train_monitor() -> Result<MonitorModel, Box<dyn Error>> {
    let runs = TRAINING_RUNS
        .iter()
        .map(|p| read_run(&crate_path(p)))
        .collect::<Result<Vec<_>, _>>()?;
    let params = MonitorParams::default().persistence(PERSISTENCE).c(C);
    let model = train(&runs, &params)?;
    for s in &model.skills {
        eprintln!(
            "monitoring skill `{}` ({} nominal executions)",
            s.skill, s.executions
        );
    }
    for (skill, why) in &model.unmonitored {
        eprintln!("not monitored: `{skill}` ({why})");
    }
    Ok(model)
}

/// A stream to monitor, and the push to add to it (demo only).
type Stream = (Box<dyn BufRead>, Option<Push>);

/// The stream named on the command line: a file, stdin (`-`), or (no argument)
/// the demo run with its push.
fn open_stream(arg: Option<&str>) -> Result<Stream, Box<dyn Error>> {
    Ok(match arg {
        Some("-") => (Box::new(std::io::stdin().lock()), None),
        Some(file) => (Box::new(BufReader::new(File::open(file)?)), None),
        None => {
            let demo = crate_path("demos/kitting/run_002.csv");
            let p = DEMO_PUSH;
            eprintln!(
                "streaming {} with +{} N on {} from {} s to {} s",
                demo.display(),
                p.newtons,
                p.column,
                p.from,
                p.to
            );
            (Box::new(BufReader::new(File::open(demo)?)), Some(p))
        }
    })
}

/// Monitor a stream line by line through the [`Detector`] trait; a bad line is
/// reported and skipped. Returns (rows monitored, alarms).
fn monitor_stream(
    model: &MonitorModel,
    reader: Box<dyn BufRead>,
    push: Option<Push>,
) -> Result<(usize, usize), Box<dyn Error>> {
    let mut lines = reader.lines();
    let header = lines
        .next()
        .ok_or("the stream is empty (no header line)")??;
    let mut parser =
        StreamParser::from_header(&header, &model.columns, TIME_COLUMN, Some(SKILL_COLUMN))?;
    let mut monitor = MonitorRunner::new(model)?;
    let push = push.and_then(|p| Some((p, model.columns.iter().position(|c| c == p.column)?)));
    let (mut rows, mut alarms) = (0, 0);
    let mut values = Vec::new();
    for (i, line) in lines.enumerate() {
        let line = line?;
        let row = match parser.parse(&line) {
            Ok(row) => row,
            Err(e) => {
                eprintln!("line {}: {e}", i + 2);
                continue;
            }
        };
        rows += 1;
        values.clear();
        values.extend_from_slice(row.values);
        if let Some((p, col)) = push {
            if (p.from..p.to).contains(&row.time) {
                values[col] += p.newtons;
            }
        }
        let obs = Observation {
            time: row.time,
            skill: row.skill,
            values: &values,
        };
        if let Some(anomaly) = monitor.observe(obs) {
            alarms += 1;
            print_alarm(&anomaly);
        }
    }
    Ok((rows, alarms))
}

fn main() -> Result<(), Box<dyn Error>> {
    let model = train_monitor()?;
    let arg = std::env::args().nth(1);
    let (reader, push) = open_stream(arg.as_deref())?;
    let (rows, alarms) = monitor_stream(&model, reader, push)?;
    println!("{rows} rows monitored, {alarms} alarm(s)");
    Ok(())
}
