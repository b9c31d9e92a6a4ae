//! The motor's maximum-torque envelope and the limit lines derived from it.

use crate::error::SimError;
use crate::exact::same_bits;
use serde::{Deserialize, Serialize};

/// How to read the envelope between its points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Piecewise-linear between points (the default).
    #[default]
    Linear,
    /// The nearest point's value, as Octave's `interp1(..., 'nearest')` in the thesis.
    Nearest,
}

/// How far beyond the envelope a point still counts as on it ([`MotorEnvelope::contains`]),
/// as a fraction of the peak torque (torque) and of the top speed (speed): rounding, never a
/// margin.
pub const ENVELOPE_TOLERANCE_FRAC: f64 = 1e-9;

/// A validated maximum-torque envelope: strictly increasing speeds, torques ≥ 0 of any shape
/// (real envelopes rise at low speed and wobble where they were measured). An envelope that
/// starts above 0 rad/s holds its first torque down to standstill (a point at 0 rad/s is
/// added; [`MotorEnvelope::held_below_radps`] says from where).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotorEnvelope {
    shaft_speed_radps: Vec<f64>,
    max_torque_nm: Vec<f64>,
    /// Slope of each segment [N·m/(rad/s)], `len() - 1` entries.
    #[serde(skip)]
    slope_nm_per_radps: Vec<f64>,
    max_power_w: f64,
    peak_torque_nm: f64,
    /// The first speed given, when it was above 0 rad/s.
    #[serde(skip)]
    held_below_radps: Option<f64>,
}

/// The slope of each segment of a piecewise-linear curve through (x, y): (y₁ − y₀)/(x₁ − x₀).
/// The envelope's torque lines and the powertrain's force lines are both drawn with it.
pub(crate) fn segment_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    x.windows(2).zip(y.windows(2)).map(|(x, y)| (y[1] - y[0]) / (x[1] - x[0])).collect()
}

/// The fastest envelope speed evld takes [rad/s]: 10⁶ rpm.
pub const MAX_SPEED_RADPS: f64 = 1e6 * crate::units::RADPS_PER_RPM;
/// The largest envelope torque evld takes [N·m].
pub const MAX_TORQUE_NM: f64 = 1e6;

impl MotorEnvelope {
    /// Validate and build the envelope.
    pub fn new(mut shaft_speed_radps: Vec<f64>, mut max_torque_nm: Vec<f64>) -> Result<Self, SimError> {
        const SERIES: &str = "motor envelope";
        if shaft_speed_radps.len() != max_torque_nm.len() || shaft_speed_radps.len() < 2 {
            return Err(SimError::BadLength {
                series: SERIES,
                count: shaft_speed_radps.len(),
                rule: format!(
                    "speeds and {} torques; at least 2 equal-length columns are needed",
                    max_torque_nm.len()
                ),
            });
        }
        let mut previous_speed = f64::NEG_INFINITY;
        for (index, (&w, &t)) in shaft_speed_radps.iter().zip(&max_torque_nm).enumerate() {
            let bad = |quantity, value, unit, rule| SimError::BadSample {
                series: SERIES,
                index,
                quantity,
                value,
                unit,
                rule,
            };
            if !w.is_finite() || w < 0.0 {
                return Err(bad("speed", w, "rad/s", "must be a finite number, 0 or above"));
            }
            if w > MAX_SPEED_RADPS {
                return Err(bad(
                    "speed",
                    w,
                    "rad/s",
                    "must be at most 104720 rad/s (1e6 rpm: no traction motor spins faster; are these rpm read as rad/s, or a typing error?)",
                ));
            }
            if w <= previous_speed {
                return Err(bad(
                    "speed",
                    w,
                    "rad/s",
                    "must be strictly greater than the previous point's speed",
                ));
            }
            if !t.is_finite() || t < 0.0 {
                return Err(bad("max torque", t, "N·m", "must be a finite number, 0 or above"));
            }
            if t > MAX_TORQUE_NM {
                return Err(bad(
                    "max torque",
                    t,
                    "N·m",
                    "must be at most 1e6 N·m (no traction motor gives more)",
                ));
            }
            previous_speed = w;
        }
        let (peak_index, peak_torque_nm) = max_torque_nm
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |a, (i, t)| if t > a.1 { (i, t) } else { a });
        if peak_torque_nm <= 0.0 {
            return Err(SimError::BadSample {
                series: SERIES,
                index: peak_index,
                quantity: "max torque",
                value: peak_torque_nm,
                unit: "N·m",
                rule: "the peak torque must be above 0, or the base speed is undefined",
            });
        }
        // Below its first point the envelope holds the first torque, down to standstill.
        let held_below_radps = (shaft_speed_radps[0] > 0.0).then_some(shaft_speed_radps[0]);
        if held_below_radps.is_some() {
            shaft_speed_radps.insert(0, 0.0);
            max_torque_nm.insert(0, max_torque_nm[0]);
        }
        let max_power_w =
            shaft_speed_radps.iter().zip(&max_torque_nm).map(|(w, t)| w * t).fold(0.0, f64::max);
        let slope_nm_per_radps = segment_slopes(&shaft_speed_radps, &max_torque_nm);
        Ok(Self {
            shaft_speed_radps,
            max_torque_nm,
            slope_nm_per_radps,
            max_power_w,
            peak_torque_nm,
            held_below_radps,
        })
    }

    /// The first speed the envelope was given at, when that was above 0 rad/s (below it the
    /// envelope holds its first torque).
    pub fn held_below_radps(&self) -> Option<f64> {
        self.held_below_radps
    }

    /// The upper hull of a map's motoring points, for maps that come without an envelope:
    /// at each distinct map speed the largest torque at that speed or any higher one
    /// (so the hull is non-increasing and covers every point), extended flat to 0 rad/s.
    pub fn upper_hull(map: &crate::EfficiencyMap) -> Result<Self, SimError> {
        let mut motoring: Vec<(f64, f64)> = map
            .points()
            .iter()
            .filter(|p| p.torque_nm > 0.0)
            .map(|p| (p.shaft_speed_radps, p.torque_nm))
            .collect();
        motoring.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut speeds: Vec<f64> = Vec::new();
        let mut torques: Vec<f64> = Vec::new();
        for (w, t) in motoring {
            match speeds.last() {
                Some(&last) if crate::same_speed_line(last, w) => {
                    if let Some(tl) = torques.last_mut() {
                        *tl = tl.max(t);
                    }
                }
                _ => {
                    speeds.push(w);
                    torques.push(t);
                }
            }
        }
        for i in (0..torques.len().saturating_sub(1)).rev() {
            torques[i] = torques[i].max(torques[i + 1]);
        }
        if speeds.first().is_some_and(|&w| w > 0.0) {
            speeds.insert(0, 0.0);
            torques.insert(0, torques[0]);
        }
        Self::new(speeds, torques)
    }

    /// Envelope speeds [rad/s].
    pub fn shaft_speed_radps(&self) -> &[f64] {
        &self.shaft_speed_radps
    }

    /// Envelope torques [N·m].
    pub fn max_torque_nm(&self) -> &[f64] {
        &self.max_torque_nm
    }

    /// Peak torque T_max, the envelope's largest torque [N·m].
    pub fn peak_torque_nm(&self) -> f64 {
        self.peak_torque_nm
    }

    /// Peak mechanical power P_max = max(T·ω) over the points [W].
    pub fn max_power_w(&self) -> f64 {
        self.max_power_w
    }

    /// Base speed ω_base = P_max / T_max [rad/s].
    pub fn base_speed_radps(&self) -> f64 {
        self.max_power_w / self.peak_torque_nm
    }

    /// Highest speed of the envelope [rad/s].
    pub fn max_speed_radps(&self) -> f64 {
        self.shaft_speed_radps[self.shaft_speed_radps.len() - 1]
    }

    /// Whether the operating point lies under the envelope, in either direction of turning
    /// and either quadrant: |T| ≤ T_max(|ω|) and |ω| ≤ the top speed, each within
    /// [`ENVELOPE_TOLERANCE_FRAC`] (of the peak torque, of the top speed) so that a point on
    /// the line is inside. NaN is outside.
    pub fn contains(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        let w = shaft_speed_radps.abs();
        if w.is_nan() || torque_nm.is_nan() || w > self.max_speed_radps() * (1.0 + ENVELOPE_TOLERANCE_FRAC) {
            return false;
        }
        let limit = self.torque_at(w.min(self.max_speed_radps()), Interpolation::Linear);
        torque_nm.abs() <= limit + ENVELOPE_TOLERANCE_FRAC * self.peak_torque_nm
    }

    /// The nodes of the grid `speeds_radps` × `torques_nm` that lie under the envelope
    /// ([`Self::contains`]), as (ω [rad/s], T [N·m]), speed by speed and each speed's torques
    /// in their order: the one walk over a grid under the envelope (the midpoint rule of an
    /// area, a search for the best point, a shape's nodes).
    pub fn grid_under<'a>(
        &'a self,
        speeds_radps: &'a [f64],
        torques_nm: &'a [f64],
    ) -> impl Iterator<Item = (f64, f64)> + 'a {
        speeds_radps
            .iter()
            .flat_map(move |&w| torques_nm.iter().map(move |&t| (w, t)))
            .filter(|&(w, t)| self.contains(t, w))
    }

    /// The midpoints of a `speeds` × `torques` grid of cells over the motoring quadrant (0 to
    /// the top speed, 0 to the peak torque) that lie under the envelope, as (ω, T): each cell
    /// of the area under the envelope once, at its centre.
    pub fn cell_centres_under(&self, speeds: u32, torques: u32) -> impl Iterator<Item = (f64, f64)> + '_ {
        let (top, peak) = (self.max_speed_radps(), self.peak_torque_nm);
        let centre = |i: u32, n: u32, span: f64| span * (f64::from(i) + 0.5) / f64::from(n);
        let speeds_radps: Vec<f64> = (0..speeds).map(|i| centre(i, speeds, top)).collect();
        let torques_nm: Vec<f64> = (0..torques).map(|j| centre(j, torques, peak)).collect();
        (0..speeds_radps.len()).flat_map(move |i| {
            let w = speeds_radps[i];
            torques_nm.clone().into_iter().map(move |t| (w, t)).filter(move |&(w, t)| self.contains(t, w))
        })
    }

    /// Maximum torque at `shaft_speed_radps` [N·m]: 0 above the envelope's last speed.
    pub fn torque_at(&self, shaft_speed_radps: f64, interpolation: Interpolation) -> f64 {
        // Start the cursor at the right segment by bisection: O(log n) for a lone lookup.
        let mut segment =
            self.shaft_speed_radps.partition_point(|&w| w < shaft_speed_radps).saturating_sub(1);
        self.torque_at_from(shaft_speed_radps, interpolation, &mut segment)
    }

    /// As [`Self::torque_at`], starting the search from `segment` (the last call's answer),
    /// which makes a slowly varying sequence of lookups O(1) each.
    #[inline(always)]
    #[allow(clippy::inline_always, reason = "a handful of instructions, run once a sample by the simulation")]
    pub fn torque_at_from(
        &self,
        shaft_speed_radps: f64,
        interpolation: Interpolation,
        segment: &mut usize,
    ) -> f64 {
        let w = shaft_speed_radps.max(0.0);
        let speeds = &self.shaft_speed_radps;
        let Some(i) = segment_from(speeds, w, segment) else {
            return 0.0;
        };
        let (w0, w1) = (speeds[i], speeds[i + 1]);
        match interpolation {
            Interpolation::Linear => self.max_torque_nm[i] + self.slope_nm_per_radps[i] * (w - w0),
            // interp1 'nearest' rounds ties up, to the higher-speed point.
            Interpolation::Nearest => {
                if w - w0 < w1 - w {
                    self.max_torque_nm[i]
                } else {
                    self.max_torque_nm[i + 1]
                }
            }
        }
    }
}

/// Constant-torque / constant-power limit lines.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LimitLines {
    /// Torque of the constant-torque line [N·m].
    pub torque_nm: f64,
    /// Power of the constant-power line [W].
    pub power_w: f64,
    /// Speed beyond which both lines are zero [rad/s].
    pub max_speed_radps: f64,
}

impl LimitLines {
    /// The lines of a motor envelope.
    pub fn from_envelope(envelope: &MotorEnvelope) -> Self {
        Self {
            torque_nm: envelope.peak_torque_nm(),
            power_w: envelope.max_power_w(),
            max_speed_radps: envelope.max_speed_radps(),
        }
    }

    /// (torque [N·m], power [W]) on the lines at `shaft_speed_radps`.
    #[inline]
    pub fn at(&self, shaft_speed_radps: f64) -> (f64, f64) {
        let w = shaft_speed_radps.max(0.0);
        if w > self.max_speed_radps {
            return (0.0, 0.0);
        }
        let torque = if w * self.torque_nm <= self.power_w { self.torque_nm } else { self.power_w / w };
        (torque, (torque * w).min(self.power_w))
    }
}

/// Whether point `i` of `values` lies inside a flat run: the same value, bit for bit, at
/// both its neighbours (the first and last points never do). Piecewise-linear interpolation
/// gives that value on both sides of it, so leaving the point out changes no value.
pub(crate) fn inside_flat_run(values: &[f64], i: usize) -> bool {
    i > 0
        && i + 1 < values.len()
        && same_bits(values[i - 1], values[i])
        && same_bits(values[i + 1], values[i])
}

/// The segment [x_i, x_{i+1}] of the increasing breakpoints `xs` (at least two) that holds
/// `x` ≥ 0, searched from `segment` (the previous answer, updated), or `None` beyond the
/// last breakpoint. Consecutive samples of a drive cycle move at most a segment or two, so
/// the cursor search is a few comparisons.
#[inline]
pub(crate) fn segment_from(xs: &[f64], x: f64, segment: &mut usize) -> Option<usize> {
    let last_segment = xs.len() - 2;
    if x > xs[last_segment + 1] {
        return None;
    }
    let mut i = (*segment).min(last_segment);
    while i > 0 && x < xs[i] {
        i -= 1;
    }
    while i < last_segment && x > xs[i + 1] {
        i += 1;
    }
    *segment = i;
    Some(i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn contains_is_under_the_line_in_every_quadrant_and_on_it() {
        let e = MotorEnvelope::new(vec![0.0, 100.0, 200.0], vec![100.0, 100.0, 50.0]).unwrap();
        assert!(e.contains(100.0, 50.0) && e.contains(100.0 + 5e-8, 50.0), "on the line");
        assert!(!e.contains(100.0 + 1e-6, 50.0));
        assert!(e.contains(-75.0, -150.0) && e.contains(75.0, -150.0) && !e.contains(-80.0, 150.0));
        assert!(e.contains(50.0, 200.0), "the top speed's point");
        assert!(!e.contains(1.0, 200.001) && !e.contains(f64::NAN, 1.0) && !e.contains(1.0, f64::NAN));
        assert!(e.contains(0.0, 0.0));
    }

    #[test]
    fn the_grid_under_the_envelope_is_the_nodes_it_contains() {
        let e = MotorEnvelope::new(vec![0.0, 100.0, 200.0], vec![100.0, 100.0, 50.0]).unwrap();
        let nodes: Vec<(f64, f64)> = e.grid_under(&[0.0, 150.0, 250.0], &[-80.0, 50.0, 75.0, 90.0]).collect();
        assert_eq!(
            nodes,
            vec![(0.0, -80.0), (0.0, 50.0), (0.0, 75.0), (0.0, 90.0), (150.0, 50.0), (150.0, 75.0)]
        );
        // 10 × 10 cells over 200 rad/s × 100 N·m: all of the first five speed columns, then
        // those whose centre is under the falling line.
        let cells: Vec<(f64, f64)> = e.cell_centres_under(10, 10).collect();
        assert_eq!(cells.len(), 50 + 10 + 9 + 8 + 7 + 6);
        assert!(cells.iter().all(|&(w, t)| t <= e.torque_at(w, Interpolation::Linear)));
        assert_relative_eq!(cells[0].0, 10.0);
        assert_relative_eq!(cells[0].1, 5.0);
    }

    fn envelope() -> MotorEnvelope {
        MotorEnvelope::new(vec![0.0, 100.0, 200.0, 400.0], vec![80.0, 80.0, 60.0, 30.0]).unwrap()
    }

    #[test]
    fn linear_and_nearest_lookup() {
        let e = envelope();
        assert_relative_eq!(e.torque_at(150.0, Interpolation::Linear), 70.0);
        assert_relative_eq!(e.torque_at(140.0, Interpolation::Nearest), 80.0);
        assert_relative_eq!(e.torque_at(150.0, Interpolation::Nearest), 60.0);
        assert_relative_eq!(e.torque_at(0.0, Interpolation::Linear), 80.0);
        assert_relative_eq!(e.torque_at(400.0, Interpolation::Linear), 30.0);
        assert_relative_eq!(e.torque_at(400.1, Interpolation::Linear), 0.0);
        // Cursor search agrees with a fresh search in any order.
        let mut segment = 2;
        for w in [399.0, 10.0, 150.0, 100.0, 250.0, 0.0, 400.0] {
            assert_relative_eq!(
                e.torque_at_from(w, Interpolation::Linear, &mut segment),
                e.torque_at(w, Interpolation::Linear)
            );
        }
    }

    #[test]
    fn base_speed_and_limit_lines() {
        let e = envelope();
        assert_relative_eq!(e.max_power_w(), 12_000.0);
        assert_relative_eq!(e.base_speed_radps(), 150.0);
        let (t, p) = LimitLines::from_envelope(&e).at(300.0);
        assert_relative_eq!(t, 40.0);
        assert_relative_eq!(p, 12_000.0);
        assert_eq!(LimitLines::from_envelope(&e).at(500.0), (0.0, 0.0));
    }

    #[test]
    fn upper_hull_covers_every_point_and_does_not_rise() {
        use crate::{EfficiencyMap, MapPoint};
        let p = |w, t| MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: 0.9 };
        let map = EfficiencyMap::new(vec![
            p(100.0, 40.0),
            p(100.0, 80.0),
            p(200.0, 60.0),
            p(300.0, 65.0),
            p(300.0, -65.0),
        ])
        .unwrap();
        let hull = MotorEnvelope::upper_hull(&map).unwrap();
        assert_eq!(hull.shaft_speed_radps(), &[0.0, 100.0, 200.0, 300.0]);
        assert_eq!(hull.max_torque_nm(), &[80.0, 80.0, 65.0, 65.0]);
    }

    #[test]
    fn takes_real_shapes_and_rejects_unsorted_speeds() {
        // Rising at low speed: the peak is the largest torque, the base speed P_max/T_max.
        let e = MotorEnvelope::new(vec![0.0, 100.0, 200.0], vec![80.0, 90.0, 45.0]).unwrap();
        assert!((e.peak_torque_nm() - 90.0).abs() < 1e-12);
        assert!((e.base_speed_radps() - 100.0).abs() < 1e-12);
        let e = MotorEnvelope::new(vec![0.0, 100.0, 100.0], vec![80.0, 80.0, 70.0]).unwrap_err();
        assert!(e.to_string().contains("strictly greater"), "{e}");
        // Starting above standstill: the first torque holds down to 0 rad/s.
        let e = MotorEnvelope::new(vec![10.0, 100.0], vec![80.0, 70.0]).unwrap();
        assert_eq!(e.held_below_radps(), Some(10.0));
        assert_eq!(e.shaft_speed_radps(), &[0.0, 10.0, 100.0]);
        assert!((e.torque_at(5.0, Interpolation::Linear) - 80.0).abs() < 1e-12);
    }
}
