//! Filled polygons clipped to the region under a motor's envelope, so no band of a field
//! has a vertex above it (the mask beyond the envelope still hides the strokes there).
//!
//! The region under a piecewise-linear envelope is not convex, but each strip between two
//! of its speeds is: the polygon is clipped strip by strip (Sutherland–Hodgman against the
//! strip's two speeds and its envelope line, mirrored below the axis with the generating
//! quadrant). A polygon already inside is kept whole.

type Ring = Vec<(f64, f64)>;

/// `ring` clipped to `|T| ≤ T_max(n)` (`T ≤ T_max(n)` alone without `generating`, as the
/// mask beyond the envelope covers the upper side only), `n` up to the envelope's top speed
/// and the envelope's first torque held below its first speed.
/// `envelope`: (speed [rpm], max torque [N·m]) by increasing speed.
pub(crate) fn under_envelope(ring: &[(f64, f64)], envelope: &[(f64, f64)], generating: bool) -> Vec<Ring> {
    if envelope.is_empty() || ring.len() < 3 {
        return vec![ring.to_vec()];
    }
    // Without the generating quadrant, any torque below the axis counts as inside.
    let drawn = crate::envelope::DrawnEnvelope::new(envelope);
    let inside = |&(n, t): &(f64, f64)| drawn.contains(n, if generating { t } else { t.max(0.0) });
    if ring.iter().all(inside) {
        return vec![ring.to_vec()];
    }
    let (ring_lo, ring_hi) =
        ring.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.0), hi.max(p.0)));
    // The strips: below the first speed the first torque, flat; then each segment.
    let mut strips = vec![((ring_lo.min(envelope[0].0), envelope[0].1), envelope[0])];
    strips.extend(envelope.windows(2).map(|w| (w[0], w[1])));
    let mut pieces = Vec::new();
    for (a, b) in strips {
        if b.0 <= a.0 || b.0 < ring_lo || a.0 > ring_hi {
            continue;
        }
        let slope = (b.1 - a.1) / (b.0 - a.0);
        let line = move |n: f64| a.1 + slope * (n - a.0);
        let mut piece = ring.to_vec();
        piece = half_plane(&piece, |p| p.0 - a.0);
        piece = half_plane(&piece, |p| b.0 - p.0);
        piece = half_plane(&piece, |p| line(p.0) - p.1);
        if generating {
            piece = half_plane(&piece, |p| p.1 + line(p.0));
        }
        if piece.len() >= 3 {
            pieces.push(piece);
        }
    }
    pieces
}

/// `ring` clipped to where `f ≥ 0`, `f` linear (Sutherland–Hodgman, one edge).
fn half_plane(ring: &[(f64, f64)], f: impl Fn((f64, f64)) -> f64) -> Ring {
    let mut out = Vec::with_capacity(ring.len() + 2);
    for (i, &p) in ring.iter().enumerate() {
        let q = ring[(i + 1) % ring.len()];
        let (fp, fq) = (f(p), f(q));
        if fp >= 0.0 {
            out.push(p);
        }
        if (fp >= 0.0) != (fq >= 0.0) {
            let s = fp / (fp - fq);
            out.push((p.0 + s * (q.0 - p.0), p.1 + s * (q.1 - p.1)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(ring: &[(f64, f64)]) -> f64 {
        let n = ring.len();
        0.5 * (0..n)
            .map(|i| ring[i].0 * ring[(i + 1) % n].1 - ring[(i + 1) % n].0 * ring[i].1)
            .sum::<f64>()
            .abs()
    }

    /// A flat-then-falling envelope: 100 N·m to 1000 rpm, 50 N·m at 2000 rpm.
    const ENVELOPE: [(f64, f64); 3] = [(0.0, 100.0), (1000.0, 100.0), (2000.0, 50.0)];

    #[test]
    fn a_polygon_inside_is_kept_whole() {
        let ring = vec![(100.0, 10.0), (900.0, 10.0), (900.0, 90.0), (100.0, 90.0)];
        assert_eq!(under_envelope(&ring, &ENVELOPE, false), vec![ring]);
    }

    #[test]
    fn the_frame_clipped_is_the_area_under_the_envelope_and_no_vertex_is_above_it() {
        // The whole frame, beyond the top speed and above the peak torque.
        let frame = vec![(0.0, 0.0), (2500.0, 0.0), (2500.0, 120.0), (0.0, 120.0)];
        let pieces = under_envelope(&frame, &ENVELOPE, false);
        let total: f64 = pieces.iter().map(|p| area(p)).sum();
        // 1000 × 100 flat, then a trapezoid 1000 × (100 + 50) / 2.
        assert!((total - 175_000.0).abs() < 1e-6, "{total}");
        let drawn = crate::envelope::DrawnEnvelope::new(&ENVELOPE);
        for p in pieces.iter().flatten() {
            assert!(p.0 <= 2000.0 + 1e-9, "{p:?} beyond the top speed");
            assert!(drawn.contains(p.0, p.1.max(0.0)), "{p:?} above the envelope");
            assert!(p.1 >= -1e-9, "{p:?} below the frame");
        }
    }

    #[test]
    fn without_the_generating_quadrant_the_lower_half_is_kept_as_the_mask_keeps_it() {
        let frame = vec![(0.0, -50.0), (2500.0, -50.0), (2500.0, 120.0), (0.0, 120.0)];
        let total: f64 = under_envelope(&frame, &ENVELOPE, false).iter().map(|p| area(p)).sum();
        // Under the envelope down to −50 N·m, to the top speed.
        assert!((total - (175_000.0 + 2000.0 * 50.0)).abs() < 1e-6, "{total}");
    }

    #[test]
    fn with_the_generating_quadrant_the_mirror_image_bounds_it_too() {
        let frame = vec![(0.0, -120.0), (2500.0, -120.0), (2500.0, 120.0), (0.0, 120.0)];
        let total: f64 = under_envelope(&frame, &ENVELOPE, true).iter().map(|p| area(p)).sum();
        assert!((total - 350_000.0).abs() < 1e-6, "{total}");
    }
}
