//! The deployable stream monitor: one CSV stream (file, stdin or a TCP client)
//! through a [`MonitorRunner`], and a loopback TCP server running one monitor per
//! client. Results are JSON lines: `anomaly`, `sample` (with tracing) and `summary`
//! lines go to [`Sinks::out`]; `error` and `listening` lines to [`Sinks::log`].
//!
//! **Robustness.** Every client has its own thread, runner and read timeout
//! ([`ServeOptions::client_timeout`]): a stalled client (silent, or stuck in the
//! middle of a row) or one that disconnects affects no other client. Rows are
//! processed as they arrive and every alarm is written at once, so when a client is
//! dropped nothing it already sent is lost: its partial last row is reported as an
//! `error` line and its `summary` line counts what was processed.

use super::{Detection, IntrospectError, MonitorModel, MonitorRunner, SamplePeriodWatch};
use crate::anomaly::{Detector, Observation};
use crate::signal::StreamParser;
use serde_json::json;
use std::io::{BufRead, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Errors of [`monitor_stream`] and [`serve`].
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// The stream ended before its header line.
    #[error("{}stream is empty (no header line)", client_prefix(.client))]
    Empty {
        /// The client (empty for a file or stdin).
        client: String,
    },
    /// The header lacks a column the model needs.
    #[error("stream header: {reason}; the model needs columns {columns:?}")]
    Header {
        /// What is wrong with the header.
        reason: crate::signal::SeriesError,
        /// The model's columns.
        columns: Vec<String>,
    },
    /// The monitor could not be prepared.
    #[error(transparent)]
    Monitor(#[from] IntrospectError),
    /// Reading the stream or writing a result line failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// An alarm could not be serialised.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The listening address does not parse.
    #[error("--listen `{addr}`: not an address:port")]
    Address {
        /// The address given.
        addr: String,
        /// Why it does not parse.
        #[source]
        source: std::net::AddrParseError,
    },
    /// The listening address is not a loopback address.
    #[error("--listen {addr}: only loopback addresses are allowed")]
    NotLoopback {
        /// The address given.
        addr: String,
    },
    /// The listener could not be bound.
    #[error("binding {addr}")]
    Bind {
        /// The address given.
        addr: String,
        /// Why binding failed.
        #[source]
        source: std::io::Error,
    },
}

fn client_prefix(client: &str) -> String {
    if client.is_empty() {
        String::new()
    } else {
        format!("client {client}: ")
    }
}

/// How a stream's rows are read.
#[derive(Debug, Clone, Default)]
pub struct StreamOptions {
    /// Time column (`None`: the one the model was trained with; see
    /// [`MonitorModel::time_column_for`]).
    pub time_column: Option<String>,
    /// Column naming the skill of each row (`None`: the one the model was
    /// trained with, if any; see [`MonitorModel::skill_column_for`]).
    pub skill_column: Option<String>,
    /// Also write a `sample` line (log-likelihood and threshold) for every row.
    pub trace: bool,
}

/// Options of the TCP server [`serve`].
#[derive(Debug, Clone, Copy)]
pub struct ServeOptions {
    /// Stop after serving this many clients (`None`: serve until killed).
    pub max_clients: Option<usize>,
    /// Read timeout of every client connection.
    pub client_timeout: Duration,
}

/// A line-oriented output shared by the threads of a server.
pub type Sink = Arc<Mutex<dyn Write + Send>>;

/// Where the JSON lines go.
#[derive(Clone)]
pub struct Sinks {
    /// Results: `anomaly`, `sample`, `summary` and `shutdown` lines.
    pub out: Sink,
    /// Diagnostics: `error` and `listening` lines.
    pub log: Sink,
}

impl Sinks {
    /// Results to stdout, diagnostics to stderr.
    pub fn stdio() -> Self {
        Self {
            out: Arc::new(Mutex::new(std::io::stdout())),
            log: Arc::new(Mutex::new(std::io::stderr())),
        }
    }
}

/// Write one line to a sink; a closed or poisoned sink drops it.
fn emit(sink: &Sink, line: &str) {
    if let Ok(mut o) = sink.lock() {
        let _ = writeln!(o, "{line}");
    }
}

/// Counts of one monitored stream.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct StreamSummary {
    /// Non-empty rows read.
    pub rows: u64,
    /// Rows that parsed and were observed.
    pub processed: u64,
    /// Rows that did not parse, and read errors.
    pub errors: u64,
    /// Alarms raised.
    pub alarms: u64,
}

/// Monitor one CSV stream (header line first) with `model` deciding by `det`;
/// `client` names the stream in every line (empty for a file or stdin).
pub fn monitor_stream<R: BufRead>(
    model: &MonitorModel,
    det: Detection,
    mut reader: R,
    options: &StreamOptions,
    client: &str,
    sinks: &Sinks,
) -> Result<StreamSummary, StreamError> {
    let mut parser = read_header(model, &mut reader, options, client)?;
    let mut m = ClientMonitor {
        model,
        runner: MonitorRunner::with_detection(model, det)?,
        period: SamplePeriodWatch::default(),
        s: StreamSummary::default(),
        client,
        sinks,
        trace: options.trace,
    };
    let mut line = String::new();
    let mut line_no = 1u64;
    loop {
        line.clear();
        match reader.read_line(&mut line) {
            Ok(0) => break,
            Ok(_) => line_no += 1,
            Err(e) => {
                m.refuse(line_no + 1, format!("read error: {e}"));
                break;
            }
        }
        if line.trim().is_empty() {
            continue;
        }
        if let Err(e) = m.row(&mut parser, &line, line_no) {
            emit_summary(sinks, client, &m.s);
            return Err(e);
        }
    }
    if let Err(e) = m.period.finish(model, client) {
        emit_summary(sinks, client, &m.s);
        return Err(e.into());
    }
    emit_summary(sinks, client, &m.s);
    Ok(m.s)
}

/// The parser of the stream's header line, with the columns the model reads
/// them with ([`MonitorModel::skill_column_for`], [`MonitorModel::time_column_for`]).
fn read_header<R: BufRead>(
    model: &MonitorModel,
    reader: &mut R,
    options: &StreamOptions,
    client: &str,
) -> Result<StreamParser, StreamError> {
    let mut header = String::new();
    if reader.read_line(&mut header)? == 0 {
        return Err(StreamError::Empty {
            client: client.to_string(),
        });
    }
    let skill_column = model.skill_column_for(options.skill_column.as_deref())?;
    let time_column = model.time_column_for(options.time_column.as_deref())?;
    StreamParser::from_header(
        &header,
        &model.columns,
        &time_column,
        skill_column.as_deref(),
    )
    .map_err(|reason| StreamError::Header {
        reason,
        columns: model.columns.clone(),
    })
}

/// One stream's monitor: its runner, period check, counts and output.
struct ClientMonitor<'a> {
    model: &'a MonitorModel,
    runner: MonitorRunner<'a>,
    period: SamplePeriodWatch,
    s: StreamSummary,
    client: &'a str,
    sinks: &'a Sinks,
    trace: bool,
}

impl ClientMonitor<'_> {
    /// An `error` line for line `line_no` (the row is skipped; counted).
    fn refuse(&mut self, line_no: u64, reason: String) {
        self.s.errors += 1;
        emit(
            &self.sinks.log,
            &json!({"type": "error", "client": self.client, "line": line_no, "reason": reason})
                .to_string(),
        );
    }

    /// One non-empty row: refused when it does not parse; otherwise observed,
    /// traced, and its alarm written. An error ends the stream (a sampling
    /// period that is not the model's, or an output failure).
    fn row(
        &mut self,
        parser: &mut StreamParser,
        line: &str,
        line_no: u64,
    ) -> Result<(), StreamError> {
        self.s.rows += 1;
        let row = match parser.parse(line) {
            Ok(r) => r,
            Err(e) => {
                self.refuse(line_no, e.to_string());
                return Ok(());
            }
        };
        self.s.processed += 1;
        self.period.push(self.model, self.client, row.time)?;
        let alarm = self.runner.observe(Observation {
            time: row.time,
            skill: row.skill,
            values: row.values,
        });
        let client = self.client;
        if self.trace {
            if let Some(st) = self.runner.status() {
                emit(&self.sinks.out, &json!({"type": "sample", "client": client, "t": row.time, "skill": row.skill, "loglik": st.loglik, "threshold": st.threshold}).to_string());
            }
        }
        if let Some(a) = alarm {
            self.s.alarms += 1;
            let mut v = serde_json::to_value(&a)?;
            v["type"] = json!("anomaly");
            v["client"] = json!(client);
            emit(&self.sinks.out, &v.to_string());
        }
        Ok(())
    }
}

fn emit_summary(sinks: &Sinks, client: &str, s: &StreamSummary) {
    emit(&sinks.out, &json!({"type": "summary", "client": client, "rows": s.rows, "processed": s.processed, "errors": s.errors, "alarms": s.alarms}).to_string());
}

/// Serve monitors on a loopback TCP address: every client sends one CSV stream
/// and gets its own thread and [`monitor_stream`]. Returns whether any client
/// raised an alarm (after a `shutdown` line, once `max_clients` were served).
pub fn serve(
    model: &MonitorModel,
    det: Detection,
    addr: &str,
    options: &StreamOptions,
    serve_options: ServeOptions,
    sinks: &Sinks,
) -> Result<bool, StreamError> {
    model.skill_column_for(options.skill_column.as_deref())?;
    let sock: std::net::SocketAddr = addr.parse().map_err(|source| StreamError::Address {
        addr: addr.to_string(),
        source,
    })?;
    if !sock.ip().is_loopback() {
        return Err(StreamError::NotLoopback {
            addr: addr.to_string(),
        });
    }
    let listener = std::net::TcpListener::bind(sock).map_err(|source| StreamError::Bind {
        addr: addr.to_string(),
        source,
    })?;
    let address = listener.local_addr()?.to_string();
    emit(
        &sinks.log,
        &json!({"type": "listening", "address": address}).to_string(),
    );
    let alarms = AtomicU64::new(0);
    std::thread::scope(|scope| {
        let mut served = 0usize;
        let mut handles = Vec::new();
        for conn in listener.incoming() {
            let stream = match conn {
                Ok(s) => s,
                Err(e) => {
                    let reason = format!("accept: {e}");
                    emit(
                        &sinks.log,
                        &json!({"type": "error", "reason": reason}).to_string(),
                    );
                    continue;
                }
            };
            handles.retain(|h: &std::thread::ScopedJoinHandle<'_, ()>| !h.is_finished());
            let client = Client {
                model,
                det,
                options,
                sinks,
                alarms: &alarms,
            };
            let timeout = serve_options.client_timeout;
            handles.push(scope.spawn(move || client.serve(stream, served, timeout)));
            served += 1;
            if serve_options.max_clients.is_some_and(|n| served >= n) {
                break;
            }
        }
        for h in handles {
            let _ = h.join();
        }
    });
    let n = alarms.load(Ordering::Relaxed);
    emit(
        &sinks.out,
        &json!({"type": "shutdown", "alarms": n}).to_string(),
    );
    Ok(n > 0)
}

/// What a server's client thread shares with the others.
struct Client<'a> {
    model: &'a MonitorModel,
    det: Detection,
    options: &'a StreamOptions,
    sinks: &'a Sinks,
    /// Alarms of all clients.
    alarms: &'a AtomicU64,
}

impl Client<'_> {
    /// Monitor one connection (the `n`-th) with a read timeout: its alarms
    /// counted, an error that ends it written as an `error` line.
    fn serve(self, stream: std::net::TcpStream, n: usize, timeout: Duration) {
        let client = stream
            .peer_addr()
            .map(|a| a.to_string())
            .unwrap_or_else(|_| format!("#{n}"));
        // A stalled client must not hold its thread forever.
        if let Err(e) = stream.set_read_timeout(Some(timeout)) {
            let reason = format!("cannot set the read timeout: {e}");
            emit(
                &self.sinks.log,
                &json!({"type": "error", "client": client, "reason": reason}).to_string(),
            );
        }
        let reader = std::io::BufReader::new(stream);
        match monitor_stream(
            self.model,
            self.det,
            reader,
            self.options,
            &client,
            self.sinks,
        ) {
            Ok(s) => {
                self.alarms.fetch_add(s.alarms, Ordering::Relaxed);
            }
            Err(e) => {
                let reason = error_chain(&e);
                emit(
                    &self.sinks.log,
                    &json!({"type": "error", "client": client, "reason": reason}).to_string(),
                );
            }
        }
    }
}

/// An error and its causes, `: `-separated (as `anyhow`'s `{:#}`).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cause = c.source();
    }
    s
}
