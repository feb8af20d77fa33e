//! Model files: migration of older schema versions, refusal of versions that
//! cannot be read, and atomic writes — a writer process killed (SIGKILL) in the
//! middle of writing leaves the previous file valid.

use serde::{Deserialize, Serialize};
use spair::model_file::{self, ModelFileError, ModelFormat};
use std::path::Path;
use std::process::{Command, Stdio};

/// Schema 2: `values`; schema 1 called the field `data` and had no `unit`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Big {
    name: String,
    unit: String,
    values: Vec<f64>,
}

impl ModelFormat for Big {
    const FORMAT: &'static str = "spair.test-big";
    const VERSION: u32 = 2;

    fn migrate(
        from: u32,
        mut p: serde_json::Value,
    ) -> Option<Result<serde_json::Value, spair::model_file::ModelProblem>> {
        (from == 1).then(|| {
            let o = p.as_object_mut().ok_or("payload is not an object")?;
            let data = o.remove("data").ok_or("version 1 payload has no `data`")?;
            o.insert("values".into(), data);
            o.insert("unit".into(), "N".into());
            Ok(p)
        })
    }

    fn validate(&self) -> Result<(), spair::model_file::ModelProblem> {
        if self.values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err("non-finite value".into())
        }
    }
}

/// Same format, no migration.
#[derive(Debug, Serialize, Deserialize)]
struct NoMigration {
    values: Vec<f64>,
}

impl ModelFormat for NoMigration {
    const FORMAT: &'static str = "spair.test-big";
    const VERSION: u32 = 2;
}

fn envelope(version: u32, model: serde_json::Value) -> Vec<u8> {
    serde_json::to_vec(&serde_json::json!({
        "format": "spair.test-big", "version": version, "spair_version": "0.0.1", "model": model
    }))
    .unwrap()
}

#[test]
fn older_versions_are_migrated_or_refused_and_newer_refused() {
    let p = Path::new("m.json");
    let v1 = envelope(1, serde_json::json!({"name": "old", "data": [1.0, 2.0]}));
    let m: Big = model_file::from_slice(p, &v1).unwrap();
    assert_eq!(m.values, [1.0, 2.0]);
    assert_eq!(m.unit, "N");
    // A migration that cannot apply is an error naming the step.
    let bad = envelope(1, serde_json::json!({"name": "old"}));
    let e = model_file::from_slice::<Big>(p, &bad)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.json") && e.contains("migration from schema version 1 to 2 failed"),
        "{e}"
    );
    // No migration from version 0: a clear refusal.
    let v0 = envelope(0, serde_json::json!({}));
    let e = model_file::from_slice::<Big>(p, &v0).unwrap_err();
    assert!(
        matches!(
            e,
            ModelFileError::Version {
                found: 0,
                supported: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = model_file::from_slice::<NoMigration>(p, &v1).unwrap_err();
    assert!(e.to_string().contains("retrain or convert"), "{e}");
    let v9 = envelope(9, serde_json::json!({}));
    let e = model_file::from_slice::<Big>(p, &v9).unwrap_err();
    assert!(e.to_string().contains("newer spair"), "{e}");
    // validate() runs on load.
    let nan = br#"{"format":"spair.test-big","version":2,"spair_version":"x","model":{"name":"n","unit":"N","values":[1e999]}}"#;
    assert!(model_file::from_slice::<Big>(p, nan).is_err());
}

const CHILD_ENV: &str = "SPAIR_TEST_KILLED_WRITER";

/// Child side of the kill test: keep rewriting a large model at the given path.
#[test]
#[ignore = "run by killed_writer_leaves_the_previous_file_valid as a child process"]
fn writer_child() {
    let Some(path) = std::env::var_os(CHILD_ENV) else {
        return;
    };
    let values: Vec<f64> = (0..3_000_000).map(|i| i as f64 * 1.000_000_1).collect();
    for g in 0.. {
        let m = Big {
            name: format!("generation {g}"),
            unit: "N".into(),
            values: values.clone(),
        };
        model_file::save(Path::new(&path), &m).unwrap();
    }
}

#[test]
fn killed_writer_leaves_the_previous_file_valid() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.json");
    let original = Big {
        name: "original".into(),
        unit: "N".into(),
        values: vec![1.0, 2.0, 3.0],
    };
    model_file::save(&path, &original).unwrap();
    let mut killed_mid_write = 0;
    for _trial in 0..5 {
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args([
                "model_file_hardening::writer_child",
                "--exact",
                "--ignored",
                "--test-threads=1",
            ])
            .env(CHILD_ENV, &path)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let tmp = dir.path().join(format!(".model.json.tmp-{}", child.id()));
        // Wait (bounded) until the child is part-way through writing its temp file.
        let mut seen = false;
        for _ in 0..20_000 {
            if std::fs::metadata(&tmp)
                .map(|m| m.len() > 1_000_000)
                .unwrap_or(false)
            {
                seen = true;
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(500));
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        // Whatever the moment of the kill, the destination is a complete model.
        let m: Big = model_file::load(&path).unwrap();
        assert!(
            m.name == "original" || m.name.starts_with("generation "),
            "{}",
            m.name
        );
        if seen {
            if let Ok(bytes) = std::fs::read(&tmp) {
                // The interrupted temp file is incomplete; it never replaced the model.
                if model_file::from_slice::<Big>(&tmp, &bytes).is_err() {
                    killed_mid_write += 1;
                }
                let _ = std::fs::remove_file(&tmp);
            }
        }
    }
    assert!(
        killed_mid_write >= 1,
        "no trial killed the writer mid-write"
    );
}
