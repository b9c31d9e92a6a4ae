//! Build the calibrate report's content (tables in display units, figures' data) from the
//! calibration; the report crate only lays it out.

use super::fit_json::CycleCheckRecord;
use super::inputs::CalibrationRun;
use super::outputs::fitted_fields;
use super::settings::ModelChoice;
use crate::error::Result;
use crate::reference_drive::ReferenceDrive;
use crate::text::file_name;
use crate::warning::{Warning, WarningKind};
use evld_fit::{
    Calibration, CycleEnergyCheck, LossInterpolator, Quadrants, Reduction, Regions, SolvePath,
    cycle_energy_check,
};
use evld_io::units::{frac_to_pct, j_to_wh, radps_to_rpm};
use evld_report::{CalibrateReport, FitPoint, Table};
use std::path::Path;

use crate::text::format_coefficient as sig;

/// Energy on the cycle with the map's own (interpolated) losses and with the fitted model
/// ([`evld_fit::cycle_energy_check`]), as a table and fit.json's record.
pub(crate) fn cycle_check(
    run: &CalibrationRun,
    fit: &Calibration,
    map: Option<&LossInterpolator>,
    cycle: Option<&Path>,
    vehicle: Option<&Path>,
    warnings: &mut Vec<Warning>,
) -> Result<(Table, CycleCheckRecord)> {
    // The bundled car geared for this motor where its own ratio cannot reach the cycle's top
    // speed with a 5 % margin; a user's car as it is (the reference drive's policy).
    let drive = ReferenceDrive::resolve(cycle, vehicle, &run.envelope, "the report's cycle check")?;
    let (cycle_path, cycle, vehicle) = (&drive.cycle_path, &drive.cycle, &drive.vehicle);
    let gear_note = drive.gear_note.as_ref().map(|note| format!("cycle check: {note}"));
    if let Some(note) = &gear_note {
        warnings.push(Warning::note(note.clone()));
    }
    let mut record = CycleCheckRecord {
        cycle: drive.cycle_name(),
        vehicle: drive.vehicle_name.clone(),
        gear_ratio: vehicle.params().gear_ratio,
        gear_ratio_of_vehicle: drive.gear_ratio_of_vehicle,
        skipped: None,
        energy_deviation_frac: None,
        outside_points_time_pct: None,
        outside_points_loss_energy_pct: None,
        term_loss_energy_j: Vec::new(),
    };
    let skipped_table = |reason: &str| {
        let mut table = Table::new(format!("Cycle check: {} (skipped)", file_name(cycle_path)), &["why"]);
        table.row(vec![reason.to_owned()]);
        table
    };
    let checked = match cycle_energy_check(vehicle, &run.envelope, cycle, fit, map) {
        CycleEnergyCheck::Done(checked) => checked,
        CycleEnergyCheck::NotSimulated(e) => {
            // The fit stands on its own: a cycle this motor cannot drive skips the check only.
            let reason = format!("cycle check on {} skipped: {e}", file_name(cycle_path));
            warnings.push(Warning::new(WarningKind::Caveat, reason.clone()));
            record.skipped = Some(e.to_string());
            return Ok((skipped_table(&reason), record));
        }
        CycleEnergyCheck::DoesNotFollow(r) => {
            let reason = format!(
                "cycle check on {} skipped: the simulated run does not follow the cycle (RMS speed error {:.2} m/s where the motor is not at a limit, distance off by {:.1} %, battery energy {:.1} Wh): the thesis car's driver does not suit this motor; give --vehicle with gains for it (evld tune)",
                file_name(cycle_path),
                r.rms_error_unlimited_mps,
                r.distance_error_frac * 100.0,
                j_to_wh(r.model_energy_j)
            );
            warnings.push(Warning::new(WarningKind::Caveat, reason.clone()));
            record.skipped = Some(reason.clone());
            return Ok((skipped_table(&reason), record));
        }
    };
    record.term_loss_energy_j.clone_from(&checked.term_loss_energy_j);
    let km = checked.distance_m / 1000.0;
    let model_j = checked.model_energy_j;
    let shortfall = checked.falls_short().then(|| {
        format!(
            "; the car falls {:.1} % short of the cycle's distance in {} steps at the motor's limit",
            checked.distance_error_frac * 100.0,
            checked.limited_steps
        )
    });
    let mut table = Table::new(
        format!(
            "Cycle check: {} with EV Model 1 ({:.3} km, {}{}), battery energy with the map's losses and with the fitted model",
            file_name(cycle_path),
            km,
            vehicle.params().name,
            gear_note.map(|n| format!("; {}", n.trim_start_matches("cycle check: "))).unwrap_or_default()
                + &shortfall.unwrap_or_default()
        ),
        &["quantity", "map (interpolated)", "fitted model", "difference"],
    );
    if let Some(map_j) = checked.map_energy_j {
        record.energy_deviation_frac = Some((model_j - map_j) / map_j);
        let diff = format!("{:+.3} %", (model_j - map_j) / map_j * 100.0);
        table.row(vec![
            "battery energy [Wh]".into(),
            format!("{:.2}", j_to_wh(map_j)),
            format!("{:.2}", j_to_wh(model_j)),
            diff.clone(),
        ]);
        table.row(vec![
            "consumption [Wh/km]".into(),
            format!("{:.3}", j_to_wh(map_j) / km),
            format!("{:.3}", j_to_wh(model_j) / km),
            diff,
        ]);
    } else {
        table.row(vec![
            "battery energy [Wh]".into(),
            "— (too few points to interpolate)".into(),
            format!("{:.2}", j_to_wh(model_j)),
            String::new(),
        ]);
        table.row(vec![
            "consumption [Wh/km]".into(),
            "—".into(),
            format!("{:.3}", j_to_wh(model_j) / km),
            String::new(),
        ]);
    }
    if let Some(c) = checked.outside_points {
        record.outside_points_time_pct = Some(frac_to_pct(c.outside_frac()));
        record.outside_points_loss_energy_pct = Some(frac_to_pct(c.outside_loss_frac()));
        table.row(vec![
            "outside the fitted points: time with torque / loss energy [%]".into(),
            String::new(),
            format!("{:.1} / {:.1}", frac_to_pct(c.outside_frac()), frac_to_pct(c.outside_loss_frac())),
            String::new(),
        ]);
    }
    Ok((table, record))
}

/// The calibrate report's content.
pub(crate) fn build(
    run: &CalibrationRun,
    fit: &Calibration,
    map: Option<&LossInterpolator>,
    sha256: &str,
    check: Table,
    record: &CycleCheckRecord,
) -> CalibrateReport {
    // The region the points cover, once for the report's masks, its efficiency-area table
    // and its line cuts (the caveats found the same with the fit; a report-less run computes
    // it only there).
    let coverage = evld_fit::PointCoverage::of_map(&run.loss_map);
    let mut header = Table::new("Input and settings", &["item", "value"]);
    let regions = match fit.regions_setting {
        Regions::One => "1".to_owned(),
        Regions::Two { base_speed_radps, continuity } => format!(
            "2, split at {:.1} rpm, {}",
            radps_to_rpm(base_speed_radps),
            if continuity { "continuous at the base speed" } else { "independent" }
        ),
    };
    for (k, v) in [
        ("motor map", file_name(&run.map_path)),
        ("SHA-256", sha256.to_owned()),
        ("evld version", env!("CARGO_PKG_VERSION").to_owned()),
        (
            "envelope",
            if run.envelope_source.contains("upper hull") {
                "upper hull of the map's points".to_owned()
            } else {
                "from the input".to_owned()
            },
        ),
        (
            "model",
            if run.model == ModelChoice::Auto {
                // What was asked for and what was used, when they differ.
                format!(
                    "auto requested → {} chosen by cross-validation: P_loss = {}",
                    fit.basis.name,
                    fit.basis.formula()
                )
            } else {
                format!("{}: P_loss = {}", fit.basis.name, fit.basis.formula())
            },
        ),
        ("regions", regions),
        ("weights", fit.weighting.to_owned()),
        ("quadrants", quadrants_fitted(run)),
        ("solver", solver_description(&fit.diagnostics)),
    ] {
        header.row(vec![k.to_owned(), v]);
    }
    // The fitted formula with its numbers, per region, so a reader can evaluate it by hand.
    for region in &fit.regions {
        header.row(vec![
            format!("fitted P_loss [W], region {} (T [N·m], ω [rad/s])", region.region.as_str()),
            fit.basis.formula_with(&region.coefficients),
        ]);
    }
    let left = &run.loss_map.left_out;
    let mut counts = Table::new("Points", &["points", "count"]);
    counts.row(vec!["in the map".into(), run.map.map.len().to_string()]);
    counts.row(vec!["used".into(), run.loss_map.points.len().to_string()]);
    counts.row(vec!["left out: zero speed (no efficiency information)".into(), left.zero_speed.to_string()]);
    counts
        .row(vec!["left out: zero torque (no efficiency information)".into(), left.zero_torque.to_string()]);
    counts.row(vec!["left out: quadrant not fitted".into(), left.other_quadrant.to_string()]);
    if let Some(t) = run.envelope_tolerance_pct {
        counts.row(vec![
            format!("left out: more than {t} % above the envelope (filler)"),
            left.above_envelope.to_string(),
        ]);
    }

    let mut coefficients = Table::new(
        "Coefficients (SI: W, W/(N·m)², W/(rad/s)^i, W/(rad/s)³)",
        &["region", "coefficient", "value", "± 95 % CI", "bound", "unconstrained LS"],
    );
    let mut statistics = Table::new(
        "Fit statistics",
        &[
            "region",
            "points",
            "RMSE [W]",
            "R²",
            "max |residual| [W]",
            "efficiency RMSE [pp]",
            "efficiency max error [pp]",
        ],
    );
    let mut diagnostics = Table::new("Diagnostics", &["region", "rank", "condition number (scaled design)"]);
    for row in super::tables::coefficient_rows(fit) {
        coefficients.row(row);
    }
    for row in super::tables::statistics_rows(fit) {
        statistics.row(row);
    }
    let mut region_notes = Vec::new();
    for r in &fit.regions {
        diagnostics.row(vec![
            r.region.as_str().into(),
            r.rank.to_string(),
            format!("{:.3e}", r.condition_number),
        ]);
        let c = &r.coefficients;
        let names: Vec<String> =
            fit.basis.terms.iter().zip(c).map(|(t, v)| format!("{} = {}", t.name, sig(*v))).collect();
        region_notes.push(format!("{}: {}", r.region.as_str().replace('_', " "), names.join(", ")));
    }
    if let Some(gap) = fit.diagnostics.continuity_max_gap_w {
        diagnostics.row(vec![
            "continuity".into(),
            fit.diagnostics.continuity_constraints.to_string(),
            format!("largest loss gap at the base speed {gap:.3e} W"),
        ]);
    }
    let points = run
        .loss_map
        .points
        .iter()
        .map(|p| (p, fit.fitted_point(p)))
        .map(|(p, f)| FitPoint {
            speed_rpm: radps_to_rpm(p.shaft_speed_radps),
            torque_nm: p.torque_nm,
            sem_loss_w: p.loss_w,
            fitted_loss_w: f.fitted_loss_w,
            efficiency_pct: frac_to_pct(p.efficiency_frac),
            fitted_efficiency_pct: frac_to_pct(f.fitted_efficiency_frac),
            region: fit.regions.iter().position(|r| r.region == f.region).unwrap_or(0),
        })
        .collect();
    let envelope = run
        .envelope
        .shaft_speed_radps()
        .iter()
        .zip(run.envelope.max_torque_nm())
        .map(|(&w, &t)| (radps_to_rpm(w), t))
        .collect();
    let (efficiency_field, loss_field) = fitted_fields(run, fit);
    CalibrateReport {
        title: file_name(&run.map_path),
        subject: format!(
            "{}, {}, {} region{}",
            file_name(&run.map_path),
            fit.basis.name,
            fit.regions.len(),
            if fit.regions.len() == 1 { "" } else { "s" }
        ),
        header,
        counts,
        coefficients,
        statistics,
        diagnostics,
        cycle_check: Some(check),
        verdict: evld_report::Verdict::default(),
        contours: run
            .map
            .digitized_contours()
            .iter()
            .map(|line| {
                let map = run.map.map.points();
                line.iter().map(|&i| (radps_to_rpm(map[i].shaft_speed_radps), map[i].torque_nm)).collect()
            })
            .collect(),
        coverage: coverage_outlines(&coverage),
        points,
        efficiency_field,
        loss_field,
        envelope,
        generating: run.loss_map.points.iter().any(|p| p.torque_nm < 0.0),
        base_speed_rpm: fit.base_speed_radps().map(radps_to_rpm),
        region_notes,
        region_labels: fit
            .regions
            .iter()
            .map(|r| {
                let name = if fit.regions.len() == 1 { "map points" } else { r.region.as_str() };
                format!("{}: RMSE {:.1} W, R² {:.4}", name.replace('_', " "), r.rmse_w, r.r_squared)
            })
            .collect(),
        selection: None,
        efficiency_areas: super::tables::efficiency_area_table(fit, &run.envelope, &coverage, map),
        line_cuts: line_cuts(fit, &run.envelope, &run.loss_map, &coverage),
        loss_terms: super::loss_terms::loss_term_maps(fit, &run.envelope, &record.term_loss_energy_j),
        efficiency_range_pct: None,
    }
}

/// One line on how the QP was solved and the design reduced.
pub(crate) fn solver_description(d: &evld_fit::Diagnostics) -> String {
    let reduction = match d.reduction {
        Reduction::Gram => "design reduced through its Gram matrix (condition number ≤ 1e3)",
        Reduction::Qr => "design reduced by Householder QR",
    };
    match d.path {
        SolvePath::Clarabel { iterations, polished } => {
            format!("clarabel, {iterations} iterations, polished on its active set: {polished}; {reduction}")
        }
        SolvePath::KktCertified => format!(
            "least-squares candidate certified optimal by the KKT conditions (clarabel not needed); {reduction}"
        ),
    }
}

/// The quadrants as fitted: those asked for that the map's points have (a map of motoring
/// points fitted with both asked is a motoring fit, said so).
fn quadrants_fitted(run: &CalibrationRun) -> String {
    let points = &run.loss_map.points;
    let motoring = points.iter().any(|p| p.mechanical_power_w > 0.0);
    let generating = points.iter().any(|p| p.mechanical_power_w < 0.0);
    match (run.quadrants, motoring, generating) {
        (Quadrants::Both, true, true) | (Quadrants::Both, false, false) => "both".to_owned(),
        (Quadrants::Both, true, false) => "motoring (the map has no generating points)".to_owned(),
        (Quadrants::Both, false, true) => "generating (the map has no motoring points)".to_owned(),
        (Quadrants::Motoring, ..) => "motoring".to_owned(),
        (Quadrants::Generating, ..) => "generating".to_owned(),
    }
}

/// The region the points cover ([`evld_fit::PointCoverage`]) as the report's outlines: speed
/// in rpm, the generating quadrant's torques below 0.
fn coverage_outlines(coverage: &evld_fit::PointCoverage) -> Vec<evld_report::Outline> {
    let [motoring, generating] = coverage.boundaries();
    let chain = |c: &[[f64; 2]], sign: f64| c.iter().map(|p| (radps_to_rpm(p[0]), sign * p[1])).collect();
    let mut outlines = Vec::new();
    if !motoring.0.is_empty() {
        outlines
            .push(evld_report::Outline { upper: chain(&motoring.0, 1.0), lower: chain(&motoring.1, 1.0) });
    }
    if !generating.0.is_empty() {
        // |T| mirrored: the highest |T| is the lowest torque.
        outlines.push(evld_report::Outline {
            upper: chain(&generating.1, -1.0),
            lower: chain(&generating.0, -1.0),
        });
    }
    outlines
}

/// The speeds a line-cuts figure shows at most.
const LINE_CUTS: usize = 5;

/// Efficiency against torque at up to [`LINE_CUTS`] speeds spread over the map (motoring): a
/// speed-line map's own lines (of three points or more), else bands of ±2 % of the top speed
/// around evenly spread speeds; each with the fitted model along it, from the lowest torque
/// measured there to the envelope.
fn line_cuts(
    fit: &Calibration,
    envelope: &evld_sim::MotorEnvelope,
    loss_map: &evld_fit::LossMap,
    coverage: &evld_fit::PointCoverage,
) -> Vec<evld_report::LineCut> {
    let points: Vec<(f64, f64, f64)> = loss_map
        .points
        .iter()
        .filter(|p| p.torque_nm > 0.0)
        .map(|p| (p.shaft_speed_radps, p.torque_nm, frac_to_pct(p.efficiency_frac)))
        .collect();
    let Some(top) = points.iter().map(|p| p.0).reduce(f64::max) else { return Vec::new() };
    // (speed [rad/s], the points there) of each cut.
    let chosen: Vec<(f64, Vec<(f64, f64)>)> =
        if matches!(coverage, evld_fit::PointCoverage::SpeedLines { .. }) {
            let mut sorted = points.clone();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let mut lines: Vec<(f64, Vec<(f64, f64)>)> = Vec::new();
            for (w, t, e) in sorted {
                match lines.last_mut() {
                    Some(line) if evld_sim::same_speed_line(line.0, w) => line.1.push((t, e)),
                    _ => lines.push((w, vec![(t, e)])),
                }
            }
            lines.retain(|l| l.1.len() >= 3);
            // Evenly spread over the lines, the first and the last among them.
            let (n, m) = (lines.len(), LINE_CUTS.min(lines.len()));
            let step = if m > 1 { (n - 1) as f64 / (m - 1) as f64 } else { 0.0 };
            let mut picks: Vec<usize> = (0..m).map(|k| (k as f64 * step).round() as usize).collect();
            picks.dedup();
            picks.into_iter().map(|i| lines[i].clone()).collect()
        } else {
            [0.15, 0.3, 0.5, 0.7, 0.85]
                .iter()
                .map(|f| {
                    let w = f * top;
                    let mut near: Vec<(f64, f64)> =
                        points.iter().filter(|p| (p.0 - w).abs() <= 0.02 * top).map(|p| (p.1, p.2)).collect();
                    near.sort_by(|a, b| a.0.total_cmp(&b.0));
                    (w, near)
                })
                .filter(|c| c.1.len() >= 3)
                .collect()
        };
    chosen
        .into_iter()
        .map(|(w, measured)| {
            // From the lowest torque measured there to the envelope (below it the model is
            // extrapolated, and its fall to 0 at no torque would squeeze the scale).
            let limit = envelope.torque_at(w, evld_sim::Interpolation::Linear);
            let lowest = measured.iter().map(|p| p.0).fold(limit, f64::min);
            let fitted = (0..=60)
                .map(|k| lowest + (limit - lowest) * f64::from(k) / 60.0)
                .filter_map(|t| {
                    evld_sim::motor_efficiency_frac(t * w, fit.loss_w(t, w)).map(|e| (t, frac_to_pct(e)))
                })
                .collect();
            evld_report::LineCut { speed_rpm: radps_to_rpm(w), measured, fitted }
        })
        .collect()
}
