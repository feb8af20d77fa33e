//! Fuzz the topological-map loader and route planning on what it accepts.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| spair::fuzz_harness::topo(data));
