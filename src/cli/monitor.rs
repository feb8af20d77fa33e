//! `spair monitor train | run | eval`: the IMP log-likelihood anomaly monitor.

use crate::anomaly::{Anomaly, Detector, Observation};
use crate::introspect::{train, MonitorModel, MonitorParams, MonitorRunner, Run};
use crate::model_file;
use crate::signal::{CsvSpec, StreamParser};
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use serde_json::json;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Arguments of `spair monitor`.
#[derive(Debug, Args)]
pub struct MonitorArgs {
    /// What to do.
    #[command(subcommand)]
    pub what: MonitorCommand,
}

/// Columns and skill labelling shared by the subcommands.
#[derive(Debug, Args, Clone)]
pub struct DataArgs {
    /// Signal columns, comma separated.
    #[arg(long, value_delimiter = ',')]
    pub columns: Vec<String>,
    /// Time column.
    #[arg(long, default_value = "time")]
    pub time_column: String,
    /// Column naming the skill of each row (absent: the whole file is one skill).
    #[arg(long)]
    pub skill_column: Option<String>,
    /// Topic mappings for `.bag` inputs.
    #[command(flatten)]
    pub bag: crate::cli::bag::BagInput,
}

/// Monitor subcommands.
#[derive(Debug, Subcommand)]
pub enum MonitorCommand {
    /// Train on nominal runs.
    Train {
        /// Nominal runs (CSV).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        data: DataArgs,
        /// Threshold width c.
        #[arg(long, default_value_t = 3.0)]
        c: f64,
        /// Folds for threshold calibration.
        #[arg(long, default_value_t = 3)]
        folds: usize,
        /// Run-level cross-validation: report false alarms on held-out nominal runs
        /// (and detections on `--anomalous` runs) with k monitors trained without them.
        #[arg(long)]
        cv: Option<usize>,
        /// Anomalous runs scored in the cross-validation.
        #[arg(long, num_args = 1..)]
        anomalous: Vec<PathBuf>,
        /// Truncation L per skill.
        #[arg(long, default_value_t = 5)]
        truncation: usize,
        /// VAR order.
        #[arg(long, default_value_t = 1)]
        ar_order: usize,
        /// Block-average this many samples.
        #[arg(long, default_value_t = 1)]
        downsample: usize,
        /// Gibbs iterations per fit.
        #[arg(long, default_value_t = 100)]
        iterations: usize,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output model file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Monitor a stream: a file, `-` for stdin, or TCP clients on loopback.
    Run {
        /// Trained monitor.
        #[arg(long)]
        model: PathBuf,
        /// Input file or `-`.
        input: Option<PathBuf>,
        #[command(flatten)]
        data: DataArgs,
        /// Listen on a loopback address (e.g. 127.0.0.1:7000) for CSV streams.
        #[arg(long)]
        listen: Option<String>,
        /// With --listen: stop after this many clients have disconnected.
        #[arg(long)]
        max_clients: Option<usize>,
        /// Print one JSON line per sample.
        #[arg(long)]
        trace: bool,
    },
    /// Plot L_t of nominal and anomalous runs against the threshold band (SVG).
    Plot {
        /// Trained monitor.
        #[arg(long)]
        model: PathBuf,
        /// Nominal runs.
        #[arg(long, num_args = 1..)]
        nominal: Vec<PathBuf>,
        /// Anomalous runs.
        #[arg(long, num_args = 1..)]
        anomalous: Vec<PathBuf>,
        #[command(flatten)]
        data: DataArgs,
        /// Output SVG.
        #[arg(long)]
        out: PathBuf,
    },
    /// Evaluate a trained monitor on recorded runs.
    Eval {
        /// Trained monitor.
        #[arg(long)]
        model: PathBuf,
        /// Runs to evaluate.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        data: DataArgs,
        /// Integer column marking anomalous rows (non-zero); files without any are nominal.
        #[arg(long)]
        truth_column: Option<String>,
        /// Treat these files as anomalous even without a truth column.
        #[arg(long)]
        all_anomalous: bool,
        /// Write the report here (JSON).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn read_runs(
    files: &[PathBuf],
    data: &DataArgs,
    columns: &[String],
    truth: Option<&str>,
) -> anyhow::Result<Vec<(Run, Vec<i64>)>> {
    let spec = CsvSpec {
        columns: Some(columns.to_vec()),
        time_column: data.time_column.clone(),
        label_columns: truth.iter().map(|s| s.to_string()).collect(),
        text_columns: data.skill_column.iter().cloned().collect(),
    };
    files
        .iter()
        .map(|f| {
            let rec = crate::cli::bag::read_input(f, &spec, &data.bag)?;
            let n = rec.series.len();
            let skills = rec
                .texts
                .first()
                .cloned()
                .unwrap_or_else(|| vec![String::new(); n]);
            let truth = rec.labels.first().cloned().unwrap_or_default();
            Ok((
                Run {
                    name: stem(f),
                    series: rec.series,
                    skills,
                },
                truth,
            ))
        })
        .collect()
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// All alarms of one recorded run.
fn alarms_of(model: &MonitorModel, run: &Run) -> anyhow::Result<Vec<Anomaly>> {
    let mut m = MonitorRunner::new(model)?;
    let mut out = Vec::new();
    for t in 0..run.series.len() {
        if let Some(a) = m.observe(Observation {
            time: run.series.time[t],
            skill: &run.skills[t],
            values: run.series.row(t),
        }) {
            out.push(a);
        }
    }
    Ok(out)
}

fn skill_starts(run: &Run) -> Vec<(String, f64)> {
    run.executions()
        .into_iter()
        .map(|(s, a, _)| (s, run.series.time[a]))
        .collect()
}

/// Run `spair monitor`.
pub fn run(args: MonitorArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.what {
        MonitorCommand::Train {
            files,
            data,
            c,
            folds,
            cv,
            anomalous,
            truncation,
            ar_order,
            downsample,
            iterations,
            seed,
            out,
        } => {
            if data.columns.is_empty() {
                bail!("--columns is required for training");
            }
            let params = MonitorParams {
                truncation,
                ar_order,
                c,
                folds,
                downsample,
                iterations,
                burn_in: iterations / 3,
                seed,
                ..Default::default()
            };
            params.check()?;
            let runs: Vec<Run> = read_runs(&files, &data, &data.columns, None)?
                .into_iter()
                .map(|r| r.0)
                .collect();
            if let Some(k) = cv {
                let anom: Vec<Run> = read_runs(&anomalous, &data, &data.columns, None)?
                    .into_iter()
                    .map(|r| r.0)
                    .collect();
                cross_validate(&runs, &anom, &params, k)?;
            }
            let model = train(&runs, &params)?;
            model_file::save(&out, &model)?;
            println!(
                "trained {} skill monitor(s) on {} runs (c = {c}); unmonitored: {:?}; wrote {}",
                model.skills.len(),
                runs.len(),
                model.unmonitored,
                out.display()
            );
            Ok(std::process::ExitCode::SUCCESS)
        }
        MonitorCommand::Eval {
            model,
            files,
            data,
            truth_column,
            all_anomalous,
            out,
        } => {
            let m: MonitorModel = model_file::load(&model)?;
            let runs = read_runs(&files, &data, &m.columns, truth_column.as_deref())?;
            let mut per_file = Vec::new();
            let (mut nominal, mut nominal_alarmed, mut anomalous, mut detected) = (0, 0, 0, 0);
            let mut latencies = Vec::new();
            println!(
                "{:<44} {:>7} {:>9} {:>7} {:>9}  alarms (skill@time)",
                "file", "kind", "1st alarm", "skill", "skill t"
            );
            for (run, truth) in &runs {
                let alarms = alarms_of(&m, run)?;
                let onset = truth
                    .iter()
                    .position(|&v| v != 0)
                    .map(|i| run.series.time[i]);
                let is_anom = all_anomalous || onset.is_some();
                let first = alarms.first();
                if is_anom {
                    anomalous += 1;
                    let hit = alarms.iter().find(|a| onset.is_none_or(|o| a.time >= o));
                    if let Some(a) = hit {
                        detected += 1;
                        if let Some(o) = onset {
                            latencies.push(a.time - o);
                        }
                    }
                } else {
                    nominal += 1;
                    if first.is_some() {
                        nominal_alarmed += 1;
                    }
                }
                println!(
                    "{:<44} {:>7} {:>9} {:>7} {:>9}  {}",
                    run.name,
                    if is_anom { "anomal." } else { "nominal" },
                    first
                        .map(|a| format!("{:.2}", a.time))
                        .unwrap_or_else(|| "-".into()),
                    first.map(|a| a.skill.clone()).unwrap_or_else(|| "-".into()),
                    first
                        .map(|a| format!("{:.2}", a.skill_time))
                        .unwrap_or_else(|| "-".into()),
                    alarms
                        .iter()
                        .map(|a| format!("{}@{:.2}", a.skill, a.time))
                        .collect::<Vec<_>>()
                        .join(" ")
                );
                per_file.push(json!({
                    "file": run.name,
                    "anomalous": is_anom,
                    "onset": onset,
                    "skill_starts": skill_starts(run),
                    "alarms": alarms.iter().map(|a| json!({"time": a.time, "skill": a.skill, "skill_time": a.skill_time, "loglik": a.score, "threshold": a.threshold, "margin": a.margin})).collect::<Vec<_>>(),
                }));
            }
            let summary = json!({
                "spair_version": env!("CARGO_PKG_VERSION"),
                "model": model,
                "params": m.params,
                "nominal_runs": nominal,
                "nominal_runs_with_alarm": nominal_alarmed,
                "anomalous_runs": anomalous,
                "anomalous_runs_detected": detected,
                "detection_latency_s": latencies,
                "per_file": per_file,
            });
            println!(
                "nominal runs with a false alarm: {nominal_alarmed}/{nominal}; anomalous runs detected: {detected}/{anomalous}"
            );
            if let Some(o) = out {
                model_file::write_atomic(&o, &serde_json::to_vec_pretty(&summary)?)?;
            }
            Ok(std::process::ExitCode::SUCCESS)
        }
        MonitorCommand::Plot {
            model,
            nominal,
            anomalous,
            data,
            out,
        } => {
            let m: MonitorModel = model_file::load(&model)?;
            let nom: Vec<Run> = read_runs(&nominal, &data, &m.columns, None)?
                .into_iter()
                .map(|r| r.0)
                .collect();
            let anom: Vec<Run> = read_runs(&anomalous, &data, &m.columns, None)?
                .into_iter()
                .map(|r| r.0)
                .collect();
            let d = m.columns.len();
            let mut panels = Vec::new();
            for sm in &m.skills {
                let curves = |runs: &[Run]| -> anyhow::Result<Vec<Vec<f64>>> {
                    let mut out = Vec::new();
                    for r in runs {
                        for (skill, a, b) in r.executions() {
                            if skill != sm.skill
                                || b - a < (m.params.ar_order + 2) * m.params.downsample
                            {
                                continue;
                            }
                            let s = crate::signal::TimeSeries {
                                time: r.series.time[a..b].to_vec(),
                                columns: r.series.columns.clone(),
                                data: r.series.data[a * d..b * d].to_vec(),
                            };
                            let design = crate::introspect::monitor::design_of(
                                &m.standardizer,
                                &s,
                                &m.params,
                            )
                            .map_err(|e| anyhow::anyhow!("{}: {e}", r.name))?;
                            out.push(crate::introspect::monitor::loglik_curve(
                                &sm.hmm, &design, d,
                            )?);
                        }
                    }
                    Ok(out)
                };
                let (nc, ac) = (curves(&nom)?, curves(&anom)?);
                let steps = nc
                    .iter()
                    .chain(&ac)
                    .map(Vec::len)
                    .max()
                    .unwrap_or(0)
                    .max(sm.curve.mean.len());
                let period = nom
                    .first()
                    .or(anom.first())
                    .map(|r| r.series.sample_period())
                    .unwrap_or(0.01);
                panels.push(crate::plot::MonitorPanel {
                    skill: sm.skill.clone(),
                    dt: period * m.params.downsample as f64,
                    mean: (0..steps).map(|t| sm.curve.at(t).0).collect(),
                    threshold: (0..steps)
                        .map(|t| sm.curve.threshold(t, m.params.c))
                        .collect(),
                    nominal: nc,
                    anomalous: ac,
                });
            }
            crate::plot::plot_monitor(&out, &panels)?;
            println!("wrote {}", out.display());
            Ok(std::process::ExitCode::SUCCESS)
        }
        MonitorCommand::Run {
            model,
            input,
            data,
            listen,
            max_clients,
            trace,
        } => {
            let m: MonitorModel = model_file::load(&model)?;
            let out = Arc::new(Mutex::new(std::io::stdout()));
            let any_alarm = if let Some(addr) = listen {
                serve(&m, &addr, &data, trace, max_clients, out)?
            } else {
                let input = input.unwrap_or_else(|| PathBuf::from("-"));
                let reader: Box<dyn BufRead> = if crate::cli::bag::is_bag(&input) {
                    let b = &data.bag;
                    let csv =
                        crate::cli::bag::bag_to_csv(&input, &b.topics, b.bag_rate, b.bag_interp)?;
                    Box::new(std::io::Cursor::new(csv))
                } else if input.as_os_str() == "-" {
                    Box::new(std::io::stdin().lock())
                } else {
                    Box::new(std::io::BufReader::new(
                        std::fs::File::open(&input)
                            .with_context(|| format!("opening {}", input.display()))?,
                    ))
                };
                let s = monitor_stream(&m, reader, &data, trace, "", &out)?;
                s.alarms > 0
            };
            Ok(if any_alarm {
                std::process::ExitCode::from(1)
            } else {
                std::process::ExitCode::SUCCESS
            })
        }
    }
}

/// Counts of one monitored stream.
#[derive(Debug, Default, Clone, Copy)]
struct StreamSummary {
    rows: u64,
    processed: u64,
    errors: u64,
    alarms: u64,
}

fn emit(out: &Mutex<std::io::Stdout>, line: String) {
    if let Ok(mut o) = out.lock() {
        let _ = writeln!(o, "{line}");
    }
}

fn monitor_stream<R: BufRead>(
    m: &MonitorModel,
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
    let mut runner = MonitorRunner::new(m)?;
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

fn serve(
    m: &MonitorModel,
    addr: &str,
    data: &DataArgs,
    trace: bool,
    max_clients: Option<usize>,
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
            let _ = stream.set_read_timeout(Some(std::time::Duration::from_secs(30)));
            let (out, alarms, data) = (Arc::clone(&out), Arc::clone(&alarms), data.clone());
            handles.push(scope.spawn(move || {
                match monitor_stream(
                    m,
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

/// Run-level k-fold cross-validation of the whole training procedure.
fn cross_validate(
    runs: &[Run],
    anomalous: &[Run],
    params: &MonitorParams,
    k: usize,
) -> anyhow::Result<()> {
    if k < 2 || k > runs.len() {
        bail!("--cv {k}: need 2 ≤ k ≤ {} (the number of runs)", runs.len());
    }
    let (mut nominal, mut false_alarms, mut anom, mut detected) = (0, 0, 0, 0);
    println!("cross-validation ({k} folds, c = {}):", params.c);
    for fold in 0..k {
        let held: Vec<&Run> = runs.iter().skip(fold).step_by(k).collect();
        let train_runs: Vec<Run> = runs
            .iter()
            .enumerate()
            .filter(|(i, _)| i % k != fold)
            .map(|(_, r)| r.clone())
            .collect();
        let model = train(&train_runs, params)?;
        let mut fa = 0;
        let mut where_fa = Vec::new();
        for r in &held {
            if let Some(a) = alarms_of(&model, r)?.first() {
                fa += 1;
                where_fa.push(format!(
                    "{} (skill {} at {:.2} s, {:.2} s into it)",
                    r.name, a.skill, a.time, a.skill_time
                ));
            }
        }
        let mut det = 0;
        for r in anomalous {
            if !alarms_of(&model, r)?.is_empty() {
                det += 1;
            }
        }
        println!(
            "  fold {fold}: {} held-out nominal runs, {fa} with a false alarm; {det}/{} anomalous runs detected",
            held.len(),
            anomalous.len()
        );
        for w in where_fa {
            println!("    false alarm: {w}");
        }
        nominal += held.len();
        false_alarms += fa;
        anom += anomalous.len();
        detected += det;
    }
    println!(
        "  overall: false alarms on held-out nominal runs {false_alarms}/{nominal} ({:.1} %), detection {detected}/{anom} ({:.1} %)",
        100.0 * false_alarms as f64 / nominal.max(1) as f64,
        100.0 * detected as f64 / anom.max(1) as f64
    );
    Ok(())
}
