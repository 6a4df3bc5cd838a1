#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| riepbd_fuzzing::spec(data));
