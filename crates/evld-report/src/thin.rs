//! Markers reduced for drawing: a figure of a million-point map draws what the whole set
//! shows at its resolution, not a million overlapping circles (hundreds of MB of SVG).

/// Markers a figure draws one for one; a plane of more is thinned for drawing ([`thinned`]).
pub const MARKERS_DRAWN_ALL: usize = 20_000;

/// Points drawn as markers of `radius_px` over `ranges` (x, y) of a [`SIZE`] figure,
/// reduced for drawing only when there are more than [`MARKERS_DRAWN_ALL`]: one per cell of a
/// grid of cells a marker wide, the point of the highest `rank` in it (the later on a tie), so
/// that the figure shows what the whole set shows at its resolution — with `rank` the size of
/// an error, no large error is hidden under a small one. Order is kept; points outside the
/// ranges are kept as they are (the frame clips them). A million points draw as at most
/// 45 000 markers of 3 px, and the SVG copy is megabytes, not hundreds of them.
///
/// [`SIZE`]: crate::style::SIZE
pub(crate) fn thinned<T: Copy>(
    points: &[T],
    at: impl Fn(&T) -> (f64, f64),
    ranges: ((f64, f64), (f64, f64)),
    radius_px: u32,
    rank: impl Fn(usize, &T) -> f64,
) -> Vec<T> {
    if points.len() <= MARKERS_DRAWN_ALL {
        return points.to_vec();
    }
    let ((x0, x1), (y0, y1)) = ranges;
    let (w, h) = crate::style::SIZE;
    let side = f64::from(2 * radius_px.max(1));
    let (nx, ny) = ((f64::from(w) / side).ceil() as usize, (f64::from(h) / side).ceil() as usize);
    let cell = |p: (f64, f64)| {
        let (fx, fy) = ((p.0 - x0) / (x1 - x0), (p.1 - y0) / (y1 - y0));
        ((0.0..=1.0).contains(&fx) && (0.0..=1.0).contains(&fy))
            .then(|| ((fx * nx as f64) as usize).min(nx - 1) + nx * ((fy * ny as f64) as usize).min(ny - 1))
    };
    // The point kept in each cell, as (rank, index).
    let mut best: Vec<Option<(f64, usize)>> = vec![None; nx * ny];
    let mut keep = vec![false; points.len()];
    for (k, p) in points.iter().enumerate() {
        match cell(at(p)) {
            Some(c) => {
                let r = rank(k, p);
                if best[c].is_none_or(|(b, _)| r.total_cmp(&b).is_ge()) {
                    best[c] = Some((r, k));
                }
            }
            None => keep[k] = true,
        }
    }
    for (_, k) in best.into_iter().flatten() {
        keep[k] = true;
    }
    points.iter().zip(keep).filter_map(|(p, kept)| kept.then_some(*p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dense_plane_is_thinned_to_a_marker_per_cell_keeping_the_largest_error() {
        let few: Vec<(f64, f64, f64)> = (0..100).map(|k| (f64::from(k), 1.0, 0.0)).collect();
        assert_eq!(thinned(&few, |p| (p.0, p.1), ((0.0, 100.0), (0.0, 2.0)), 3, |_, p| p.2), few);
        // A 400 × 400 grid on a 1600 × 1000 px frame with 3 px markers: cells 6 px a side.
        let mut dense: Vec<(f64, f64, f64, usize)> =
            (0..160_000_u32).map(|k| (f64::from(k % 400), f64::from(k / 400), 0.0, k as usize)).collect();
        dense[12_345].2 = -50.0;
        dense.push((1e9, 0.0, 0.0, 160_000)); // beyond the frame: kept, for the frame to clip
        let drawn = thinned(&dense, |p| (p.0, p.1), ((0.0, 400.0), (0.0, 400.0)), 3, |_, p| p.2.abs());
        let cells = (1600_usize / 6 + 1) * (1000_usize / 6 + 1);
        assert!(drawn.len() <= cells + 1 && drawn.len() > cells / 2, "{} markers", drawn.len());
        assert!(drawn.contains(&dense[12_345]), "the one large error is drawn");
        assert!(drawn.contains(&dense[160_000]));
        let order: Vec<usize> = drawn.iter().map(|p| p.3).collect();
        assert!(order.windows(2).all(|w| w[0] < w[1]), "drawing order kept");
    }
}
