//! The region of the torque–speed plane that a set of measured points covers: where a loss
//! function made from them (the map interpolated, a model fitted to them) stands on
//! measurements, and outside which its value comes from a rule (an interpolator's hold, a
//! formula's extrapolation). fit.json records it (`model.coverage`) so that a run with a
//! fitted model counts its time and loss energy outside the points as a run with the map does.

use serde::{Deserialize, Serialize};

/// The points' region, per quadrant (motoring T ≥ 0, generating T < 0), in |T| and ω. A
/// quadrant without points covers nothing: a mirrored quadrant is outside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "layout", rename_all = "snake_case", deny_unknown_fields)]
pub enum PointCoverage {
    /// A map on speed lines: each line's speed and its lowest and highest measured |T|
    /// ([rad/s, N·m, N·m], by increasing speed). A point is covered on a line within its
    /// torques, or between two adjacent lines within both lines' torques.
    SpeedLines {
        /// Motoring lines.
        motoring: Vec<[f64; 3]>,
        /// Generating lines.
        generating: Vec<[f64; 3]>,
    },
    /// Scattered points: the convex hull of (ω [rad/s], |T| [N·m]), counter-clockwise.
    Hull {
        /// Motoring hull.
        motoring: Vec<[f64; 2]>,
        /// Generating hull.
        generating: Vec<[f64; 2]>,
    },
}

/// Two speeds on the same line: within 1e-9 relative (at least 1e-9 rad/s).
fn same_speed(a_radps: f64, b_radps: f64) -> bool {
    (a_radps - b_radps).abs() <= 1e-9 * a_radps.abs().max(b_radps.abs()).max(1.0)
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise, without
/// collinear vertices; fewer than 3 distinct points give those points.
pub(crate) fn convex_hull(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * points.len());
    for pass in [&points[..], &points.iter().rev().copied().collect::<Vec<_>>()[..]] {
        let start = hull.len();
        for &p in pass {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

impl PointCoverage {
    /// Speed lines from `(speed [rad/s], |T| [N·m])` points of each quadrant, grouped by
    /// [`same_speed`].
    pub fn speed_lines(motoring: &[(f64, f64)], generating: &[(f64, f64)]) -> Self {
        let lines = |points: &[(f64, f64)]| {
            let mut sorted = points.to_vec();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut lines: Vec<[f64; 3]> = Vec::new();
            for (w, t) in sorted {
                match lines.last_mut() {
                    Some(line) if same_speed(line[0], w) => {
                        line[1] = line[1].min(t);
                        line[2] = line[2].max(t);
                    }
                    _ => lines.push([w, t, t]),
                }
            }
            lines
        };
        Self::SpeedLines { motoring: lines(motoring), generating: lines(generating) }
    }

    /// The hulls of `(speed [rad/s], |T| [N·m])` points of each quadrant.
    pub fn hull(motoring: &[(f64, f64)], generating: &[(f64, f64)]) -> Self {
        let hull = |points: &[(f64, f64)]| convex_hull(points.iter().map(|&(w, t)| [w, t]).collect());
        Self::Hull { motoring: hull(motoring), generating: hull(generating) }
    }

    /// Whether (T [N·m], ω [rad/s]) lies in the region, in T's quadrant (T = 0 is motoring).
    pub fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        let generating = torque_nm < 0.0;
        let (t, w) = (torque_nm.abs(), shaft_speed_radps);
        match self {
            Self::SpeedLines { motoring, generating: g } => {
                let lines = if generating { g } else { motoring };
                let within = |l: &[f64; 3]| t >= l[1] && t <= l[2];
                let i = lines.partition_point(|l| l[0] < w && !same_speed(l[0], w));
                if i < lines.len() && same_speed(lines[i][0], w) {
                    return within(&lines[i]);
                }
                i > 0 && i < lines.len() && within(&lines[i - 1]) && within(&lines[i])
            }
            Self::Hull { motoring, generating: g } => {
                let hull = if generating { g } else { motoring };
                if hull.len() < 3 {
                    return false;
                }
                // A tolerance of 1e-12 of the hull's extent, in each axis's own scale.
                let (w_span, t_span) =
                    hull.iter().fold((0.0_f64, 0.0_f64), |(a, b), p| (a.max(p[0]), b.max(p[1])));
                let q = [w / w_span.max(1e-300), t / t_span.max(1e-300)];
                let n = hull.len();
                (0..n).all(|k| {
                    let (a, b) = (hull[k], hull[(k + 1) % n]);
                    let a = [a[0] / w_span.max(1e-300), a[1] / t_span.max(1e-300)];
                    let b = [b[0] / w_span.max(1e-300), b[1] / t_span.max(1e-300)];
                    cross(a, b, q) >= -1e-12 * ((b[0] - a[0]).hypot(b[1] - a[1])).max(1e-300)
                })
            }
        }
    }

    /// The region of a motor scaled by s_T in torque and s_ω in speed.
    #[must_use]
    pub fn scaled(&self, torque_factor: f64, speed_factor: f64) -> Self {
        let (s_t, s_w) = (torque_factor, speed_factor);
        let lines = |v: &[[f64; 3]]| v.iter().map(|l| [l[0] * s_w, l[1] * s_t, l[2] * s_t]).collect();
        let hull = |v: &[[f64; 2]]| v.iter().map(|p| [p[0] * s_w, p[1] * s_t]).collect();
        match self {
            Self::SpeedLines { motoring, generating } => {
                Self::SpeedLines { motoring: lines(motoring), generating: lines(generating) }
            }
            Self::Hull { motoring, generating } => {
                Self::Hull { motoring: hull(motoring), generating: hull(generating) }
            }
        }
    }

    /// Whether every number is finite and the layout is well formed (speed lines increasing
    /// with lowest ≤ highest torque, at least one motoring or generating point).
    pub fn is_valid(&self) -> bool {
        match self {
            Self::SpeedLines { motoring, generating } => {
                let ok = |v: &[[f64; 3]]| {
                    v.iter().all(|l| l.iter().all(|x| x.is_finite() && *x >= 0.0) && l[1] <= l[2])
                        && v.windows(2).all(|p| p[0][0] < p[1][0])
                };
                ok(motoring) && ok(generating) && !(motoring.is_empty() && generating.is_empty())
            }
            Self::Hull { motoring, generating } => {
                let ok = |v: &[[f64; 2]]| v.iter().all(|p| p.iter().all(|x| x.is_finite() && *x >= 0.0));
                ok(motoring) && ok(generating) && !(motoring.is_empty() && generating.is_empty())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_lines_cover_within_and_between_adjacent_lines() {
        let points = [(100.0, 10.0), (100.0, 50.0), (200.0, 20.0), (200.0, 40.0), (300.0, 5.0)];
        let c = PointCoverage::speed_lines(&points, &[]);
        assert!(c.covers(10.0, 100.0) && c.covers(50.0, 100.0));
        assert!(!c.covers(9.9, 100.0) && !c.covers(50.1, 100.0));
        // Between 100 and 200 rad/s: within both lines' torques, 20 to 40 N·m.
        assert!(c.covers(30.0, 150.0) && !c.covers(15.0, 150.0) && !c.covers(45.0, 150.0));
        // Between 200 and 300: 20 to 5 … 40 and 5 … 5: nothing.
        assert!(!c.covers(20.0, 250.0));
        // Above the highest speed, below the lowest, in the generating quadrant: outside.
        assert!(!c.covers(5.0, 301.0) && !c.covers(20.0, 50.0) && !c.covers(-30.0, 150.0));
        let s = c.scaled(2.0, 3.0);
        assert!(s.covers(60.0, 450.0) && !s.covers(30.0, 450.0) && s.covers(20.0, 300.0));
    }

    #[test]
    fn a_hull_covers_its_inside_and_edges_only() {
        let points: Vec<(f64, f64)> =
            vec![(0.0, 0.0), (1000.0, 0.0), (1000.0, 100.0), (0.0, 100.0), (500.0, 50.0), (500.0, 100.0)];
        let c = PointCoverage::hull(&points, &points[..3]);
        let PointCoverage::Hull { motoring, .. } = &c else { panic!("{c:?}") };
        assert_eq!(motoring.len(), 4, "{motoring:?}");
        assert!(
            c.covers(50.0, 500.0) && c.covers(100.0, 500.0) && c.covers(0.0, 0.0) && c.covers(100.0, 1000.0)
        );
        assert!(!c.covers(100.001, 500.0) && !c.covers(50.0, 1000.1));
        // The generating triangle (0,0), (1000,0), (1000,100): below its diagonal only.
        assert!(c.covers(-20.0, 500.0) && !c.covers(-80.0, 500.0));
        assert!(c.scaled(0.5, 2.0).covers(50.0, 2000.0) && !c.scaled(0.5, 2.0).covers(51.0, 2000.0));
    }

    #[test]
    fn it_reads_back_as_written() {
        let c = PointCoverage::speed_lines(&[(100.0, 1.0), (100.0, 2.0)], &[(100.0, 0.5)]);
        let text = serde_json::to_string(&c).unwrap();
        assert_eq!(
            text,
            r#"{"layout":"speed_lines","motoring":[[100.0,1.0,2.0]],"generating":[[100.0,0.5,0.5]]}"#
        );
        assert_eq!(serde_json::from_str::<PointCoverage>(&text).unwrap(), c);
        assert!(c.is_valid());
        assert!(
            !PointCoverage::SpeedLines { motoring: vec![[1.0, 2.0, 1.0]], generating: vec![] }.is_valid()
        );
    }
}
