//! A motor efficiency map: scattered (speed, torque, efficiency) points.

use crate::error::SimError;
use crate::exact::same_bits;
use serde::{Deserialize, Serialize};

/// Largest map accepted, in points.
pub const MAX_MAP_POINTS: usize = 10_000_000;

/// One measured (or datasheet) operating point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapPoint {
    /// Shaft speed ω [rad/s], ≥ 0.
    pub shaft_speed_radps: f64,
    /// Shaft torque T [N·m]; negative in the generating quadrant.
    pub torque_nm: f64,
    /// Efficiency η [fraction], in (0, 1): P_mech/P_elec motoring, P_elec/|P_mech| generating.
    pub efficiency_frac: f64,
}

/// How far apart two shaft speeds may lie and still be one speed line of a map: relative to
/// the larger (and at least 1e-9 rad/s apart) — rounding, as one cell converted twice, never
/// a measured difference.
pub const SPEED_LINE_TOLERANCE_FRAC: f64 = 1e-9;

/// Whether two shaft speeds [rad/s] lie on one speed line ([`SPEED_LINE_TOLERANCE_FRAC`]):
/// the one test of "the same speed" for maps, envelopes, coverage, interpolation and the
/// cross-validation's speed groups.
pub fn same_speed_line(a_radps: f64, b_radps: f64) -> bool {
    (a_radps - b_radps).abs() <= SPEED_LINE_TOLERANCE_FRAC * a_radps.abs().max(b_radps.abs()).max(1.0)
}

/// The order of `count` points by speed, then torque (`f64::total_cmp`), points with equal
/// keys in input order: indices `i` of the points, whose speed and torque are
/// `speed_and_torque(i)`. Points that already come so (most maps are
/// written speed line by speed line) are not sorted; others sort by integer keys, not by
/// indices into the points.
pub fn speed_torque_order(count: usize, speed_and_torque: impl Fn(usize) -> (f64, f64)) -> Vec<usize> {
    use crate::exact::total_order_key;
    let key = |i: usize| {
        let (w, t) = speed_and_torque(i);
        (total_order_key(w), total_order_key(t))
    };
    if (1..count).all(|i| key(i - 1) <= key(i)) {
        return (0..count).collect();
    }
    let mut keys: Vec<(i64, i64, usize)> = (0..count).map(|i| (key(i).0, key(i).1, i)).collect();
    // The index makes every key distinct: the unstable sort keeps equal points in input order.
    keys.sort_unstable();
    keys.into_iter().map(|(_, _, i)| i).collect()
}

/// A validated efficiency map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EfficiencyMap {
    points: Vec<MapPoint>,
}

impl EfficiencyMap {
    /// Validate: finite values, speed ≥ 0, 0 < η < 1, and no two points at the same
    /// (speed, torque) with different efficiencies. Exact repeats are kept (they are
    /// legitimate repeated measurements).
    pub fn new(points: Vec<MapPoint>) -> Result<Self, SimError> {
        const SERIES: &str = "efficiency map";
        if points.is_empty() {
            return Err(SimError::BadLength {
                series: SERIES,
                count: 0,
                rule: "at least 1 point is needed".to_owned(),
            });
        }
        if points.len() > MAX_MAP_POINTS {
            return Err(SimError::BadLength {
                series: SERIES,
                count: points.len(),
                rule: format!("at most {MAX_MAP_POINTS} are accepted"),
            });
        }
        for (index, p) in points.iter().enumerate() {
            let bad = |quantity, value, unit, rule| SimError::BadSample {
                series: SERIES,
                index,
                quantity,
                value,
                unit,
                rule,
            };
            if !p.shaft_speed_radps.is_finite() || p.shaft_speed_radps < 0.0 {
                return Err(bad(
                    "speed",
                    p.shaft_speed_radps,
                    "rad/s",
                    "must be a finite number, 0 or above",
                ));
            }
            if !p.torque_nm.is_finite() {
                return Err(bad("torque", p.torque_nm, "N·m", "must be a finite number"));
            }
            if !p.efficiency_frac.is_finite() || p.efficiency_frac <= 0.0 || p.efficiency_frac >= 1.0 {
                return Err(bad(
                    "efficiency",
                    p.efficiency_frac * 100.0,
                    "%",
                    "must lie strictly between 0 % and 100 %",
                ));
            }
        }
        // Duplicates are adjacent in (speed, torque) order.
        let order = speed_torque_order(points.len(), |i| (points[i].shaft_speed_radps, points[i].torque_nm));
        for pair in order.windows(2) {
            let (a, b) = (points[pair[0]], points[pair[1]]);
            let same_point =
                same_bits(a.shaft_speed_radps, b.shaft_speed_radps) && same_bits(a.torque_nm, b.torque_nm);
            if same_point && !same_bits(a.efficiency_frac, b.efficiency_frac) {
                return Err(SimError::DuplicatePoint {
                    first: pair[0],
                    second: pair[1],
                    speed_radps: a.shaft_speed_radps,
                    torque_nm: a.torque_nm,
                    first_efficiency_pct: a.efficiency_frac * 100.0,
                    second_efficiency_pct: b.efficiency_frac * 100.0,
                });
            }
        }
        Ok(Self { points })
    }

    /// The points, in input order.
    pub fn points(&self) -> &[MapPoint] {
        &self.points
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: a map has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// True when some point has negative torque (the generating quadrant).
    pub fn has_generating_points(&self) -> bool {
        self.points.iter().any(|p| p.torque_nm < 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(w: f64, t: f64, e: f64) -> MapPoint {
        MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: e }
    }

    #[test]
    fn points_are_ordered_by_speed_then_torque_with_ties_in_input_order() {
        let keys = [(2.0, 1.0), (1.0, 5.0), (1.0, -5.0), (2.0, 1.0), (0.0, 3.0), (1.0, -5.0), (-0.0, 3.0)];
        let order = speed_torque_order(keys.len(), |i| keys[i]);
        assert_eq!(order, [6, 4, 2, 5, 1, 0, 3]);
        let sorted = [(0.0, 1.0), (0.0, 2.0), (1.0, 1.0), (1.0, 1.0)];
        assert_eq!(speed_torque_order(sorted.len(), |i| sorted[i]), [0, 1, 2, 3]);
        assert!(speed_torque_order(0, |_| (0.0, 0.0)).is_empty());
    }

    #[test]
    fn rejects_out_of_range_efficiency_and_conflicting_duplicates() {
        let e = EfficiencyMap::new(vec![p(100.0, 10.0, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("strictly between 0 % and 100 %"), "{e}");
        let e = EfficiencyMap::new(vec![p(100.0, 10.0, 0.9), p(50.0, 1.0, 0.8), p(100.0, 10.0, 0.91)])
            .unwrap_err();
        assert!(e.to_string().contains("samples 0 and 2"), "{e}");
        assert!(EfficiencyMap::new(vec![p(100.0, 10.0, 0.9), p(100.0, 10.0, 0.9)]).is_ok());
        let e = EfficiencyMap::new(vec![p(-1.0, 10.0, 0.9)]).unwrap_err();
        assert!(e.to_string().contains("speed"), "{e}");
    }
}
