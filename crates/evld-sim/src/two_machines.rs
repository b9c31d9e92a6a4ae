//! Two machines, one per axle, driven as the one machine the simulation sees.
//!
//! Both axles roll with the car, so at a vehicle speed v the first machine turns at
//! ω₁ = i₁·v/r and the second at ω₂ = ρ·ω₁, ρ = i₂/i₁ (the same wheel radius r). A torque T
//! on the first machine's shaft is the wheel force T·i₁/r·η; the second machine gives the
//! same wheel force with T/ρ on its own shaft. The pair is therefore one machine on the first
//! machine's shaft (the vehicle's gear ratio is the first's):
//!
//! - its envelope is T_max(ω) = T₁,max(ω) + ρ·T₂,max(ρ·ω), up to the lower of the two top
//!   speeds (both machines are geared to their wheels and neither may overspeed), exact on
//!   the union of the two envelopes' breakpoints;
//! - a torque T is split as T₁ = s·T and T₂ = (1 − s)·T/ρ, s the first machine's share of
//!   the wheel force, by the [`TorqueSplit`] rule, within what each can give (a machine at
//!   its limit leaves the rest to the other);
//! - its loss is L₁(T₁, ω₁) + L₂(T₂, ω₂): an idle machine still turns, and pays its
//!   no-load loss (a map's or a model's loss at zero torque).
//!
//! The transmission efficiency η is the vehicle's, the same for both axles.

use crate::envelope::{Interpolation, MotorEnvelope};
use crate::error::SimError;
use crate::losses::LossBreakdown;
use crate::motor::{LossFunction, Motor, MotorLosses};
use std::sync::Arc;

/// How a torque is shared between the two machines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TorqueSplit {
    /// A fixed share of the wheel force on the first machine (0 to 1), the rest on the
    /// second; where one cannot give its share the other takes what it can of the rest.
    FixedShare {
        /// The first machine's share [fraction].
        first_share_frac: f64,
    },
    /// At each step the share that gives the least total loss: a grid of
    /// [`MIN_LOSS_GRID_INTERVALS`] intervals over the shares both machines can give, then a
    /// golden-section search in the best grid point's neighbourhood to 1e-9 of the share;
    /// never worse than any share of the grid (all on either machine, half and half among
    /// them), and the global least loss where the total loss is convex in the share (any
    /// loss convex in torque, as K_T·T²).
    MinimumLoss,
}

/// Intervals of the minimum-loss split's grid of shares.
pub const MIN_LOSS_GRID_INTERVALS: usize = 20;

/// Two machines, one per axle, and the rule that splits the torque between them.
#[derive(Debug, Clone)]
pub struct TwoMachines {
    first: Motor,
    second: Motor,
    /// ρ = ω₂/ω₁ = i₂/i₁.
    speed_ratio: f64,
    split: TorqueSplit,
    envelope: MotorEnvelope,
}

impl TwoMachines {
    /// The pair: each machine with its gear ratio (i, shaft speed per wheel speed), and the
    /// split rule.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] for a gear ratio that is not a finite number above 0 or a
    /// fixed share outside 0 to 1; [`SimError::BadSample`] where the summed envelope is not
    /// an envelope (a top speed of 0).
    pub fn new(
        first: Motor,
        first_gear_ratio: f64,
        second: Motor,
        second_gear_ratio: f64,
        split: TorqueSplit,
    ) -> Result<Self, SimError> {
        for (name, ratio) in
            [("first.gear_ratio", first_gear_ratio), ("second.gear_ratio", second_gear_ratio)]
        {
            if !(ratio.is_finite() && ratio > 0.0) {
                return Err(SimError::BadParameter {
                    name,
                    value: ratio,
                    unit: "",
                    rule: "must be a finite number above 0",
                });
            }
        }
        if let TorqueSplit::FixedShare { first_share_frac } = split
            && !(0.0..=1.0).contains(&first_share_frac)
        {
            return Err(SimError::BadParameter {
                name: "split.first_share",
                value: first_share_frac * 100.0,
                unit: "%",
                rule: "must be from 0 to 100 %",
            });
        }
        let speed_ratio = second_gear_ratio / first_gear_ratio;
        let envelope = summed_envelope(&first.envelope, &second.envelope, speed_ratio)?;
        Ok(Self { first, second, speed_ratio, split, envelope })
    }

    /// The pair as one machine on the first machine's shaft: the summed envelope, and the
    /// split losses.
    pub fn motor(self) -> Motor {
        let envelope = self.envelope.clone();
        Motor { envelope, losses: MotorLosses::Function(Arc::new(self)) }
    }

    /// ρ = ω₂/ω₁, the second machine's shaft speed per the first's.
    pub fn speed_ratio(&self) -> f64 {
        self.speed_ratio
    }

    /// The split rule.
    pub fn split(&self) -> TorqueSplit {
        self.split
    }

    /// The torque of each machine on its own shaft, (T₁, T₂) [N·m], for a torque T on the
    /// first machine's shaft at its speed ω₁ [rad/s].
    pub fn torques_nm(&self, torque_nm: f64, first_shaft_radps: f64) -> (f64, f64) {
        let share = self.share_frac(torque_nm, first_shaft_radps);
        (share * torque_nm, (1.0 - share) * torque_nm / self.speed_ratio)
    }

    /// The first machine's share s of a torque T at ω₁ by the split rule (for T = 0, the
    /// fixed share, or 1).
    pub fn share_frac(&self, torque_nm: f64, first_shaft_radps: f64) -> f64 {
        let (low, high) = self.feasible_shares(torque_nm, first_shaft_radps);
        match self.split {
            TorqueSplit::FixedShare { first_share_frac } => first_share_frac.clamp(low, high),
            TorqueSplit::MinimumLoss if torque_nm == 0.0 => 1.0,
            TorqueSplit::MinimumLoss => self.least_loss_share(torque_nm, first_shaft_radps, low, high),
        }
    }

    /// The shares both machines can give of T at ω₁: s·|T| ≤ T₁,max(ω₁) and
    /// (1 − s)·|T| ≤ ρ·T₂,max(ρ·ω₁), within 0 to 1 (all of 0 to 1 when T is within both, or
    /// beyond their sum: then the loss is read beyond the envelope, as for one machine).
    fn feasible_shares(&self, torque_nm: f64, first_shaft_radps: f64) -> (f64, f64) {
        let magnitude_nm = torque_nm.abs();
        if magnitude_nm == 0.0 {
            return (0.0, 1.0);
        }
        let first_max_nm = self.first.envelope.torque_at(first_shaft_radps, Interpolation::Linear);
        let second_max_nm = self.speed_ratio
            * self.second.envelope.torque_at(self.speed_ratio * first_shaft_radps, Interpolation::Linear);
        let high = (first_max_nm / magnitude_nm).min(1.0);
        let low = (1.0 - second_max_nm / magnitude_nm).max(0.0);
        if low <= high { (low, high) } else { (0.0, 1.0) }
    }

    /// The total loss with the first machine's share s [W].
    fn loss_at_share_w(&self, share: f64, torque_nm: f64, first_shaft_radps: f64) -> f64 {
        self.breakdown_at_share(share, torque_nm, first_shaft_radps).total_w
    }

    fn breakdown_at_share(&self, share: f64, torque_nm: f64, first_shaft_radps: f64) -> LossBreakdown {
        let a = self.first.losses.breakdown(share * torque_nm, first_shaft_radps);
        let b = self
            .second
            .losses
            .breakdown((1.0 - share) * torque_nm / self.speed_ratio, self.speed_ratio * first_shaft_radps);
        LossBreakdown {
            base_w: a.base_w + b.base_w,
            copper_w: a.copper_w + b.copper_w,
            iron_w: a.iron_w + b.iron_w,
            windage_w: a.windage_w + b.windage_w,
            other_w: a.other_w + b.other_w,
            total_w: a.total_w + b.total_w,
        }
    }

    /// The share of [low, high] with the least total loss: the best point of a grid, then a
    /// golden-section search between its neighbours; the best share evaluated is returned.
    fn least_loss_share(&self, torque_nm: f64, first_shaft_radps: f64, low: f64, high: f64) -> f64 {
        let loss = |s: f64| self.loss_at_share_w(s, torque_nm, first_shaft_radps);
        let n = MIN_LOSS_GRID_INTERVALS;
        let width = high - low;
        let at = |k: usize| if k == n { high } else { low + width * k as f64 / n as f64 };
        let (mut best_share, mut best_loss) = (at(0), loss(at(0)));
        let mut best_k = 0;
        for k in 1..=n {
            let l = loss(at(k));
            if l < best_loss {
                (best_share, best_loss, best_k) = (at(k), l, k);
            }
        }
        if width <= 0.0 {
            return best_share;
        }
        let (mut a, mut b) = (at(best_k.saturating_sub(1)), at((best_k + 1).min(n)));
        let inverse_phi = (5.0_f64.sqrt() - 1.0) / 2.0;
        let mut c = b - inverse_phi * (b - a);
        let mut d = a + inverse_phi * (b - a);
        let (mut fc, mut fd) = (loss(c), loss(d));
        while b - a > 1e-9 {
            if fc < fd {
                (b, d, fd) = (d, c, fc);
                c = b - inverse_phi * (b - a);
                fc = loss(c);
            } else {
                (a, c, fc) = (c, d, fd);
                d = a + inverse_phi * (b - a);
                fd = loss(d);
            }
        }
        for (s, l) in [(c, fc), (d, fd)] {
            if l < best_loss {
                (best_share, best_loss) = (s, l);
            }
        }
        best_share
    }
}

impl LossFunction for TwoMachines {
    fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown {
        let share = self.share_frac(torque_nm, shaft_speed_radps);
        self.breakdown_at_share(share, torque_nm, shaft_speed_radps)
    }

    fn describe(&self) -> String {
        let split = match self.split {
            TorqueSplit::FixedShare { first_share_frac } => {
                format!("{:.0} % of the wheel force on the first", first_share_frac * 100.0)
            }
            TorqueSplit::MinimumLoss => "the split of least loss at each step".to_owned(),
        };
        format!(
            "two machines ({}; {} at {:.4}× the first's speed), {split}",
            self.first.losses.describe(),
            self.second.losses.describe(),
            self.speed_ratio
        )
    }

    fn splits_terms(&self) -> bool {
        self.first.losses.is_split() && self.second.losses.is_split()
    }

    fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        let (t1, t2) = self.torques_nm(torque_nm, shaft_speed_radps);
        self.first.losses.covers(t1, shaft_speed_radps)
            && self.second.losses.covers(t2, self.speed_ratio * shaft_speed_radps)
    }
}

/// T₁,max(ω) + ρ·T₂,max(ρ·ω) on the union of both envelopes' breakpoints (the second's at
/// ω₂/ρ), up to the lower top speed.
fn summed_envelope(
    first: &MotorEnvelope,
    second: &MotorEnvelope,
    rho: f64,
) -> Result<MotorEnvelope, SimError> {
    let top_radps = first.max_speed_radps().min(second.max_speed_radps() / rho);
    let mut speeds: Vec<f64> = first
        .shaft_speed_radps()
        .iter()
        .copied()
        .chain(second.shaft_speed_radps().iter().map(|w| w / rho))
        .filter(|&w| w < top_radps)
        .chain(std::iter::once(top_radps))
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| crate::same_speed_line(*a, *b));
    let torques = speeds
        .iter()
        .map(|&w| {
            first.torque_at(w.min(first.max_speed_radps()), Interpolation::Linear)
                + rho * second.torque_at((rho * w).min(second.max_speed_radps()), Interpolation::Linear)
        })
        .collect();
    MotorEnvelope::new(speeds, torques)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::losses::LossModel;

    fn motor(peak_nm: f64, power_w: f64, top_radps: f64, model: LossModel) -> Motor {
        let base = power_w / peak_nm;
        let mut w = vec![0.0, base];
        let mut t = vec![peak_nm, peak_nm];
        for k in 1..=10 {
            let x = base + (top_radps - base) * f64::from(k) / 10.0;
            w.push(x);
            t.push(power_w / x);
        }
        Motor { envelope: MotorEnvelope::new(w, t).unwrap(), losses: model.into() }
    }

    #[test]
    fn the_summed_envelope_adds_both_machines_at_their_own_speeds_to_the_lower_top_speed() {
        let front = motor(200.0, 80e3, 1200.0, LossModel::THESIS);
        let rear = motor(300.0, 150e3, 1500.0, LossModel::THESIS);
        // The rear is geared 1.5× the front: at ω₁ it turns at 1.5·ω₁ and counts 1.5×.
        let pair =
            TwoMachines::new(front.clone(), 8.0, rear.clone(), 12.0, TorqueSplit::MinimumLoss).unwrap();
        let e = &pair.envelope;
        assert!((e.max_speed_radps() - 1000.0).abs() < 1e-9, "{}", e.max_speed_radps());
        for w in [0.0, 123.0, 400.0, 999.0] {
            let expected = front.envelope.torque_at(w, Interpolation::Linear)
                + 1.5 * rear.envelope.torque_at(1.5 * w, Interpolation::Linear);
            let got = e.torque_at(w, Interpolation::Linear);
            assert!((got - expected).abs() <= 1e-9 * expected, "ω {w}: {got} against {expected}");
        }
    }

    #[test]
    fn a_fixed_share_leaves_what_one_machine_cannot_give_to_the_other() {
        let front = motor(100.0, 50e3, 1200.0, LossModel::THESIS);
        let rear = motor(300.0, 150e3, 1200.0, LossModel::THESIS);
        let pair = TwoMachines::new(front, 9.0, rear, 9.0, TorqueSplit::FixedShare { first_share_frac: 0.5 })
            .unwrap();
        assert_eq!(pair.torques_nm(100.0, 10.0), (50.0, 50.0));
        // 300 N·m: the front can give 100 of its 150 share, the rear the other 200.
        let (t1, t2) = pair.torques_nm(300.0, 10.0);
        assert!((t1 - 100.0).abs() < 1e-9 && (t2 - 200.0).abs() < 1e-9, "{t1} {t2}");
        assert!(
            TwoMachines::new(
                pair.first.clone(),
                9.0,
                pair.second.clone(),
                9.0,
                TorqueSplit::FixedShare { first_share_frac: 1.2 }
            )
            .is_err()
        );
    }
}
