//! Any bytes as a CSV motor map (long or grid): an error or a valid map, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::io::Write;

fuzz_target!(|data: &[u8]| {
    let Ok(mut f) = tempfile::Builder::new().suffix(".csv").tempfile() else { return };
    if f.write_all(data).is_err() {
        return;
    }
    if let Ok(m) = evld_io::read_motor_map(f.path()) {
        for p in m.map.points() {
            assert!(p.efficiency_frac > 0.0 && p.efficiency_frac < 1.0 && p.shaft_speed_radps >= 0.0);
        }
    }
    let _ = evld_io::read_envelope(f.path());
});
