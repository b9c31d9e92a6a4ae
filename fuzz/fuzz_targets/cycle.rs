//! Any bytes as a CSV driving cycle: an error or a valid cycle, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::io::Write;

fuzz_target!(|data: &[u8]| {
    let Ok(mut f) = tempfile::Builder::new().suffix(".csv").tempfile() else { return };
    if f.write_all(data).is_err() {
        return;
    }
    if let Ok(c) = evld_io::read_cycle(f.path()) {
        assert!(c.time_s().windows(2).all(|w| w[1] > w[0]));
        assert!(c.speed_mps().iter().all(|v| v.is_finite() && *v >= 0.0));
    }
});
