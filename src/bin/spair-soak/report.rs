//! The soak's verdict: rows sent against rows the server counted, memory over
//! time, and per-row latency; printed and optionally written as JSON.

use crate::client::{row_of, Sent};
use crate::server::{Counts, Output};
use crate::Opts;

/// Per-client counts and whether they match what was sent.
pub fn clients_table(sent: &[Sent], out: &Output) -> (bool, Vec<serde_json::Value>) {
    let mut ok = true;
    let mut rows = Vec::new();
    println!("client  sent(valid)  sent(corrupt)  server rows  processed  refused  connections");
    for (c, s) in sent.iter().enumerate() {
        let mut k = Counts::default();
        let mut connections = 0;
        for conn in &s.connections {
            if let Some(n) = out.summaries.get(&conn.local) {
                connections += 1;
                k.rows += n.rows;
                k.processed += n.processed;
                k.errors += n.errors;
            }
        }
        let good = k.processed == s.valid && k.errors == s.corrupt && k.rows == s.valid + s.corrupt;
        ok &= good;
        println!(
            "{c:>6}  {:>11}  {:>13}  {:>11}  {:>9}  {:>7}  {connections:>11}{}",
            s.valid,
            s.corrupt,
            k.rows,
            k.processed,
            k.errors,
            if good { "" } else { "  MISMATCH" }
        );
        rows.push(serde_json::json!({"client": c, "sent_valid": s.valid, "sent_corrupt": s.corrupt,
            "server_rows": k.rows, "processed": k.processed, "refused": k.errors, "connections": connections}));
    }
    (ok, rows)
}

/// Resident memory: peak, first- and last-quarter means (KiB), and whether it
/// stayed flat (last quarter ≤ 1.5 × first + 4 MiB).
pub struct Memory {
    /// Peak.
    pub peak: u64,
    /// Mean of the first quarter of the samples.
    pub first: f64,
    /// Mean of the last quarter.
    pub last: f64,
    /// Whether it did not grow.
    pub flat: bool,
}

/// [`Memory`] of `(time, KiB)` samples.
pub fn memory(rss: &[(f64, u64)]) -> Memory {
    let peak = rss.iter().map(|r| r.1).max().unwrap_or(0);
    let q = (rss.len() / 4).max(1);
    let mean = |v: &[(f64, u64)]| v.iter().map(|r| r.1 as f64).sum::<f64>() / v.len().max(1) as f64;
    let first = mean(&rss[..q.min(rss.len())]);
    let last = mean(&rss[rss.len().saturating_sub(q)..]);
    Memory {
        peak,
        first,
        last,
        flat: last <= first * 1.5 + 4096.0,
    }
}

/// Latency (µs) of every traced row: its trace line's arrival minus its send
/// time, sorted.
pub fn latencies_us(sent: &[Sent], out: &Output) -> Vec<f64> {
    let mut by_id = vec![None; out.connection_ids.len()];
    for conn in sent.iter().flat_map(|s| &s.connections) {
        if let Some(&id) = out.connection_ids.get(&conn.local) {
            by_id[id as usize] = Some(&conn.send_s);
        }
    }
    let mut lat: Vec<f64> = out
        .samples
        .iter()
        .filter_map(|&(id, t, recv)| {
            let send = by_id.get(id as usize).copied().flatten()?;
            Some((recv - send.get(row_of(t)?)?) * 1e6)
        })
        .collect();
    lat.sort_by(f64::total_cmp);
    lat
}

/// The `q` quantile of sorted values (NaN when empty).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Timings of the run (s since its start).
pub struct Timing {
    /// When every client had sent its rows.
    pub clients_done: f64,
    /// When the server had exited.
    pub elapsed: f64,
}

/// Everything a soak run measured.
pub struct Measured<'a> {
    /// What each client sent.
    pub sent: &'a [Sent],
    /// What the server wrote.
    pub out: &'a Output,
    /// The server's `error` lines.
    pub error_lines: u64,
    /// Its exit code (`None`: killed, or ended by a signal).
    pub exit: Option<i32>,
    /// Its memory.
    pub mem: Memory,
    /// Sorted per-row latencies (µs).
    pub lat: Vec<f64>,
    /// When the clients and the server finished.
    pub time: Timing,
}

/// Print the summary lines; the JSON report.
pub fn summary(o: &Opts, m: &Measured) -> serde_json::Value {
    let tv: u64 = m.sent.iter().map(|s| s.valid).sum();
    let tb: u64 = m.sent.iter().map(|s| s.corrupt).sum();
    let (p50, p99) = (percentile(&m.lat, 0.5), percentile(&m.lat, 0.99));
    let (time, mem) = (&m.time, &m.mem);
    println!(
        "{} clients x {} rows ({:.1} % corrupt, {} reconnects each): {tv} valid + {tb} corrupt rows in {:.1} s ({:.0} rows/s); server done after {:.1} s",
        o.clients,
        o.rows,
        o.corrupt * 100.0,
        o.reconnects,
        time.clients_done,
        (tv + tb) as f64 / time.clients_done,
        time.elapsed
    );
    println!(
        "alarms {}, error lines {}, server exit {:?}; RSS peak {:.1} MiB, first-quarter mean {:.1} MiB, last-quarter mean {:.1} MiB ({}); latency send->trace p50 {p50:.0} us, p99 {p99:.0} us over {} rows",
        m.out.alarms,
        m.error_lines,
        m.exit,
        mem.peak as f64 / 1024.0,
        mem.first / 1024.0,
        mem.last / 1024.0,
        if mem.flat { "flat" } else { "GREW" },
        m.lat.len()
    );
    serde_json::json!({
        "clients": o.clients, "rows_per_client": o.rows, "corrupt": o.corrupt,
        "reconnects": o.reconnects, "seed": o.seed,
        "alarms": m.out.alarms, "error_lines": m.error_lines,
        "send_seconds": time.clients_done, "elapsed_seconds": time.elapsed,
        "rss_peak_kib": mem.peak, "latency_us": {"p50": p50, "p99": p99, "rows": m.lat.len()},
    })
}
