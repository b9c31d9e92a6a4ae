//! Numbers, names and fields as the outputs show them to people.

use std::path::Path;

/// A coefficient for people: fixed notation in 1e-3..1e5, scientific outside.
pub fn format_coefficient(v: f64) -> String {
    if v.abs() >= 1e-3 && v.abs() < 1e5 || evld_sim::exact::is_zero(v) {
        format!("{v:.6}")
    } else {
        format!("{v:.4e}")
    }
}

/// A path's file name, for labels (the whole path when it has none).
pub fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// A motor's efficiency [%] by `efficiency(P_mech, loss)` on 201 speeds from 0 to the
/// envelope's top by 301 torques from −peak to +peak (0 where no power flows): the field the
/// simulate and scale reports draw.
pub fn efficiency_field(
    envelope: &evld_sim::MotorEnvelope,
    efficiency: fn(f64, f64) -> Option<f64>,
    loss_w: impl Fn(f64, f64) -> f64,
) -> evld_report::Field {
    use evld_io::units::{frac_to_pct, radps_to_rpm, rpm_to_radps};
    let max_rpm = radps_to_rpm(envelope.max_speed_radps());
    let peak_nm = envelope.peak_torque_nm();
    let speeds_rpm: Vec<f64> = (0..=200).map(|i| max_rpm * f64::from(i) / 200.0).collect();
    let torques_nm: Vec<f64> = (-150..=150).map(|j| peak_nm * f64::from(j) / 150.0).collect();
    let values = torques_nm
        .iter()
        .flat_map(|&t| speeds_rpm.iter().map(move |&n| (t, rpm_to_radps(n))))
        .map(|(t, w)| efficiency(t * w, loss_w(t, w)).map_or(0.0, frac_to_pct))
        .collect();
    evld_report::Field { speeds_rpm, torques_nm, values, outlines: Vec::new() }
}
