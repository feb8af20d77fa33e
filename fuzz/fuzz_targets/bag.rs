//! Fuzz the bag reader, the message-definition parser and decoder, and the
//! export of every topic onto one clock.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spair::signal::bag::export::{export, Interp, TopicSelection};
use spair::signal::bag::Bag;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(bag) = Bag::from_bytes(Path::new("fuzz.bag"), data.to_vec()) else {
        return;
    };
    let info = bag.info();
    for t in &info {
        let _ = bag.decode_topic(&t.topic);
    }
    let sel: Vec<TopicSelection> = info
        .iter()
        .map(|t| TopicSelection {
            topic: t.topic.clone(),
            fields: vec![],
        })
        .collect();
    if let Ok(table) = export(&bag, &sel, None, Interp::Linear) {
        let _ = table.to_csv();
    }
    // A fixed rate only over short spans (a long span is a valid, large export).
    if info.iter().all(|t| t.last - t.first < 100.0) {
        let _ = export(&bag, &sel, Some(7.0), Interp::Nearest);
    }
});
