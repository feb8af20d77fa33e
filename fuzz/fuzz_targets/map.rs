//! Fuzz the occupancy-map loader: the map YAML parser and the PGM decoder (the
//! first byte chooses), and the grid built from a decoded image.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| spair::fuzz_harness::map(data));
