//! `spair monitor train | run | eval`: the IMP log-likelihood anomaly monitor.

use super::monitor_eval::{eval, plot, print_cv, selection_header, selection_line};
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use spair::hmm::HdpVarHmmParams;
use spair::introspect::select;
use spair::introspect::stream::{monitor_stream, serve, ServeOptions, Sinks, StreamOptions};
use spair::introspect::{
    train, Band, Detection, MonitorModel, MonitorParams, MonitorValidParams, Run, ThresholdKind,
};
use spair::model_file;
use spair::signal::load::{bag_to_csv, is_bag};
use spair::signal::CsvSpec;
use std::io::BufRead;
use std::path::{Path, PathBuf};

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

impl DataArgs {
    /// These options with the skill column `model` must be read with
    /// ([`MonitorModel::skill_column_for`]: the model's own when none is
    /// given; an error on a mismatch).
    pub(super) fn for_model(&self, model: &MonitorModel) -> anyhow::Result<DataArgs> {
        Ok(DataArgs {
            skill_column: model.skill_column_for(self.skill_column.as_deref())?,
            ..self.clone()
        })
    }
}

/// Overrides of the trained detection rule (default: as trained).
#[derive(Debug, Args, Clone, Default)]
pub struct DetectArgs {
    /// Threshold kind: `cumulative` (L_t against μ(t) − cσ(t)) or `latent` (per hidden state).
    #[arg(long)]
    pub threshold: Option<ThresholdKind>,
    /// Band rule: `gaussian` (μ − cσ) or `student` (small-sample prediction bound).
    #[arg(long)]
    pub band: Option<Band>,
    /// Threshold width c.
    #[arg(long)]
    pub c: Option<f64>,
    /// Seconds below the threshold before an alarm.
    #[arg(long)]
    pub persistence: Option<f64>,
}

impl DetectArgs {
    pub(super) fn apply(&self, mut d: Detection) -> anyhow::Result<Detection> {
        if let Some(t) = self.threshold {
            d.threshold = t;
        }
        if let Some(b) = self.band {
            d.band = b;
        }
        if let Some(c) = self.c {
            d.c = c;
        }
        if let Some(p) = self.persistence {
            d.persistence = p;
        }
        d.check()?;
        Ok(d)
    }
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
        #[arg(long, default_value_t = MonitorValidParams::default().c())]
        c: f64,
        /// Folds for threshold calibration.
        #[arg(long, default_value_t = MonitorValidParams::default().folds())]
        folds: usize,
        /// Run-level cross-validation: report false alarms on held-out nominal runs
        /// (and detections on `--anomalous` runs) with k monitors trained without them.
        #[arg(long)]
        cv: Option<usize>,
        /// Anomalous runs scored in the cross-validation.
        #[arg(long, num_args = 1..)]
        anomalous: Vec<PathBuf>,
        /// Threshold the deployed monitor tests (both are trained): `cumulative` or `latent`.
        #[arg(long, default_value = "cumulative")]
        threshold: ThresholdKind,
        /// Band rule: `student` (small-sample prediction bound with the tail
        /// probability of c) or `gaussian` (μ − cσ, the IMP papers).
        #[arg(long, default_value = "student")]
        band: Band,
        /// Seconds the score must stay below the threshold before an alarm.
        #[arg(long, default_value_t = 0.0)]
        persistence: f64,
        /// Window (modelled steps) of the latent-state score.
        #[arg(long, default_value_t = MonitorValidParams::default().latent_window())]
        latent_window: usize,
        /// With --cv: also score, with the same fold models, every rule of
        /// {cumulative, latent} × {gaussian, student} × {0, --compare-persistence}.
        #[arg(long)]
        compare: bool,
        /// The non-zero persistence (s) --compare scores.
        #[arg(long, default_value_t = 0.5)]
        compare_persistence: f64,
        /// With --cv and --anomalous: choose truncation, VAR order and columns from
        /// the grid by held-out balanced accuracy, then train with the best.
        #[arg(long)]
        select: bool,
        /// Selection grid: truncations.
        #[arg(long, value_delimiter = ',', default_value = "3,5,8")]
        grid_truncation: Vec<usize>,
        /// Selection grid: VAR orders.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        grid_ar: Vec<usize>,
        /// Selection grid: column sets, `;`-separated lists of `,`-separated
        /// columns (default: --columns only).
        #[arg(long)]
        grid_columns: Option<String>,
        /// Truncation L per skill.
        #[arg(long, default_value_t = MonitorValidParams::default().hmm().truncation())]
        truncation: usize,
        /// VAR order.
        #[arg(long, default_value_t = MonitorValidParams::default().hmm().ar_order())]
        ar_order: usize,
        /// Block-average this many samples.
        #[arg(long, default_value_t = 1)]
        downsample: usize,
        /// Gibbs iterations per fit.
        #[arg(long, default_value_t = MonitorValidParams::default().hmm().iterations())]
        iterations: usize,
        /// Seed.
        #[arg(long, default_value_t = MonitorValidParams::default().hmm().seed())]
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
        /// With --listen: drop a client that sends nothing for this many seconds
        /// (what it sent before is kept: its rows are processed, its summary printed).
        #[arg(long, default_value_t = 30.0)]
        client_timeout: f64,
        #[command(flatten)]
        detect: DetectArgs,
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
        #[command(flatten)]
        detect: DetectArgs,
        /// Write the report here (JSON).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

pub(super) fn read_runs(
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

/// Column sets of `--grid-columns` (`a,b;c,d`).
fn parse_column_sets(s: &str) -> anyhow::Result<Vec<Vec<String>>> {
    let sets: Vec<Vec<String>> = s
        .split(';')
        .map(|set| {
            set.split(',')
                .map(|c| c.trim().to_string())
                .filter(|c| !c.is_empty())
                .collect::<Vec<_>>()
        })
        .collect();
    if sets.iter().any(Vec::is_empty) {
        bail!("--grid-columns `{s}`: every `;`-separated set needs at least one column");
    }
    Ok(sets)
}

pub(super) fn skill_starts(run: &Run) -> Vec<(String, f64)> {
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
            threshold,
            band,
            persistence,
            latent_window,
            compare,
            compare_persistence,
            select: do_select,
            grid_truncation,
            grid_ar,
            grid_columns,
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
            let hmm = HdpVarHmmParams::monitoring()
                .truncation(truncation)
                .ar_order(ar_order)
                .iterations(iterations)
                .burn_in(iterations / 3)
                .seed(seed)
                .check()?;
            let mut params = MonitorParams::default()
                .hmm(hmm)
                .c(c)
                .folds(folds)
                .downsample(downsample)
                .threshold(threshold)
                .band(band)
                .persistence(persistence)
                .latent_window(latent_window);
            params.checked()?;
            if compare && cv.is_none() {
                bail!("--compare scores rules in the cross-validation: add --cv k");
            }
            if compare && do_select {
                bail!("--compare and --select do not combine: select first, then compare with the chosen setting");
            }
            if grid_columns.is_some() && !do_select {
                bail!("--grid-columns is only used with --select");
            }
            let column_sets = match &grid_columns {
                Some(g) if do_select => parse_column_sets(g)?,
                _ => vec![data.columns.clone()],
            };
            let mut all_columns = data.columns.clone();
            for c in column_sets.iter().flatten() {
                if !all_columns.contains(c) {
                    all_columns.push(c.clone());
                }
            }
            let runs: Vec<Run> = read_runs(&files, &data, &all_columns, None)?
                .into_iter()
                .map(|r| r.0)
                .collect();
            let anom: Vec<Run> = read_runs(&anomalous, &data, &all_columns, None)?
                .into_iter()
                .map(|r| r.0)
                .collect();
            let mut columns = data.columns.clone();
            let mut selection = None;
            if do_select {
                let k = cv.unwrap_or(3);
                if anom.is_empty() {
                    bail!("--select scores detection too: give --anomalous runs");
                }
                let g = select::grid(&grid_truncation, &grid_ar, &column_sets);
                println!(
                    "model selection: {} settings, {k}-fold run-level CV, {} (c = {c})",
                    g.len(),
                    params.checked()?.detection()
                );
                println!("{}", selection_header());
                let report = select::select(&runs, &anom, &params, &g, k, |row| {
                    println!("{}", selection_line(row, false));
                })?;
                let best = &report.rows[report.best];
                println!("best: {}", selection_line(best, true));
                let hmm = HdpVarHmmParams::from(params.checked()?.hmm())
                    .truncation(best.setting.truncation)
                    .ar_order(best.setting.ar_order)
                    .check()?;
                params = params.hmm(hmm);
                columns = best.setting.columns.clone();
                selection = Some(report);
            }
            let sub = |rs: &[Run]| -> anyhow::Result<Vec<Run>> {
                Ok(rs
                    .iter()
                    .map(|r| r.with_columns(&columns))
                    .collect::<Result<_, _>>()?)
            };
            let (runs, anom) = (sub(&runs)?, sub(&anom)?);
            let mut cv_results = None;
            if let Some(k) = cv.filter(|_| !do_select) {
                let mut rules = vec![params.checked()?.detection()];
                if compare {
                    for t in [ThresholdKind::Cumulative, ThresholdKind::Latent] {
                        for b in [Band::Gaussian, Band::Student] {
                            for p in [0.0, compare_persistence] {
                                let d = Detection {
                                    threshold: t,
                                    band: b,
                                    c,
                                    persistence: p,
                                };
                                if !rules.contains(&d) {
                                    rules.push(d);
                                }
                            }
                        }
                    }
                }
                let res = select::cross_validate(&runs, &anom, &params, k, &rules)?;
                print_cv(&res, k, c);
                cv_results = Some(res);
            }
            let mut model = train(&runs, &params)?;
            model.selection = selection;
            model.cv = cv_results;
            model.skill_column = data.skill_column.clone();
            model_file::save(&out, &model)?;
            println!(
                "trained {} skill monitor(s) on {} runs (L = {}, r = {}, columns {}, {}); unmonitored: {:?}; wrote {}",
                model.skills.len(),
                runs.len(),
                model.params.hmm().truncation(),
                model.params.hmm().ar_order(),
                columns.join(","),
                model.params.detection(),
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
            detect,
            out,
        } => eval(model, files, data, truth_column, all_anomalous, detect, out),
        MonitorCommand::Plot {
            model,
            nominal,
            anomalous,
            data,
            out,
        } => plot(model, nominal, anomalous, data, out),
        MonitorCommand::Run {
            model,
            input,
            data,
            listen,
            max_clients,
            trace,
            client_timeout,
            detect,
        } => {
            if !(client_timeout.is_finite() && client_timeout > 0.0) {
                bail!("--client-timeout must be a positive number of seconds");
            }
            let m: MonitorModel = model_file::load(&model)?;
            let det = detect.apply(m.params.detection())?;
            let sinks = Sinks::stdio();
            let options = StreamOptions {
                time_column: data.time_column.clone(),
                skill_column: data.skill_column.clone(),
                trace,
            };
            let any_alarm = if let Some(addr) = listen {
                let serving = ServeOptions {
                    max_clients,
                    client_timeout: std::time::Duration::from_secs_f64(client_timeout),
                };
                serve(&m, det, &addr, &options, serving, &sinks)?
            } else {
                let input = input.unwrap_or_else(|| PathBuf::from("-"));
                let reader: Box<dyn BufRead> = if is_bag(&input) {
                    let csv = bag_to_csv(&input, &data.bag.options(), &mut super::bag::warn)?;
                    Box::new(std::io::Cursor::new(csv))
                } else if input.as_os_str() == "-" {
                    Box::new(std::io::stdin().lock())
                } else {
                    Box::new(std::io::BufReader::new(
                        std::fs::File::open(&input)
                            .with_context(|| format!("opening {}", input.display()))?,
                    ))
                };
                let s = monitor_stream(&m, det, reader, &options, "", &sinks)?;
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
