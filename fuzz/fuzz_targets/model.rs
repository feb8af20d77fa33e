//! Fuzz model-file loading (envelope, format tag, version, payload) for the
//! monitor, segmentation and diagnoser models, and use what loads: a loaded
//! monitor is run on a few rows, as `spair monitor run` does.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spair::anomaly::{Detector, Sample};
use spair::hmm::SegmentationModel;
use spair::introspect::diagnoser::Diagnoser;
use spair::introspect::{MonitorModel, MonitorRunner};
use spair::model_file;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.json");
    let _ = model_file::from_slice::<SegmentationModel>(path, data);
    let _ = model_file::from_slice::<Diagnoser>(path, data);
    if let Ok(m) = model_file::from_slice::<MonitorModel>(path, data) {
        if let Ok(mut r) = MonitorRunner::new(&m) {
            let skill = m.skills.first().map(|s| s.skill.clone()).unwrap_or_default();
            for t in 0..8 {
                let s = Sample {
                    time: t as f64 * 0.1,
                    skill: skill.clone(),
                    values: vec![0.5; m.columns.len()],
                };
                let _ = r.observe(s.as_observation());
            }
        }
    }
});
