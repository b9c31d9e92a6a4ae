//! Any bytes as a workbook motor map: an error or a valid map, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::io::Write;

fuzz_target!(|data: &[u8]| {
    let Ok(mut f) = tempfile::Builder::new().suffix(".xlsx").tempfile() else { return };
    if f.write_all(data).is_err() {
        return;
    }
    let _ = evld_io::read_motor_map(f.path());
    let _ = evld_io::read_cycle(f.path());
});
