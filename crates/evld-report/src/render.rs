//! Rendering figures to PNG bytes (users) and SVG text (tests, and anyone who prefers vectors).

use crate::charts::DrawResult;
use crate::error::ReportError;
use crate::style::{SIZE, ensure_font};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Each of `figures` drawn by `draw` (its PNG and its SVG copy), the figures on every core
/// (each is drawn alone: nothing is shared but the report read), in `figures`' order.
pub(crate) fn each_figure<F: Sync + Send>(
    figures: &[F],
    draw: impl Fn(&F) -> Result<[(String, Vec<u8>); 2], ReportError> + Sync + Send,
) -> Result<Vec<(String, Vec<u8>)>, ReportError> {
    use rayon::prelude::*;
    ensure_font();
    let drawn: Vec<[(String, Vec<u8>); 2]> = figures.par_iter().map(draw).collect::<Result<_, _>>()?;
    Ok(drawn.into_iter().flatten().collect())
}

/// Render with `draw` into an RGB buffer and encode it as PNG.
///
/// The encoder writes no timestamps or other metadata, so the same figure gives the same bytes.
pub fn png(
    name: &str,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
) -> Result<Vec<u8>, ReportError> {
    ensure_font();
    let (w, h) = SIZE;
    let mut rgb = vec![255_u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root).map_err(|reason| ReportError::Draw { figure: name.to_owned(), reason })?;
        root.present().map_err(|e| ReportError::Draw { figure: name.to_owned(), reason: e.to_string() })?;
    }
    let mut out = Vec::with_capacity(256 * 1024);
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        let encode_err =
            |e: png::EncodingError| ReportError::Encode { figure: name.to_owned(), reason: e.to_string() };
        let mut writer = encoder.write_header().map_err(encode_err)?;
        writer.write_image_data(&rgb).map_err(encode_err)?;
        writer.finish().map_err(encode_err)?;
    }
    Ok(out)
}

/// Render with `draw` into an SVG document.
pub fn svg(
    name: &str,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
) -> Result<String, ReportError> {
    ensure_font();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        draw(&root).map_err(|reason| ReportError::Draw { figure: name.to_owned(), reason })?;
        root.present().map_err(|e| ReportError::Draw { figure: name.to_owned(), reason: e.to_string() })?;
    }
    // The font beside the SVG and the line joins, declared right after its opening tag.
    if let Some(end) = text.find('>') {
        text.insert_str(end + 1, &format!("\n{}", crate::style::SVG_STYLE));
    }
    Ok(text)
}
