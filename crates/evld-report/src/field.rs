//! A scalar field over the torque–speed plane on a regular grid, and the fields the report
//! derives by geometry alone: scattered points (the measured map) interpolated over a
//! Delaunay triangulation.

/// Values on a regular grid: `values[j * speeds_rpm.len() + i]` at (`speeds_rpm[i]`,
/// `torques_nm[j]`); NaN is "no value here". The axes are evenly spaced and increasing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Field {
    /// Speeds [rpm], evenly spaced, increasing.
    pub speeds_rpm: Vec<f64>,
    /// Torques [N·m], evenly spaced, increasing.
    pub torques_nm: Vec<f64>,
    /// Values, torque-major (a row per torque); NaN where there is none.
    pub values: Vec<f64>,
    /// Where the values are known, as closed polygons (speed [rpm], torque [N·m]): the
    /// hull of each quadrant's points for a triangulated map; empty means everywhere.
    pub outlines: Vec<Vec<(f64, f64)>>,
}

impl Field {
    /// Whether the field has a grid of at least 2 × 2 with one value for each point.
    pub fn is_drawable(&self) -> bool {
        self.speeds_rpm.len() >= 2
            && self.torques_nm.len() >= 2
            && self.values.len() == self.speeds_rpm.len() * self.torques_nm.len()
    }

    /// The value at grid point (`i`, `j`).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[j * self.speeds_rpm.len() + i]
    }

    /// The same grid with `value` at each point.
    fn with_values(&self, value: impl Fn(usize, usize) -> f64) -> Self {
        let nx = self.speeds_rpm.len();
        let values = (0..self.values.len()).map(|k| value(k % nx, k / nx)).collect();
        Self {
            speeds_rpm: self.speeds_rpm.clone(),
            torques_nm: self.torques_nm.clone(),
            values,
            outlines: Vec::new(),
        }
    }

    /// The field with each point that has no value given the mean of its neighbours',
    /// growing out from the data until the grid is full — for marching squares only, so that
    /// bands run smoothly to the data's outline, where drawing clips them.
    pub(crate) fn extended(&self) -> Vec<f64> {
        let (nx, ny) = (self.speeds_rpm.len(), self.torques_nm.len());
        let mut values = self.values.clone();
        let mut known: Vec<bool> = values.iter().map(|v| v.is_finite()).collect();
        if known.iter().all(|&k| k) || !known.iter().any(|&k| k) {
            return values;
        }
        let neighbours = move |k: usize| {
            let (i, j) = (k % nx, k / nx);
            [
                (i > 0).then(|| k - 1),
                (i + 1 < nx).then(|| k + 1),
                (j > 0).then(|| k - nx),
                (j + 1 < ny).then(|| k + nx),
            ]
            .into_iter()
            .flatten()
        };
        // Layer by layer: the points next to the known ones take the mean of their known
        // neighbours, then count as known.
        let mut frontier: Vec<usize> =
            (0..values.len()).filter(|&k| !known[k] && neighbours(k).any(|n| known[n])).collect();
        while !frontier.is_empty() {
            let layer: Vec<(usize, f64)> = frontier
                .iter()
                .map(|&k| {
                    let (sum, count) = neighbours(k)
                        .filter(|&n| known[n])
                        .fold((0.0, 0.0), |(s, c), n| (s + values[n], c + 1.0));
                    (k, sum / count)
                })
                .collect();
            for &(k, v) in &layer {
                values[k] = v;
                known[k] = true;
            }
            let mut next: Vec<usize> =
                layer.iter().flat_map(|&(k, _)| neighbours(k)).filter(|&n| !known[n]).collect();
            next.sort_unstable();
            next.dedup();
            frontier = next;
        }
        values
    }

    /// Scattered points `(speed [rpm], torque [N·m], value)` interpolated linearly on this
    /// field's grid over a Delaunay triangulation of each quadrant's points (the plane scaled
    /// to the points' extent first, so that rpm and N·m weigh alike). Grid points outside the
    /// points' hull, and at zero torque, have no value.
    #[must_use]
    pub fn triangulated(&self, points: &[(f64, f64, f64)]) -> Self {
        let mut out = self.with_values(|_, _| f64::NAN);
        out.outlines.clear();
        for motoring in [true, false] {
            let quadrant: Vec<(f64, f64, f64)> = points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite())
                .filter(|p| if motoring { p.1 > 0.0 } else { p.1 < 0.0 })
                .collect();
            if let Some(hull) = interpolate_quadrant(&quadrant, &mut out) {
                out.outlines.push(hull);
            }
        }
        out
    }
}

/// Linear interpolation of `points` over their Delaunay triangles onto `field`'s grid points
/// of the same torque sign; returns the points' hull.
fn interpolate_quadrant(points: &[(f64, f64, f64)], field: &mut Field) -> Option<Vec<(f64, f64)>> {
    if points.len() < 3 {
        return None;
    }
    let x_scale = points.iter().map(|p| p.0.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let y_scale = points.iter().map(|p| p.1.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let scaled: Vec<delaunator::Point> =
        points.iter().map(|p| delaunator::Point { x: p.0 / x_scale, y: p.1 / y_scale }).collect();
    let triangulation = delaunator::triangulate(&scaled);
    let nx = field.speeds_rpm.len();
    let (x0, dx) = (field.speeds_rpm[0], field.speeds_rpm[1] - field.speeds_rpm[0]);
    let (y0, dy) = (field.torques_nm[0], field.torques_nm[1] - field.torques_nm[0]);
    let positive = points[0].1 > 0.0;
    for t in triangulation.triangles.chunks_exact(3) {
        let [a, b, c] = [points[t[0]], points[t[1]], points[t[2]]];
        let det = (b.1 - c.1) * (a.0 - c.0) + (c.0 - b.0) * (a.1 - c.1);
        if det.abs() <= f64::EPSILON * (x_scale * y_scale) {
            continue; // a sliver: its neighbours cover the same place
        }
        let index_range = |lo: f64, hi: f64, origin: f64, step: f64, n: usize| {
            let first = ((lo - origin) / step).ceil().max(0.0) as usize;
            let last = (((hi - origin) / step).floor().max(-1.0) + 1.0) as usize;
            first..last.min(n)
        };
        let xs = index_range(a.0.min(b.0).min(c.0), a.0.max(b.0).max(c.0), x0, dx, nx);
        let ys = index_range(a.1.min(b.1).min(c.1), a.1.max(b.1).max(c.1), y0, dy, field.torques_nm.len());
        for j in ys {
            let y = field.torques_nm[j];
            let same_quadrant = if positive { y > 0.0 } else { y < 0.0 };
            if !same_quadrant {
                continue;
            }
            for i in xs.clone() {
                let x = field.speeds_rpm[i];
                let wa = ((b.1 - c.1) * (x - c.0) + (c.0 - b.0) * (y - c.1)) / det;
                let wb = ((c.1 - a.1) * (x - c.0) + (a.0 - c.0) * (y - c.1)) / det;
                let wc = 1.0 - wa - wb;
                let tolerance = -1e-12;
                if wa >= tolerance && wb >= tolerance && wc >= tolerance {
                    field.values[j * nx + i] = wa * a.2 + wb * b.2 + wc * c.2;
                }
            }
        }
    }
    (triangulation.hull.len() >= 3)
        .then(|| triangulation.hull.iter().map(|&k| (points[k].0, points[k].1)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Field {
        Field {
            speeds_rpm: (0..=10).map(|i| f64::from(i) * 100.0).collect(),
            torques_nm: (-5..=5).map(|j| f64::from(j) * 10.0).collect(),
            values: vec![0.0; 121],
            outlines: Vec::new(),
        }
    }

    #[test]
    fn a_plane_is_interpolated_exactly_inside_each_quadrants_hull() {
        let plane = |n: f64, t: f64| 3.0 + 0.01 * n - 0.2 * t;
        let mut pts = Vec::new();
        for n in [0.0, 500.0, 1000.0] {
            for t in [-50.0, -10.0, 10.0, 50.0] {
                pts.push((n, t, plane(n, t)));
            }
        }
        let field = grid().triangulated(&pts);
        for j in 0..11 {
            for i in 0..11 {
                let (n, t) = (field.speeds_rpm[i], field.torques_nm[j]);
                let v = field.at(i, j);
                if t.abs() >= 10.0 {
                    assert!((v - plane(n, t)).abs() < 1e-9, "({n}, {t}): {v}");
                } else {
                    assert!(v.is_nan(), "no value between the quadrants: ({n}, {t}) = {v}");
                }
            }
        }
    }

    #[test]
    fn points_outside_the_hull_have_no_value() {
        let pts = [(0.0, 10.0, 1.0), (500.0, 10.0, 1.0), (0.0, 30.0, 1.0)];
        let field = grid().triangulated(&pts);
        // (1000, 50) lies outside the triangle.
        assert!(field.at(10, 10).is_nan());
        assert!((field.at(0, 6) - 1.0).abs() < 1e-12);
        assert_eq!(field.outlines.len(), 1);
        assert_eq!(field.outlines[0].len(), 3);
        let full = field.extended();
        assert!(full.iter().all(|v| (v - 1.0).abs() < 1e-12), "grown from the data: {full:?}");
    }
}
