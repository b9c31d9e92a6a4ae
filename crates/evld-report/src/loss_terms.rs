//! The loss separation of a fitted physical model: each term's map (base, copper, iron,
//! windage, …) as its share of the total loss over the torque–speed plane, one panel a term
//! on one colour scale — what a physical model gives that a lookup table cannot.

use crate::bands::{Bands, band_bar};
use crate::charts::{Axes, BAR_PX, DrawResult, LegendAt, Series, SeriesStyle};
use crate::field::Field;
use crate::iso_map::{IsoLayer, iso_plot};
use crate::style::LIMIT;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One term of a fitted model, over the plane.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LossTermMap {
    /// What it is, and its form: `copper (k_t·T²)`.
    pub label: String,
    /// Its share of the model's loss over the envelope's area [%] (the sum of its loss over
    /// the grid under the envelope over the sum of the total).
    pub share_of_loss_pct: f64,
    /// Its share of the fitted loss energy on the cycle check [%] and that energy [Wh];
    /// `None` when the check did not run.
    pub cycle_share: Option<(f64, f64)>,
    /// Its share of the total loss at each grid point [%] (NaN where no loss).
    pub share_pct: Field,
}

/// The figure's caption.
pub const LOSS_TERMS_CAPTION: &str = "Loss separation of the fitted model: each term's share of the total loss at each operating point (one colour scale, 0–100 %), under the envelope, with its share of the loss summed over the envelope's area in its title (after the dash), then its share of the fitted model's loss energy on the cycle check and that energy (`cycle 38 % (112 Wh)`: where this car drives the motor, not the whole plane) (base: p_base_w; copper: T²; iron: ω^i or ω²; eddy current: ω^1.5; windage: ω³; field weakening: T²ω²). A physical model separates the copper (T²), iron (ω^i) and windage (ω³) losses a map only measures together; the shares are the model's, so they are as trustworthy as its caveats say.";

/// The panels of `terms` (two or three a row), each titled with its label and share, under
/// `envelope` (speed [rpm], max torque [N·m]), titled `title` above them all.
pub(crate) fn loss_terms<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    terms: &[LossTermMap],
    envelope: &[(f64, f64)],
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let (maps, bar) = root.split_horizontally(w.saturating_sub(BAR_PX));
    let bands = Bands::sequential(0.0, 100.0, 10);
    // Two panels a row up to four terms, three beyond (two rows either way for five or six).
    let columns = if terms.len() <= 4 { 2 } else { 3 };
    let rows = terms.len().div_ceil(columns).max(1);
    let titled = maps
        .titled(title, (crate::style::FAMILY, f64::from(crate::style::TITLE)))
        .map_err(crate::charts::err)?;
    // A little room between the figure's title and the panels' own.
    let (_, below) = titled.split_vertically(12);
    let panels = below.split_evenly((rows, columns));
    let x_max = envelope.iter().map(|e| e.0).fold(0.0, f64::max).max(1.0);
    let t_max = envelope.iter().map(|e| e.1).fold(0.0, f64::max).max(1.0);
    let overlays = [Series {
        label: String::new(),
        points: envelope.to_vec(),
        color: LIMIT,
        style: SeriesStyle::Line(3),
    }];
    for (term, panel) in terms.iter().zip(&panels) {
        let axes = Axes {
            title: match term.cycle_share {
                Some((pct, wh)) => {
                    format!(
                        "{} — {:.0} % · cycle {:.0} % ({wh:.0} Wh)",
                        term.label, term.share_of_loss_pct, pct
                    )
                }
                None => format!("{}: {:.0} %", term.label, term.share_of_loss_pct),
            },
            x_label: "speed [rpm]".into(),
            y_label: "torque [N·m]".into(),
            x: (0.0, 1.03 * x_max),
            y: (0.0, 1.06 * t_max),
            legend: LegendAt::UpperRight,
            y_counts: false,
        };
        let layer = IsoLayer {
            field: &term.share_pct,
            bands: &bands,
            labels: false,
            envelope,
            generating: false,
            points: &[],
            marks: Vec::new(),
            overlays: &overlays,
            measured: &[],
            dashed: None,
            dots: &[],
        };
        iso_plot(panel, &axes, &layer)?;
    }
    band_bar(&bar, &bands, "share of the loss [%]")
}
