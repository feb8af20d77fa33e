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

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::collections::HashMap;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

struct Opts {
    clients: usize,
    rows: u64,
    corrupt: f64,
    reconnects: usize,
    seed: u64,
    max_seconds: f64,
    spair: PathBuf,
    work: PathBuf,
    out: Option<PathBuf>,
}

fn parse_opts() -> Result<Opts, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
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
            .ok_or(format!("{}: missing value", args[i]))?;
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| format!("{}: `{s}` is not a number", args[i]))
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
            other => return Err(format!("unknown option `{other}`")),
        }
        i += 2;
    }
    if o.clients == 0 || !(0.0..1.0).contains(&o.corrupt) {
        return Err("--clients must be ≥ 1 and --corrupt in [0, 1)".into());
    }
    Ok(o)
}

/// Synthetic nominal runs: two channels following a slow sine plus noise.
fn train_monitor(o: &Opts) -> Result<PathBuf, String> {
    std::fs::create_dir_all(&o.work).map_err(|e| e.to_string())?;
    let mut rng = StdRng::seed_from_u64(o.seed);
    let mut files = Vec::new();
    for r in 0..4 {
        let p = o.work.join(format!("nominal-{r}.csv"));
        let mut s = String::from("time,a,b,skill\n");
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let a = (t * 2.0).sin() + 0.05 * (rng.random::<f64>() - 0.5);
            let b = (t * 2.0).cos() + 0.05 * (rng.random::<f64>() - 0.5);
            s.push_str(&format!("{t:.3},{a:.5},{b:.5},reach\n"));
        }
        std::fs::write(&p, s).map_err(|e| e.to_string())?;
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
        .map_err(|e| format!("{}: {e}", o.spair.display()))?;
    if !st.success() {
        return Err("spair monitor train failed".into());
    }
    Ok(model)
}

#[derive(Default, Clone, Copy, Debug)]
struct Counts {
    connections: u64,
    rows: u64,
    processed: u64,
    errors: u64,
    alarms: u64,
}

#[derive(Default)]
struct Shared {
    /// Client-side local address of each connection → logical client.
    conn_client: HashMap<String, usize>,
    server: Vec<Counts>,
    error_lines: u64,
    alarms: u64,
    latencies_us: Vec<f32>,
}

fn rss_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let l = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    l.split_whitespace().nth(1)?.parse().ok()
}

/// One corrupt row of a few kinds the server must refuse (and go on).
fn corrupt_row(rng: &mut StdRng, t: f64, first: bool) -> String {
    // A time stamp that goes backwards is only wrong after a first row.
    match rng.random_range(0..if first { 4u32 } else { 5 }) {
        0 => format!("{t:.9},abc,0.5,reach\n"),
        1 => format!("{t:.9},0.5,reach\n"),
        2 => format!("{t:.9},NaN,0.5,reach\n"),
        3 => format!("{t:.9},\"0.5\",0.5,reach\n"),
        _ => "0.0,0.1,0.2,reach\n".to_string(), // time goes backwards
    }
}

/// Client `c`: its rows split into `reconnects + 1` connections at random points.
fn client(
    c: usize,
    addr: &str,
    o: &Opts,
    start: Instant,
    deadline: Instant,
    shared: &Mutex<Shared>,
) -> Result<(u64, u64), String> {
    let mut rng = StdRng::seed_from_u64(o.seed.wrapping_mul(1000).wrapping_add(c as u64 + 1));
    let mut cuts: Vec<u64> = (0..o.reconnects)
        .map(|_| rng.random_range(0..=o.rows))
        .collect();
    cuts.push(o.rows);
    cuts.sort_unstable();
    let (mut valid, mut bad, mut sent) = (0u64, 0u64, 0u64);
    let mut line = String::with_capacity(128);
    for &end in &cuts {
        let stream = TcpStream::connect(addr).map_err(|e| format!("client {c}: connect: {e}"))?;
        let local = stream.local_addr().map_err(|e| e.to_string())?.to_string();
        if let Ok(mut s) = shared.lock() {
            s.conn_client.insert(local, c);
        }
        let mut w = BufWriter::with_capacity(1 << 16, &stream);
        w.write_all(b"time,a,b,skill\n")
            .map_err(|e| e.to_string())?;
        let mut last = 0.0f64;
        let mut conn_rows = 0u64;
        while sent < end && Instant::now() < deadline {
            // Time stamps are send times (s since the start), strictly increasing
            // per connection, so the trace line of a row gives its latency.
            let t = start.elapsed().as_secs_f64().max(last + 1e-6);
            last = t;
            line.clear();
            if rng.random::<f64>() < o.corrupt {
                line.push_str(&corrupt_row(&mut rng, t, conn_rows == 0));
                bad += 1;
            } else {
                let phase = (sent % 300) as f64 * 0.02;
                use std::fmt::Write as _;
                let _ = writeln!(line, "{t:.9},{:.5},{:.5},reach", phase.sin(), phase.cos());
                valid += 1;
            }
            w.write_all(line.as_bytes())
                .map_err(|e| format!("client {c}: send: {e}"))?;
            sent += 1;
            conn_rows += 1;
        }
        w.flush().map_err(|e| format!("client {c}: flush: {e}"))?;
        drop(w);
        // Disconnect at a row boundary: everything sent must be read and counted.
        let _ = stream.shutdown(std::net::Shutdown::Write);
        let mut sink = [0u8; 64];
        let _ = std::io::Read::read(&mut &stream, &mut sink);
    }
    Ok((valid, bad))
}

fn percentile(sorted: &[f32], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize] as f64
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

fn run() -> Result<bool, String> {
    let o = parse_opts()?;
    let model = train_monitor(&o)?;
    let total_conns = o.clients * (o.reconnects + 1);
    let mut server = Command::new(&o.spair)
        .args(["monitor", "run", "--model"])
        .arg(&model)
        .args([
            "--listen",
            "127.0.0.1:0",
            "--skill-column",
            "skill",
            "--trace",
            "--max-clients",
        ])
        .arg(total_conns.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("{}: {e}", o.spair.display()))?;
    let pid = server.id();
    let shared = Arc::new(Mutex::new(Shared {
        server: vec![Counts::default(); o.clients],
        ..Shared::default()
    }));
    let start = Instant::now();
    // stderr: the listening address first, then one `error` line per refused row.
    let stderr = server.stderr.take().ok_or("no stderr")?;
    let (addr_tx, addr_rx) = std::sync::mpsc::channel();
    let sh = Arc::clone(&shared);
    let err_thread = std::thread::spawn(move || {
        for l in BufReader::new(stderr).lines().map_while(Result::ok) {
            if l.contains("\"listening\"") {
                let v: serde_json::Value = serde_json::from_str(&l).unwrap_or_default();
                let _ = addr_tx.send(v["address"].as_str().unwrap_or("").to_string());
            } else if l.contains("\"error\"") {
                if let Ok(mut s) = sh.lock() {
                    s.error_lines += 1;
                }
            }
        }
    });
    let stdout = server.stdout.take().ok_or("no stdout")?;
    let sh = Arc::clone(&shared);
    let out_thread = std::thread::spawn(move || {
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
        let mut lat = Vec::new();
        for l in BufReader::with_capacity(1 << 20, stdout)
            .lines()
            .map_while(Result::ok)
        {
            let Ok(v) = serde_json::from_str::<Line>(&l) else {
                continue;
            };
            match v.kind {
                "sample" => lat.push(((start.elapsed().as_secs_f64() - v.t) * 1e6) as f32),
                "anomaly" => {
                    if let Ok(mut s) = sh.lock() {
                        s.alarms += 1;
                    }
                }
                "summary" => {
                    if let Ok(mut s) = sh.lock() {
                        if let Some(&c) = s.conn_client.get(&v.client) {
                            let k = &mut s.server[c];
                            k.connections += 1;
                            k.rows += v.rows;
                            k.processed += v.processed;
                            k.errors += v.errors;
                            k.alarms += v.alarms;
                        }
                    }
                }
                _ => {}
            }
        }
        if let Ok(mut s) = sh.lock() {
            s.latencies_us = lat;
        }
    });
    let addr = addr_rx
        .recv_timeout(Duration::from_secs(30))
        .map_err(|_| "the server did not report its address")?;
    if !addr.starts_with("127.") {
        return Err(format!("server address {addr} is not loopback"));
    }
    let rss = Arc::new(Mutex::new(Vec::<(f64, u64)>::new()));
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (r2, d2) = (Arc::clone(&rss), Arc::clone(&done));
    let rss_thread = std::thread::spawn(move || {
        while !d2.load(std::sync::atomic::Ordering::Relaxed) {
            if let (Some(k), Ok(mut v)) = (rss_kib(pid), r2.lock()) {
                v.push((start.elapsed().as_secs_f64(), k));
            }
            std::thread::sleep(Duration::from_millis(250));
        }
    });
    let deadline = start + Duration::from_secs_f64(o.max_seconds);
    let sent: Vec<Result<(u64, u64), String>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..o.clients)
            .map(|c| {
                let (addr, o, shared) = (&addr, &o, &shared);
                s.spawn(move || client(c, addr, o, start, deadline, shared))
            })
            .collect();
        hs.into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("client thread panicked".into()))
            })
            .collect()
    });
    let clients_done = start.elapsed().as_secs_f64();
    // The server exits once every planned connection has closed.
    let wait_until = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Ok(Some(st)) = server.try_wait() {
            break Some(st);
        }
        if Instant::now() > wait_until {
            let _ = server.kill();
            let _ = server.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let elapsed = start.elapsed().as_secs_f64();
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = rss_thread.join();
    let _ = out_thread.join();
    let _ = err_thread.join();

    let s = shared.lock().map_err(|_| "poisoned")?;
    let mut ok = status.is_some();
    let mut per_client = Vec::new();
    let (mut tv, mut tb) = (0u64, 0u64);
    println!("client  sent(valid)  sent(corrupt)  server rows  processed  refused  connections");
    for (c, r) in sent.iter().enumerate() {
        let (v, b) = r.clone()?;
        let k = s.server[c];
        let good = k.processed == v && k.errors == b && k.rows == v + b;
        ok &= good;
        tv += v;
        tb += b;
        println!(
            "{c:>6}  {v:>11}  {b:>13}  {:>11}  {:>9}  {:>7}  {:>11}{}",
            k.rows,
            k.processed,
            k.errors,
            k.connections,
            if good { "" } else { "  MISMATCH" }
        );
        per_client.push(serde_json::json!({"client": c, "sent_valid": v, "sent_corrupt": b,
            "server_rows": k.rows, "processed": k.processed, "refused": k.errors, "connections": k.connections}));
    }
    let rss = rss.lock().map_err(|_| "poisoned")?.clone();
    let peak = rss.iter().map(|r| r.1).max().unwrap_or(0);
    let q = (rss.len() / 4).max(1);
    let mean = |v: &[(f64, u64)]| v.iter().map(|r| r.1 as f64).sum::<f64>() / v.len().max(1) as f64;
    let (first_q, last_q) = (
        mean(&rss[..q.min(rss.len())]),
        mean(&rss[rss.len().saturating_sub(q)..]),
    );
    let flat = last_q <= first_q * 1.5 + 4096.0;
    ok &= flat;
    let mut lat = s.latencies_us.clone();
    lat.sort_by(|a, b| a.total_cmp(b));
    let (p50, p99) = (percentile(&lat, 0.5), percentile(&lat, 0.99));
    println!(
        "{} clients x {} rows ({:.1} % corrupt, {} reconnects each): {tv} valid + {tb} corrupt rows in {clients_done:.1} s ({:.0} rows/s); server done after {elapsed:.1} s",
        o.clients,
        o.rows,
        o.corrupt * 100.0,
        o.reconnects,
        (tv + tb) as f64 / clients_done
    );
    println!(
        "alarms {}, error lines {}, server exit {:?}; RSS peak {:.1} MiB, first-quarter mean {:.1} MiB, last-quarter mean {:.1} MiB ({}); latency send->trace p50 {:.0} us, p99 {:.0} us over {} rows",
        s.alarms,
        s.error_lines,
        status.and_then(|s| s.code()),
        peak as f64 / 1024.0,
        first_q / 1024.0,
        last_q / 1024.0,
        if flat { "flat" } else { "GREW" },
        p50,
        p99,
        lat.len()
    );
    println!("{}", if ok { "soak: PASS" } else { "soak: FAIL" });
    if let Some(out) = &o.out {
        let v = serde_json::json!({
            "clients": o.clients, "rows_per_client": o.rows, "corrupt": o.corrupt,
            "reconnects": o.reconnects, "seed": o.seed, "per_client": per_client,
            "alarms": s.alarms, "error_lines": s.error_lines,
            "send_seconds": clients_done, "elapsed_seconds": elapsed,
            "rss_kib": rss, "rss_peak_kib": peak, "latency_us": {"p50": p50, "p99": p99, "rows": lat.len()},
            "pass": ok,
        });
        write_json(out, &v)?;
    }
    let _ = std::fs::remove_dir_all(&o.work);
    Ok(ok)
}

fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), String> {
    let bytes = serde_json::to_vec_pretty(v).map_err(|e| e.to_string())?;
    spair::model_file::write_atomic(path, &bytes).map_err(|e| e.to_string())
}
