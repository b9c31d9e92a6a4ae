//! The console's tables of a calibration: coefficients, statistics, the model selection.

use crate::text_table::TextTable;
use evld::calibrate::tables::{coefficient_rows, selection_table, statistics_rows};
use evld::calibrate::{CalibrationRun, Searches};
use evld::fit::Calibration;
use evld::io::units::radps_to_rpm;
/// Print the coefficient table and fit statistics.
pub(crate) fn print_fit(run: &CalibrationRun, fit: &Calibration) {
    let left = &run.loss_map.left_out;
    crate::say!(
        "map: {} ({} points; {} used; left out: {} at zero speed, {} at zero torque, {} in the other quadrant, {} above the envelope)",
        run.map_path.display(),
        run.map.map.len(),
        run.loss_map.points.len(),
        left.zero_speed,
        left.zero_torque,
        left.other_quadrant,
        left.above_envelope
    );
    crate::say!("envelope: {}", run.envelope_source);
    if let Some(wb) = fit.base_speed_radps() {
        crate::say!("base speed: {:.1} rpm ({:.2} rad/s)", radps_to_rpm(wb), wb);
    }
    crate::say!("model: {}: P_loss = {}; weights: {}", fit.basis.name, fit.basis.formula(), fit.weighting);
    let mut t = TextTable::new(&["region", "coefficient", "value", "± 95 % CI", "bound"]);
    for mut row in coefficient_rows(fit) {
        row.truncate(5);
        t.row(row);
    }
    crate::say!("{}", t.render().trim_end());
    let mut s = TextTable::new(&[
        "region",
        "points",
        "RMSE [W]",
        "R²",
        "max |res| [W]",
        "η RMSE [pp]",
        "η max [pp]",
        "cond",
    ]);
    for (mut row, r) in statistics_rows(fit).into_iter().zip(&fit.regions) {
        row.push(format!("{:.3e}", r.condition_number));
        s.row(row);
    }
    crate::say!("{}", s.render().trim_end());
    if let Some(gap) = fit.diagnostics.continuity_max_gap_w {
        crate::say!("continuity at the base speed: largest loss gap {gap:.3e} W");
    }
}

pub(crate) fn print_searches(searches: &Searches) {
    if let Some(t) = selection_table(searches) {
        let mut text = TextTable::new(&t.header.iter().map(String::as_str).collect::<Vec<_>>());
        for row in t.rows {
            text.row(
                row.into_iter()
                    .map(|c| {
                        if c.len() > 60 {
                            format!("{}…", &c[..c.char_indices().nth(57).map_or(c.len(), |(i, _)| i)])
                        } else {
                            c
                        }
                    })
                    .collect(),
            );
        }
        crate::say!("{}", text.render().trim_end());
    }
    if let Some(i) = searches.iron_exponent {
        crate::say!("fitted iron exponent i = {i:.4} (Brent's method on [1, 2])");
    }
    if let Some(wb) = searches.base_speed_radps {
        crate::say!("fitted base speed {:.1} rpm ({wb:.2} rad/s, Brent's method)", radps_to_rpm(wb));
    }
}
