//! Fuzz the stream line parser: the first line is the header (its first field is
//! the time column, a `skill` field the skill column, the rest signal columns),
//! every further line a data row.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spair::signal::StreamParser;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut lines = text.split('\n');
    let Some(header) = lines.next() else {
        return;
    };
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let time = names[0].clone();
    let skill = names.iter().find(|n| *n == "skill").cloned();
    let columns: Vec<String> = names
        .iter()
        .skip(1)
        .filter(|n| Some(*n) != skill.as_ref())
        .cloned()
        .collect();
    let Ok(mut p) = StreamParser::from_header(header, &columns, &time, skill.as_deref()) else {
        return;
    };
    let mut last = f64::NEG_INFINITY;
    for line in lines {
        if let Ok(row) = p.parse(line) {
            assert!(row.time > last && row.time.is_finite());
            assert_eq!(row.values.len(), columns.len());
            last = row.time;
        }
    }
});
