//! Any text as a fit.json: an error naming the key, or a model that is finite everywhere
//! under its envelope, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = std::path::Path::new("fuzz.json");
    if let Ok(file) = evld::fit_file::parse_fit_file(text, path) {
        let losses = file.model.losses("fuzz").expect("a model parse_fit_file accepts evaluates");
        let envelope = file.model.motor_envelope().expect("and has an envelope");
        let (t, w) = (envelope.peak_torque_nm(), envelope.max_speed_radps());
        for (torque, speed) in [(t, w), (0.5 * t, 0.5 * w), (-t, w), (0.0, 0.0)] {
            assert!(losses.loss_w(torque, speed).is_finite(), "{torque} N·m, {speed} rad/s");
        }
    }
    // The reader simulate uses (older files too) never panics either.
    let _ = evld::fit_file::parse_fit_json(text, path);
});
