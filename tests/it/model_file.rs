//! Model files: versioned, refused when from another version or corrupted, written atomically.

use serde::{Deserialize, Serialize};
use spair::model_file::{load, save, ModelFormat};

#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Toy {
    x: Vec<f64>,
}
impl ModelFormat for Toy {
    const FORMAT: &'static str = "spair.toy";
    const VERSION: u32 = 3;
}

#[test]
fn round_trip_and_refusals() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.json");
    save(&p, &Toy { x: vec![1.0, 2.0] }).unwrap();
    assert_eq!(load::<Toy>(&p).unwrap(), Toy { x: vec![1.0, 2.0] });
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, text.replace("\"version\": 3", "\"version\": 2")).unwrap();
    let e = load::<Toy>(&p).unwrap_err().to_string();
    assert!(e.contains("version 2") && e.contains("m.json"), "{e}");
    std::fs::write(&p, &text[..text.len() / 2]).unwrap();
    let e = load::<Toy>(&p).unwrap_err().to_string();
    assert!(e.contains("corrupted"), "{e}");
    std::fs::write(&p, text.replace("spair.toy", "spair.other")).unwrap();
    let e = load::<Toy>(&p).unwrap_err().to_string();
    assert!(e.contains("spair.other"), "{e}");
    // No temporary files are left behind.
    save(&p, &Toy { x: vec![3.0] }).unwrap();
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}
