//! The server under test: `spair monitor run --listen --trace` as a child
//! process, and the threads that read its JSON lines.

use crate::error::{io, SoakError};
use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::Receiver;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the server's `summary` line said about one connection.
#[derive(Default, Clone, Copy, Debug)]
pub struct Counts {
    /// Non-empty rows received.
    pub rows: u64,
    /// Rows processed.
    pub processed: u64,
    /// Rows refused.
    pub errors: u64,
    /// Alarms raised.
    pub alarms: u64,
}

/// Everything read from the server's stdout.
#[derive(Default, Debug)]
pub struct Output {
    /// Per connection (by the client-side address): its summary.
    pub summaries: HashMap<String, Counts>,
    /// Trace lines: (connection, time stamp, receive time in s since start).
    pub samples: Vec<(u32, f64, f64)>,
    /// Connection ids of `samples`, by client-side address.
    pub connection_ids: HashMap<String, u32>,
    /// `anomaly` lines.
    pub alarms: u64,
}

/// The running server and its reader threads.
pub struct Server {
    /// The child process.
    pub child: Child,
    /// Reads stdout.
    pub out: JoinHandle<Output>,
    /// Reads stderr; counts `error` lines.
    pub err: JoinHandle<u64>,
    /// The address it reported.
    pub address: Receiver<String>,
}

#[derive(serde::Deserialize)]
struct Line<'a> {
    #[serde(rename = "type")]
    kind: &'a str,
    #[serde(default)]
    client: String,
    #[serde(default)]
    t: f64,
    #[serde(default)]
    rows: u64,
    #[serde(default)]
    processed: u64,
    #[serde(default)]
    errors: u64,
    #[serde(default)]
    alarms: u64,
}

/// Start `spair monitor run --listen 127.0.0.1:0` on `model` for `connections`
/// connections, with its reader threads.
pub fn start(
    spair: &Path,
    model: &Path,
    connections: usize,
    start: Instant,
) -> Result<Server, SoakError> {
    let mut child = Command::new(spair)
        .args(["monitor", "run", "--model"])
        .arg(model)
        .args([
            "--listen",
            "127.0.0.1:0",
            "--skill-column",
            "skill",
            "--trace",
        ])
        .arg("--max-clients")
        .arg(connections.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(io(format!("running {}", spair.display())))?;
    let stderr = (child.stderr.take()).ok_or_else(|| SoakError::Run("no stderr".into()))?;
    let stdout = (child.stdout.take()).ok_or_else(|| SoakError::Run("no stdout".into()))?;
    let (tx, address) = std::sync::mpsc::channel();
    // stderr: the listening address first, then one `error` line per refused row.
    let err = std::thread::spawn(move || {
        let mut errors = 0;
        for l in BufReader::new(stderr).lines().map_while(Result::ok) {
            if l.contains("\"listening\"") {
                let v: serde_json::Value = serde_json::from_str(&l).unwrap_or_default();
                let _ = tx.send(v["address"].as_str().unwrap_or("").to_string());
            } else if l.contains("\"error\"") {
                errors += 1;
            }
        }
        errors
    });
    let out =
        std::thread::spawn(move || read_output(BufReader::with_capacity(1 << 20, stdout), start));
    Ok(Server {
        child,
        out,
        err,
        address,
    })
}

fn read_output(reader: impl BufRead, start: Instant) -> Output {
    let mut o = Output::default();
    for l in reader.lines().map_while(Result::ok) {
        let Ok(v) = serde_json::from_str::<Line>(&l) else {
            continue;
        };
        match v.kind {
            "sample" => {
                let next = o.connection_ids.len() as u32;
                let id = *o.connection_ids.entry(v.client).or_insert(next);
                o.samples.push((id, v.t, start.elapsed().as_secs_f64()));
            }
            "anomaly" => o.alarms += 1,
            "summary" => {
                let k = o.summaries.entry(v.client).or_default();
                k.rows += v.rows;
                k.processed += v.processed;
                k.errors += v.errors;
                k.alarms += v.alarms;
            }
            _ => {}
        }
    }
    o
}

/// Wait up to `limit` for the server to exit (it does once every planned
/// connection has closed); kill it after that. `None`: it had to be killed.
pub fn wait(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let until = Instant::now() + limit;
    loop {
        if let Ok(Some(st)) = child.try_wait() {
            return Some(st);
        }
        if Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
