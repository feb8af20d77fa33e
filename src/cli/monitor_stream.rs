//! The streaming side of `spair monitor run`: one CSV stream (file, stdin or a
//! TCP client) through a [`MonitorRunner`], and the loopback TCP server.
//!
//! **Robustness.** Every client has its own thread, runner and read timeout
//! (`--client-timeout`): a stalled client (silent, or stuck in the middle of a
//! row) or one that disconnects affects no other client. Rows are processed as
//! they arrive and every alarm is printed at once, so when a client is dropped
//! nothing it already sent is lost: its partial last row is reported as an
//! `error` line and its `summary` line counts what was processed.

use super::monitor::DataArgs;
use crate::anomaly::{Detector, Observation};
use crate::introspect::{Detection, MonitorModel, MonitorRunner};
use crate::signal::StreamParser;
use anyhow::{bail, Context};
use serde_json::json;
use std::io::{BufRead, Write};
use std::sync::{Arc, Mutex};

/// Counts of one monitored stream.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct StreamSummary {
    pub rows: u64,
    pub processed: u64,
    pub errors: u64,
    pub alarms: u64,
}

pub(super) fn emit(out: &Mutex<std::io::Stdout>, line: String) {
    if let Ok(mut o) = out.lock() {
        let _ = writeln!(o, "{line}");
    }
}

pub(super) fn monitor_stream<R: BufRead>(
    m: &MonitorModel,
    det: Detection,
    mut reader: R,
    data: &DataArgs,
    trace: bool,
    client: &str,
    out: &Mutex<std::io::Stdout>,
) -> anyhow::Result<StreamSummary> {
    let mut header = String::new();
    if reader.read_line(&mut header)? == 0 {
        bail!(
            "{}stream is empty (no header line)",
            if client.is_empty() {
                String::new()
            } else {
                format!("client {client}: ")
            }
        );
    }
    let mut parser = StreamParser::from_header(
        &header,
        &m.columns,
        &data.time_column,
        data.skill_column.as_deref(),
    )
    .map_err(|e| {
        anyhow::anyhow!(
            "stream header: {e}; the model needs columns {:?}",
            m.columns
        )
    })?;
    let mut runner = MonitorRunner::with_detection(m, det)?;
    let mut s = StreamSummary::default();
    let mut line = String::new();
    let mut line_no = 1u64;
    loop {
        line.clear();
        match reader.read_line(&mut line) {
            Ok(0) => break,
            Ok(_) => {}
            Err(e) => {
                eprintln!(
                    "{}",
                    json!({"type": "error", "client": client, "line": line_no + 1, "reason": format!("read error: {e}")})
                );
                s.errors += 1;
                break;
            }
        }
        line_no += 1;
        if line.trim().is_empty() {
            continue;
        }
        s.rows += 1;
        let row = match parser.parse(&line) {
            Ok(r) => r,
            Err(reason) => {
                s.errors += 1;
                eprintln!(
                    "{}",
                    json!({"type": "error", "client": client, "line": line_no, "reason": reason})
                );
                continue;
            }
        };
        s.processed += 1;
        let alarm = runner.observe(Observation {
            time: row.time,
            skill: row.skill,
            values: row.values,
        });
        if trace {
            if let Some(st) = runner.status() {
                emit(out, json!({"type": "sample", "client": client, "t": row.time, "skill": row.skill, "loglik": st.loglik, "threshold": st.threshold}).to_string());
            }
        }
        if let Some(a) = alarm {
            s.alarms += 1;
            let mut v = serde_json::to_value(&a)?;
            v["type"] = json!("anomaly");
            v["client"] = json!(client);
            emit(out, v.to_string());
        }
    }
    emit(out, json!({"type": "summary", "client": client, "rows": s.rows, "processed": s.processed, "errors": s.errors, "alarms": s.alarms}).to_string());
    Ok(s)
}

#[allow(clippy::too_many_arguments)]
pub(super) fn serve(
    m: &MonitorModel,
    det: Detection,
    addr: &str,
    data: &DataArgs,
    trace: bool,
    max_clients: Option<usize>,
    timeout: std::time::Duration,
    out: Arc<Mutex<std::io::Stdout>>,
) -> anyhow::Result<bool> {
    let sock: std::net::SocketAddr = addr
        .parse()
        .with_context(|| format!("--listen `{addr}`: not an address:port"))?;
    if !sock.ip().is_loopback() {
        bail!("--listen {addr}: only loopback addresses are allowed");
    }
    let listener = std::net::TcpListener::bind(sock).with_context(|| format!("binding {addr}"))?;
    eprintln!(
        "{}",
        json!({"type": "listening", "address": listener.local_addr()?.to_string()})
    );
    let alarms = Arc::new(std::sync::atomic::AtomicU64::new(0));
    std::thread::scope(|scope| -> anyhow::Result<()> {
        let mut served = 0usize;
        let mut handles = Vec::new();
        for conn in listener.incoming() {
            let stream = match conn {
                Ok(s) => s,
                Err(e) => {
                    eprintln!(
                        "{}",
                        json!({"type": "error", "reason": format!("accept: {e}")})
                    );
                    continue;
                }
            };
            let client = stream
                .peer_addr()
                .map(|a| a.to_string())
                .unwrap_or_else(|_| format!("#{served}"));
            // A stalled client must not hold its thread forever.
            if let Err(e) = stream.set_read_timeout(Some(timeout)) {
                eprintln!(
                    "{}",
                    json!({"type": "error", "client": client, "reason": format!("cannot set the read timeout: {e}")})
                );
            }
            handles.retain(|h: &std::thread::ScopedJoinHandle<'_, ()>| !h.is_finished());
            let (out, alarms, data) = (Arc::clone(&out), Arc::clone(&alarms), data.clone());
            handles.push(scope.spawn(move || {
                match monitor_stream(
                    m,
                    det,
                    std::io::BufReader::new(stream),
                    &data,
                    trace,
                    &client,
                    &out,
                ) {
                    Ok(s) => {
                        alarms.fetch_add(s.alarms, std::sync::atomic::Ordering::Relaxed);
                    }
                    Err(e) => eprintln!(
                        "{}",
                        json!({"type": "error", "client": client, "reason": format!("{e:#}")})
                    ),
                }
            }));
            served += 1;
            if max_clients.is_some_and(|n| served >= n) {
                break;
            }
        }
        for h in handles {
            let _ = h.join();
        }
        Ok(())
    })?;
    let n = alarms.load(std::sync::atomic::Ordering::Relaxed);
    emit(&out, json!({"type": "shutdown", "alarms": n}).to_string());
    Ok(n > 0)
}
