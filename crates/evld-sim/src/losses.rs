//! The thesis's motor loss model and motor efficiency.

use crate::exact::same_bits;
use serde::{Deserialize, Serialize};

/// P_loss(T, ω) = P_base + K_T·T² + K_I·ω^i + K_W·ω³, with i = 1 in the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossModel {
    /// Base (constant) loss P_base [W].
    pub p_base_w: f64,
    /// Copper-loss coefficient K_T [W/(N·m)²].
    pub k_t: f64,
    /// Iron-loss coefficient K_I [W/(rad/s)^i].
    pub k_i: f64,
    /// Windage-loss coefficient K_W [W/(rad/s)³].
    pub k_w: f64,
    /// Iron-loss speed exponent i [-].
    pub iron_exponent: f64,
}

impl LossModel {
    /// The thesis's graphical fit: 300 W, 0.35, 1.5, 0, i = 1.
    pub const THESIS: Self = Self { p_base_w: 300.0, k_t: 0.35, k_i: 1.5, k_w: 0.0, iron_exponent: 1.0 };

    /// Each loss term at (torque [N·m], shaft speed [rad/s]).
    #[inline]
    pub fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown {
        let w = shaft_speed_radps.abs();
        // Exactly 1 (the thesis) skips the costly powf.
        let iron_w = if same_bits(self.iron_exponent, 1.0) {
            self.k_i * w
        } else {
            self.k_i * w.powf(self.iron_exponent)
        };
        let copper_w = self.k_t * torque_nm * torque_nm;
        let windage_w = self.k_w * w * w * w;
        LossBreakdown {
            base_w: self.p_base_w,
            copper_w,
            iron_w,
            windage_w,
            other_w: 0.0,
            total_w: self.p_base_w + copper_w + iron_w + windage_w,
        }
    }

    /// Total loss [W].
    #[inline]
    pub fn total_w(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        self.breakdown(torque_nm, shaft_speed_radps).total_w
    }
}

impl Default for LossModel {
    fn default() -> Self {
        Self::THESIS
    }
}

/// The four loss terms and their sum [W].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LossBreakdown {
    /// Base loss [W].
    pub base_w: f64,
    /// Copper loss K_T·T² [W].
    pub copper_w: f64,
    /// Iron loss K_I·ω^i [W].
    pub iron_w: f64,
    /// Windage loss K_W·ω³ [W].
    pub windage_w: f64,
    /// Loss not split into those terms (a family's mixed terms, an interpolated map) [W].
    pub other_w: f64,
    /// Total loss [W].
    pub total_w: f64,
}

/// Motor efficiency from mechanical power and loss (evld's definition).
///
/// Motoring (P_mech > 0): η = P_mech / (P_mech + P_loss).
/// Generating (P_mech < 0): η = (|P_mech| − P_loss) / |P_mech|, floored at 0 (when the loss
/// exceeds the braking power, no energy reaches the battery).
/// `None` when no power flows.
#[inline]
pub fn motor_efficiency_frac(mechanical_power_w: f64, loss_w: f64) -> Option<f64> {
    if mechanical_power_w > 0.0 {
        Some(mechanical_power_w / (mechanical_power_w + loss_w))
    } else if mechanical_power_w < 0.0 {
        let p = -mechanical_power_w;
        Some(((p - loss_w) / p).max(0.0))
    } else {
        None
    }
}

/// Whether a machine at `shaft_speed_radps` carrying `torque_nm` has losses: when it turns or
/// carries torque (at standstill without torque it is off).
#[inline]
pub fn has_losses(shaft_speed_radps: f64, torque_nm: f64) -> bool {
    shaft_speed_radps > 0.0 || crate::exact::is_nonzero(torque_nm)
}

/// The printed thesis program's efficiency: |P| / (|P| + P_loss) in both quadrants.
#[inline]
pub fn thesis_efficiency_frac(mechanical_power_w: f64, loss_w: f64) -> Option<f64> {
    let p = mechanical_power_w.abs();
    if p > 0.0 { Some(p / (p + loss_w)) } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn thesis_model_terms() {
        let b = LossModel::THESIS.breakdown(80.874, 1006.0);
        assert_relative_eq!(b.copper_w, 0.35 * 80.874 * 80.874, max_relative = 1e-15);
        assert_relative_eq!(b.iron_w, 1509.0, max_relative = 1e-15);
        assert_relative_eq!(b.total_w, 300.0 + b.copper_w + 1509.0, max_relative = 1e-15);
        let m = LossModel { iron_exponent: 1.5, ..LossModel::THESIS };
        assert_relative_eq!(m.breakdown(0.0, 100.0).iron_w, 1500.0, max_relative = 1e-14);
    }

    #[test]
    fn efficiency_in_both_quadrants() {
        assert_relative_eq!(motor_efficiency_frac(900.0, 100.0).unwrap(), 0.9);
        assert_relative_eq!(motor_efficiency_frac(-1000.0, 100.0).unwrap(), 0.9);
        assert_relative_eq!(motor_efficiency_frac(-100.0, 300.0).unwrap(), 0.0);
        assert!(motor_efficiency_frac(0.0, 300.0).is_none());
        assert_relative_eq!(thesis_efficiency_frac(-900.0, 100.0).unwrap(), 0.9);
    }
}
