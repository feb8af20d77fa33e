//! Fuzz model-file loading (envelope, format tag, version, payload) for the
//! monitor, segmentation and diagnoser models, and use what loads: a loaded
//! monitor is run on a few rows, as `spair monitor run` does.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| spair::fuzz_harness::model(data));
