//! Loss looked up in the map itself (no model), for comparing "map" and "model" consumption.

use crate::coverage::{PointCoverage, convex_hull};
use crate::sem::LossMap;
use evld_sim::Triangulation;

/// One speed line of a datasheet map: the SEM losses at increasing |torque|.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedLine {
    speed_radps: f64,
    torque_nm: Vec<f64>,
    loss_w: Vec<f64>,
}

impl SpeedLine {
    /// Linear in |T| between points. Below the lowest measured torque the loss is held at
    /// that point's (a loss does not fall as the torque falls to 0 faster than the map shows,
    /// and is never 0 there: the map's no-load losses are in it); above the highest, linear
    /// along the last two points but never below the last point's loss.
    fn loss_at(&self, torque_abs_nm: f64) -> f64 {
        let (t, l) = (&self.torque_nm, &self.loss_w);
        let last = t.len() - 1;
        if torque_abs_nm <= t[0] || t.len() == 1 {
            return if torque_abs_nm <= t[0] { l[0] } else { l[last] };
        }
        if torque_abs_nm >= t[last] {
            let slope = (l[last] - l[last - 1]) / (t[last] - t[last - 1]);
            return l[last] + slope.max(0.0) * (torque_abs_nm - t[last]);
        }
        let i = t.partition_point(|&x| x < torque_abs_nm).clamp(1, last);
        let (t0, t1, l0, l1) = (t[i - 1], t[i], l[i - 1], l[i]);
        l0 + (l1 - l0) * (torque_abs_nm - t0) / (t1 - t0)
    }
}

/// Interpolates the SEM losses of a map. A map laid out on speed lines (a datasheet) is
/// interpolated linearly in torque along the two speed lines around ω, then linearly between
/// them, clamped to the first/last speed line outside the map's speed range (bilinear on a
/// grid); below a line's lowest measured torque its lowest point's loss holds, above its
/// highest the last two points' slope (never falling). Scattered maps are triangulated
/// (Delaunay, in speed and torque normalised by their ranges) and interpolated linearly,
/// with the nearest point's value outside the hull. No rule gives 0 W where the map's losses
/// are not 0; [`LossInterpolator::coverage`] says where the map has points.
/// Motoring and generating quadrants are interpolated separately (a map without generating
/// points serves both with |T|).
#[derive(Debug, Clone, PartialEq)]
pub enum LossInterpolator {
    /// Along speed lines.
    SpeedLines {
        /// Motoring, generating.
        quadrants: [Vec<SpeedLine>; 2],
    },
    /// On a Delaunay triangulation.
    Scattered {
        /// Motoring, generating (`None` when the quadrant has too few points).
        quadrants: Box<[Option<Triangulation>; 2]>,
        /// Normalisation (speed [rad/s], |torque| [N·m]).
        scale: (f64, f64),
    },
}

impl LossInterpolator {
    /// Build from a loss map: along speed lines when at least 80 % of the points share their
    /// speed with another point, else by triangulation. `None` when neither works (fewer
    /// than 3 points, or all on one line).
    pub fn new(loss_map: &LossMap) -> Option<Self> {
        let quadrants = [false, true].map(|generating| sorted_quadrant(loss_map, generating));
        let counts = |q: &[(f64, f64, f64)]| {
            let mut counts = Vec::new();
            group_speed_lines(q, |first, _| match counts.last_mut() {
                Some(count) if !first => *count += 1,
                _ => counts.push(1),
            });
            counts
        };
        if crate::coverage::is_speed_line_layout(&counts(&quadrants[0]), &counts(&quadrants[1])) {
            Some(Self::on_speed_lines(quadrants))
        } else {
            Self::triangulated(loss_map, quadrants)
        }
    }

    /// The triangulated interpolator, whatever the layout.
    pub fn scattered(loss_map: &LossMap) -> Option<Self> {
        Self::triangulated(loss_map, [false, true].map(|generating| sorted_quadrant(loss_map, generating)))
    }

    /// The triangulated interpolator of `quadrants`: each quadrant's points (ω, |T|, loss),
    /// sorted by speed, then |T| ([`sorted_quadrant`]), normalised by the map's largest
    /// speed and |torque|.
    fn triangulated(loss_map: &LossMap, quadrants: [Vec<(f64, f64, f64)>; 2]) -> Option<Self> {
        let w_max = loss_map.points.iter().map(|p| p.shaft_speed_radps).fold(0.0, f64::max).max(1e-12);
        let t_max = loss_map.points.iter().map(|p| p.torque_nm.abs()).fold(0.0, f64::max).max(1e-12);
        let build = |points: Vec<(f64, f64, f64)>| {
            let mut pts: Vec<(f64, f64, f64)> =
                points.into_iter().map(|(w, t, l)| (w / w_max, t / t_max, l)).collect();
            // Scaling keeps the order but for a tie it can make: sort again only then.
            let order =
                |a: &(f64, f64, f64), b: &(f64, f64, f64)| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1));
            if !pts.is_sorted_by(|a, b| order(a, b).is_le()) {
                pts.sort_by(order);
            }
            pts.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
            let (xy, v): (Vec<(f64, f64)>, Vec<f64>) = pts.into_iter().map(|(x, y, l)| ((x, y), l)).unzip();
            Triangulation::new(&xy, &v)
        };
        let [motoring, generating] = quadrants;
        let quadrants = Box::new([build(motoring), build(generating)]);
        quadrants[0].as_ref()?;
        Some(Self::Scattered { quadrants, scale: (w_max, t_max) })
    }

    fn on_speed_lines(sorted: [Vec<(f64, f64, f64)>; 2]) -> Self {
        let quadrants = sorted.map(|q| {
            let mut lines: Vec<SpeedLine> = Vec::new();
            group_speed_lines(&q, |first, &(w, t, l)| match lines.last_mut() {
                Some(line) if !first => {
                    line.torque_nm.push(t);
                    line.loss_w.push(l);
                }
                _ => lines.push(SpeedLine { speed_radps: w, torque_nm: vec![t], loss_w: vec![l] }),
            });
            lines
        });
        Self::SpeedLines { quadrants }
    }

    /// The region the map's measured points cover ([`PointCoverage`]): the speed lines'
    /// measured torques, or the hull of the triangulated points, per quadrant.
    pub fn coverage(&self) -> PointCoverage {
        match self {
            Self::SpeedLines { quadrants } => {
                let lines = |q: &[SpeedLine]| -> Vec<[f64; 3]> {
                    q.iter()
                        .map(|l| [l.speed_radps, l.torque_nm[0], l.torque_nm[l.torque_nm.len() - 1]])
                        .collect()
                };
                PointCoverage::SpeedLines { motoring: lines(&quadrants[0]), generating: lines(&quadrants[1]) }
            }
            Self::Scattered { quadrants, scale } => {
                let hull = |q: &Option<Triangulation>| -> Vec<[f64; 2]> {
                    q.as_ref().map_or_else(Vec::new, |tri| {
                        convex_hull(tri.points().iter().map(|&(x, y)| [x * scale.0, y * scale.1]).collect())
                    })
                };
                PointCoverage::Hull { motoring: hull(&quadrants[0]), generating: hull(&quadrants[1]) }
            }
        }
    }

    /// Interpolated loss at (T, ω) [W].
    pub fn loss_w(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        let quadrants = match self {
            Self::SpeedLines { quadrants } => quadrants,
            Self::Scattered { quadrants, scale } => {
                let tri = match (&quadrants[0], &quadrants[1]) {
                    (_, Some(g)) if torque_nm < 0.0 => g,
                    (Some(m), _) => m,
                    (None, Some(g)) => g,
                    (None, None) => return 0.0,
                };
                return tri.value_at((shaft_speed_radps / scale.0, torque_nm.abs() / scale.1));
            }
        };
        let generating = torque_nm < 0.0 && !quadrants[1].is_empty();
        let lines = &quadrants[usize::from(generating)];
        let t = torque_nm.abs();
        let i = lines.partition_point(|l| l.speed_radps < shaft_speed_radps);
        if i == 0 {
            return lines[0].loss_at(t);
        }
        if i == lines.len() {
            return lines[lines.len() - 1].loss_at(t);
        }
        let (a, b) = (&lines[i - 1], &lines[i]);
        let f = (shaft_speed_radps - a.speed_radps) / (b.speed_radps - a.speed_radps);
        a.loss_at(t) * (1.0 - f) + b.loss_at(t) * f
    }
}

/// One quadrant's points (ω, |T|, loss), sorted by speed, then |T|.
fn sorted_quadrant(loss_map: &LossMap, generating: bool) -> Vec<(f64, f64, f64)> {
    let mut pts: Vec<(f64, f64, f64)> = loss_map
        .points
        .iter()
        .filter(|p| (p.torque_nm < 0.0) == generating)
        .map(|p| (p.shaft_speed_radps, p.torque_nm.abs(), p.loss_w))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts
}

/// Walk sorted points as speed lines ([`evld_sim::same_speed_line`] with the line's first
/// speed): `visit(true, p)` at each line's first point, `visit(false, p)` at each further
/// distinct torque (a torque within 1e-12 N·m of the line's last is a repeat, skipped).
fn group_speed_lines(sorted: &[(f64, f64, f64)], mut visit: impl FnMut(bool, &(f64, f64, f64))) {
    let mut current: Option<(f64, f64)> = None;
    for p in sorted {
        match &mut current {
            Some((speed, last)) if evld_sim::same_speed_line(*speed, p.0) => {
                if (*last - p.1).abs() > 1e-12 {
                    *last = p.1;
                    visit(false, p);
                }
            }
            _ => {
                current = Some((p.0, p.1));
                visit(true, p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sem::Quadrants;
    use evld_sim::{EfficiencyMap, MapPoint};

    #[test]
    fn reproduces_a_bilinear_loss_exactly() {
        // loss = 100 + 2·T + 0.5·ω is bilinear: the interpolation is exact inside the map.
        let mut points = Vec::new();
        for w in [100.0, 200.0, 300.0] {
            for t in [10.0, 20.0, 40.0] {
                let loss: f64 = 100.0 + 2.0 * t + 0.5 * w;
                let p = t * w;
                points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: p / (p + loss) });
            }
        }
        let lm = LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Both);
        let i = LossInterpolator::new(&lm).unwrap();
        assert!(matches!(i, LossInterpolator::SpeedLines { .. }));
        for (t, w) in [(15.0, 150.0), (30.0, 250.0), (10.0, 100.0), (40.0, 300.0)] {
            let want = 100.0 + 2.0 * t + 0.5 * w;
            assert!((i.loss_w(t, w) - want).abs() < 1e-9 * want, "({t}, {w}): {} vs {want}", i.loss_w(t, w));
        }
        // The triangulated interpolator reproduces a linear loss too.
        let d = LossInterpolator::scattered(&lm).unwrap();
        for (t, w) in [(15.0, 150.0), (30.0, 250.0), (12.0, 280.0)] {
            let want = 100.0 + 2.0 * t + 0.5 * w;
            assert!((d.loss_w(t, w) - want).abs() < 1e-9 * want, "({t}, {w}): {} vs {want}", d.loss_w(t, w));
        }
    }
}
