//! Fuzz the stream line parser: the first line is the header (its first field is
//! the time column, a `skill` field the skill column, the rest signal columns),
//! every further line a data row.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| spair::fuzz_harness::stream(data));
