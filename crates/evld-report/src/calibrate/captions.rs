//! The calibrate figures' captions: what each shows, with the scales' ranges, which
//! depend on the data.

use super::{
    CalibrateFigure, CalibrateReport, EFFICIENCY_ERROR_SCALE_MIN_PP, efficiency_errors, max_abs, round_up,
};
use crate::bands::{end_text, level_text};

impl CalibrateFigure {
    /// The caption without the note of a fixed colour scale.
    pub(super) fn own_caption(self, r: &CalibrateReport) -> String {
        match self {
            Self::LossMaps => "The two loss maps the thesis matched by eye: from the efficiency map (SEM, left, titled with the map's file) and from the fitted model (right, titled with its family and regions), on one colour scale (one bar).".to_owned(),
            Self::ResidualMap => {
                let m = max_abs(r.points.iter().map(|p| p.fitted_loss_w - p.sem_loss_w));
                format!("Loss error at each map point: fitted − SEM loss (one sign everywhere: fitted − measured); the diverging scale is centred at 0 and spans ±{} W, the largest error.", rounded_up_text(m))
            }
            Self::Parity => "SEM loss against fitted loss, coloured by region with each region's RMSE and R² in the legend; points on the diagonal are fitted exactly, the grey dashed lines are ±5 % of the SEM loss.".to_owned(),
            Self::MeasuredEfficiencyMap => format!("The measured efficiency map: iso-efficiency bands interpolated linearly over a Delaunay triangulation of the map's points (grey dots{}), each quadrant on its own, inside the envelope; blank beyond the region the points cover (a speed-line map: each line's torques and, between two lines, those both measured; scattered points: their hull), where nothing was measured (every point lies inside the drawn area); the ring marks the highest measured efficiency. The colour bar's ends are the map's lowest and highest efficiency, each band as tall as its range.", if r.contours.is_empty() { "" } else { "; digitized from a figure: each contour drawn as the line its points were traced along" }),
            Self::EfficiencyMap => format!(
                "The fitted model's iso-efficiency map on the same bands as the measured map, masked to the envelope{}; the measured map's iso-lines dashed over it at the same levels; thin grey lines of constant power (T = P/ω) at round steps of the envelope's peak power, the step in the legend; the cross marks the fitted peak, the ring the measured one (their speeds and torques in fit.json and the verdict's caveats); paler beyond the region the measured points cover, where the model is extrapolated. The colour bar's ends are the lowest and highest efficiency shown.",
                if r.base_speed_rpm.is_some() { ", with the base speed between the regions" } else { "" }
            ),
            Self::EfficiencyErrorMap => {
                let (m, rms) = efficiency_errors(r);
                let ends = if m < EFFICIENCY_ERROR_SCALE_MIN_PP {
                    format!("end at ±{} pp, beyond every error at a point (the largest is {m:.1e} pp: the fit is exact for any purpose)", end_text(EFFICIENCY_ERROR_SCALE_MIN_PP))
                } else {
                    format!("end at ±{} pp, the largest error at a point (the fit statistics' maximum), each band about the RMSE of {rms:.2} pp wide", end_text(m))
                };
                format!("Efficiency error: fitted − measured efficiency in percentage points (pp; one sign everywhere: fitted − measured) at the map's points (grey dots), interpolated over their triangulation like the measured map (so never beyond the points' own errors); the diverging bands are symmetric about 0 and {ends}.")
            }
            Self::LineCuts => crate::calibrate_charts::LINE_CUTS_CAPTION.to_owned(),
            Self::LossTerms => crate::loss_terms::LOSS_TERMS_CAPTION.to_owned(),
            Self::ResidualHistogram => "Distribution of the loss errors, fitted − SEM; the counts are points.".to_owned(),
        }
    }
}

/// `v` rounded up to two significant digits, as text: in scientific notation below 0.001 (an
/// exact fit's 1.2e-11 W), where fixed decimals would print 0.
fn rounded_up_text(v: f64) -> String {
    let r = round_up(v);
    if r > 0.0 && r < 1e-3 { format!("{r:.1e}") } else { level_text(r) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FitPoint;

    fn report_with_loss_errors(errors_w: &[f64]) -> CalibrateReport {
        let points = errors_w
            .iter()
            .map(|&e| FitPoint {
                speed_rpm: 3000.0,
                torque_nm: 50.0,
                sem_loss_w: 500.0,
                fitted_loss_w: 500.0 + e,
                efficiency_pct: 95.0,
                fitted_efficiency_pct: 95.0,
                region: 0,
            })
            .collect();
        CalibrateReport { points, ..CalibrateReport::default() }
    }

    #[test]
    fn the_loss_error_scale_is_written_at_any_magnitude() {
        let caption =
            |errors: &[f64]| CalibrateFigure::ResidualMap.own_caption(&report_with_loss_errors(errors));
        assert!(caption(&[1.16e-11, -3e-12]).contains("spans ±1.2e-11 W"), "{}", caption(&[1.16e-11]));
        assert!(caption(&[-37.2, 5.0]).contains("spans ±38 W"), "{}", caption(&[-37.2]));
        assert!(caption(&[0.0]).contains("spans ±0 W"));
    }
}
