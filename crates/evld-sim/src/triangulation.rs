//! Delaunay triangulation (the `delaunator` crate) of scattered points carrying values, and
//! linear interpolation on it: the one triangulation the loss interpolator and the report's
//! maps share. A query costs a few triangles, not a scan of all of them: the triangles are
//! bucketed on a grid sized to their own spread, and the nearest vertex (the value outside
//! the hull) is found in a k-d tree.

/// A triangulated point set with a value at each vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Triangulation {
    points: Vec<(f64, f64)>,
    values: Vec<f64>,
    /// Each vertex's index among the points given to [`Triangulation::new`].
    source: Vec<u32>,
    triangles: Vec<[u32; 3]>,
    buckets: Buckets,
    /// The vertices' indices as an implicit k-d tree (median split, x first).
    tree: Vec<u32>,
}

/// Twice the signed area of (a, b, c): > 0 counter-clockwise.
fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// How far outside a triangle, in barycentric weight, a point still counts as inside it.
const BARYCENTRIC_TOLERANCE: f64 = 1e-12;

impl Triangulation {
    /// Triangulate `points` (distinct, in a unit-ish box: normalise them first) carrying
    /// `values`. `None` when they are fewer than 3, all collinear, or too many for `u32` triangle numbers (2³¹).
    pub fn new(points: &[(f64, f64)], values: &[f64]) -> Option<Self> {
        let n = points.len();
        if n < 3 || n != values.len() || u32::try_from(2 * n).is_err() {
            return None;
        }
        let (lo, hi) = bounds(points.iter().copied());
        // Along a Hilbert curve, neighbours in the plane are neighbours in memory: the
        // triangulation and every lookup then touch memory in order (1.7× faster on a million
        // scattered points).
        let order = hilbert_order(points, lo, hi);
        let points: Vec<(f64, f64)> = order.iter().map(|&k| points[k as usize]).collect();
        let values: Vec<f64> = order.iter().map(|&k| values[k as usize]).collect();
        let source = order;
        let vertices: Vec<delaunator::Point> =
            points.iter().map(|&(x, y)| delaunator::Point { x, y }).collect();
        let delaunay = delaunator::triangulate(&vertices);
        drop(vertices);
        let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-12);
        let index = |k: usize| u32::try_from(k).unwrap_or(u32::MAX);
        // Slivers (three nearly collinear points) carry no area to interpolate over.
        let triangles: Vec<[u32; 3]> = delaunay
            .triangles
            .chunks_exact(3)
            .filter(|t| orient(points[t[0]], points[t[1]], points[t[2]]).abs() > 1e-14 * span * span)
            .map(|t| [index(t[0]), index(t[1]), index(t[2])])
            .collect();
        if triangles.is_empty() {
            return None;
        }
        drop(delaunay);
        let buckets = Buckets::of_triangles(&points, &triangles, lo, hi);
        let mut tree: Vec<u32> = (0..index(n)).collect();
        build_tree(&points, &mut tree, 0);
        Some(Self { points, values, source, triangles, buckets, tree })
    }

    /// The vertices.
    #[must_use]
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// Linear interpolation inside the triangle holding `p` (the first found where two share
    /// an edge: the same value but for rounding); `None` outside every triangle (beyond the
    /// hull, or a NaN).
    #[must_use]
    pub fn interpolate(&self, p: (f64, f64)) -> Option<f64> {
        let (t, w) = self.locate(p)?;
        Some(w[0] * self.values[t[0]] + w[1] * self.values[t[1]] + w[2] * self.values[t[2]])
    }

    /// The triangle holding `p` as [`Triangulation::interpolate`] finds it: its vertices, as
    /// indices into the points given to [`Triangulation::new`], and their barycentric weights
    /// (summing to 1). One triangulation then interpolates any number of value sets over the
    /// same points: Σ wᵢ·vᵢ is what `interpolate` gives for the values it was built with.
    #[must_use]
    pub fn barycentric(&self, p: (f64, f64)) -> Option<([usize; 3], [f64; 3])> {
        let (t, w) = self.locate(p)?;
        Some((t.map(|v| self.source[v] as usize), w))
    }

    /// The first triangle of `p`'s bucket holding it: its vertices (own order) and weights.
    fn locate(&self, p: (f64, f64)) -> Option<([usize; 3], [f64; 3])> {
        let (i, j) = self.buckets.cell(p);
        self.buckets.items(i, j).iter().find_map(|&k| {
            let t = self.triangles[k as usize].map(|v| v as usize);
            let (a, b, c) = (self.points[t[0]], self.points[t[1]], self.points[t[2]]);
            let area = orient(a, b, c);
            let wa = orient(b, c, p) / area;
            let wb = orient(c, a, p) / area;
            let wc = 1.0 - wa - wb;
            (wa >= -BARYCENTRIC_TOLERANCE && wb >= -BARYCENTRIC_TOLERANCE && wc >= -BARYCENTRIC_TOLERANCE)
                .then_some((t, [wa, wb, wc]))
        })
    }

    /// Whether `p` lies in one of the triangles (inside the points' hull).
    #[must_use]
    pub fn contains(&self, p: (f64, f64)) -> bool {
        self.interpolate(p).is_some()
    }

    /// [`Triangulation::interpolate`] inside the hull; outside it, the nearest vertex's value.
    #[must_use]
    pub fn value_at(&self, p: (f64, f64)) -> f64 {
        self.interpolate(p).unwrap_or_else(|| self.values[self.nearest_vertex(p)])
    }

    /// The vertex nearest `p` (squared distance, ties to the lower index).
    fn nearest_vertex(&self, p: (f64, f64)) -> usize {
        let distance = |k: u32| {
            let q = self.points[k as usize];
            (q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)
        };
        let mut best = (f64::INFINITY, u32::MAX);
        // (range of `tree`, depth) still to search, nearer side first.
        let mut stack = vec![(0, self.tree.len(), 0_u32)];
        while let Some((start, end, depth)) = stack.pop() {
            if start >= end {
                continue;
            }
            let mid = start + (end - start) / 2;
            let k = self.tree[mid];
            let d = distance(k);
            if d < best.0 || (d.total_cmp(&best.0).is_eq() && k < best.1) || best.1 == u32::MAX {
                best = (d, k);
            }
            let q = self.points[k as usize];
            let along = if depth.is_multiple_of(2) { p.0 - q.0 } else { p.1 - q.1 };
            let (near, far) =
                if along < 0.0 { ((start, mid), (mid + 1, end)) } else { ((mid + 1, end), (start, mid)) };
            // Ties need the far side too (an equally near vertex of lower index).
            if along * along <= best.0 || along.is_nan() {
                stack.push((far.0, far.1, depth + 1));
            }
            stack.push((near.0, near.1, depth + 1));
        }
        best.1 as usize
    }
}

/// A box: its lowest (x, y) and its highest.
type BoundingBox = ((f64, f64), (f64, f64));

/// The box around `points`.
fn bounds(points: impl Iterator<Item = (f64, f64)>) -> BoundingBox {
    points
        .fold(((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY)), |(lo, hi), (x, y)| {
            ((lo.0.min(x), lo.1.min(y)), (hi.0.max(x), hi.1.max(y)))
        })
}

/// The points' indices in the order of a Hilbert curve over their box (2¹⁶ cells a side).
fn hilbert_order(points: &[(f64, f64)], lo: (f64, f64), hi: (f64, f64)) -> Vec<u32> {
    const SIDE: f64 = 65_535.0;
    let scale = (SIDE / (hi.0 - lo.0).max(1e-300), SIDE / (hi.1 - lo.1).max(1e-300));
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(k, &(x, y))| {
            let cell = |v: f64, lo: f64, scale: f64| ((v - lo) * scale).clamp(0.0, SIDE) as u32;
            (
                hilbert_index(cell(x, lo.0, scale.0), cell(y, lo.1, scale.1)),
                u32::try_from(k).unwrap_or(u32::MAX),
            )
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, k)| k).collect()
}

/// The distance along the Hilbert curve of the cell (x, y) of a 2¹⁶ × 2¹⁶ grid.
fn hilbert_index(mut x: u32, mut y: u32) -> u64 {
    const SIDE: u32 = 1 << 16;
    let mut d = 0_u64;
    let mut s = SIDE / 2;
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d += u64::from(s) * u64::from(s) * u64::from((3 * rx) ^ ry);
        if ry == 0 {
            if rx == 1 {
                x = SIDE - 1 - x;
                y = SIDE - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

/// Order `tree` (vertex indices) as an implicit k-d tree: the median by x (even depth) or y
/// at the middle, the smaller half before it, recursively.
fn build_tree(points: &[(f64, f64)], tree: &mut [u32], depth: u32) {
    if tree.len() <= 1 {
        return;
    }
    let mid = tree.len() / 2;
    let key = |k: &u32| {
        let q = points[*k as usize];
        if depth.is_multiple_of(2) { q.0 } else { q.1 }
    };
    tree.select_nth_unstable_by(mid, |a, b| key(a).total_cmp(&key(b)));
    let (left, right) = tree.split_at_mut(mid);
    build_tree(points, left, depth + 1);
    build_tree(points, &mut right[1..], depth + 1);
}

/// Triangles bucketed by the grid cells their (slightly widened) boxes cover, each cell's
/// list in increasing triangle order.
#[derive(Debug, Clone, PartialEq)]
struct Buckets {
    lo: (f64, f64),
    cells_per_unit: (f64, f64),
    nx: usize,
    ny: usize,
    /// Cell (i, j)'s triangles are `items[start[j·nx + i]..start[j·nx + i + 1]]`.
    start: Vec<usize>,
    items: Vec<u32>,
}

impl Buckets {
    /// Cells about the median triangle's box in each direction (a map's triangles can be long
    /// and thin, all one way; the median of up to 4096 of them), at most about two per
    /// triangle, coarser while the lists would hold more than 16 entries a triangle.
    fn of_triangles(points: &[(f64, f64)], triangles: &[[u32; 3]], lo: (f64, f64), hi: (f64, f64)) -> Self {
        let boxed = |t: &[u32; 3]| {
            let (a, b) = bounds(t.iter().map(|&k| points[k as usize]));
            // Widened by the barycentric tolerance's reach (and then some).
            let pad = 1e-9 * ((b.0 - a.0) + (b.1 - a.1)) + 1e-300;
            ((a.0 - pad, a.1 - pad), (b.0 + pad, b.1 + pad))
        };
        let stride = triangles.len().div_ceil(4096).max(1);
        let sample: Vec<BoundingBox> = triangles.iter().step_by(stride).map(boxed).collect();
        let median = |extent: fn(&BoundingBox) -> f64| {
            let mut e: Vec<f64> = sample.iter().map(extent).collect();
            let mid = e.len() / 2;
            *e.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let (width, height) = ((hi.0 - lo.0).max(1e-300), (hi.1 - lo.1).max(1e-300));
        let along = |span: f64, cell: f64| (span / cell.max(span * 1e-6)).clamp(1.0, 1e6);
        let (mut fx, mut fy) =
            (along(width, median(|b| b.1.0 - b.0.0)), along(height, median(|b| b.1.1 - b.0.1)));
        let most = 2.0 * triangles.len() as f64 + 1.0;
        if fx * fy > most {
            let shrink = (most / (fx * fy)).sqrt();
            (fx, fy) = ((fx * shrink).max(1.0), (fy * shrink).max(1.0));
        }
        loop {
            let mut grid = Self::with_cells(lo, (width, height), (fx.ceil() as usize, fy.ceil() as usize));
            let mut count = vec![0_usize; grid.nx * grid.ny + 1];
            let mut entries = 0;
            for t in triangles {
                let (a, b) = boxed(t);
                let ((i0, j0), (i1, j1)) = (grid.cell(a), grid.cell(b));
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        count[j * grid.nx + i + 1] += 1;
                    }
                }
                entries += (i1 - i0 + 1) * (j1 - j0 + 1);
            }
            if entries <= 16 * triangles.len() || (grid.nx == 1 && grid.ny == 1) {
                for c in 1..count.len() {
                    count[c] += count[c - 1];
                }
                let mut items = vec![0_u32; entries];
                let mut next = count.clone();
                for (k, t) in triangles.iter().enumerate() {
                    let (a, b) = boxed(t);
                    let ((i0, j0), (i1, j1)) = (grid.cell(a), grid.cell(b));
                    for j in j0..=j1 {
                        for i in i0..=i1 {
                            let cell = j * grid.nx + i;
                            items[next[cell]] = u32::try_from(k).unwrap_or(u32::MAX);
                            next[cell] += 1;
                        }
                    }
                }
                grid.start = count;
                grid.items = items;
                return grid;
            }
            (fx, fy) = ((fx / 2.0).max(1.0), (fy / 2.0).max(1.0));
        }
    }

    fn with_cells(lo: (f64, f64), size: (f64, f64), (nx, ny): (usize, usize)) -> Self {
        let cells_per_unit = (nx as f64 / size.0, ny as f64 / size.1);
        Self { lo, cells_per_unit, nx, ny, start: Vec::new(), items: Vec::new() }
    }

    /// The cell holding `p`, clamped to the grid (a NaN to the first cell).
    fn cell(&self, p: (f64, f64)) -> (usize, usize) {
        let i = (((p.0 - self.lo.0) * self.cells_per_unit.0).max(0.0) as usize).min(self.nx - 1);
        let j = (((p.1 - self.lo.1) * self.cells_per_unit.1).max(0.0) as usize).min(self.ny - 1);
        (i, j)
    }

    fn items(&self, i: usize, j: usize) -> &[u32] {
        let c = j * self.nx + i;
        &self.items[self.start[c]..self.start[c + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The lowest-numbered triangle holding p, and the nearest vertex, by scanning them all.
    fn scanned(t: &Triangulation, p: (f64, f64)) -> f64 {
        for tri in &t.triangles {
            let [a, b, c] = tri.map(|v| t.points[v as usize]);
            let area = orient(a, b, c);
            let (wa, wb) = (orient(b, c, p) / area, orient(c, a, p) / area);
            if wa >= -1e-12 && wb >= -1e-12 && 1.0 - wa - wb >= -1e-12 {
                let [va, vb, vc] = tri.map(|v| t.values[v as usize]);
                return wa * va + wb * vb + (1.0 - wa - wb) * vc;
            }
        }
        let d = |q: &(f64, f64)| (q.0 - p.0).powi(2) + (q.1 - p.1).powi(2);
        let nearest = t.points.iter().enumerate().min_by(|x, y| d(x.1).total_cmp(&d(y.1))).map_or(0, |x| x.0);
        t.values[nearest]
    }

    #[test]
    fn linear_functions_are_reproduced_inside_the_hull() {
        // Scattered points of f(x, y) = 2 + 3x − y.
        let mut next = uniform(7);
        let points: Vec<(f64, f64)> = (0..200).map(|_| (next(), next())).collect();
        let values: Vec<f64> = points.iter().map(|&(x, y)| 2.0 + 3.0 * x - y).collect();
        let t = Triangulation::new(&points, &values).unwrap();
        for p in [(0.5, 0.5), (0.3, 0.7), (0.8, 0.2)] {
            assert!((t.value_at(p) - (2.0 + 3.0 * p.0 - p.1)).abs() < 1e-9, "{p:?}");
        }
        assert!(Triangulation::new(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)], &[1.0; 3]).is_none());
    }

    /// A lattice (every four neighbours on one circle, the degenerate case for Delaunay):
    /// covered without holes, linear values reproduced, nothing outside the hull contained.
    #[test]
    fn a_lattice_is_covered_and_interpolated() {
        let points: Vec<(f64, f64)> =
            (0..10).flat_map(|i| (0..10).map(move |j| (f64::from(i), f64::from(j)))).collect();
        let values: Vec<f64> = points.iter().map(|&(x, y)| 1.0 - 0.5 * x + 2.0 * y).collect();
        let t = Triangulation::new(&points, &values).unwrap();
        for k in 0..=90 {
            let p = (0.1 * f64::from(k), 9.0 - 0.1 * f64::from(k));
            assert!(t.contains(p), "{p:?}");
            assert!((t.value_at(p) - (1.0 - 0.5 * p.0 + 2.0 * p.1)).abs() < 1e-9, "{p:?}");
        }
        assert!(!t.contains((9.5, 4.0)) && !t.contains((-0.1, 0.0)));
    }

    /// The index finds what a scan of every triangle finds, bit for bit, inside and outside
    /// the hull, on random points, a lattice, points on two lines (long, thin triangles all
    /// one way) and a cluster with a few far points.
    #[test]
    fn the_index_answers_as_a_scan_of_every_triangle() {
        let mut next = uniform(11);
        let layouts: Vec<Vec<(f64, f64)>> = vec![
            (0..500).map(|_| (next(), next())).collect(),
            (0..30).flat_map(|i| (0..30).map(move |j| (f64::from(i) / 29.0, f64::from(j) / 29.0))).collect(),
            (0..400).map(|k| (if k % 2 == 0 { 0.1 } else { 0.9 }, next())).collect(),
            (0..300)
                .map(|_| (0.5 + 0.001 * next(), 0.5 + 0.001 * next()))
                .chain([(0.0, 0.0), (1.0, 0.2), (0.3, 1.0)])
                .collect(),
        ];
        for (n, points) in layouts.into_iter().enumerate() {
            let values: Vec<f64> = points.iter().map(|&(x, y)| (7.0 * x).sin() + y * y).collect();
            let t = Triangulation::new(&points, &values).unwrap();
            for _ in 0..3000 {
                let p = (1.4 * next() - 0.2, 1.4 * next() - 0.2);
                assert_eq!(t.value_at(p).to_bits(), scanned(&t, p).to_bits(), "layout {n} at {p:?}");
            }
            for &v in &t.points {
                assert_eq!(t.value_at(v).to_bits(), scanned(&t, v).to_bits(), "layout {n} at vertex {v:?}");
            }
            assert!(t.interpolate((f64::NAN, 0.5)).is_none());
        }
    }

    /// Another value set over the same points, through the weights: what a triangulation
    /// built with those values gives, bit for bit; and the indices are the caller's.
    #[test]
    fn barycentric_weights_carry_any_values_over_the_same_triangles() {
        let mut next = uniform(5);
        let points: Vec<(f64, f64)> = (0..400).map(|_| (next(), next())).collect();
        let first: Vec<f64> = points.iter().map(|&(x, y)| x - y).collect();
        let second: Vec<f64> = points.iter().map(|&(x, y)| (5.0 * x).cos() * y).collect();
        let t = Triangulation::new(&points, &first).unwrap();
        let own = Triangulation::new(&points, &second).unwrap();
        for _ in 0..2000 {
            let p = (1.2 * next() - 0.1, 1.2 * next() - 0.1);
            let through = t
                .barycentric(p)
                .map(|(v, w)| w[0] * second[v[0]] + w[1] * second[v[1]] + w[2] * second[v[2]]);
            assert_eq!(through.map(f64::to_bits), own.interpolate(p).map(f64::to_bits), "at {p:?}");
        }
        for (k, &p) in points.iter().enumerate() {
            let (v, w) = t.barycentric(p).unwrap();
            let at_vertex = v.iter().zip(w).find(|(_, w)| (*w - 1.0).abs() < 1e-12).map(|(v, _)| *v);
            assert_eq!(at_vertex, Some(k), "the vertex given as point {k} is its own index");
        }
    }
}
