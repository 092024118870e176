//! A `.glb` (container, JSON chunk, BIN chunk) through the whole import.
#![no_main]

mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::load_model(data, "glb"));
