//! Fuzz the URDF loader (pre-scan, urdf-rs, validation, chain building).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| spair::fuzz_harness::urdf(data));
