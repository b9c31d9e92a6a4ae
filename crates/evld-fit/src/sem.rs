//! The single-efficiency-measurement (SEM) loss map: losses derived from an efficiency map.

use evld_sim::EfficiencyMap;
use evld_sim::exact::is_zero;
use serde::{Deserialize, Serialize};

/// Which quadrants of the map to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quadrants {
    /// Motoring and generating points (the default).
    #[default]
    Both,
    /// Motoring (T > 0) only.
    Motoring,
    /// Generating (T < 0) only.
    Generating,
}

impl Quadrants {
    /// The name in fit.json and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Both => "both",
            Self::Motoring => "motoring",
            Self::Generating => "generating",
        }
    }

    /// The quadrants of a name written by [`Quadrants::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "both" => Some(Self::Both),
            "motoring" => Some(Self::Motoring),
            "generating" => Some(Self::Generating),
            _ => None,
        }
    }
}

/// One point of the loss map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LossPoint {
    /// Index of the point in the efficiency map.
    pub map_index: usize,
    /// Shaft speed ω [rad/s].
    pub shaft_speed_radps: f64,
    /// Torque T [N·m] (negative generating).
    pub torque_nm: f64,
    /// Map efficiency [fraction].
    pub efficiency_frac: f64,
    /// Mechanical power T·ω [W].
    pub mechanical_power_w: f64,
    /// SEM loss [W].
    pub loss_w: f64,
}

/// Points left out of the loss map, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LeftOut {
    /// At zero speed: no mechanical power, so no efficiency information.
    pub zero_speed: usize,
    /// At zero torque: likewise.
    pub zero_torque: usize,
    /// In a quadrant the settings exclude.
    pub other_quadrant: usize,
    /// More than the tolerance above the envelope at their speed: filler cells of a grid
    /// (ADVISOR fills the cells above the envelope with placeholder efficiencies).
    pub above_envelope: usize,
}

impl LeftOut {
    /// Total left out.
    pub fn total(&self) -> usize {
        self.zero_speed + self.zero_torque + self.other_quadrant + self.above_envelope
    }
}

/// The SEM loss map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LossMap {
    /// Usable points, in map order.
    pub points: Vec<LossPoint>,
    /// What was left out and why.
    pub left_out: LeftOut,
}

/// SEM loss of one point: P_mech·(1/η − 1) motoring, |P_mech|·(1 − η) generating [W].
#[inline]
pub fn sem_loss_w(mechanical_power_w: f64, efficiency_frac: f64) -> f64 {
    if mechanical_power_w > 0.0 {
        mechanical_power_w * (1.0 / efficiency_frac - 1.0)
    } else {
        -mechanical_power_w * (1.0 - efficiency_frac)
    }
}

/// Efficiency of a (power, loss) pair, the inverse of [`sem_loss_w`] [fraction]: evld's one
/// definition, [`evld_sim::motor_efficiency_frac`] (floored at 0 where a generating loss
/// exceeds the braking power), NaN where no power flows.
#[inline]
pub fn efficiency_from_loss(mechanical_power_w: f64, loss_w: f64) -> f64 {
    evld_sim::motor_efficiency_frac(mechanical_power_w, loss_w).unwrap_or(f64::NAN)
}

impl LossMap {
    /// The quadrants its points cover (`Both` when it has none of either, or both).
    pub fn quadrants(&self) -> Quadrants {
        let motoring = self.points.iter().any(|p| p.torque_nm > 0.0);
        let generating = self.points.iter().any(|p| p.torque_nm < 0.0);
        match (motoring, generating) {
            (true, false) => Quadrants::Motoring,
            (false, true) => Quadrants::Generating,
            _ => Quadrants::Both,
        }
    }

    /// Derive the loss map from an efficiency map.
    pub fn from_map(map: &EfficiencyMap, quadrants: Quadrants) -> Self {
        let mut left_out = LeftOut::default();
        let mut points = Vec::with_capacity(map.len());
        for (map_index, p) in map.points().iter().enumerate() {
            if p.shaft_speed_radps <= 0.0 {
                left_out.zero_speed += 1;
                continue;
            }
            if is_zero(p.torque_nm) {
                left_out.zero_torque += 1;
                continue;
            }
            let keep = match quadrants {
                Quadrants::Both => true,
                Quadrants::Motoring => p.torque_nm > 0.0,
                Quadrants::Generating => p.torque_nm < 0.0,
            };
            if !keep {
                left_out.other_quadrant += 1;
                continue;
            }
            let mechanical_power_w = p.torque_nm * p.shaft_speed_radps;
            points.push(LossPoint {
                map_index,
                shaft_speed_radps: p.shaft_speed_radps,
                torque_nm: p.torque_nm,
                efficiency_frac: p.efficiency_frac,
                mechanical_power_w,
                loss_w: sem_loss_w(mechanical_power_w, p.efficiency_frac),
            });
        }
        Self { points, left_out }
    }

    /// Leave out the points whose |T| lies more than `tolerance_frac` above `limit_nm(ω)`, the
    /// envelope's torque at their speed; returns the map indices left out, in map order.
    pub fn leave_out_above(&mut self, tolerance_frac: f64, limit_nm: impl Fn(f64) -> f64) -> Vec<usize> {
        let mut left = Vec::new();
        self.points.retain(|p| {
            let above = p.torque_nm.abs() > (1.0 + tolerance_frac) * limit_nm(p.shaft_speed_radps) + 1e-9;
            if above {
                left.push(p.map_index);
            }
            !above
        });
        self.left_out.above_envelope += left.len();
        left
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use evld_sim::MapPoint;

    #[test]
    fn sem_in_both_quadrants_and_left_out_points() {
        let p = |w, t, e| MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: e };
        let map = EfficiencyMap::new(vec![
            p(100.0, 10.0, 0.8),
            p(100.0, -10.0, 0.8),
            p(0.0, 10.0, 0.5),
            p(50.0, 0.0, 0.5),
        ])
        .unwrap();
        let lm = LossMap::from_map(&map, Quadrants::Both);
        assert_eq!(lm.points.len(), 2);
        assert_relative_eq!(lm.points[0].loss_w, 1000.0 * 0.25, max_relative = 1e-15);
        assert_relative_eq!(lm.points[1].loss_w, 1000.0 * 0.2, max_relative = 1e-15);
        assert_eq!((lm.left_out.zero_speed, lm.left_out.zero_torque), (1, 1));
        let motoring = LossMap::from_map(&map, Quadrants::Motoring);
        assert_eq!((motoring.points.len(), motoring.left_out.other_quadrant), (1, 1));
        let mut clipped = LossMap::from_map(&map, Quadrants::Both);
        assert_eq!(clipped.leave_out_above(0.02, |_| 9.0), vec![0, 1]);
        assert_eq!((clipped.points.len(), clipped.left_out.above_envelope), (0, 2));
        let mut kept = LossMap::from_map(&map, Quadrants::Both);
        assert!(kept.leave_out_above(0.02, |_| 9.81).is_empty());
        assert_relative_eq!(efficiency_from_loss(1000.0, 250.0), 0.8);
        assert_relative_eq!(efficiency_from_loss(-1000.0, 200.0), 0.8);
    }
}
