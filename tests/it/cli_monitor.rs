//! `spair monitor` end to end: training, a stream with bad rows, a mismatched stream.

use std::io::Write;
use std::process::{Command, Stdio};

fn spair() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spair"))
}

#[test]
fn train_then_stream_with_bad_rows() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d");
    assert!(spair()
        .args([
            "demo",
            "synth",
            "--sequences",
            "6",
            "--samples",
            "400",
            "--dim",
            "2",
            "--modes",
            "2",
            "--out"
        ])
        .arg(&data)
        .status()
        .unwrap()
        .success());
    let files: Vec<_> = (0..6)
        .map(|i| data.join(format!("synth-{i:02}.csv")))
        .collect();
    let model = dir.path().join("monitor.json");
    let o = spair()
        .args(["monitor", "train"])
        .args(&files[..5])
        .args(["--columns", "y0,y1", "--iterations", "30", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // Stream the held-out file through stdin with two corrupt rows inserted.
    let text = std::fs::read_to_string(&files[5]).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(10, "0.0999,abc,1,0");
    lines.insert(20, "1,2");
    let mut child = spair()
        .args(["monitor", "run", "--model"])
        .arg(&model)
        .args(["-", "--trace"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all((lines.join("\n") + "\n").as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.matches("\"type\":\"error\"").count(), 2, "{stderr}");
    assert!(stderr.contains("\"line\":11"), "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(summary["type"], "summary");
    assert_eq!(summary["processed"], 400, "every valid row is processed");
    assert_eq!(summary["errors"], 2);
    let samples = stdout.matches("\"type\":\"sample\"").count();
    assert!(samples >= 390, "{samples} trace lines");

    // A stream whose columns differ from the model's is refused clearly.
    let mut child = spair()
        .args(["monitor", "run", "--model"])
        .arg(&model)
        .arg("-")
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"time,q,y1\n0,1,2\n")
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no column `y0`"));
}

/// Run `spair monitor run --model MODEL FILE [extra]`; exit code and stderr.
fn run_monitor(model: &std::path::Path, file: &std::path::Path, extra: &[&str]) -> (i32, String) {
    let o = spair()
        .args(["monitor", "run", "--model"])
        .arg(model)
        .arg(file)
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_model_is_read_with_its_skill_column_or_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d");
    let synth = [
        "demo",
        "synth",
        "--sequences",
        "6",
        "--samples",
        "600",
        "--dim",
        "2",
    ];
    assert!(spair()
        .args(synth)
        .args(["--modes", "2", "--out"])
        .arg(&data)
        .status()
        .unwrap()
        .success());
    let files: Vec<_> = (0..6)
        .map(|i| data.join(format!("synth-{i:02}.csv")))
        .collect();
    let train = |out: &std::path::Path, skill: &[&str]| {
        let o = spair()
            .args(["monitor", "train"])
            .args(&files[..5])
            .args(["--columns", "y0,y1", "--iterations", "30"])
            .args(skill)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let per_skill = dir.path().join("per_skill.json");
    train(&per_skill, &["--skill-column", "mode"]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&per_skill).unwrap()).unwrap();
    assert_eq!(
        json["model"]["skill_column"], "mode",
        "the model records its skill column"
    );

    // Without --skill-column the model's own is used (no error: exit 0 or 1).
    let (code, err) = run_monitor(&per_skill, &files[5], &[]);
    assert!(code == 0 || code == 1, "{code}: {err}");
    // Another skill column is a mismatch, named.
    let (code, err) = run_monitor(&per_skill, &files[5], &["--skill-column", "y0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("trained with skill column `mode`"), "{err}");

    // A per-skill model that does not record its column (an older file) is not
    // run as one unknown skill: it asks for the flag.
    let mut old = json.clone();
    old["model"].as_object_mut().unwrap().remove("skill_column");
    let old_path = dir.path().join("old.json");
    std::fs::write(&old_path, serde_json::to_string(&old).unwrap()).unwrap();
    let (code, err) = run_monitor(&old_path, &files[5], &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--skill-column"), "{err}");

    // A whole-recording model read with a skill column is refused too.
    let whole = dir.path().join("whole.json");
    train(&whole, &[]);
    let (code, err) = run_monitor(&whole, &files[5], &["--skill-column", "mode"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("without skill column `mode`"), "{err}");
}

/// Every option a trained monitor fixes (columns, time column, sampling rate)
/// is the model's when not given, and an error when given otherwise: train with
/// non-default options, then run, eval and plot with defaults and with others.
#[test]
fn a_model_refuses_other_columns_time_column_and_sampling_rate() {
    let dir = tempfile::tempdir().unwrap();
    let synth = |out: &std::path::Path, rate: &str| {
        let o = spair()
            .args(["demo", "synth", "--sequences", "6", "--samples", "600"])
            .args(["--dim", "3", "--modes", "2", "--rate", rate, "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (at100, at50) = (dir.path().join("d100"), dir.path().join("d50"));
    synth(&at100, "100");
    synth(&at50, "50");
    let file = |d: &std::path::Path, i: usize| d.join(format!("synth-{i:02}.csv"));
    // The training files with their time column renamed to `t`.
    let renamed: Vec<_> = (0..6)
        .map(|i| {
            let text = std::fs::read_to_string(file(&at100, i)).unwrap();
            let p = dir.path().join(format!("t-{i}.csv"));
            std::fs::write(&p, text.replacen("time,", "t,", 1)).unwrap();
            p
        })
        .collect();
    let model = dir.path().join("m.json");
    let o = spair()
        .args(["monitor", "train"])
        .args(&renamed[..5])
        .args([
            "--columns",
            "y0,y2",
            "--time-column",
            "t",
            "--downsample",
            "2",
        ])
        .args(["--skill-column", "mode", "--iterations", "30", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // Defaults: the model's columns, time column and skill column.
    let (code, err) = run_monitor(&model, &renamed[5], &[]);
    assert!(code == 0 || code == 1, "{code}: {err}");
    // Other columns, another time column: refused, naming the model's.
    let (code, err) = run_monitor(&model, &renamed[5], &["--columns", "y0,y1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(r#"trained on columns ["y0", "y2"]"#), "{err}");
    let (code, err) = run_monitor(&model, &renamed[5], &["--time-column", "time"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("trained with time column `t`"), "{err}");

    // Data at half the training rate: refused by run (a stream), eval and plot.
    let slow = dir.path().join("slow.csv");
    let text = std::fs::read_to_string(file(&at50, 0)).unwrap();
    std::fs::write(&slow, text.replacen("time,", "t,", 1)).unwrap();
    let (code, err) = run_monitor(&model, &slow, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sampling period 0.020000 s"), "{err}");
    for args in [
        vec!["eval".to_string(), slow.display().to_string()],
        vec![
            "plot".into(),
            "--nominal".into(),
            slow.display().to_string(),
        ],
    ] {
        let o = spair()
            .arg("monitor")
            .args(&args)
            .arg("--model")
            .arg(&model)
            .args(["--out"])
            .arg(dir.path().join("out.x"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("differs from the training data's 0.010000 s"),
            "{err}"
        );
    }
}
