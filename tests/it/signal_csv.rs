//! Strict CSV reading: each kind of bad input gives an error naming file, line and problem.

use spair::signal::{read_csv, CsvSpec, Standardizer};
use std::io::Write;

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.path().join(name);
    std::fs::File::create(&p)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    p
}

fn spec(cols: &[&str]) -> CsvSpec {
    CsvSpec {
        columns: Some(cols.iter().map(|s| s.to_string()).collect()),
        time_column: "time".into(),
        label_columns: vec![],
        text_columns: vec![],
    }
}

fn err_of(text: &str, cols: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "bad.csv", text);
    let e = read_csv(&p, &spec(cols)).unwrap_err().to_string();
    assert!(e.contains("bad.csv"), "error does not name the file: {e}");
    e
}

#[test]
fn good_file_reads() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "ok.csv", "time,a,b,state\n0.0,1,2,0\n0.1,3,4,1\n");
    let mut s = spec(&["b", "a"]);
    s.label_columns = vec!["state".into()];
    let r = read_csv(&p, &s).unwrap();
    assert_eq!(r.series.data, vec![2.0, 1.0, 4.0, 3.0]);
    assert_eq!(r.labels[0], vec![0, 1]);
}

#[test]
fn malformed_row() {
    let e = err_of("time,a\n0.0,1\n0.1,1,2\n", &["a"]);
    assert!(e.contains("line 3") && e.contains("fields"), "{e}");
}

#[test]
fn not_a_number() {
    let e = err_of("time,a\n0.0,1\n0.1,abc\n", &["a"]);
    assert!(
        e.contains("line 3") && e.contains("not a number") && e.contains("`a`"),
        "{e}"
    );
}

#[test]
fn nan_and_inf() {
    let e = err_of("time,a\n0.0,NaN\n", &["a"]);
    assert!(e.contains("line 2") && e.contains("not finite"), "{e}");
    let e = err_of("time,a\n0.0,1\n0.1,inf\n", &["a"]);
    assert!(e.contains("line 3") && e.contains("not finite"), "{e}");
}

#[test]
fn non_increasing_time() {
    let e = err_of("time,a\n0.0,1\n0.1,2\n0.1,3\n", &["a"]);
    assert!(
        e.contains("line 4") && e.contains("does not increase"),
        "{e}"
    );
}

#[test]
fn missing_column() {
    let e = err_of("time,a\n0.0,1\n", &["a", "zz"]);
    assert!(e.contains("no column `zz`"), "{e}");
}

#[test]
fn empty_files() {
    let e = err_of("", &["a"]);
    assert!(e.contains("empty") || e.contains("no column"), "{e}");
    let e = err_of("time,a\n", &["a"]);
    assert!(e.contains("no data row"), "{e}");
}

#[test]
fn bad_label() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "lab.csv", "time,a,state\n0.0,1,0\n0.1,2,x\n");
    let mut s = spec(&["a"]);
    s.label_columns = vec!["state".into()];
    let e = read_csv(&p, &s).unwrap_err().to_string();
    assert!(e.contains("line 3") && e.contains("integer label"), "{e}");
}

#[test]
fn nan_in_unselected_column_is_fine() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "n.csv", "time,a,x\n0.0,1,nan\n0.1,2,nan\n");
    assert!(read_csv(&p, &spec(&["a"])).is_ok());
}

#[test]
fn standardizer_rejects_other_columns() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "s.csv", "time,a,b\n0.0,1,5\n0.1,3,5\n");
    let r = read_csv(&p, &spec(&["a", "b"])).unwrap();
    let st = Standardizer::fit(std::slice::from_ref(&r.series)).unwrap();
    assert_eq!(st.mean, vec![2.0, 5.0]);
    assert_eq!(st.std, vec![1.0, 1.0]);
    let other = read_csv(&p, &spec(&["b", "a"])).unwrap();
    assert!(st.apply(&other.series).is_err());
}
