//! The fitted model on a grid of speeds and torques, inside the envelope.

use super::result::Calibration;
use crate::sem::efficiency_from_loss;
use evld_sim::MotorEnvelope;

/// The fitted model on a speed × torque grid: loss and efficiency at every node inside the
/// envelope (`None` above it), `[speed][torque]`.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedGrid {
    /// Grid speeds [rad/s].
    pub shaft_speed_radps: Vec<f64>,
    /// Grid torques [N·m] (negative: generating).
    pub torque_nm: Vec<f64>,
    /// Fitted loss [W].
    pub loss_w: Vec<Vec<Option<f64>>>,
    /// Efficiency of the fitted loss at the node's power [fraction] (0 or below where the loss
    /// exceeds the braking power).
    pub efficiency_frac: Vec<Vec<Option<f64>>>,
}

impl Calibration {
    /// Efficiency of the fitted loss at (T, ω) [fraction]: P/(P + loss) motoring,
    /// (|P| − loss)/|P| generating (0 where the loss exceeds the braking power), 0 where no
    /// mechanical power flows. Defined beyond the envelope too: a formula.
    pub fn efficiency_frac(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        let power_w = torque_nm * shaft_speed_radps;
        if power_w.abs() > 0.0 {
            efficiency_from_loss(power_w, self.loss_w(torque_nm, shaft_speed_radps))
        } else {
            0.0
        }
    }

    /// The fitted model at every (speed, torque) of the grid under the envelope
    /// ([`MotorEnvelope::contains`]); `None` elsewhere.
    pub fn grid(
        &self,
        envelope: &MotorEnvelope,
        shaft_speed_radps: Vec<f64>,
        torque_nm: Vec<f64>,
    ) -> FittedGrid {
        let mut loss_w = Vec::with_capacity(shaft_speed_radps.len());
        let mut efficiency_frac = Vec::with_capacity(shaft_speed_radps.len());
        for &w in &shaft_speed_radps {
            let (mut l_row, mut e_row) =
                (Vec::with_capacity(torque_nm.len()), Vec::with_capacity(torque_nm.len()));
            for &t in &torque_nm {
                if !envelope.contains(t, w) {
                    l_row.push(None);
                    e_row.push(None);
                    continue;
                }
                let l = self.loss_w(t, w);
                l_row.push(Some(l));
                e_row.push(Some(efficiency_from_loss(t * w, l)));
            }
            loss_w.push(l_row);
            efficiency_frac.push(e_row);
        }
        FittedGrid { shaft_speed_radps, torque_nm, loss_w, efficiency_frac }
    }
}
