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
    /// Where the values are known, one region per quadrant for a triangulated map ([`Outline`]);
    /// empty means everywhere.
    pub outlines: Vec<Outline>,
}

/// A region of the torque–speed plane bounded above and below by chains running left to
/// right (speed [rpm], torque [N·m]): where a map's points cover the plane. For a map measured
/// on speed lines the chains join each line's highest and lowest torque (nothing between two
/// lines is taken beyond what both measured); for scattered points (a digitized map's
/// contours, a logger's samples) they are the points' hull.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Outline {
    /// The upper boundary, left to right.
    pub upper: Vec<(f64, f64)>,
    /// The lower boundary, left to right.
    pub lower: Vec<(f64, f64)>,
}

impl Outline {
    /// The torque of `chain` at `speed_rpm` (linear between its points; where the chain
    /// steps at that speed, its highest point for the upper chain, `upper`, else its lowest),
    /// `None` beyond its ends.
    fn at(chain: &[(f64, f64)], speed_rpm: f64, upper: bool) -> Option<f64> {
        let (first, last) = (chain.first()?, chain.last()?);
        if speed_rpm < first.0 || speed_rpm > last.0 {
            return None;
        }
        let i = chain.partition_point(|p| p.0 < speed_rpm);
        // The chain's points at this very speed (`partition_point` found the first: none
        // below it, so not above is equal).
        let at_speed = chain[i..].iter().take_while(|p| p.0 <= speed_rpm).map(|p| p.1);
        let extreme = if upper {
            at_speed.fold(f64::NEG_INFINITY, f64::max)
        } else {
            at_speed.fold(f64::INFINITY, f64::min)
        };
        if extreme.is_finite() {
            return Some(extreme);
        }
        let (a, b) = (chain[i - 1], chain[i]);
        let f = if b.0 > a.0 { (speed_rpm - a.0) / (b.0 - a.0) } else { 1.0 };
        Some(a.1 + f * (b.1 - a.1))
    }

    /// Whether (`speed_rpm`, `torque_nm`) lies in the region (its boundary included, to
    /// 1e-9 of the region's torque span).
    pub fn contains(&self, speed_rpm: f64, torque_nm: f64) -> bool {
        let (Some(hi), Some(lo)) =
            (Self::at(&self.upper, speed_rpm, true), Self::at(&self.lower, speed_rpm, false))
        else {
            return false;
        };
        let slack = 1e-9 * (hi - lo).abs().max(hi.abs()).max(f64::MIN_POSITIVE);
        torque_nm <= hi + slack && torque_nm >= lo - slack
    }

    /// Every point of both chains.
    pub fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.upper.iter().chain(&self.lower)
    }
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

    /// Scattered points (`points[k]`: speed [rpm], torque [N·m]) with several value sets
    /// (`values[s][k]` at `points[k]`) interpolated linearly on this field's grid, one field
    /// each, over a Delaunay triangulation of each quadrant's points (the plane scaled to the
    /// points' extent first, so that rpm and N·m weigh alike), within `coverage`: the region
    /// each quadrant's points cover as the library states it (a speed-line map's lines, the
    /// points' hull: `evld_fit`'s `PointCoverage`), each outline lying in one quadrant. Grid
    /// points outside it, at zero torque, or in a quadrant without an outline have no value.
    /// The sets whose values are finite at the same points share one triangulation per
    /// quadrant (a million points triangulate in about a second), and each field is what its
    /// own triangulation would give, bit for bit.
    #[must_use]
    pub fn triangulated_each(
        &self,
        points: &[(f64, f64)],
        values: &[&[f64]],
        coverage: &[Outline],
    ) -> Vec<Self> {
        let blank = || Self { outlines: Vec::new(), ..self.with_values(|_, _| f64::NAN) };
        let mut out: Vec<Self> = values.iter().map(|_| blank()).collect();
        for motoring in [true, false] {
            let in_quadrant =
                |o: &&Outline| o.points().all(|p| if motoring { p.1 >= 0.0 } else { p.1 <= 0.0 });
            let Some(outline) = coverage.iter().filter(|o| !o.upper.is_empty()).find(in_quadrant) else {
                continue;
            };
            // (the points a set takes in this quadrant, the sets that take exactly those).
            let mut groups: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
            for (set, v) in values.iter().enumerate() {
                let taken: Vec<usize> = (0..points.len().min(v.len()))
                    .filter(|&k| {
                        let (x, y) = points[k];
                        x.is_finite()
                            && y.is_finite()
                            && v[k].is_finite()
                            && if motoring { y > 0.0 } else { y < 0.0 }
                    })
                    .collect();
                match groups.iter_mut().find(|g| g.0 == taken) {
                    Some(group) => group.1.push(set),
                    None => groups.push((taken, vec![set])),
                }
            }
            for (taken, sets) in groups {
                if !taken.is_empty() && interpolate_quadrant(points, &taken, values, &sets, &mut out, outline)
                {
                    for &set in &sets {
                        out[set].outlines.push(outline.clone());
                    }
                }
            }
        }
        out
    }
}

/// Linear interpolation of the value sets `sets` of `values` at the points `taken` (all in
/// the quadrant of `outline`) over their Delaunay triangles ([`evld_sim::Triangulation`], the
/// plane scaled by the points' largest |speed| and |torque|) onto the grid points of
/// `fields[set]` inside `outline` (nothing beyond what the points cover: a hull's chord
/// between two speed lines bridges what neither measured); false when the points do not
/// triangulate.
fn interpolate_quadrant(
    points: &[(f64, f64)],
    taken: &[usize],
    values: &[&[f64]],
    sets: &[usize],
    fields: &mut [Field],
    outline: &Outline,
) -> bool {
    let x_scale = taken.iter().map(|&k| points[k].0.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let y_scale = taken.iter().map(|&k| points[k].1.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let scaled = |k: usize| (points[k].0 / x_scale, points[k].1 / y_scale);
    // The triangulation takes distinct points: the first of each repeated one.
    let mut order: Vec<usize> = taken.to_vec();
    order.sort_by(|&a, &b| {
        let (a, b) = (scaled(a), scaled(b));
        a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1))
    });
    order.dedup_by(|a, b| {
        let (a, b) = (scaled(*a), scaled(*b));
        a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits()
    });
    let xy: Vec<(f64, f64)> = order.iter().map(|&k| scaled(k)).collect();
    let first: Vec<f64> = order.iter().map(|&k| values[sets[0]][k]).collect();
    let Some(triangulation) = evld_sim::Triangulation::new(&xy, &first) else { return false };
    drop((xy, first));
    let motoring = points[taken[0]].1 > 0.0;
    let (speeds, torques) = (&fields[sets[0]].speeds_rpm, &fields[sets[0]].torques_nm);
    let nx = speeds.len();
    let mut found: Vec<(usize, [usize; 3], [f64; 3])> = Vec::new();
    for (j, &y) in torques.iter().enumerate() {
        if (motoring && y <= 0.0) || (!motoring && y >= 0.0) {
            continue;
        }
        for (i, &x) in speeds.iter().enumerate() {
            if !outline.contains(x, y) {
                continue;
            }
            if let Some((v, w)) = triangulation.barycentric((x / x_scale, y / y_scale)) {
                found.push((j * nx + i, v.map(|v| order[v]), w));
            }
        }
    }
    for &set in sets {
        let v = values[set];
        for &(k, t, w) in &found {
            fields[set].values[k] = w[0] * v[t[0]] + w[1] * v[t[1]] + w[2] * v[t[2]];
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `points` (speed, torque, value) interpolated on `grid` within `coverage`.
    fn triangulated(grid: &Field, points: &[(f64, f64, f64)], coverage: &[Outline]) -> Field {
        let (xy, values): (Vec<(f64, f64)>, Vec<f64>) = points.iter().map(|&(x, y, v)| ((x, y), v)).unzip();
        grid.triangulated_each(&xy, &[&values], coverage).pop().unwrap()
    }

    /// The rectangle from `speeds` and `torques` (low, high), as an outline.
    fn rectangle(speeds: (f64, f64), torques: (f64, f64)) -> Outline {
        Outline {
            upper: vec![(speeds.0, torques.1), (speeds.1, torques.1)],
            lower: vec![(speeds.0, torques.0), (speeds.1, torques.0)],
        }
    }

    fn grid() -> Field {
        Field {
            speeds_rpm: (0..=10).map(|i| f64::from(i) * 100.0).collect(),
            torques_nm: (-5..=5).map(|j| f64::from(j) * 10.0).collect(),
            values: vec![0.0; 121],
            outlines: Vec::new(),
        }
    }

    #[test]
    fn a_field_ends_where_its_coverage_does() {
        // Field weakening: 200 N·m to 3000 rpm, then 200·3000/n; lines every 1000 rpm, their
        // covered region stepping between them (the library's rule).
        let envelope = |n: f64| if n <= 3000.0 { 200.0 } else { 200.0 * 3000.0 / n };
        let mut points = Vec::new();
        let (mut upper, mut lower) = (Vec::new(), Vec::new());
        for k in 1..=9 {
            let n = 1000.0 * f64::from(k);
            for j in 1..=5 {
                points.push((n, envelope(n) * f64::from(j) / 5.0, 90.0));
            }
            if k > 1 {
                let before = 1000.0 * f64::from(k - 1);
                let top = envelope(before).min(envelope(n));
                let bottom = (envelope(before) / 5.0).max(envelope(n) / 5.0);
                upper.extend([(before, top), (n, top)]);
                lower.extend([(before, bottom), (n, bottom)]);
            }
            upper.push((n, envelope(n)));
            lower.push((n, envelope(n) / 5.0));
        }
        let outline = Outline { upper, lower };
        // Between 5000 and 6000 rpm: up to the lower line's top, 100 N·m; at 6000 its own.
        assert!(!outline.contains(5500.0, 110.0) && outline.contains(5500.0, 99.0));
        assert!(outline.contains(6000.0, 100.0) && outline.contains(5000.0, 120.0));
        assert!(!outline.contains(500.0, 50.0) && !outline.contains(9500.0, 20.0));
        let grid = Field {
            speeds_rpm: (0..=100).map(|i| f64::from(i) * 100.0).collect(),
            torques_nm: (0..=50).map(|j| f64::from(j) * 5.0).collect(),
            values: vec![0.0; 101 * 51],
            outlines: Vec::new(),
        };
        let field = triangulated(&grid, &points, &[outline]);
        assert!(field.at(55, 22).is_nan(), "(5500, 110) lies above the covered region");
        assert!((field.at(55, 19) - 90.0).abs() < 1e-9, "(5500, 95) is covered");
        let uncovered = triangulated(&grid, &points, &[]);
        assert!(
            uncovered.values.iter().all(|v| v.is_nan()) && uncovered.outlines.is_empty(),
            "nothing covered"
        );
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
        let coverage = [rectangle((0.0, 1000.0), (10.0, 50.0)), rectangle((0.0, 1000.0), (-50.0, -10.0))];
        let field = triangulated(&grid(), &pts, &coverage);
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
    fn points_outside_the_coverage_have_no_value() {
        let pts = [(0.0, 10.0, 1.0), (500.0, 10.0, 1.0), (0.0, 30.0, 1.0)];
        let triangle =
            Outline { upper: vec![(0.0, 30.0), (500.0, 10.0)], lower: vec![(0.0, 10.0), (500.0, 10.0)] };
        let field = triangulated(&grid(), &pts, &[triangle]);
        // (1000, 50) lies outside the triangle, and no generating outline is given.
        assert!(field.at(10, 10).is_nan());
        assert!(field.values[..5 * 11].iter().all(|v| v.is_nan()));
        assert!((field.at(0, 6) - 1.0).abs() < 1e-12);
        assert_eq!(field.outlines.len(), 1);
        assert_eq!(field.outlines[0].points().count(), 4, "{:?}", field.outlines[0]);
        let full = field.extended();
        assert!(full.iter().all(|v| (v - 1.0).abs() < 1e-12), "grown from the data: {full:?}");
    }
}
