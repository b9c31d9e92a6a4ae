//! Where a map is drawn: white beyond the motor's envelope and outside the points' coverage,
//! and a wash over a model's map where it is extrapolated beyond the measured points.

use crate::charts::{Axes, DrawResult, err};
use crate::field::Outline;
use plotters::prelude::*;

type Ring = Vec<(f64, f64)>;

/// The colour of the mask beyond the envelope: white to the eye, one unit off pure white so
/// that a reader of the SVG (a test) tells it from the masks where a field has no data.
pub const ENVELOPE_MASK: RGBColor = RGBColor(255, 255, 254);

/// White over everything beyond the envelope (above it, beyond its top speed and, with the
/// generating quadrant, below its mirror image), so bands and lines end exactly on it.
pub(crate) fn mask_beyond_envelope<DB: DrawingBackend>(
    chart: &mut crate::charts::Plane<'_, DB>,
    axes: &Axes,
    envelope: &[(f64, f64)],
    generating: bool,
) -> DrawResult {
    let Some(&(n_last, _)) = envelope.last() else { return Ok(()) };
    let (x_lo, x_hi) = axes.x;
    let (y_lo, y_hi) = axes.y;
    let first_torque = envelope[0].1;
    let mut quadrants = vec![1.0];
    if generating {
        quadrants.push(-1.0);
    }
    for sign in quadrants {
        let edge = if sign > 0.0 { y_hi } else { y_lo };
        let mut mask = vec![(x_lo, edge), (x_lo, sign * first_torque)];
        mask.extend(envelope.iter().map(|&(n, t)| (n.max(x_lo), sign * t)));
        mask.extend([(n_last, 0.0), (x_hi, 0.0), (x_hi, edge)]);
        chart.draw_series(std::iter::once(Polygon::new(mask, ENVELOPE_MASK.filled()))).map_err(err)?;
    }
    Ok(())
}

/// The parts of the frame outside `outlines` (where a field has no data), when there are
/// any. Each outline lies in one quadrant: that quadrant's half of the frame less the outline
/// is four simple polygons — the strips left and right of it and the parts above its upper
/// and below its lower chain.
pub(crate) fn outside(axes: &Axes, outlines: &[Outline]) -> Vec<Ring> {
    let mut pieces: Vec<Ring> = Vec::new();
    if outlines.is_empty() {
        return pieces;
    }
    let (x_lo, x_hi) = axes.x;
    let (y_lo, y_hi) = axes.y;
    let mut halves = vec![(0.0_f64.max(y_lo), y_hi)];
    if y_lo < 0.0 {
        halves.push((y_lo, 0.0));
    }
    for (bottom, top) in halves {
        let outline = outlines.iter().find(|o| {
            !o.upper.is_empty()
                && !o.lower.is_empty()
                && o.points()
                    .all(|p| p.1 >= bottom - 1e-9 * (top - bottom) && p.1 <= top + 1e-9 * (top - bottom))
        });
        match outline {
            None => pieces.push(vec![(x_lo, bottom), (x_hi, bottom), (x_hi, top), (x_lo, top)]),
            Some(outline) => {
                let (upper, lower) = (outline.upper.clone(), outline.lower.clone());
                let (hx_lo, hx_hi) = (upper[0].0, upper[upper.len() - 1].0);
                pieces.push(vec![(x_lo, bottom), (hx_lo, bottom), (hx_lo, top), (x_lo, top)]);
                pieces.push(vec![(hx_hi, bottom), (x_hi, bottom), (x_hi, top), (hx_hi, top)]);
                let mut above = upper;
                above.extend([(hx_hi, top), (hx_lo, top)]);
                let mut below = lower;
                below.extend([(hx_hi, bottom), (hx_lo, bottom)]);
                pieces.extend([above, below]);
            }
        }
    }
    pieces
}

/// Paint `style` over everything outside `outlines`: white where a field has no data, a
/// translucent wash where a model is extrapolated beyond the measured points.
pub(crate) fn paint_outside<DB: DrawingBackend>(
    chart: &mut crate::charts::Plane<'_, DB>,
    axes: &Axes,
    outlines: &[Outline],
    style: ShapeStyle,
) -> DrawResult {
    for piece in outside(axes, outlines) {
        chart.draw_series(std::iter::once(Polygon::new(piece, style))).map_err(err)?;
    }
    Ok(())
}
