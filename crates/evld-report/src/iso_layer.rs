//! What an iso-line map shows: its field and bands, the envelope, points, marks, overlays,
//! the measured region and the dots over it — the input of `iso_map` and `placement`.

use crate::bands::Bands;
use crate::charts::Series;
use crate::field::Field;

/// What an iso-line map shows.
#[derive(Debug, Clone)]
pub struct IsoLayer<'a> {
    /// The field (NaN: no value, left blank).
    pub field: &'a Field,
    /// Its bands.
    pub bands: &'a Bands,
    /// Label the contour lines with their level.
    pub labels: bool,
    /// The envelope (speed [rpm], max torque [N·m]): nothing is drawn beyond it.
    pub envelope: &'a [(f64, f64)],
    /// Mask the generating quadrant by the mirrored envelope too.
    pub generating: bool,
    /// Points drawn light and small over the bands (the map's points).
    pub points: &'a [(f64, f64)],
    /// A marked point and its label (the peak).
    pub marks: Vec<Mark>,
    /// Lines over the map (envelope, base speed), with their legend.
    pub overlays: &'a [Series],
    /// The region the measured points cover, for a model's map: washed out beyond it,
    /// where the model is extrapolated (empty: nothing washed).
    pub measured: &'a [crate::field::Outline],
    /// Another field whose iso-lines are drawn dashed over the map at the same levels, where
    /// it has values (the measured map's over the model's).
    pub dashed: Option<&'a Field>,
    /// Dots over the map (centre [rpm, N·m], radius [px]; a simulation's time spent), under
    /// the overlays: the contour labels keep clear of them, and a legend at
    /// [`LegendAt::Auto`] goes in the corner covering the fewest of them.
    pub dots: &'a [((f64, f64), i32)],
}

/// A marked point: the measured peak (a ring, its label below) or the fitted one (a cross,
/// its label above).
#[derive(Debug, Clone)]
pub struct Mark {
    /// Where (speed [rpm], torque [N·m]).
    pub at: (f64, f64),
    /// Its label.
    pub text: String,
    /// A measured point (ring) rather than a model's (cross).
    pub measured: bool,
    /// Label it on its left (away from another mark to its right), room permitting.
    pub label_left: bool,
}
