//! Any text as a vehicle file: an error or a valid vehicle, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(v) = evld_io::parse_vehicle(text, std::path::Path::new("fuzz.toml")) {
            assert!(v.equivalent_mass_kg() > 0.0 && v.tau_per_m() > 0.0);
        }
    }
});
