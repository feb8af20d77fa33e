//! The anomaly diagnoser on synthetic anomaly types: held-out accuracy, the
//! `unknown` answer, CV arithmetic, column checks and the model file.

use spair::hmm::synthetic::switching_var;
use spair::hmm::HdpVarHmmParams;
use spair::introspect::cv::{stratified_folds, ConfusionReport};
use spair::introspect::diagnoser::{
    DiagnoserError, DiagnoserOptions, HmmDiagnoser, LabelledWindow,
};
use spair::model_file;
use spair::signal::TimeSeries;
use std::process::Command;
use std::sync::OnceLock;

const N: usize = 150;

fn series(data: Vec<f64>, columns: &[&str]) -> TimeSeries {
    let n = data.len() / columns.len();
    TimeSeries::new(
        (0..n).map(|t| t as f64 * 0.01).collect(),
        columns.iter().map(|c| c.to_string()).collect(),
        data,
    )
    .unwrap()
}

/// Three synthetic "anomaly types", all switching VAR(1) processes in 2-D:
/// `slow` (2 modes, long dwells), `flipped` (the same generator, sign flipped, so
/// other levels) and `busy` (3 modes, short dwells, half the amplitude).
fn window(class: &str, seed: u64) -> TimeSeries {
    let data = match class {
        "slow" => switching_var(seed, N, 2, 2, 30, 60).data,
        "flipped" => switching_var(seed, N, 2, 2, 30, 60)
            .data
            .iter()
            .map(|v| -v)
            .collect(),
        "busy" => switching_var(seed, N, 2, 3, 5, 12)
            .data
            .iter()
            .map(|v| 0.5 * v + 1.0)
            .collect(),
        _ => unreachable!(),
    };
    series(data, &["y0", "y1"])
}

const CLASSES: [&str; 3] = ["busy", "flipped", "slow"];

fn training_set() -> Vec<LabelledWindow> {
    let mut w = Vec::new();
    for (c, class) in CLASSES.iter().enumerate() {
        for i in 0..6u64 {
            w.push(LabelledWindow {
                name: format!("{class}-{i}"),
                series: window(class, 100 * c as u64 + i),
                label: class.to_string(),
            });
        }
    }
    w
}

fn params() -> HdpVarHmmParams {
    HdpVarHmmParams::default()
        .truncation(10)
        .iterations(30)
        .burn_in(10)
        .chains(1)
        .seed(7)
}

fn trained() -> &'static HmmDiagnoser {
    static MODEL: OnceLock<HmmDiagnoser> = OnceLock::new();
    MODEL.get_or_init(|| {
        HmmDiagnoser::train(
            &training_set(),
            "time",
            &params(),
            &DiagnoserOptions::default(),
        )
        .unwrap()
    })
}

#[test]
fn held_out_synthetic_windows_are_classified() {
    let model = trained();
    assert_eq!(model.class_names(), CLASSES);
    assert_eq!(model.calibration.method, "out-of-fold");
    let mut correct = 0;
    let mut total = 0;
    for class in CLASSES {
        for i in 0..8u64 {
            let d = model
                .diagnose("held-out", &window(class, 5000 + i))
                .unwrap();
            total += 1;
            if d.label.as_deref() == Some(class) {
                correct += 1;
            }
            assert!((d.probabilities.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            assert!(d.confidence > 0.0 && d.confidence <= 1.0);
        }
    }
    let acc = correct as f64 / total as f64;
    eprintln!("held-out synthetic accuracy {acc} ({correct}/{total})");
    assert!(acc >= 0.9, "held-out accuracy {acc} ({correct}/{total})");
}

#[test]
fn out_of_distribution_window_is_unknown() {
    let model = trained();
    // A type never seen: fast white noise at a level none of the types visits.
    let mut rng_state = 12345u64;
    let mut noise = || {
        rng_state = rng_state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng_state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let data: Vec<f64> = (0..2 * N).map(|_| 12.0 + 8.0 * noise()).collect();
    let d = model.diagnose("ood", &series(data, &["y0", "y1"])).unwrap();
    assert_eq!(d.label, None, "OOD window diagnosed as {:?}", d);
    // An in-distribution window of the same length is accepted.
    let ok = model.diagnose("in", &window("slow", 9001)).unwrap();
    assert_eq!(ok.label.as_deref(), Some("slow"));
}

#[test]
fn confusion_report_arithmetic() {
    let classes = vec!["a".to_string(), "b".to_string()];
    // truth a a a b b, predicted a a b b unknown
    let r = ConfusionReport::new(
        &classes,
        &[0, 0, 0, 1, 1],
        &[Some(0), Some(0), Some(1), Some(1), None],
    )
    .unwrap();
    assert_eq!(r.counts, vec![vec![2, 1, 0], vec![0, 1, 1]]);
    assert!((r.accuracy - 0.6).abs() < 1e-12);
    assert_eq!(r.abstained, 1);
    let a = &r.per_class[0];
    assert!((a.precision - 1.0).abs() < 1e-12);
    assert!((a.recall - 2.0 / 3.0).abs() < 1e-12);
    assert!((a.f1 - 0.8).abs() < 1e-12);
    let b = &r.per_class[1];
    assert!((b.precision - 0.5).abs() < 1e-12);
    assert!((b.recall - 0.5).abs() < 1e-12);
    assert!((b.f1 - 0.5).abs() < 1e-12);
    assert_eq!((a.support, b.support), (3, 2));
    assert!((r.macro_f1 - 0.65).abs() < 1e-12);
    // A class never predicted: precision 0 by convention, not NaN.
    let r = ConfusionReport::new(&classes, &[0, 1], &[Some(0), Some(0)]).unwrap();
    assert_eq!(r.per_class[1].precision, 0.0);
    assert_eq!(r.per_class[1].f1, 0.0);
    assert!(ConfusionReport::new(&classes, &[0], &[]).is_err());
}

#[test]
fn stratified_folds_balance_classes_and_refuse_small_classes() {
    let names: Vec<String> = ["x", "y"].iter().map(|s| s.to_string()).collect();
    let labels = [0, 0, 0, 0, 0, 0, 1, 1, 1];
    let f = stratified_folds(&labels, &names, 3, 1).unwrap();
    for fold in 0..3 {
        let xs = (0..9).filter(|&i| f[i] == fold && labels[i] == 0).count();
        let ys = (0..9).filter(|&i| f[i] == fold && labels[i] == 1).count();
        assert_eq!((xs, ys), (2, 1), "fold {fold}: {f:?}");
    }
    assert_eq!(f, stratified_folds(&labels, &names, 3, 1).unwrap());
    let e = stratified_folds(&labels, &names, 4, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`y`") && e.contains("3 window"), "{e}");
}

#[test]
fn mismatched_columns_are_a_clear_error() {
    let model = trained();
    let w = window("slow", 1);
    let swapped = TimeSeries::new(
        w.time.clone(),
        vec!["y1".into(), "y0".into()],
        w.data.clone(),
    )
    .unwrap();
    let e = model.diagnose("swapped.csv", &swapped).unwrap_err();
    assert!(matches!(e, DiagnoserError::Columns { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("swapped.csv")
            && msg.contains("\"y1\", \"y0\"")
            && msg.contains("\"y0\", \"y1\""),
        "{msg}"
    );
    // Training windows must agree too.
    let mut set = training_set();
    set[3].series = swapped;
    let e = HmmDiagnoser::train(&set, "time", &params(), &DiagnoserOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("do not match"), "{e}");
}

#[test]
fn a_window_at_another_sampling_rate_is_refused() {
    let model = trained();
    let w = window("slow", 1);
    let slow = TimeSeries::new(
        w.time.iter().map(|t| 2.0 * t).collect(),
        w.columns.clone(),
        w.data.clone(),
    )
    .unwrap();
    let e = model.diagnose("half-rate.csv", &slow).unwrap_err();
    assert!(matches!(e, DiagnoserError::SamplePeriod { .. }), "{e}");
    assert!(e.to_string().contains("half-rate.csv"), "{e}");
    // Within 5 % is the same rate.
    let close = TimeSeries::new(
        w.time.iter().map(|t| 1.03 * t).collect(),
        w.columns.clone(),
        w.data.clone(),
    )
    .unwrap();
    assert!(model.diagnose("close.csv", &close).is_ok());
}

#[test]
fn model_file_round_trip_and_wrong_version() {
    let model = trained();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("diagnoser.json");
    model_file::save(&p, model).unwrap();
    let back: HmmDiagnoser = model_file::load(&p).unwrap();
    back.validate().unwrap();
    let w = window("busy", 777);
    assert_eq!(
        back.diagnose("w", &w).unwrap(),
        model.diagnose("w", &w).unwrap()
    );
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("\"format\": \"spair.diagnoser\""));
    std::fs::write(&p, text.replace("\"version\": 1,", "\"version\": 2,")).unwrap();
    let e = model_file::load::<HmmDiagnoser>(&p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("version 2") && e.contains("diagnoser.json"),
        "{e}"
    );
}

fn write_csv(path: &std::path::Path, s: &TimeSeries) {
    let mut out = String::from("time,y0,y1\n");
    for t in 0..s.len() {
        let r = s.row(t);
        out.push_str(&format!("{},{},{}\n", s.time[t], r[0], r[1]));
    }
    std::fs::write(path, out).unwrap();
}

#[test]
fn cli_train_run_eval() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for class in CLASSES {
        for i in 0..3u64 {
            let p = dir.path().join(format!("{class}_{i}.csv"));
            write_csv(&p, &window(class, 300 + i));
            files.push(p);
        }
    }
    let model = dir.path().join("diagnoser.json");
    let rules = ["--label-match", "busy=busy,flipped=flipped,slow=slow"];
    let common = [
        "--columns",
        "y0,y1",
        "--iterations",
        "20",
        "--burn-in",
        "5",
        "--chains",
        "1",
    ];
    let o = Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(["diagnose", "train"])
        .args(&files)
        .args(rules)
        .args(common)
        .arg("--out")
        .arg(&model)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(["diagnose", "run", "--model"])
        .arg(&model)
        .arg(&files[0])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(line["label"], "busy");
    assert!(line["confidence"].as_f64().unwrap() > 0.0);
    assert!(line["log_likelihood_per_sample"]["slow"].is_number());
    // A file without the model's columns.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "time,a,b\n0,1,2\n0.01,2,3\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(["diagnose", "run", "--model"])
        .arg(&model)
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.csv") && err.contains("`y0`"), "{err}");
    // Evaluation with a labels table.
    let table = dir.path().join("labels.csv");
    let mut t = String::from("file,label\n");
    for f in &files {
        let n = f.file_name().unwrap().to_string_lossy().into_owned();
        t.push_str(&format!("{n},{}\n", n.split('_').next().unwrap()));
    }
    std::fs::write(&table, t).unwrap();
    let report = dir.path().join("report.json");
    let o = Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(["diagnose", "eval"])
        .args(&files)
        .arg("--labels")
        .arg(&table)
        .args(common)
        .args(["--cv", "3", "--repeats", "2", "--out"])
        .arg(&report)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("logistic regression") && text.contains("RBF SVM"),
        "{text}"
    );
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(doc["report"]["k"], 3);
    assert_eq!(doc["report"]["windows"].as_array().unwrap().len(), 9);
    assert_eq!(doc["repeat_reports"].as_array().unwrap().len(), 1);
    assert!(text.contains("2 repeats"), "{text}");
}

#[test]
fn tare_removes_the_initial_offset() {
    use spair::introspect::diagnoser::tare;
    let s = series(vec![3.0, 1.0, 5.0, 1.0, 7.0, 2.0, 9.0, 4.0], &["a", "b"]);
    // Samples at 0, 0.01, 0.02, 0.03 s: the first 0.015 s hold two samples.
    let t = tare(&s, 0.015);
    assert_eq!(t.data, vec![-1.0, 0.0, 1.0, 0.0, 3.0, 1.0, 5.0, 3.0]);
    assert_eq!(tare(&s, 0.0), s);
}

#[test]
fn calibration_is_finite_on_separable_scores_and_orders_classes() {
    use spair::introspect::diagnoser::{calibrated_probabilities, fit_calibration};
    // Perfectly separated windows: plain maximum likelihood would send λ to ∞.
    let scores = vec![
        vec![5.0, 1.0, -100.0],
        vec![0.0, 4.0, -50.0],
        vec![-30.0, -2.0, 3.0],
    ];
    let (lambda, eps) = fit_calibration(&scores, &[0, 1, 2]);
    assert!(lambda.is_finite() && lambda > 0.0, "λ = {lambda}");
    assert!((eps - 1.0 / 6.0).abs() < 1e-12);
    let p = calibrated_probabilities(&[2.0, 1.0, -10.0], lambda);
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(p[0] > p[1] && p[1] > p[2], "{p:?}");
    // One window on the wrong side lowers the confidence the fit allows.
    let mut noisy = scores.clone();
    noisy.push(vec![3.0, 0.0, -20.0]);
    let (lambda_noisy, _) = fit_calibration(&noisy, &[0, 1, 2, 1]);
    assert!(lambda_noisy < lambda, "{lambda_noisy} vs {lambda}");
    assert_eq!(
        calibrated_probabilities(&[f64::NEG_INFINITY; 2], 1.0),
        vec![0.5, 0.5]
    );
}

#[test]
fn cli_label_sources() {
    let dir = tempfile::tempdir().unwrap();
    let spair = || Command::new(env!("CARGO_BIN_EXE_spair"));
    // A label column that changes inside a window is refused.
    let mixed = dir.path().join("mixed.csv");
    std::fs::write(&mixed, "time,y0,y1,type\n0,1,2,1\n0.01,2,3,1\n0.02,2,1,2\n").unwrap();
    let o = spair()
        .args(["diagnose", "train"])
        .arg(&mixed)
        .args(["--label-column", "type", "--columns", "y0,y1", "--out"])
        .arg(dir.path().join("m.json"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("mixed.csv") && err.contains("one label"),
        "{err}"
    );
    // Two label sources at once are refused by the argument parser.
    let o = spair()
        .args(["diagnose", "train"])
        .arg(&mixed)
        .args(["--label-column", "type", "--label-from-dir"])
        .args(["--columns", "y0,y1", "--out", "x.json"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    // --label-from-dir uses the directory name; a file no rule matches is refused.
    let mut files = Vec::new();
    for class in ["busy", "slow"] {
        std::fs::create_dir_all(dir.path().join(class)).unwrap();
        for i in 0..2u64 {
            let p = dir.path().join(class).join(format!("w{i}.csv"));
            write_csv(&p, &window(class, 40 + i));
            files.push(p);
        }
    }
    let model = dir.path().join("dir.json");
    let o = spair()
        .args(["diagnose", "train"])
        .args(&files)
        .args([
            "--label-from-dir",
            "--columns",
            "y0,y1",
            "--iterations",
            "15",
        ])
        .args(["--burn-in", "5", "--chains", "1", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: HmmDiagnoser = model_file::load(&model).unwrap();
    assert_eq!(m.class_names(), ["busy", "slow"]);
    let o = spair()
        .args(["diagnose", "train"])
        .args(&files)
        .args(["--label-match", "busy=b", "--columns", "y0,y1", "--out"])
        .arg(dir.path().join("n.json"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no --label-match rule"), "{err}");
}
