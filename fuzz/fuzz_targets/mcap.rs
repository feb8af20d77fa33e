//! Fuzz the MCAP reader, the `ros2msg` schema parser, the CDR decoder and the
//! export of every topic onto one clock.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| spair::fuzz_harness::mcap(data));
