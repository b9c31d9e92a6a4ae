//! The region of the torque–speed plane that a set of measured points covers: where a loss
//! function made from them (the map interpolated, a model fitted to them) stands on
//! measurements, and outside which its value comes from a rule (an interpolator's hold, a
//! formula's extrapolation). fit.json records it (`model.coverage`) so that a run with a
//! fitted model counts its time and loss energy outside the points as a run with the map does.

use evld_sim::same_speed_line as same_speed;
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

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise, without
/// collinear vertices; fewer than 3 distinct points give those points. Points well inside
/// the octagon of the extreme points are dropped before the sort (Akl–Toussaint): a million
/// scattered points sort as a few thousand.
pub(crate) fn convex_hull(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    drop_interior(&mut points);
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

/// A number of a point, to find the points where it is extreme.
type PointKey = fn(&[f64; 2]) -> f64;

/// Drop the points inside the polygon of the extreme points in x, y, x + y and x − y, by a
/// margin (1e-9 of the points' span, squared) far beyond the rounding of the hull's own tests.
fn drop_interior(points: &mut Vec<[f64; 2]>) {
    if points.len() < 64 {
        return;
    }
    let extreme = |key: PointKey, lowest: bool| {
        let by = |a: &&[f64; 2], b: &&[f64; 2]| key(a).total_cmp(&key(b));
        if lowest { points.iter().min_by(by) } else { points.iter().max_by(by) }.copied()
    };
    // Counter-clockwise: lowest y, lowest x − y … around the compass.
    let keys: [(PointKey, bool); 8] = [
        (|p| p[1], true),
        (|p| p[0] - p[1], false),
        (|p| p[0], false),
        (|p| p[0] + p[1], false),
        (|p| p[1], false),
        (|p| p[0] - p[1], true),
        (|p| p[0], true),
        (|p| p[0] + p[1], true),
    ];
    let mut polygon: Vec<[f64; 2]> = keys.iter().filter_map(|&(key, lowest)| extreme(key, lowest)).collect();
    polygon.dedup();
    while polygon.len() > 1 && polygon.first() == polygon.last() {
        polygon.pop();
    }
    if polygon.len() < 3 || polygon.iter().any(|p| !p[0].is_finite() || !p[1].is_finite()) {
        return;
    }
    let span = polygon.iter().fold(0.0_f64, |m, p| m.max(p[0].abs()).max(p[1].abs())).max(f64::MIN_POSITIVE);
    let margin = 1e-9 * span * span;
    let edges: Vec<([f64; 2], [f64; 2])> =
        polygon.iter().zip(polygon.iter().cycle().skip(1)).map(|(&a, &b)| (a, b)).collect();
    points.retain(|&p| edges.iter().any(|&(a, b)| cross(a, b, p) <= margin));
}

/// A quadrant's region as its upper and its lower boundary, left to right (ω [rad/s], |T| [N·m]).
pub type Boundaries = (Vec<[f64; 2]>, Vec<[f64; 2]>);

/// Whether points grouped into speed lines are a map measured on speed lines: two motoring
/// lines at least, and 80 % of all the points on lines of two distinct torques or more.
/// `lines` holds, per quadrant (motoring, generating), each line's count of distinct torques.
pub(crate) fn is_speed_line_layout(motoring: &[usize], generating: &[usize]) -> bool {
    let all = || motoring.iter().chain(generating);
    let total: usize = all().sum();
    let on_lines: usize = all().filter(|&&n| n >= 2).sum();
    motoring.len() >= 2 && (on_lines as f64) >= 0.8 * total as f64
}

impl PointCoverage {
    /// The region a loss map's points cover, as its interpolator reads them
    /// ([`crate::LossInterpolator::new`]): the speed lines where the points lie on them
    /// ([`is_speed_line_layout`]), else each quadrant's hull.
    pub fn of_map(loss_map: &crate::LossMap) -> Self {
        let quadrant = |generating: bool| -> Vec<(f64, f64)> {
            let mut points: Vec<(f64, f64)> = loss_map
                .points
                .iter()
                .filter(|p| (p.torque_nm < 0.0) == generating)
                .map(|p| (p.shaft_speed_radps, p.torque_nm.abs()))
                .collect();
            // Unstable: points equal under both keys are the same bits, and no scratch copy.
            points.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            points
        };
        let (motoring, generating) = (quadrant(false), quadrant(true));
        // Each line's count of distinct torques (the interpolator merges repeats within 1e-12).
        let counts = |points: &[(f64, f64)]| {
            let mut counts: Vec<(f64, f64, usize)> = Vec::new();
            for &(w, t) in points {
                match counts.last_mut() {
                    Some(line) if same_speed(line.0, w) => {
                        if (line.1 - t).abs() > 1e-12 {
                            line.2 += 1;
                        }
                        line.1 = t;
                    }
                    _ => counts.push((w, t, 1)),
                }
            }
            counts.into_iter().map(|c| c.2).collect::<Vec<usize>>()
        };
        if is_speed_line_layout(&counts(&motoring), &counts(&generating)) {
            Self::speed_lines(&motoring, &generating)
        } else {
            Self::hull(&motoring, &generating)
        }
    }

    /// Each quadrant's region as its upper and lower boundary, left to right, in
    /// (ω [rad/s], |T| [N·m]): (motoring, generating), a quadrant without points empty. For
    /// speed lines the boundaries step at each line, between two lines at the lower of their
    /// highest torques and the higher of their lowest ([`PointCoverage::covers`]); for a hull
    /// its upper and lower chains.
    pub fn boundaries(&self) -> [Boundaries; 2] {
        match self {
            Self::SpeedLines { motoring, generating } => {
                let chains = |lines: &[[f64; 3]]| {
                    let (mut upper, mut lower) = (Vec::new(), Vec::new());
                    for (k, l) in lines.iter().enumerate() {
                        if k > 0 {
                            let p = lines[k - 1];
                            let (top, bottom) = (p[2].min(l[2]), p[1].max(l[1]));
                            upper.extend([[p[0], top], [l[0], top]]);
                            lower.extend([[p[0], bottom], [l[0], bottom]]);
                        }
                        upper.push([l[0], l[2]]);
                        lower.push([l[0], l[1]]);
                    }
                    // Between two lines whose torques do not overlap, nothing is covered.
                    (upper, lower)
                };
                [chains(motoring), chains(generating)]
            }
            Self::Hull { motoring, generating } => {
                let chains = |hull: &[[f64; 2]]| {
                    if hull.len() < 3 {
                        return (Vec::new(), Vec::new());
                    }
                    let n = hull.len();
                    // Counter-clockwise from the leftmost (lowest) point: the lower chain runs
                    // to the rightmost, the upper one back.
                    let key = |p: &[f64; 2]| (p[0], p[1]);
                    let left = (0..n)
                        .min_by(|&a, &b| {
                            key(&hull[a]).partial_cmp(&key(&hull[b])).unwrap_or(std::cmp::Ordering::Equal)
                        })
                        .unwrap_or(0);
                    let right = (0..n)
                        .max_by(|&a, &b| {
                            key(&hull[a]).partial_cmp(&key(&hull[b])).unwrap_or(std::cmp::Ordering::Equal)
                        })
                        .unwrap_or(0);
                    let walk = |from: usize, to: usize| {
                        let mut chain = vec![hull[from]];
                        let mut k = from;
                        while k != to {
                            k = (k + 1) % n;
                            chain.push(hull[k]);
                        }
                        chain
                    };
                    let lower = walk(left, right);
                    let mut upper = walk(right, left);
                    upper.reverse();
                    (upper, lower)
                };
                [chains(motoring), chains(generating)]
            }
        }
    }
    /// Speed lines from `(speed [rad/s], |T| [N·m])` points of each quadrant, grouped by
    /// [`same_speed`].
    pub fn speed_lines(motoring: &[(f64, f64)], generating: &[(f64, f64)]) -> Self {
        let lines = |points: &[(f64, f64)]| {
            // A copy sorted by speed only when the points are not (a map's, sorted by
            // `of_map`, are: a million points not copied).
            let sorted: std::borrow::Cow<'_, [(f64, f64)]> =
                if points.is_sorted_by(|a, b| a.0.total_cmp(&b.0).is_le()) {
                    points.into()
                } else {
                    let mut copy = points.to_vec();
                    copy.sort_by(|a, b| a.0.total_cmp(&b.0));
                    copy.into()
                };
            let mut lines: Vec<[f64; 3]> = Vec::new();
            for &(w, t) in sorted.iter() {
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

    /// The hull with the interior dropped first is the hull of every point, on random
    /// points, points under a field-weakening envelope, and a lattice.
    #[test]
    fn dropping_the_interior_keeps_the_hull() {
        let full = |mut points: Vec<[f64; 2]>| {
            points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            points
        };
        let mut state = 3_u64;
        let mut next = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let random: Vec<[f64; 2]> = (0..5000).map(|_| [next(), next()]).collect();
        let under: Vec<[f64; 2]> = (0..5000)
            .map(|_| {
                let w = 1000.0 * next();
                [w, 200.0_f64.min(60_000.0 / w.max(1.0)) * next()]
            })
            .collect();
        let lattice: Vec<[f64; 2]> =
            (0..40).flat_map(|i| (0..40).map(move |j| [f64::from(i), f64::from(j)])).collect();
        for points in [random, under, lattice] {
            let mut kept = points.clone();
            drop_interior(&mut kept);
            assert!(kept.len() < points.len() / 2, "{} of {} kept", kept.len(), points.len());
            // The monotone chain on the sorted points, all of them and the kept ones.
            let chain = |p: Vec<[f64; 2]>| {
                let mut p = full(p);
                p.dedup();
                let mut hull: Vec<[f64; 2]> = Vec::new();
                for pass in [&p[..], &p.iter().rev().copied().collect::<Vec<_>>()[..]] {
                    let start = hull.len();
                    for &q in pass {
                        while hull.len() >= start + 2
                            && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
                        {
                            hull.pop();
                        }
                        hull.push(q);
                    }
                    hull.pop();
                }
                hull
            };
            assert_eq!(chain(kept), chain(points.clone()));
            assert_eq!(convex_hull(points.clone()), chain(points));
        }
    }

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
