//! Fuzz the strict CSV reader: any bytes give a recording or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| spair::fuzz_harness::csv(data));
