//! `spair report check`: the regression guard `.ci/run` applies to reports.

use std::process::Command;

fn check(args: &[&str]) -> (bool, String) {
    let dir = tempfile::tempdir().expect("temp dir");
    let report = dir.path().join("report.json");
    std::fs::write(&report, r#"{"summary": {"rate": 0.8, "name": "x"}}"#).expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(["report", "check"])
        .arg(&report)
        .args(args)
        .output()
        .expect("run spair");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

#[test]
fn bounds_that_hold_pass_and_others_fail() {
    assert!(
        check(&[
            "--at-least",
            "summary.rate=0.7",
            "--at-most",
            "summary.rate=0.9"
        ])
        .0
    );
    let (ok, text) = check(&["--at-least", "summary.rate=0.85"]);
    assert!(!ok && text.contains("FAILED"), "{text}");
    assert!(!check(&["--at-most", "summary.rate=0.5"]).0);
}

#[test]
fn a_missing_or_non_numeric_figure_fails() {
    let (ok, text) = check(&["--at-least", "summary.nothing=0"]);
    assert!(!ok && text.contains("missing"), "{text}");
    assert!(!check(&["--at-least", "summary.name=0"]).0);
}
