//! Delaunay triangulation (Bowyer–Watson) and linear interpolation on it, for maps whose
//! points are scattered rather than laid out on speed lines.

/// A triangulated point set with a value at each vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Triangulation {
    points: Vec<(f64, f64)>,
    values: Vec<f64>,
    triangles: Vec<[usize; 3]>,
}

fn circumcircle_contains(a: (f64, f64), b: (f64, f64), c: (f64, f64), p: (f64, f64)) -> bool {
    // Sign of the in-circle determinant, for counter-clockwise (a, b, c).
    let (ax, ay) = (a.0 - p.0, a.1 - p.1);
    let (bx, by) = (b.0 - p.0, b.1 - p.1);
    let (cx, cy) = (c.0 - p.0, c.1 - p.1);
    let det = (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay)
        + (cx * cx + cy * cy) * (ax * by - bx * ay);
    det > 0.0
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
        // A super-triangle far around the points; its vertices are n, n+1, n+2.
        let (mut lo_x, mut lo_y, mut hi_x, mut hi_y) =
            (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for &(x, y) in &points {
            lo_x = lo_x.min(x);
            lo_y = lo_y.min(y);
            hi_x = hi_x.max(x);
            hi_y = hi_y.max(y);
        }
        let span = (hi_x - lo_x).max(hi_y - lo_y).max(1e-12);
        let (mx, my) = (0.5 * (lo_x + hi_x), 0.5 * (lo_y + hi_y));
        let mut all = points.clone();
        all.push((mx - 20.0 * span, my - span));
        all.push((mx, my + 20.0 * span));
        all.push((mx + 20.0 * span, my - span));
        let mut triangles: Vec<[usize; 3]> = vec![[n, n + 2, n + 1]];
        if orient(all[n], all[n + 2], all[n + 1]) < 0.0 {
            triangles[0] = [n, n + 1, n + 2];
        }
        for (i, &p) in points.iter().enumerate() {
            let (bad, good): (Vec<[usize; 3]>, Vec<[usize; 3]>) = triangles
                .into_iter()
                .partition(|t| circumcircle_contains(all[t[0]], all[t[1]], all[t[2]], p));
            // The cavity's boundary: edges of bad triangles not shared with another bad one.
            let mut edges: Vec<(usize, usize)> = Vec::new();
            for t in &bad {
                for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    if let Some(k) = edges.iter().position(|&(x, y)| (x, y) == (b, a) || (x, y) == (a, b)) {
                        edges.swap_remove(k);
                    } else {
                        edges.push((a, b));
                    }
                }
            }
            triangles = good;
            for (a, b) in edges {
                let t = if orient(all[a], all[b], p) > 0.0 { [a, b, i] } else { [b, a, i] };
                triangles.push(t);
            }
        }
        triangles.retain(|t| t.iter().all(|&v| v < n));
        triangles.retain(|t| orient(all[t[0]], all[t[1]], all[t[2]]).abs() > 1e-14 * span * span);
        if triangles.is_empty() {
            return None;
        }
        Some(Self { points, values, triangles })
    }

    /// Whether `p` lies in one of the triangles (inside the points' hull).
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
}
