//! The fitted model as FASTSim's electric machine takes it: efficiency against output-power
//! fraction. For FASTSim 2 (fastsim-core's `RustVehicle`, as in FASTSim 2.1): `mc_max_kw`
//! (peak output power), `mc_pwr_out_perc` (output power over peak, as fractions despite the
//! name) and `mc_eff_map` (efficiency at each), written as a YAML fragment of a vehicle file.

use super::ExportHeader;
use crate::fit_model::FitModel;
use evld_fit::FittedLosses;
use evld_sim::Interpolation;
use std::fmt::Write as _;

/// FASTSim's own breakpoints of `mc_pwr_out_perc`.
pub const FASTSIM_POWER_FRACTIONS: [f64; 11] = [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0];

/// Speeds the envelope-weighted efficiency averages over.
const SPEEDS: u32 = 200;

/// FASTSim's motor fields.
#[derive(Debug, Clone, PartialEq)]
pub struct FastsimMotor {
    /// Peak output power [kW]: the envelope's largest T·ω.
    pub mc_max_kw: f64,
    /// Output power fractions.
    pub mc_pwr_out_perc: Vec<f64>,
    /// Efficiency at each fraction.
    pub mc_eff_map: Vec<f64>,
}

/// The envelope-weighted efficiency of `losses` at each of FASTSim's power fractions f:
/// with P = f·P_max, η(f) = P/(P + mean_k L(P/ω_k, ω_k)) over the speeds ω_k = k·ω_max/200
/// (k = 1…200) and the envelope's own speeds at which the envelope can give P
/// (P/ω_k ≤ T_env(ω_k)), each alike (full power at the envelope points that reach it); at f = 0,
/// where the efficiency of no output is 0 and FASTSim would divide by it, the value at
/// f = 0.01.
///
/// # Errors
/// When the model's envelope is not a valid envelope.
pub fn fastsim(model: &FitModel, losses: &FittedLosses) -> Result<FastsimMotor, String> {
    let envelope = model.motor_envelope().map_err(|e| e.to_string())?;
    let top = envelope.max_speed_radps();
    let peak_w = envelope
        .shaft_speed_radps()
        .iter()
        .zip(envelope.max_torque_nm())
        .map(|(w, t)| w * t)
        .fold(0.0, f64::max);
    // The sampled speeds and the envelope's own points, so that full power, reached at an
    // envelope point, is among them.
    let mut speeds: Vec<f64> = (1..=SPEEDS).map(|k| top * f64::from(k) / f64::from(SPEEDS)).collect();
    speeds.extend(envelope.shaft_speed_radps().iter().copied().filter(|&w| w > 0.0));
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let efficiency_at = |fraction: f64| {
        let power_w = fraction * peak_w;
        let (mut sum, mut n) = (0.0, 0_u32);
        for &w in &speeds {
            let torque = power_w / w;
            if torque <= envelope.torque_at(w, Interpolation::Linear) * (1.0 + 1e-12) {
                sum += losses.loss_w(torque, w);
                n += 1;
            }
        }
        if n == 0 { f64::NAN } else { power_w / (power_w + sum / f64::from(n)) }
    };
    let mc_eff_map: Vec<f64> =
        FASTSIM_POWER_FRACTIONS.iter().map(|&f| efficiency_at(if f > 0.0 { f } else { 0.01 })).collect();
    if let Some(bad) = mc_eff_map.iter().find(|e| !(e.is_finite() && **e > 0.0 && **e <= 1.0)) {
        return Err(format!("an efficiency of the FASTSim curve is {bad}, not in (0, 1]"));
    }
    Ok(FastsimMotor {
        mc_max_kw: peak_w / 1000.0,
        mc_pwr_out_perc: FASTSIM_POWER_FRACTIONS.to_vec(),
        mc_eff_map,
    })
}

impl FastsimMotor {
    /// The YAML fragment, with the header and the formula as comments.
    pub fn yaml(&self, header: &ExportHeader) -> String {
        let mut s = String::from(
            "# FASTSim 2 (fastsim-core RustVehicle) electric machine fields, from the loss model fitted by evld.\n\
             # mc_eff_map[i] is the envelope-weighted efficiency at output power mc_pwr_out_perc[i]·mc_max_kw:\n\
             # P/(P + mean loss over the 200 speeds k·w_max/200 at which the envelope can give P); the first\n\
             # (zero output) takes the value at 1 % of peak power. Paste into the vehicle file.\n",
        );
        for line in header.lines() {
            let _ = writeln!(s, "# {line}");
        }
        let list = |v: &[f64]| v.iter().map(|x| super::number(*x)).collect::<Vec<_>>().join(", ");
        let _ = writeln!(s, "mc_max_kw: {}", super::number(self.mc_max_kw));
        let _ = writeln!(s, "mc_pwr_out_perc: [{}]", list(&self.mc_pwr_out_perc));
        let _ = writeln!(s, "mc_eff_map: [{}]", list(&self.mc_eff_map));
        s
    }
}
