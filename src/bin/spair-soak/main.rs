//! Soak test of `spair monitor run --listen`: trains a tiny monitor on synthetic
//! runs, starts the server on a loopback port, and has N concurrent clients each
//! stream R rows at full speed — with a fraction of corrupt rows and random
//! disconnects/reconnects (seeded) — for a bounded time. Reports, per client, the
//! rows sent (valid and corrupt) against the rows the server's per-connection
//! `summary` lines say it received, processed and refused; alarms; the server's
//! resident memory over time (from /proc); and per-row latency (client send →
//! the server's `--trace` line for that row).
//!
//! Loopback only: the server refuses other addresses, and so does this tool.
//! Exit code 1 if a valid row was not processed, a corrupt row was not refused,
//! or memory grew by more than half between the first and last quarter.
//!
//! `spair-soak [--clients 8] [--rows 1000000] [--corrupt 0.01] [--reconnects 3]
//!  [--seed 0] [--max-seconds 600] [--spair target/debug/spair] [--work DIR] [--out FILE.json]`

mod client;
mod error;
mod report;
mod server;

use error::{io, SoakError};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Sampling period of the training runs and of the streamed rows' time stamps
/// (the server refuses a stream at another rate).
pub const PERIOD_S: f64 = 0.01;

/// Command-line options.
pub struct Opts {
    pub clients: usize,
    pub rows: u64,
    pub corrupt: f64,
    pub reconnects: usize,
    pub seed: u64,
    pub max_seconds: f64,
    pub spair: PathBuf,
    pub work: PathBuf,
    pub out: Option<PathBuf>,
}

fn parse_opts() -> Result<Opts, SoakError> {
    let exe = std::env::current_exe().map_err(io("locating spair-soak"))?;
    let mut o = Opts {
        clients: 8,
        rows: 1_000_000,
        corrupt: 0.01,
        reconnects: 3,
        seed: 0,
        max_seconds: 600.0,
        spair: exe.with_file_name("spair"),
        work: std::env::temp_dir().join(format!("spair-soak-{}", std::process::id())),
        out: None,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let v = args
            .get(i + 1)
            .cloned()
            .ok_or_else(|| SoakError::Usage(format!("{}: missing value", args[i])))?;
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| SoakError::Usage(format!("{}: `{s}` is not a number", args[i])))
        };
        match args[i].as_str() {
            "--clients" => o.clients = num(&v)? as usize,
            "--rows" => o.rows = num(&v)? as u64,
            "--corrupt" => o.corrupt = num(&v)?,
            "--reconnects" => o.reconnects = num(&v)? as usize,
            "--seed" => o.seed = num(&v)? as u64,
            "--max-seconds" => o.max_seconds = num(&v)?,
            "--spair" => o.spair = v.into(),
            "--work" => o.work = v.into(),
            "--out" => o.out = Some(v.into()),
            other => return Err(SoakError::Usage(format!("unknown option `{other}`"))),
        }
        i += 2;
    }
    if o.clients == 0 || !(0.0..1.0).contains(&o.corrupt) {
        return Err(SoakError::Usage(
            "--clients must be ≥ 1 and --corrupt in [0, 1)".into(),
        ));
    }
    Ok(o)
}

/// Synthetic nominal runs: two channels following a slow sine plus noise.
fn train_monitor(o: &Opts) -> Result<PathBuf, SoakError> {
    std::fs::create_dir_all(&o.work).map_err(io(format!("creating {}", o.work.display())))?;
    let mut rng = StdRng::seed_from_u64(o.seed);
    let mut files = Vec::new();
    for r in 0..4 {
        let p = o.work.join(format!("nominal-{r}.csv"));
        let mut s = String::from("time,a,b,skill\n");
        for k in 0..300 {
            let t = k as f64 * PERIOD_S;
            let a = (t * 2.0).sin() + 0.05 * (rng.random::<f64>() - 0.5);
            let b = (t * 2.0).cos() + 0.05 * (rng.random::<f64>() - 0.5);
            s.push_str(&format!("{t:.3},{a:.5},{b:.5},reach\n"));
        }
        std::fs::write(&p, s).map_err(io(format!("writing {}", p.display())))?;
        files.push(p);
    }
    let model = o.work.join("monitor.json");
    let st = Command::new(&o.spair)
        .args(["monitor", "train"])
        .args(&files)
        .args([
            "--columns",
            "a,b",
            "--skill-column",
            "skill",
            "--iterations",
            "30",
            "--seed",
        ])
        .arg(o.seed.to_string())
        .arg("--out")
        .arg(&model)
        .stdout(Stdio::null())
        .status()
        .map_err(io(format!("running {}", o.spair.display())))?;
    if !st.success() {
        return Err(SoakError::Run("spair monitor train failed".into()));
    }
    Ok(model)
}

fn rss_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let l = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    l.split_whitespace().nth(1)?.parse().ok()
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::from(1),
        Err(e) => {
            eprintln!("spair-soak: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

/// Train, serve, stream, then judge: `Ok(true)` when every valid row was
/// processed, every corrupt row refused and memory stayed flat.
fn run() -> Result<bool, SoakError> {
    let o = parse_opts()?;
    let model = train_monitor(&o)?;
    let start = Instant::now();
    let mut srv = server::start(&o.spair, &model, o.clients * (o.reconnects + 1), start)?;
    let addr = srv
        .address
        .recv_timeout(Duration::from_secs(30))
        .map_err(|_| SoakError::Run("the server did not report its address".into()))?;
    if !addr.starts_with("127.") {
        return Err(SoakError::Run(format!(
            "server address {addr} is not loopback"
        )));
    }
    let memory = RssSampler::start(srv.child.id(), start);
    let deadline = start + Duration::from_secs_f64(o.max_seconds);
    let sent = std::thread::scope(|s| {
        let hs: Vec<_> = (0..o.clients)
            .map(|c| {
                let (addr, o) = (&addr, &o);
                s.spawn(move || client::client(c, addr, o, start, deadline))
            })
            .collect();
        hs.into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(SoakError::Run("client thread panicked".into())))
            })
            .collect::<Result<Vec<_>, SoakError>>()
    })?;
    let clients_done = start.elapsed().as_secs_f64();
    let status = server::wait(&mut srv.child, Duration::from_secs(120));
    let elapsed = start.elapsed().as_secs_f64();
    let rss = memory.stop();
    let out = srv
        .out
        .join()
        .map_err(|_| SoakError::Run("stdout reader panicked".into()))?;
    let error_lines = srv
        .err
        .join()
        .map_err(|_| SoakError::Run("stderr reader panicked".into()))?;
    let (counted, per_client) = report::clients_table(&sent, &out);
    let m = report::Measured {
        lat: report::latencies_us(&sent, &out),
        sent: &sent,
        out: &out,
        error_lines,
        exit: status.and_then(|s| s.code()),
        mem: report::memory(&rss),
        time: report::Timing {
            clients_done,
            elapsed,
        },
    };
    let mut v = report::summary(&o, &m);
    let ok = status.is_some() && counted && m.mem.flat;
    println!("{}", if ok { "soak: PASS" } else { "soak: FAIL" });
    if let Some(path) = &o.out {
        v["per_client"] = serde_json::json!(per_client);
        v["rss_kib"] = serde_json::json!(rss);
        v["pass"] = serde_json::json!(ok);
        write_json(path, &v)?;
    }
    let _ = std::fs::remove_dir_all(&o.work);
    Ok(ok)
}

/// Samples a process's resident memory every 250 ms on a thread.
struct RssSampler {
    samples: Arc<Mutex<Vec<(f64, u64)>>>,
    done: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

impl RssSampler {
    fn start(pid: u32, start: Instant) -> Self {
        let samples = Arc::new(Mutex::new(Vec::new()));
        let done = Arc::new(AtomicBool::new(false));
        let (s, d) = (Arc::clone(&samples), Arc::clone(&done));
        let thread = std::thread::spawn(move || {
            while !d.load(Ordering::Relaxed) {
                if let (Some(k), Ok(mut v)) = (rss_kib(pid), s.lock()) {
                    v.push((start.elapsed().as_secs_f64(), k));
                }
                std::thread::sleep(Duration::from_millis(250));
            }
        });
        Self {
            samples,
            done,
            thread,
        }
    }

    /// `(time, KiB)` samples taken.
    fn stop(self) -> Vec<(f64, u64)> {
        self.done.store(true, Ordering::Relaxed);
        let _ = self.thread.join();
        self.samples.lock().map(|v| v.clone()).unwrap_or_default()
    }
}

fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), SoakError> {
    let bytes = serde_json::to_vec_pretty(v)?;
    Ok(spair::model_file::write_atomic(path, &bytes)?)
}
