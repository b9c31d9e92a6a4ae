//! Delaunay triangulation (the `delaunator` crate, as the report's maps use) and linear
//! interpolation on it, for maps whose points are scattered rather than laid out on speed lines.

/// A triangulated point set with a value at each vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Triangulation {
    points: Vec<(f64, f64)>,
    values: Vec<f64>,
    triangles: Vec<[usize; 3]>,
}

fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

impl Triangulation {
    /// Triangulate `points` (distinct, in a unit-ish box) carrying `values`. `None` when they
    /// are fewer than 3 or all collinear.
    pub fn new(points: Vec<(f64, f64)>, values: Vec<f64>) -> Option<Self> {
        let n = points.len();
        if n < 3 {
            return None;
        }
        let vertices: Vec<delaunator::Point> =
            points.iter().map(|&(x, y)| delaunator::Point { x, y }).collect();
        let mut triangles: Vec<[usize; 3]> = delaunator::triangulate(&vertices)
            .triangles
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        // Slivers (three nearly collinear points) carry no area to interpolate over.
        let (lo, hi) = points.iter().fold(
            ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY)),
            |(lo, hi), &(x, y)| ((lo.0.min(x), lo.1.min(y)), (hi.0.max(x), hi.1.max(y))),
        );
        let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-12);
        let all = &points;
        triangles.retain(|t| orient(all[t[0]], all[t[1]], all[t[2]]).abs() > 1e-14 * span * span);
        if triangles.is_empty() {
            return None;
        }
        Some(Self { points, values, triangles })
    }

    /// The vertices.
    pub(crate) fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// Whether `p` lies in one of the triangles (inside the points' hull).
    #[cfg(test)]
    pub fn contains(&self, p: (f64, f64)) -> bool {
        self.triangles.iter().any(|t| {
            let (a, b, c) = (self.points[t[0]], self.points[t[1]], self.points[t[2]]);
            let area = orient(a, b, c);
            let wa = orient(b, c, p) / area;
            let wb = orient(c, a, p) / area;
            wa >= -1e-12 && wb >= -1e-12 && 1.0 - wa - wb >= -1e-12
        })
    }

    /// Linear interpolation inside the triangle holding `p`; outside the convex hull, the
    /// nearest vertex's value.
    pub fn value_at(&self, p: (f64, f64)) -> f64 {
        for t in &self.triangles {
            let (a, b, c) = (self.points[t[0]], self.points[t[1]], self.points[t[2]]);
            let area = orient(a, b, c);
            let wa = orient(b, c, p) / area;
            let wb = orient(c, a, p) / area;
            let wc = 1.0 - wa - wb;
            if wa >= -1e-12 && wb >= -1e-12 && wc >= -1e-12 {
                return wa * self.values[t[0]] + wb * self.values[t[1]] + wc * self.values[t[2]];
            }
        }
        let nearest = self
            .points
            .iter()
            .enumerate()
            .min_by(|x, y| {
                let dx = (x.1.0 - p.0).powi(2) + (x.1.1 - p.1).powi(2);
                let dy = (y.1.0 - p.0).powi(2) + (y.1.1 - p.1).powi(2);
                dx.total_cmp(&dy)
            })
            .map_or(0, |(i, _)| i);
        self.values[nearest]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_functions_are_reproduced_inside_the_hull() {
        // Scattered points of f(x, y) = 2 + 3x − y.
        let mut state = 7_u64;
        let mut next = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let points: Vec<(f64, f64)> = (0..200).map(|_| (next(), next())).collect();
        let values = points.iter().map(|&(x, y)| 2.0 + 3.0 * x - y).collect();
        let t = Triangulation::new(points, values).unwrap();
        for p in [(0.5, 0.5), (0.3, 0.7), (0.8, 0.2)] {
            assert!((t.value_at(p) - (2.0 + 3.0 * p.0 - p.1)).abs() < 1e-9, "{p:?}");
        }
        assert!(Triangulation::new(vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)], vec![1.0; 3]).is_none());
    }

    /// A lattice (every four neighbours on one circle, the degenerate case for Delaunay):
    /// covered without holes, linear values reproduced, nothing outside the hull contained.
    #[test]
    fn a_lattice_is_covered_and_interpolated() {
        let points: Vec<(f64, f64)> =
            (0..10).flat_map(|i| (0..10).map(move |j| (f64::from(i), f64::from(j)))).collect();
        let values = points.iter().map(|&(x, y)| 1.0 - 0.5 * x + 2.0 * y).collect();
        let t = Triangulation::new(points, values).unwrap();
        for k in 0..=90 {
            let p = (0.1 * f64::from(k), 9.0 - 0.1 * f64::from(k));
            assert!(t.contains(p), "{p:?}");
            assert!((t.value_at(p) - (1.0 - 0.5 * p.0 + 2.0 * p.1)).abs() < 1e-9, "{p:?}");
        }
        assert!(!t.contains((9.5, 4.0)) && !t.contains((-0.1, 0.0)));
    }
}
