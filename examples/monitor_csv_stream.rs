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
use spair::introspect::{train, MonitorParams, MonitorRunner, Run};
use spair::signal::{read_csv, CsvSpec, StreamParser};
use std::error::Error;
use std::io::BufRead;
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

/// The simulated push of the demo stream: (start s, end s, added N on `f_norm`).
const DEMO_PUSH: (f64, f64, f64) = (20.0, 21.0, 8.0);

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

fn main() -> Result<(), Box<dyn Error>> {
    // 1. Train: one sticky HDP-VAR-HMM per skill, thresholds μ − c·σ calibrated on
    //    held-out folds (defaults: L = 5, c = 3, 3 folds).
    let runs = TRAINING_RUNS
        .iter()
        .map(|p| read_run(&crate_path(p)))
        .collect::<Result<Vec<_>, _>>()?;
    let params = MonitorParams {
        persistence: PERSISTENCE,
        c: C,
        ..MonitorParams::default()
    };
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

    // 2. Open the stream: a file, stdin (`-`), or the demo run with a push.
    let arg = std::env::args().nth(1);
    let (reader, push): (Box<dyn BufRead>, Option<(f64, f64, f64)>) = match arg.as_deref() {
        Some("-") => (Box::new(std::io::stdin().lock()), None),
        Some(file) => (
            Box::new(std::io::BufReader::new(std::fs::File::open(file)?)),
            None,
        ),
        None => {
            let demo = crate_path("demos/kitting/run_002.csv");
            eprintln!(
                "streaming {} with +{} N on f_norm from {} s to {} s",
                demo.display(),
                DEMO_PUSH.2,
                DEMO_PUSH.0,
                DEMO_PUSH.1
            );
            let file = std::fs::File::open(demo)?;
            (Box::new(std::io::BufReader::new(file)), Some(DEMO_PUSH))
        }
    };

    // 3. Monitor it line by line: a bad line is reported and skipped.
    let mut lines = reader.lines();
    let header = lines
        .next()
        .ok_or("the stream is empty (no header line)")??;
    let mut parser =
        StreamParser::from_header(&header, &model.columns, TIME_COLUMN, Some(SKILL_COLUMN))?;
    let mut monitor = MonitorRunner::new(&model)?;
    let pushed = model.columns.iter().position(|c| c == "f_norm");
    let (mut rows, mut alarms) = (0usize, 0usize);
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
        if let (Some((from, to, newtons)), Some(col)) = (push, pushed) {
            if (from..to).contains(&row.time) {
                values[col] += newtons;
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
    println!("{rows} rows monitored, {alarms} alarm(s)");
    Ok(())
}
