//! The bad-input corpus (`tests/bad_inputs/`): every file listed in
//! `MANIFEST.tsv` (file, reader, expected text) must be refused with an error that
//! names the file and contains the expected text — which gives the place (line,
//! offset, field or element) — and no reader may panic on it.
//!
//! Stream rows are parsed one line at a time without knowing the file; the line
//! number is what the caller adds (as `spair monitor run` does in its error lines),
//! and so does this harness.

use spair::introspect::MonitorModel;
use spair::nav::map::Pgm;
use spair::nav::{OccupancyGrid, TopoMap};
use spair::robot::RobotModel;
use spair::signal::bag::Bag;
use spair::signal::ros2::McapRecording;
use spair::signal::{read_csv, CsvSpec, StreamParser};
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs")
}

fn stream(path: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    let cols = ["fx".to_string(), "fy".to_string()];
    let mut p = StreamParser::from_header(header, &cols, "time", Some("skill"))
        .map_err(|e| format!("{}: line 1: {e}", path.display()))?;
    for (i, l) in lines.enumerate() {
        p.parse(l)
            .map_err(|e| format!("{}: line {}: {e}", path.display(), i + 2))?;
    }
    Ok(())
}

fn bag(path: &Path) -> Result<(), String> {
    let bag = Bag::open(path).map_err(|e| e.to_string())?;
    if !bag.problems.is_empty() {
        return Err(format!("{}: {}", path.display(), bag.problems.join("; ")));
    }
    for t in bag.info() {
        bag.decode_topic(&t.topic).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn mcap(path: &Path) -> Result<(), String> {
    let rec = McapRecording::open(path).map_err(|e| e.to_string())?;
    if !rec.problems.is_empty() {
        return Err(format!("{}: {}", path.display(), rec.problems.join("; ")));
    }
    for t in rec.info() {
        rec.decode_topic(&t.topic).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Run `reader` on `path`; `Ok` means it (wrongly) accepted the file.
fn read(reader: &str, path: &Path) -> Result<(), String> {
    let s = |e: &dyn std::fmt::Display| e.to_string();
    match reader {
        "csv" => read_csv(path, &CsvSpec::default())
            .map(drop)
            .map_err(|e| s(&e)),
        "csv_labels" => {
            let spec = CsvSpec {
                label_columns: vec!["state".into()],
                ..CsvSpec::default()
            };
            read_csv(path, &spec).map(drop).map_err(|e| s(&e))
        }
        "stream" => stream(path),
        "urdf" => RobotModel::load(path).map(drop).map_err(|e| s(&e)),
        "map" => OccupancyGrid::load(path).map(drop).map_err(|e| s(&e)),
        "pgm" => {
            let bytes = std::fs::read(path).map_err(|e| s(&e))?;
            Pgm::parse(path, &bytes).map(drop).map_err(|e| s(&e))
        }
        "topo" => TopoMap::load(path).map(drop).map_err(|e| s(&e)),
        "model" => spair::model_file::load::<MonitorModel>(path)
            .map(drop)
            .map_err(|e| s(&e)),
        "bag" => bag(path),
        "mcap" => mcap(path),
        other => panic!("MANIFEST.tsv: unknown reader `{other}`"),
    }
}

#[test]
fn every_bad_input_is_refused_with_file_and_place() {
    let manifest = std::fs::read_to_string(dir().join("MANIFEST.tsv")).unwrap();
    let mut failures = Vec::new();
    let mut n = 0;
    let mut readers = std::collections::BTreeSet::new();
    for (lno, line) in manifest.lines().enumerate() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let parts: Vec<&str> = line.split('\t').collect();
        assert_eq!(parts.len(), 3, "MANIFEST.tsv line {}: `{line}`", lno + 1);
        let (file, reader, expected) = (parts[0], parts[1], parts[2]);
        let path = dir().join(file);
        assert!(
            path.is_file(),
            "MANIFEST.tsv line {}: no file {file}",
            lno + 1
        );
        n += 1;
        readers.insert(reader.to_string());
        let got = std::panic::catch_unwind(|| read(reader, &path));
        match got {
            Err(_) => failures.push(format!("{file}: {reader} PANICKED")),
            Ok(Ok(())) => failures.push(format!("{file}: {reader} accepted it")),
            Ok(Err(msg)) => {
                if std::env::var_os("BAD_INPUTS_PRINT").is_some() {
                    println!("{file}\t{reader}\t{msg}");
                }
                if !msg.contains(file) {
                    failures.push(format!("{file}: error does not name the file: {msg}"));
                } else if !msg.contains(expected) {
                    failures.push(format!("{file}: expected `{expected}` in: {msg}"));
                }
            }
        }
    }
    assert!(n >= 50, "only {n} bad inputs in the manifest");
    assert!(readers.len() >= 9, "readers covered: {readers:?}");
    assert!(
        failures.is_empty(),
        "{} of {n} failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_file_in_the_corpus_is_in_the_manifest() {
    let manifest = std::fs::read_to_string(dir().join("MANIFEST.tsv")).unwrap();
    for e in std::fs::read_dir(dir()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name == "MANIFEST.tsv" || name.starts_with("ok_") {
            continue;
        }
        assert!(
            manifest
                .lines()
                .any(|l| l.split('\t').next() == Some(name.as_str())),
            "{name} is not in MANIFEST.tsv"
        );
    }
}
