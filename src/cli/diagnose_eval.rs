//! `spair diagnose eval`: repeated stratified k-fold cross-validation of the
//! diagnoser beside the linfa baselines, printed as tables and written as a
//! [`DiagnoseEvalReport`].

use super::diagnose::{class_counts, file_name, params_and_options, read_windows, EvalArgs};
use anyhow::bail;
use spair::introspect::compare::{evaluate, EvalReport};
use spair::introspect::cv::ConfusionReport;
use spair::introspect::repeats::{spread_by_method, DiagnoseEvalReport, MethodSpread, Spread};
use spair::model_file;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Run `spair diagnose eval`.
pub(super) fn eval(a: EvalArgs) -> anyhow::Result<std::process::ExitCode> {
    let (params, options) = params_and_options(&a.fit)?;
    let windows = read_windows(&a.fit)?;
    if a.repeats < 1 {
        bail!("--repeats must be ≥ 1");
    }
    let start = Instant::now();
    let mut reports = Vec::with_capacity(a.repeats);
    for r in 0..a.repeats as u64 {
        let seed = a.fit.hmm.seed.wrapping_add(r);
        let p = params.clone().seed(seed);
        reports.push(evaluate(
            &windows,
            &a.fit.time_column,
            &p,
            &options,
            a.cv,
            seed,
        )?);
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{}-fold stratified CV (seed {}) on {} windows: {}  [{wall:.1} s for {} repeat(s)]",
        a.cv,
        a.fit.hmm.seed,
        windows.len(),
        class_counts(&windows),
        a.repeats
    );
    print_tables(&reports[0]);
    let repeat_summary = if a.repeats > 1 {
        let s = spread_by_method(&reports);
        print_repeats(&a, &reports, &s);
        s
    } else {
        BTreeMap::new()
    };
    if let Some(p) = &a.out {
        let mut reports = reports.into_iter();
        let doc = DiagnoseEvalReport {
            spair_version: env!("CARGO_PKG_VERSION"),
            command: "diagnose eval",
            files: a.fit.files.clone(),
            columns: a.fit.columns.clone(),
            seed: a.fit.hmm.seed,
            params,
            options,
            wall_seconds: wall,
            repeats: a.repeats,
            report: reports
                .next()
                .ok_or_else(|| anyhow::anyhow!("no repeat ran"))?,
            repeat_summary,
            repeat_reports: reports.collect(),
        };
        model_file::write_atomic(p, &serde_json::to_vec_pretty(&doc)?)?;
        println!("wrote {}", p.display());
    }
    Ok(std::process::ExitCode::SUCCESS)
}

fn summary_row(name: &str, r: &ConfusionReport) -> String {
    format!(
        "{:<32} {:>8.3} {:>9.3} {:>8}",
        name, r.accuracy, r.macro_f1, r.abstained
    )
}

/// The first repeat's tables: summary, per class, confusion matrices, windows.
fn print_tables(report: &EvalReport) {
    println!(
        "{:<32} {:>8} {:>9} {:>8}",
        "method", "accuracy", "macro F1", "unknown"
    );
    for (n, r) in report.methods() {
        println!("{}", summary_row(n, r));
    }
    println!(
        "HMM calibrated log loss (held out): {:.3} nats",
        report.hmm_log_loss
    );
    println!();
    let w = report
        .classes
        .iter()
        .map(|c| c.len())
        .max()
        .unwrap_or(5)
        .max(5);
    print_per_class(report, w);
    for (n, r) in report.methods() {
        println!("\nconfusion matrix, {n}:");
        print!("{}", r.matrix_table());
    }
    print_windows(report, w);
}

/// Precision, recall and F1 per class and method.
fn print_per_class(report: &EvalReport, w: usize) {
    print!("{:<w$} {:>4}", "class", "n");
    for h in ["HMM", "HMM forced", "logistic", "SVM"] {
        print!(" | {h:^16}");
    }
    println!();
    print!("{:<w$} {:>4}", "", "");
    for _ in 0..4 {
        print!(" | {:>4} {:>5} {:>5}", "P", "R", "F1");
    }
    println!();
    for (i, c) in report.classes.iter().enumerate() {
        print!("{c:<w$} {:>4}", report.hmm.per_class[i].support);
        for (_, r) in report.methods() {
            let s = &r.per_class[i];
            print!(" | {:>4.2} {:>5.2} {:>5.2}", s.precision, s.recall, s.f1);
        }
        println!();
    }
}

/// Every held-out window: truth and each method's answer.
fn print_windows(report: &EvalReport, w: usize) {
    println!("\nper window (held out):");
    let nw = report
        .windows
        .iter()
        .map(|o| file_name(Path::new(&o.window)).len())
        .max()
        .unwrap_or(6);
    println!(
        "{:<nw$} {:<w$} {:<w$} {:>6} {:<w$} {:<w$}",
        "window", "truth", "HMM", "conf", "logistic", "SVM"
    );
    for o in &report.windows {
        println!(
            "{:<nw$} {:<w$} {:<w$} {:>6.3} {:<w$} {:<w$}",
            file_name(Path::new(&o.window)),
            o.truth,
            o.diagnosis.label.as_deref().unwrap_or("unknown"),
            o.diagnosis.confidence,
            o.logistic,
            o.svm
        );
    }
}

/// Mean ± sd [min, max] of every method over the repeats.
fn print_repeats(a: &EvalArgs, reports: &[EvalReport], spread: &BTreeMap<String, MethodSpread>) {
    println!(
        "\n{} repeats (seeds {}..={}): accuracy and macro F1 as mean ± sd [min, max]",
        a.repeats,
        a.fit.hmm.seed,
        a.fit.hmm.seed.wrapping_add(a.repeats as u64 - 1)
    );
    for (name, _) in reports[0].methods() {
        let Some(m) = spread.get(name) else { continue };
        let (acc, f1) = (Spread::of(&m.accuracy), Spread::of(&m.macro_f1));
        println!(
            "{name:<32} acc {:.3} ± {:.3} [{:.3}, {:.3}]   macro F1 {:.3} ± {:.3} [{:.3}, {:.3}]",
            acc.mean, acc.sd, acc.min, acc.max, f1.mean, f1.sd, f1.min, f1.max
        );
    }
    let ll: Vec<f64> = reports.iter().map(|r| r.hmm_log_loss).collect();
    let l = Spread::of(&ll);
    println!(
        "HMM calibrated log loss          {:.3} ± {:.3} [{:.3}, {:.3}] nats",
        l.mean, l.sd, l.min, l.max
    );
}
