//! fit.json: the calibration's record, as a type (serialised through a `serde_json::Value`,
//! so that its keys are sorted at every level).

use super::inputs::CalibrationRun;
use super::model::Searches;
use super::settings::ModelChoice;
use evld_fit::{Calibration, CandidateScore, Caveat, Quadrants, Regions, ShapeCertificate, Solver, Term};
use evld_fit::{FIT_SCHEMA_VERSION, FitModel, LossInterpolator};
use evld_io::units::radps_to_rpm;
use serde::Serialize;
use std::collections::BTreeMap;

/// What the cycle check ran on, for fit.json.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CycleCheckRecord {
    /// The cycle's file name.
    pub cycle: String,
    /// The vehicle: the bundled thesis car, or the `--vehicle` file's name.
    pub vehicle: String,
    /// The gear ratio simulated (lowered for the bundled car when the motor needs it).
    pub gear_ratio: f64,
    /// The vehicle's own gear ratio.
    pub gear_ratio_of_vehicle: f64,
    /// Why the check was skipped, if it was.
    pub skipped: Option<String>,
    /// The battery energy with the model over that with the map's own losses, minus 1.
    pub energy_deviation_frac: Option<f64>,
    /// The share of the run's time with torque outside the points fitted [%].
    pub outside_points_time_pct: Option<f64>,
    /// The share of the fitted model's loss energy over that time spent outside the points
    /// fitted [%].
    pub outside_points_loss_energy_pct: Option<f64>,
    /// Each term's part of the fitted model's loss energy on the cycle [J], in the basis's
    /// order (the report's loss separation; not in fit.json).
    #[serde(skip)]
    pub term_loss_energy_j: Vec<f64>,
}

/// The whole of fit.json.
#[derive(Debug, Serialize)]
pub(crate) struct FitJson<'a> {
    /// The schema version (docs/fit.schema.json).
    schema_version: u32,
    evld_version: &'static str,
    /// The fitted model, stated completely.
    model: FitModel,
    input: Input<'a>,
    settings: Settings<'a>,
    regions: Vec<RegionRecord<'a>>,
    base_speed_rpm: Option<f64>,
    /// The same base speed at full precision: the boundary `simulate --losses` reads.
    base_speed_radps: Option<f64>,
    diagnostics: Diagnostics<'a>,
    selection_folds: Option<usize>,
    cycle_check: Option<&'a CycleCheckRecord>,
    basis_terms: &'a [Term],
    model_selection: Option<Vec<SelectionRow<'a>>>,
    /// What a reader must know before trusting the fit, each with its number.
    caveats: &'a [Caveat],
    /// How far the caveats let a reader trust the fit (`good`, `usable`, `poor`): the
    /// verdict's headline, quoted wherever the fit is used.
    standing: &'static str,
}

/// The map fitted.
#[derive(Debug, Serialize)]
struct Input<'a> {
    path: String,
    sha256: &'a str,
    /// The map's points as read ([`evld_io::map_points_sha256`]): the same table in another
    /// file is the same motor.
    points_sha256: String,
}

/// What the calibration was asked to do.
#[derive(Debug, Serialize)]
struct Settings<'a> {
    /// The `--model` given (`auto`, or the family).
    model: String,
    chosen_model: &'a str,
    formula: String,
    iron_exponent: f64,
    regions: u8,
    /// With two regions: whether continuity was imposed.
    continuity: Option<bool>,
    weights: &'static str,
    cycle: Option<String>,
    quadrants: &'static str,
    /// The shape required of the model (`--shape`).
    shape: &'static str,
    envelope: &'a str,
    solver: Solver,
}

/// One region's fit, its coefficients keyed by term name.
#[derive(Debug, Serialize)]
struct RegionRecord<'a> {
    region: &'static str,
    points: usize,
    coefficients: BTreeMap<&'a str, f64>,
    ci95: BTreeMap<&'a str, Option<f64>>,
    active_bounds: Vec<&'a str>,
    rmse_w: f64,
    r_squared: f64,
    max_abs_residual_w: f64,
    efficiency_rmse_pct_points: f64,
    efficiency_max_abs_error_pct_points: f64,
    unconstrained_coefficients: BTreeMap<&'a str, f64>,
    rank: usize,
    condition_number: f64,
}

/// The points left out of the fit, by reason.
#[derive(Debug, Serialize)]
struct LeftOut {
    zero_speed: usize,
    zero_torque: usize,
    other_quadrant: usize,
    above_envelope: usize,
}

/// How the map was read and the problem solved.
#[derive(Debug, Serialize)]
struct Diagnostics<'a> {
    map_points: usize,
    points_used: usize,
    left_out: LeftOut,
    envelope_tolerance_pct: Option<f64>,
    envelope_base_speed_rpm: f64,
    envelope_max_power_w: f64,
    envelope_peak_torque_nm: f64,
    solver: &'static str,
    reduction: &'static str,
    solver_iterations: u32,
    objective_w2: f64,
    polished: bool,
    continuity_constraints: usize,
    continuity_max_gap_w: Option<f64>,
    /// What the shape constraints certified.
    shape: &'a ShapeCertificate,
    warnings: Vec<&'a String>,
    fitted_iron_exponent: Option<f64>,
    fitted_base_speed_rpm: Option<f64>,
}

/// One candidate of `--model auto`, with whether it was chosen.
#[derive(Debug, Serialize)]
struct SelectionRow<'a> {
    #[serde(flatten)]
    score: &'a CandidateScore,
    chosen: bool,
}

impl<'a> FitJson<'a> {
    /// fit.json's content for a calibration.
    pub(crate) fn new(
        run: &'a CalibrationRun,
        fit: &'a Calibration,
        sha256: &'a str,
        searches: &'a Searches,
        cycle_check: Option<&'a CycleCheckRecord>,
        map: Option<&LossInterpolator>,
    ) -> Self {
        let names: Vec<&str> = fit.basis.terms.iter().map(|t| t.name.as_str()).collect();
        let keyed = |values: &[f64]| names.iter().copied().zip(values.iter().copied()).collect();
        let keyed_ci = |values: &[Option<f64>]| names.iter().copied().zip(values.iter().copied()).collect();
        let regions = fit
            .regions
            .iter()
            .map(|r| RegionRecord {
                region: r.region.as_str(),
                points: r.points,
                coefficients: keyed(&r.coefficients),
                ci95: keyed_ci(&r.ci95),
                active_bounds: names.iter().zip(&r.at_bound).filter(|(_, b)| **b).map(|(n, _)| *n).collect(),
                rmse_w: r.rmse_w,
                r_squared: r.r_squared,
                max_abs_residual_w: r.max_abs_residual_w,
                efficiency_rmse_pct_points: r.efficiency_rmse_pct_points,
                efficiency_max_abs_error_pct_points: r.efficiency_max_abs_error_pct_points,
                unconstrained_coefficients: keyed(&r.unconstrained),
                rank: r.rank,
                condition_number: r.condition_number,
            })
            .collect();
        let (regions_setting, continuity) = match fit.regions_setting {
            Regions::One => (1, None),
            Regions::Two { continuity, .. } => (2, Some(continuity)),
        };
        let left = &run.loss_map.left_out;
        let d = &fit.diagnostics;
        let quadrants = match run.quadrants {
            Quadrants::Both => "both",
            Quadrants::Motoring => "motoring",
            Quadrants::Generating => "generating",
        };
        Self {
            schema_version: FIT_SCHEMA_VERSION,
            evld_version: env!("CARGO_PKG_VERSION"),
            model: FitModel {
                map_winding_temp_c: run.given.map_winding_temp_c,
                ..FitModel::of(fit, &run.envelope, &run.loss_map.points, map)
            },
            input: Input {
                path: run.map_path.display().to_string(),
                sha256,
                points_sha256: evld_io::map_points_sha256(&run.map.map),
            },
            settings: Settings {
                model: if run.model == ModelChoice::Auto {
                    "auto".to_owned()
                } else {
                    fit.basis.name.clone()
                },
                chosen_model: &fit.basis.name,
                formula: fit.basis.formula(),
                iron_exponent: run.iron_exponent,
                regions: regions_setting,
                continuity,
                weights: fit.weighting,
                cycle: run.cycle_path.as_ref().map(|p| p.display().to_string()),
                quadrants,
                shape: run.settings.shape.name(),
                envelope: &run.envelope_source,
                solver: run.settings.solver,
            },
            regions,
            base_speed_rpm: fit.base_speed_radps().map(radps_to_rpm),
            base_speed_radps: fit.base_speed_radps(),
            diagnostics: Diagnostics {
                map_points: run.map.map.len(),
                points_used: run.loss_map.points.len(),
                left_out: LeftOut {
                    zero_speed: left.zero_speed,
                    zero_torque: left.zero_torque,
                    other_quadrant: left.other_quadrant,
                    above_envelope: left.above_envelope,
                },
                envelope_tolerance_pct: run.envelope_tolerance_pct,
                envelope_base_speed_rpm: radps_to_rpm(run.envelope.base_speed_radps()),
                envelope_max_power_w: run.envelope.max_power_w(),
                envelope_peak_torque_nm: run.envelope.peak_torque_nm(),
                solver: d.path.name(),
                reduction: d.reduction.name(),
                solver_iterations: d.path.iterations(),
                objective_w2: d.objective,
                polished: d.path.polished(),
                continuity_constraints: d.continuity_constraints,
                continuity_max_gap_w: d.continuity_max_gap_w,
                shape: &d.shape,
                warnings: run.warning_texts().chain(&searches.caveats).collect(),
                fitted_iron_exponent: searches.iron_exponent,
                fitted_base_speed_rpm: searches.base_speed_radps.map(radps_to_rpm),
            },
            selection_folds: searches.folds,
            cycle_check,
            basis_terms: &fit.basis.terms,
            caveats: &searches.fit_caveats,
            standing: evld_fit::Standing::of(searches.fit_caveats.iter().map(|c| c.kind)).name(),
            model_selection: searches.selection.as_ref().map(|(scores, chosen)| {
                scores
                    .iter()
                    .enumerate()
                    .map(|(i, score)| SelectionRow { score, chosen: i == *chosen })
                    .collect()
            }),
        }
    }

    /// The file's bytes: pretty-printed, keys sorted at every level.
    pub(crate) fn to_vec_pretty(&self) -> serde_json::Result<Vec<u8>> {
        serde_json::to_vec_pretty(&serde_json::to_value(self)?)
    }
}
