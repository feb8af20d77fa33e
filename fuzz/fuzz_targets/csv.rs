//! Fuzz the strict CSV reader: any bytes give a recording or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spair::signal::{CsvSpec, Recording};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, body)) = data.split_first() else {
        return;
    };
    // The first byte picks a spec: every column, or label/text columns as well.
    let mut spec = CsvSpec::default();
    if sel & 1 == 1 {
        spec.label_columns = vec!["state".into()];
    }
    if sel & 2 == 2 {
        spec.text_columns = vec!["skill".into()];
    }
    if sel & 4 == 4 {
        spec.columns = Some(vec!["fx".into(), "fy".into()]);
    }
    let r: Result<Recording, _> = spair::signal::read_csv_from(Path::new("fuzz.csv"), body, &spec);
    if let Ok(r) = r {
        let s = &r.series;
        assert_eq!(s.data.len(), s.time.len() * s.columns.len());
        assert!(s.time.windows(2).all(|w| w[0] < w[1]));
    }
});
