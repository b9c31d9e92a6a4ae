//! `evld calibrate`: fit a loss model to a motor efficiency map.

use crate::cli::{
    CalibrateArgs, DuplicatesArg, ModelFamilyArg, QuadrantsArg, RegionsArg, SolverArg, WeightsArg,
};
use crate::data::{STANDIN_MAP, THESIS_CAR, WLTC_3B, or_bundled};
use crate::text_table::TextTable;
use anyhow::{Context, Result, bail};
use evld_fit::{
    Calibration, Candidate, CandidateScore, Family, FitSettings, LossBasis, LossMap, Quadrants, Regions,
    SelectionSettings, Solver, Weighting, calibrate, cycle_dwell_weights, fit_base_speed, fit_iron_exponent,
    select,
};
use evld_io::units::{frac_to_pct, radps_to_rpm, rpm_to_radps};
use evld_io::{
    Duplicates, GridDatasheet, MapReadOptions, MotorMapInput, OutputSet, grid_xlsx, push_fixed, read_cycle,
    read_envelope_with, read_motor_map_with, read_vehicle, sha256_hex,
};
use evld_report::ModelGrid;
use evld_sim::{LossModel, Motor, MotorEnvelope, SimSettings, simulate};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Everything `calibrate` read and decided before fitting.
pub struct CalibrationRun {
    pub map_path: PathBuf,
    pub map: MotorMapInput,
    pub envelope: MotorEnvelope,
    pub envelope_source: String,
    pub loss_map: LossMap,
    pub basis: LossBasis,
    pub settings: FitSettings,
    pub quadrants: Quadrants,
    pub iron_exponent: f64,
    pub model: ModelFamilyArg,
    pub cycle_path: Option<PathBuf>,
    pub warnings: Vec<String>,
    pub out: PathBuf,
    /// The envelope tolerance [%] points above which are left out; `None` with
    /// `--keep-off-envelope`.
    pub envelope_tolerance_pct: Option<f64>,
}

impl CalibrationRun {
    /// Read the inputs and turn the arguments into fit settings.
    /// `envelope`: the map's own envelope file (paired in a folder), used when `--envelope`
    /// is not given.
    pub fn load(
        args: &CalibrateArgs,
        map_path: &Path,
        envelope: Option<&Path>,
        out: PathBuf,
    ) -> Result<Self> {
        let map_path = map_path.to_owned();
        let read_options = map_read_options(args)?;
        let mut map = read_motor_map_with(&map_path, &read_options).context("reading the motor map")?;
        let mut warnings = map.warnings.clone();
        let (envelope, envelope_source) = if let Some(path) = args.envelope.as_deref().or(envelope) {
            (
                read_envelope_with(path, &read_options).context("reading the torque envelope")?,
                path.display().to_string(),
            )
        } else if let Some(e) = &map.envelope {
            (e.clone(), format!("{} (sheet '{}')", map_path.display(), evld_io::ENVELOPE_SHEET))
        } else {
            let e = MotorEnvelope::upper_hull(&map.map).with_context(|| {
                format!("{}: the map's points give no usable envelope", map_path.display())
            })?;
            warnings.push(format!(
                "{} has no envelope: using the upper hull of its map points (give --envelope to set one)",
                map_path.display()
            ));
            (e, format!("upper hull of {}", map_path.display()))
        };
        if let Some(first_radps) = envelope.held_below_radps() {
            map.notes.push(format!(
                "the envelope starts at {:.0} rpm: below that it holds its first torque, {:.1} N·m",
                radps_to_rpm(first_radps),
                envelope.max_torque_nm()[0]
            ));
        }
        for (name, step) in [("--grid-step-rpm", args.grid_step_rpm), ("--grid-step-nm", args.grid_step_nm)] {
            if let Some(s) = step
                && !(s.is_finite() && s > 0.0)
            {
                bail!("{name} {s}: must be a finite step above 0");
            }
        }
        if !(args.envelope_tolerance.is_finite() && args.envelope_tolerance >= 0.0) {
            bail!(
                "--envelope-tolerance {}: must be a finite percentage, 0 or above",
                args.envelope_tolerance
            );
        }
        let quadrants = match args.quadrants {
            None | Some(QuadrantsArg::Both) => Quadrants::Both,
            Some(QuadrantsArg::Motoring) => Quadrants::Motoring,
            Some(QuadrantsArg::Generating) => Quadrants::Generating,
        };
        if quadrants == Quadrants::Generating && !map.map.has_generating_points() {
            bail!(
                "{}: --quadrants generating, but the map has no generating (negative-torque) points",
                map_path.display()
            );
        }
        if args.quadrants == Some(QuadrantsArg::Both) && !map.map.has_generating_points() {
            warnings.push(format!(
                "{}: --quadrants both, but the map has no generating quadrant",
                map_path.display()
            ));
        }
        let mut loss_map = LossMap::from_map(&map.map, quadrants);
        leave_out_off_envelope(&mut loss_map, &map, &envelope, args, &mut warnings);
        if !(args.iron_exponent.is_finite() && args.iron_exponent > 0.0) {
            bail!("--iron-exponent {}: must be a finite number above 0", args.iron_exponent);
        }
        let peak_torque_nm = envelope.peak_torque_nm();
        let top_speed_radps = envelope.max_speed_radps();
        let basis = match args.model {
            ModelFamilyArg::Custom => {
                let Some(terms) = &args.terms else {
                    bail!("--model custom needs --terms, e.g. --terms \"1, T^2, w, w^3\"");
                };
                // A .toml file holds the terms as `terms = [...]`.
                let is_file = Path::new(terms).extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"));
                let spec = if is_file {
                    evld_io::read_terms_toml(Path::new(terms)).context("reading --terms")?
                } else {
                    terms.clone()
                };
                LossBasis::custom(&spec).context("reading --terms")?
            }
            other => {
                if args.terms.is_some() {
                    warnings.push("--terms has effect only with --model custom".to_owned());
                }
                family_of(other).basis(args.iron_exponent, peak_torque_nm, top_speed_radps)
            }
        };
        if args.fit_iron_exponent && !matches!(args.model, ModelFamilyArg::Thesis | ModelFamilyArg::ThesisFw)
        {
            bail!("--fit-iron-exponent works with --model thesis or thesis+fw (the families with K_I·ω^i)");
        }
        if args.model == ModelFamilyArg::Auto && (args.fit_iron_exponent || args.fit_base_speed) {
            bail!("--model auto does not combine with --fit-iron-exponent or --fit-base-speed");
        }
        if args.fit_base_speed && args.regions != Some(RegionsArg::Two) {
            bail!("--fit-base-speed needs --regions 2");
        }
        if args.fit_iron_exponent && args.fit_base_speed {
            bail!("--fit-iron-exponent and --fit-base-speed search one parameter at a time: give one");
        }
        // Free-sign families are kept non-negative on a grid inside the envelope too.
        let positivity_points = if matches!(args.model, ModelFamilyArg::Poly3 | ModelFamilyArg::Auto) {
            positivity_grid(&envelope, map.map.has_generating_points() && quadrants != Quadrants::Motoring)
        } else {
            Vec::new()
        };
        match args.folds {
            Some(k) if k < 2 => bail!("--folds {k}: a cross-validation needs at least 2 folds"),
            Some(_) if args.model != ModelFamilyArg::Auto => {
                warnings.push("--folds has effect only with --model auto (ignored)".to_owned());
            }
            _ => {}
        }
        let two_regions = args.regions == Some(RegionsArg::Two)
            || (args.model == ModelFamilyArg::Auto && args.regions.is_none());
        if !two_regions && (args.no_continuity || args.continuity) {
            warnings
                .push("--continuity/--no-continuity have effect only with two regions (ignored)".to_owned());
        }
        let regions = match args.regions.unwrap_or(RegionsArg::One) {
            RegionsArg::One => {
                if args.base_speed_rpm.is_some() && !two_regions {
                    warnings.push("--base-speed-rpm has no effect with --regions 1".to_owned());
                }
                Regions::One
            }
            RegionsArg::Two => {
                let base_speed_radps = match args.base_speed_rpm {
                    Some(rpm) if rpm.is_finite() && rpm > 0.0 => rpm_to_radps(rpm),
                    Some(rpm) => bail!("--base-speed-rpm {rpm}: must be a finite speed above 0"),
                    None => envelope.base_speed_radps(),
                };

                Regions::Two { base_speed_radps, continuity: !args.no_continuity }
            }
        };
        // With the envelope's own boundary, a side of it without enough points for the model
        // (a coarse map whose base speed is its top speed) is fitted as one region, said so;
        // a boundary the user gave stays as asked (and fails with the region named).
        let regions = match regions {
            Regions::Two { base_speed_radps, .. }
                if args.base_speed_rpm.is_none() && !args.fit_base_speed =>
            {
                let below =
                    loss_map.points.iter().filter(|p| p.shaft_speed_radps <= base_speed_radps).count();
                let above = loss_map.points.len() - below;
                let needed = basis.len();
                if below < needed || above < needed {
                    warnings.push(format!(
                        "--regions 2: the base speed {:.0} rpm leaves {below} points below it and {above} above, fewer than the model's {needed} coefficients on one side: fitted as one region",
                        radps_to_rpm(base_speed_radps)
                    ));
                    Regions::One
                } else {
                    regions
                }
            }
            other => other,
        };
        let mut cycle_path = None;
        let weighting = match args.weights {
            WeightsArg::Uniform => Weighting::Uniform,
            WeightsArg::Relative => Weighting::Relative,
            WeightsArg::Cycle => {
                let path = or_bundled(args.cycle.as_deref(), WLTC_3B);
                let cycle = read_cycle(&path).context("reading the driving cycle for --weights cycle")?;
                let vehicle_path = or_bundled(args.vehicle.as_deref(), THESIS_CAR);
                let mut vehicle =
                    read_vehicle(&vehicle_path).context("reading the vehicle for --weights cycle")?;
                if args.vehicle.is_none()
                    && let Some((adapted, note)) = geared_for(&vehicle, &cycle, &envelope)?
                {
                    vehicle = adapted;
                    map.notes.push(format!("--weights cycle: {note}"));
                }
                // The operating points do not depend on the loss model, only on the envelope.
                let motor = Motor { envelope: envelope.clone(), losses: LossModel::THESIS };
                let trace = simulate(&vehicle, &motor, &cycle, &SimSettings::default())
                    .with_context(|| format!("simulating {} for --weights cycle", path.display()))?;
                cycle_path = Some(path);
                Weighting::Cycle(cycle_dwell_weights(&loss_map, &trace))
            }
        };
        Ok(Self {
            map_path,
            map,
            envelope,
            envelope_source,
            loss_map,
            basis,
            settings: FitSettings {
                regions,
                weighting,
                positivity_points,
                solver: match args.solver {
                    SolverArg::Auto => Solver::Auto,
                    SolverArg::Clarabel => Solver::Clarabel,
                },
            },
            quadrants,
            iron_exponent: args.iron_exponent,
            model: args.model,
            cycle_path,
            warnings,
            out,
            envelope_tolerance_pct: (!args.keep_off_envelope).then_some(args.envelope_tolerance),
        })
    }
}

/// The bundled car with a gear ratio that lets `envelope`'s top speed cover the cycle's top
/// speed with a 5 % margin, and a line saying so; `None` when its own ratio already does.
pub fn geared_for(
    vehicle: &evld_sim::Vehicle,
    cycle: &evld_sim::DriveCycle,
    envelope: &MotorEnvelope,
) -> Result<Option<(evld_sim::Vehicle, String)>> {
    let needed_radps = 1.05 * vehicle.tau_per_m() * cycle.max_speed_mps();
    let top_radps = envelope.max_speed_radps();
    if needed_radps <= top_radps || cycle.max_speed_mps() <= 0.0 {
        return Ok(None);
    }
    let mut params = vehicle.params().clone();
    let old_ratio = params.gear_ratio;
    params.gear_ratio = old_ratio * top_radps / needed_radps;
    let note = format!(
        "gear ratio {old_ratio:.2} → {:.2} so that {:.0} rpm covers {:.1} km/h with a 5 % margin",
        params.gear_ratio,
        radps_to_rpm(top_radps),
        cycle.max_speed_mps() * 3.6
    );
    let adapted = evld_sim::Vehicle::new(params).context("the bundled car with an adapted gear ratio")?;
    Ok(Some((adapted, note)))
}

/// The map reader's options from the command line.
fn map_read_options(args: &CalibrateArgs) -> Result<MapReadOptions> {
    Ok(MapReadOptions {
        sheet: args.sheet.clone(),
        columns: match &args.columns {
            Some(spec) => MapReadOptions::parse_columns(spec).map_err(anyhow::Error::msg)?,
            None => Vec::new(),
        },
        units: match &args.units {
            Some(spec) => MapReadOptions::parse_units(spec).map_err(anyhow::Error::msg)?,
            None => Vec::new(),
        },
        duplicates: match args.duplicates {
            DuplicatesArg::Error => Duplicates::Error,
            DuplicatesArg::Mean => Duplicates::Mean,
        },
    })
}

/// The shipped family of a command-line choice (custom and auto have none: thesis stands in).
fn family_of(model: ModelFamilyArg) -> Family {
    match model {
        ModelFamilyArg::Auckland => Family::Auckland,
        ModelFamilyArg::Polito => Family::Polito,
        ModelFamilyArg::ThesisFw => Family::ThesisFw,
        ModelFamilyArg::Poly3 => Family::Poly3,
        ModelFamilyArg::Thesis | ModelFamilyArg::Custom | ModelFamilyArg::Auto => Family::Thesis,
    }
}

/// A 40 × 21 (per quadrant) grid inside the envelope where free-sign models must give a
/// loss ≥ 0: (torque [N·m], speed [rad/s]).
fn positivity_grid(envelope: &MotorEnvelope, generating: bool) -> Vec<(f64, f64)> {
    let top = envelope.max_speed_radps();
    let mut points = Vec::new();
    for i in 1..=40 {
        let w = top * f64::from(i) / 40.0;
        let t_max = envelope.torque_at(w, evld_sim::Interpolation::Linear);
        for j in 0..=20 {
            let t = t_max * f64::from(j) / 20.0;
            points.push((t, w));
            if generating && j > 0 {
                points.push((-t, w));
            }
        }
    }
    points
}

/// Leave the map points well above the envelope out of the fit (or, with
/// `--keep-off-envelope`, keep them with a warning).
fn leave_out_off_envelope(
    loss_map: &mut LossMap,
    map: &MotorMapInput,
    envelope: &MotorEnvelope,
    args: &CalibrateArgs,
    warnings: &mut Vec<String>,
) {
    let tolerance_frac = args.envelope_tolerance / 100.0;
    let limit = |w: f64| envelope.torque_at(w, evld_sim::Interpolation::Linear);
    let above: Vec<usize> = if args.keep_off_envelope {
        let mut probe = loss_map.clone();
        probe.leave_out_above(tolerance_frac, limit)
    } else {
        loss_map.leave_out_above(tolerance_frac, limit)
    };
    if let Some(&first) = above.first() {
        let at = map.sources.get(first).map_or_else(String::new, |l| format!(" (first: {l})"));
        let tolerance = args.envelope_tolerance;
        warnings.push(if args.keep_off_envelope {
            format!("{} map points lie more than {tolerance} % above the envelope and are fitted (--keep-off-envelope){at}", above.len())
        } else {
            format!("left out {} map points more than {tolerance} % above the envelope, as filler{at}; --keep-off-envelope fits them", above.len())
        });
    }
}

/// fit.json.
pub fn fit_json(
    run: &CalibrationRun,
    fit: &Calibration,
    sha256: &str,
    searches: &Searches,
    cycle_check: Option<&crate::calibrate_report::CycleCheckRecord>,
) -> Value {
    let names: Vec<&str> = fit.basis.terms.iter().map(|t| t.name.as_str()).collect();
    let regions: Vec<Value> = fit
        .regions
        .iter()
        .map(|r| {
            let coefficients: serde_json::Map<String, Value> =
                names.iter().zip(&r.coefficients).map(|(n, c)| ((*n).to_owned(), json!(c))).collect();
            let ci: serde_json::Map<String, Value> =
                names.iter().zip(&r.ci95).map(|(n, c)| ((*n).to_owned(), json!(c))).collect();
            let unconstrained: serde_json::Map<String, Value> =
                names.iter().zip(&r.unconstrained).map(|(n, c)| ((*n).to_owned(), json!(c))).collect();
            let active: Vec<&str> =
                names.iter().zip(&r.at_bound).filter(|(_, b)| **b).map(|(n, _)| *n).collect();
            json!({
                "region": r.region.as_str(),
                "points": r.points,
                "coefficients": coefficients,
                "ci95": ci,
                "active_bounds": active,
                "rmse_w": r.rmse_w,
                "r_squared": r.r_squared,
                "max_abs_residual_w": r.max_abs_residual_w,
                "efficiency_rmse_pct_points": r.efficiency_rmse_pct_points,
                "efficiency_max_abs_error_pct_points": r.efficiency_max_abs_error_pct_points,
                "unconstrained_coefficients": unconstrained,
                "rank": r.rank,
                "condition_number": r.condition_number,
            })
        })
        .collect();
    let (regions_setting, continuity) = match fit.regions_setting {
        Regions::One => (1, Value::Null),
        Regions::Two { continuity, .. } => (2, json!(continuity)),
    };
    let left = &run.loss_map.left_out;
    json!({
        "evld_version": env!("CARGO_PKG_VERSION"),
        "input": { "path": run.map_path.display().to_string(), "sha256": sha256 },
        "settings": {
            "model": if run.model == ModelFamilyArg::Auto { "auto".to_owned() } else { fit.basis.name.clone() },
            "chosen_model": fit.basis.name,
            "formula": fit.basis.formula(),
            "iron_exponent": run.iron_exponent,
            "regions": regions_setting,
            "continuity": continuity,
            "weights": fit.weighting,
            "cycle": run.cycle_path.as_ref().map(|p| p.display().to_string()),
            "quadrants": match run.quadrants { Quadrants::Both => "both", Quadrants::Motoring => "motoring", Quadrants::Generating => "generating" },
            "envelope": run.envelope_source,
            "solver": run.settings.solver,
        },
        "regions": regions,
        "base_speed_rpm": fit.base_speed_radps().map(radps_to_rpm),
        "diagnostics": {
            "map_points": run.map.map.len(),
            "points_used": run.loss_map.points.len(),
            "left_out": { "zero_speed": left.zero_speed, "zero_torque": left.zero_torque, "other_quadrant": left.other_quadrant, "above_envelope": left.above_envelope },
            "envelope_tolerance_pct": run.envelope_tolerance_pct,
            "envelope_base_speed_rpm": radps_to_rpm(run.envelope.base_speed_radps()),
            "envelope_max_power_w": run.envelope.max_power_w(),
            "envelope_peak_torque_nm": run.envelope.peak_torque_nm(),
            "solver": fit.diagnostics.solver,
            "reduction": fit.diagnostics.reduction,
            "solver_iterations": fit.diagnostics.solver_iterations,
            "objective_w2": fit.diagnostics.objective,
            "polished": fit.diagnostics.polished,
            "continuity_constraints": fit.diagnostics.continuity_constraints,
            "continuity_max_gap_w": fit.diagnostics.continuity_max_gap_w,
            "warnings": run.warnings.iter().chain(&searches.caveats).collect::<Vec<_>>(),
            "fitted_iron_exponent": searches.iron_exponent,
            "fitted_base_speed_rpm": searches.base_speed_radps.map(radps_to_rpm),
        },
        "selection_folds": searches.folds,
        "cycle_check": cycle_check,
        "basis_terms": fit.basis.terms,
        "model_selection": searches.selection.as_ref().map(|(scores, chosen)| {
            scores
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let mut v = serde_json::to_value(s).unwrap_or(Value::Null);
                    if let Value::Object(m) = &mut v {
                        m.insert("chosen".into(), json!(i == *chosen));
                    }
                    v
                })
                .collect::<Vec<_>>()
        }),
    })
}

/// loss_map.csv: one row per used point, written straight to its file by the returned
/// function (a million-point map makes a ~65 MB table: it is never held in memory). A second
/// thread formats blocks of rows while this one writes the previous block.
pub fn loss_map_csv<'a>(
    run: &'a CalibrationRun,
    fit: &'a Calibration,
) -> impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()> + 'a {
    /// Rows per formatted block (about 1 MB).
    const BLOCK_ROWS: usize = 16_384;
    let format_block = move |points: &[evld_fit::LossPoint]| {
        let mut text = String::with_capacity(points.len() * 72);
        for p in points {
            let f = fit.fitted_point(p);
            for (i, v) in [radps_to_rpm(p.shaft_speed_radps), p.torque_nm, frac_to_pct(p.efficiency_frac)]
                .into_iter()
                .enumerate()
            {
                if i > 0 {
                    text.push(',');
                }
                push_fixed(&mut text, v, 4);
            }
            text.push(',');
            text.push_str(f.region.as_str());
            for v in [p.loss_w, f.fitted_loss_w, f.residual_w, frac_to_pct(f.fitted_efficiency_frac)] {
                text.push(',');
                push_fixed(&mut text, v, 4);
            }
            text.push('\n');
        }
        text
    };
    move |w| {
        w.write_all(b"speed_rpm,torque_nm,efficiency_pct,region,sem_loss_w,fitted_loss_w,residual_w,fitted_efficiency_pct\n")?;
        let points = &run.loss_map.points;
        if points.len() <= BLOCK_ROWS {
            return w.write_all(format_block(points).as_bytes());
        }
        std::thread::scope(|scope| {
            // Blocks are formatted in parallel a window at a time on a second thread while
            // this one writes; at most two windows wait, so memory stays a few MB.
            let (sender, receiver) = std::sync::mpsc::sync_channel::<Vec<String>>(2);
            scope.spawn(move || {
                use rayon::prelude::*;
                let blocks: Vec<&[evld_fit::LossPoint]> = points.chunks(BLOCK_ROWS).collect();
                for window in blocks.chunks(4) {
                    let texts = window.par_iter().map(|b| format_block(b)).collect();
                    if sender.send(texts).is_err() {
                        break; // the writer stopped on an error
                    }
                }
            });
            for texts in receiver {
                for text in texts {
                    w.write_all(text.as_bytes())?;
                }
            }
            Ok(())
        })
    }
}

/// The fitted model on a regular grid inside the envelope, about `speed_divisions` speeds by
/// `torque_divisions` torques per quadrant, at round steps (display units; rounded as a
/// datasheet: 0.01 % and 0.1 W).
pub fn model_grid(
    run: &CalibrationRun,
    fit: &Calibration,
    speed_divisions: f64,
    torque_divisions: f64,
) -> ModelGrid {
    let max_rpm = radps_to_rpm(run.envelope.max_speed_radps());
    let speed_step = nice_step(max_rpm / speed_divisions);
    let peak = run.envelope.peak_torque_nm();
    let torque_step = nice_step(peak / torque_divisions);
    let speed_count = (max_rpm / speed_step + 1e-9).floor() as u32;
    let speeds_rpm: Vec<f64> = (1..=speed_count).map(|i| f64::from(i) * speed_step).collect();
    let generating = run.loss_map.points.iter().any(|p| p.torque_nm < 0.0);
    let top = (peak / torque_step).floor() as i32;
    let bottom = if generating { -top } else { 1 };
    let torques_nm: Vec<f64> =
        (bottom..=top).filter(|&i| i != 0).map(|i| f64::from(i) * torque_step).collect();
    model_on(run, fit, speeds_rpm, torques_nm)
}

/// Round steps from `from` to `to` (both included: the ends are added when they are not on
/// the steps), `step` apart.
fn steps_covering(from: f64, to: f64, step: f64) -> Vec<f64> {
    let mut values = Vec::new();
    let first = (from / step + 1e-9).ceil() as i64;
    if from < first as f64 * step - 1e-9 * step {
        values.push(from);
    }
    let mut k = first;
    while (k as f64) * step <= to + 1e-9 * step {
        values.push(k as f64 * step);
        k += 1;
    }
    if values.last().is_none_or(|&v| v < to - 1e-9 * step) {
        values.push(to);
    }
    values
}

/// The datasheets' grid: speeds [rpm] from the map's lowest to its highest speed (or the
/// envelope's top speed, whichever is higher), torques [N·m] up to the envelope's peak (and
/// down to minus it with a generating quadrant), `speed_step_rpm` and `torque_step_nm` apart
/// (default: round steps of about 1/24 and 1/20 of the ranges); the exact ends are rows and
/// columns of their own.
pub fn datasheet_grid(
    run: &CalibrationRun,
    fit: &Calibration,
    speed_step_rpm: Option<f64>,
    torque_step_nm: Option<f64>,
) -> ModelGrid {
    let speeds = run.loss_map.points.iter().map(|p| radps_to_rpm(p.shaft_speed_radps));
    let lowest_rpm = speeds.clone().fold(f64::INFINITY, f64::min);
    let highest_rpm = speeds.fold(radps_to_rpm(run.envelope.max_speed_radps()), f64::max);
    let lowest_rpm = if lowest_rpm.is_finite() { lowest_rpm } else { 0.0 };
    let speed_step = speed_step_rpm.unwrap_or_else(|| nice_step(highest_rpm / 24.0));
    let peak =
        run.loss_map.points.iter().map(|p| p.torque_nm.abs()).fold(run.envelope.peak_torque_nm(), f64::max);
    let torque_step = torque_step_nm.unwrap_or_else(|| nice_step(peak / 20.0));
    let speeds_rpm: Vec<f64> =
        steps_covering(lowest_rpm, highest_rpm, speed_step).into_iter().filter(|&n| n > 0.0).collect();
    let positive: Vec<f64> =
        steps_covering(torque_step.min(peak), peak, torque_step).into_iter().filter(|&t| t > 0.0).collect();
    let generating = run.loss_map.points.iter().any(|p| p.torque_nm < 0.0);
    let mut torques_nm: Vec<f64> =
        if generating { positive.iter().rev().map(|t| -t).collect() } else { Vec::new() };
    torques_nm.extend(&positive);
    model_on(run, fit, speeds_rpm, torques_nm)
}

/// The fitted model on a grid of speeds [rpm] and torques [N·m], blank above the envelope.
fn model_on(
    run: &CalibrationRun,
    fit: &Calibration,
    speeds_rpm: Vec<f64>,
    torques_nm: Vec<f64>,
) -> ModelGrid {
    let mut efficiency_pct = Vec::with_capacity(speeds_rpm.len());
    let mut loss_w = Vec::with_capacity(speeds_rpm.len());
    for &n in &speeds_rpm {
        let w = rpm_to_radps(n);
        let limit = run.envelope.torque_at(w, evld_sim::Interpolation::Linear);
        let mut e_row = Vec::with_capacity(torques_nm.len());
        let mut l_row = Vec::with_capacity(torques_nm.len());
        for &t in &torques_nm {
            if t.abs() > limit + 1e-9 {
                e_row.push(None);
                l_row.push(None);
                continue;
            }
            let l = fit.loss_w(t, w);
            let eta = evld_fit::efficiency_from_loss(t * w, l);
            e_row.push((eta > 0.0).then(|| (frac_to_pct(eta) * 100.0).round() / 100.0));
            l_row.push(Some((l * 10.0).round() / 10.0));
        }
        efficiency_pct.push(e_row);
        loss_w.push(l_row);
    }
    ModelGrid { speeds_rpm, torques_nm, loss_w, efficiency_pct }
}

/// The thesis's two datasheets of the fitted model: (efficiency sheet, loss sheet).
pub fn datasheets(
    run: &CalibrationRun,
    fit: &Calibration,
    args: &CalibrateArgs,
) -> (GridDatasheet, GridDatasheet) {
    let g = datasheet_grid(run, fit, args.grid_step_rpm, args.grid_step_nm);
    (
        GridDatasheet {
            sheet: "Motor_Efficiency_map".into(),
            corner: "efficiency [%] | speed [rpm] \\ torque [Nm]".into(),
            speeds_rpm: g.speeds_rpm.clone(),
            torques_nm: g.torques_nm.clone(),
            cells: g.efficiency_pct,
        },
        GridDatasheet {
            sheet: "Power_loss_map".into(),
            corner: "loss [W] | speed [rpm] \\ torque [Nm]".into(),
            speeds_rpm: g.speeds_rpm,
            torques_nm: g.torques_nm,
            cells: g.loss_w,
        },
    )
}

/// A round step (1, 2, 2.5 or 5 × 10^k) near `raw`.
fn nice_step(raw: f64) -> f64 {
    let exp = raw.log10().floor();
    let base = 10f64.powf(exp);
    let f = raw / base;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// One row per region and coefficient: region, name, value, ± 95 % CI, bound, unconstrained.
pub fn coefficient_rows(fit: &Calibration) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for r in &fit.regions {
        for (j, term) in fit.basis.terms.iter().enumerate() {
            rows.push(vec![
                r.region.as_str().to_owned(),
                term.name.clone(),
                format_coefficient(r.coefficients[j]),
                r.ci95[j].map_or_else(|| "—".into(), format_coefficient),
                if r.at_bound[j] { "active (= 0)".into() } else { String::new() },
                format_coefficient(r.unconstrained[j]),
            ]);
        }
    }
    rows
}

/// One row per region: region, points, RMSE, R², max |residual|, efficiency RMSE and max.
pub fn statistics_rows(fit: &Calibration) -> Vec<Vec<String>> {
    fit.regions
        .iter()
        .map(|r| {
            vec![
                r.region.as_str().to_owned(),
                r.points.to_string(),
                format!("{:.3}", r.rmse_w),
                format!("{:.6}", r.r_squared),
                format!("{:.3}", r.max_abs_residual_w),
                format!("{:.4}", r.efficiency_rmse_pct_points),
                format!("{:.4}", r.efficiency_max_abs_error_pct_points),
            ]
        })
        .collect()
}

/// A coefficient for people: fixed notation in 1e-3..1e5, scientific outside.
pub fn format_coefficient(v: f64) -> String {
    if v.abs() >= 1e-3 && v.abs() < 1e5 || v.abs() <= 0.0 { format!("{v:.6}") } else { format!("{v:.4e}") }
}

/// Print the coefficient table and fit statistics.
pub fn print_fit(run: &CalibrationRun, fit: &Calibration) {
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

/// What the searches around the convex fit found.
#[derive(Debug, Default)]
pub struct Searches {
    /// `--model auto`: every candidate's scores and the chosen index.
    pub selection: Option<(Vec<CandidateScore>, usize)>,
    /// `--model auto`: the folds of its cross-validation.
    pub folds: Option<usize>,
    /// Caveats on the chosen model (free signs), one line each.
    pub caveats: Vec<String>,
    /// `--fit-iron-exponent`: the exponent found.
    pub iron_exponent: Option<f64>,
    /// `--fit-base-speed`: the boundary found [rad/s].
    pub base_speed_radps: Option<f64>,
}

/// Fit the chosen model, running the selection or searches the arguments ask for.
fn fit_model(
    run: &CalibrationRun,
    args: &CalibrateArgs,
) -> Result<(Calibration, Searches), evld_fit::FitError> {
    let mut searches = Searches::default();
    if run.model == ModelFamilyArg::Auto {
        let two = match run.settings.regions {
            Regions::Two { .. } => run.settings.regions,
            Regions::One => Regions::Two {
                base_speed_radps: run.envelope.base_speed_radps(),
                continuity: !args.no_continuity,
            },
        };
        // --regions, when given, limits the candidates to that many regions.
        let region_counts: Vec<Regions> = match args.regions {
            Some(RegionsArg::One) => vec![Regions::One],
            Some(RegionsArg::Two) if run.settings.regions == Regions::One => vec![Regions::One],
            Some(RegionsArg::Two) => vec![two],
            None => vec![Regions::One, two],
        };
        let mut candidates = Vec::new();
        for family in Family::ALL {
            for &regions in &region_counts {
                let basis = family.basis(
                    run.iron_exponent,
                    run.envelope.peak_torque_nm(),
                    run.envelope.max_speed_radps(),
                );
                let settings = FitSettings { regions, ..run.settings.clone() };
                candidates.push(Candidate { basis, settings });
            }
        }
        let selection = SelectionSettings { folds: args.folds.unwrap_or(5), ..SelectionSettings::default() };
        let (scores, chosen, fit) = select(&run.loss_map, &candidates, &selection)?;
        searches.caveats = model_caveats(run, &fit, Some((&scores, chosen)));
        searches.selection = Some((scores, chosen));
        searches.folds = Some(selection.folds);
        return Ok((fit, searches));
    }
    if args.fit_iron_exponent {
        let family = family_of(run.model);
        let (i, fit) = fit_iron_exponent(&run.loss_map, family, &run.settings, (1.0, 2.0))?;
        searches.iron_exponent = Some(i);
        return Ok((fit, searches));
    }
    if args.fit_base_speed {
        let nominal = match run.settings.regions {
            Regions::Two { base_speed_radps, .. } => base_speed_radps,
            Regions::One => run.envelope.base_speed_radps(),
        };
        let (wb, fit) =
            fit_base_speed(&run.loss_map, &run.basis, &run.settings, (0.5 * nominal, 2.0 * nominal))?;
        searches.base_speed_radps = Some(wb);
        return Ok((fit, searches));
    }
    let fit = match calibrate(&run.loss_map, &run.basis, &run.settings) {
        Ok(fit) => fit,
        // The envelope's own boundary leaves a region the data cannot fit (a coarse map): one
        // region, said so. A boundary the user gave stays as asked.
        Err(e @ (evld_fit::FitError::TooFewPoints { .. } | evld_fit::FitError::Unidentifiable { .. }))
            if matches!(run.settings.regions, Regions::Two { .. }) && args.base_speed_rpm.is_none() =>
        {
            searches
                .caveats
                .push(format!("--regions 2 cannot be fitted on this map ({e}): fitted as one region"));
            calibrate(
                &run.loss_map,
                &run.basis,
                &FitSettings { regions: Regions::One, ..run.settings.clone() },
            )?
        }
        Err(e) => return Err(e),
    };
    searches.caveats.extend(model_caveats(run, &fit, None));
    Ok((fit, searches))
}

/// Caveats on a model with free-signed coefficients (poly3, custom `~` terms): the best
/// physically signed candidate of a selection, coefficients whose 95 % interval contains 0,
/// and negative predicted losses inside the envelope (on the 40 × 21 positivity grid).
fn model_caveats(
    run: &CalibrationRun,
    fit: &Calibration,
    selection: Option<(&[CandidateScore], usize)>,
) -> Vec<String> {
    let mut caveats = Vec::new();
    if fit.basis.terms.iter().all(|t| t.non_negative) {
        return caveats;
    }
    if let Some((scores, chosen)) = selection {
        let best_signed =
            scores.iter().filter(|s| s.physically_signed && s.cv_rmse_w.is_some()).min_by(|a, b| {
                a.cv_rmse_w.unwrap_or(f64::INFINITY).total_cmp(&b.cv_rmse_w.unwrap_or(f64::INFINITY))
            });
        let chosen = &scores[chosen];
        if let Some(best) = best_signed {
            caveats.push(format!(
                "auto chose {} ({} region(s)), whose coefficients have free signs (CV RMSE {:.3} W); the best physically signed candidate is {} ({} region(s)), CV RMSE {:.3} W",
                chosen.model,
                chosen.regions,
                chosen.cv_rmse_w.unwrap_or(f64::NAN),
                best.model,
                best.regions,
                best.cv_rmse_w.unwrap_or(f64::NAN)
            ));
        }
    }
    for region in &fit.regions {
        for ((term, value), half) in fit.basis.terms.iter().zip(&region.coefficients).zip(&region.ci95) {
            if let Some(h) = half
                && value.abs() <= *h
            {
                caveats.push(format!(
                    "region '{}': {} = {} ± {}: its 95 % interval contains 0",
                    region.region.as_str(),
                    term.name,
                    format_coefficient(*value),
                    format_coefficient(*h)
                ));
            }
        }
    }
    let generating = run.map.map.has_generating_points() && run.quadrants != Quadrants::Motoring;
    let lowest = positivity_grid(&run.envelope, generating)
        .into_iter()
        .map(|(t, w)| (fit.loss_w(t, w), t, w))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((loss, t, w)) = lowest
        && loss < 0.0
    {
        caveats.push(format!(
            "the fitted model predicts a negative loss inside the envelope: {loss:.1} W at {t:.1} N·m, {:.0} rpm (lowest on the 40 × 21 grid)",
            radps_to_rpm(w)
        ));
    }
    caveats
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |x| format!("{x:.decimals$}"))
}

/// The model-selection table (text cells), when there was a selection.
pub fn selection_table(searches: &Searches) -> Option<evld_report::Table> {
    let (scores, chosen) = searches.selection.as_ref()?;
    let mut t = evld_report::Table::new(
        "Model selection (lowest k-fold CV RMSE wins; within 1 % the simpler model)",
        &[
            "model",
            "regions",
            "parameters",
            "RMSE [W]",
            "CV RMSE [W]",
            "leave-one-speed-out RMSE [W]",
            "AIC",
            "BIC",
            "chosen",
        ],
    );
    for (i, s) in scores.iter().enumerate() {
        t.row(vec![
            s.model.clone(),
            s.regions.to_string(),
            s.parameters.to_string(),
            opt(s.rmse_w, 3),
            opt(s.cv_rmse_w, 3),
            opt(s.loso_rmse_w, 3),
            opt(s.aic, 1),
            opt(s.bic, 1),
            if i == *chosen {
                "✔".into()
            } else {
                s.error.clone().map(|e| format!("failed: {e}")).unwrap_or_default()
            },
        ]);
    }
    Some(t)
}

fn print_searches(searches: &Searches) {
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

/// One region's headline figures: (region, coefficients, RMSE [W], R², efficiency RMSE [pp]).
type RegionLine = (String, String, f64, f64, f64);
/// A calibration's headline: (model, one line per region).
type Headline = (String, Vec<RegionLine>);

/// One map's line in the multi-map summary.
pub struct MapSummary {
    /// The map file.
    pub map: PathBuf,
    /// Its output folder's name under the batch's base (distinct for every map).
    pub folder: String,
    /// Outcome: the calibration's headline figures, or the error.
    pub outcome: Result<Headline, String>,
}

fn map_stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "map".into(), |s| s.to_string_lossy().into_owned())
}

/// A map to calibrate, with the envelope file found beside it (folders only).
pub struct MapFile {
    /// The map.
    pub path: PathBuf,
    /// `NAME_envelope.csv` or `NAME.envelope.csv` beside `NAME.csv` (also beside
    /// `NAME_grid.csv`, `NAME_long.csv`, `NAME_map.csv`), when the map came from a folder.
    pub envelope: Option<PathBuf>,
}

/// The envelope file that belongs to a map in a folder, if there is one.
fn paired_envelope(map: &Path) -> Option<PathBuf> {
    let folder = map.parent()?;
    let stem = map_stem(map);
    let mut stems = vec![stem.clone()];
    for suffix in ["_grid", "_long", "_map", "_efficiency", "_eff"] {
        if let Some(base) = stem.strip_suffix(suffix) {
            stems.push(base.to_owned());
        }
    }
    stems
        .iter()
        .flat_map(|s| {
            ["csv", "xlsx"]
                .into_iter()
                .flat_map(move |ext| [format!("{s}_envelope.{ext}"), format!("{s}.envelope.{ext}")])
        })
        .map(|name| folder.join(name))
        .find(|p| p.is_file())
}

/// Distinct output folder names: the file stem; where stems repeat, the parent folder's name
/// before it when the parents differ (`a_map`, `b_map`), else the extension (`map_csv`), else
/// a number (`map_1`).
fn distinct_folders(maps: &[MapFile]) -> Vec<String> {
    let stems: Vec<String> = maps.iter().map(|m| map_stem(&m.path)).collect();
    let part = |p: Option<&std::ffi::OsStr>| p.map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut names = stems.clone();
    for (i, stem) in stems.iter().enumerate() {
        let group: Vec<usize> = (0..stems.len()).filter(|&j| stems[j] == *stem).collect();
        if group.len() < 2 {
            continue;
        }
        let distinct = |key: &dyn Fn(&MapFile) -> String| {
            let keys: std::collections::BTreeSet<String> = group.iter().map(|&j| key(&maps[j])).collect();
            keys.len() == group.len()
        };
        let parent = |m: &MapFile| part(m.path.parent().and_then(Path::file_name));
        let extension = |m: &MapFile| part(m.path.extension());
        names[i] = if distinct(&parent) {
            format!("{}_{stem}", parent(&maps[i]))
        } else if distinct(&extension) {
            format!("{stem}_{}", extension(&maps[i]))
        } else {
            format!("{stem}_{}", group.iter().position(|&j| j == i).unwrap_or(0) + 1)
        };
    }
    names
}

/// Expand folders into the map files they hold (sorted, each with its paired envelope), keep
/// files as given.
fn expand_maps(given: &[PathBuf]) -> Result<(Vec<MapFile>, bool)> {
    if given.is_empty() {
        return Ok((vec![MapFile { path: crate::data::bundled(STANDIN_MAP), envelope: None }], false));
    }
    let mut maps = Vec::new();
    let mut any_dir = false;
    for p in given {
        if p.is_dir() {
            any_dir = true;
            let entries =
                std::fs::read_dir(p).with_context(|| format!("{}: cannot list the folder", p.display()))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|f| {
                    f.is_file()
                        && f.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                            matches!(
                                e.to_ascii_lowercase().as_str(),
                                "csv" | "xlsx" | "xlsm" | "xls" | "xlsb" | "ods"
                            )
                        })
                        && !f.file_name().is_some_and(|n| n.to_string_lossy().contains("envelope"))
                })
                .collect();
            found.sort();
            if found.is_empty() {
                bail!(
                    "{}: the folder holds no motor maps (.csv, .xlsx, .xlsm, .xls, .xlsb, .ods)",
                    p.display()
                );
            }
            maps.extend(found.into_iter().map(|path| MapFile { envelope: paired_envelope(&path), path }));
        } else {
            maps.push(MapFile { path: p.clone(), envelope: None });
        }
    }
    Ok((maps, any_dir))
}

pub fn run(args: &CalibrateArgs) -> Result<()> {
    use rayon::prelude::*;
    let (maps, any_dir) = expand_maps(&args.maps)?;
    if maps.len() == 1 && !any_dir {
        let map = &maps[0];
        let out = args.out.clone().unwrap_or_else(|| Path::new("reports").join(map_stem(&map.path)));
        return calibrate_one(args, map, out, false).map(|_| ());
    }
    let base = args.out.clone().unwrap_or_else(|| PathBuf::from("reports"));
    let stems = distinct_folders(&maps);
    // Progress on stderr; indicatif draws nothing when stderr is not a terminal.
    let progress = indicatif::ProgressBar::new(maps.len() as u64).with_message("calibrating");
    let summaries: Vec<MapSummary> = maps
        .par_iter()
        .zip(stems.par_iter())
        .map(|(map, stem)| {
            let outcome = calibrate_one(args, map, base.join(stem), true).map_err(|e| format!("{e:#}"));
            progress.inc(1);
            MapSummary { map: map.path.clone(), folder: stem.clone(), outcome }
        })
        .collect();
    progress.finish_and_clear();
    write_summary(&base, &summaries)
}

/// The multi-map summary: a table on stdout, summary.csv and summary.html under `base`.
fn write_summary(base: &Path, summaries: &[MapSummary]) -> Result<()> {
    let mut table =
        TextTable::new(&["map", "model", "region", "coefficients", "RMSE [W]", "R²", "η RMSE [pp]"]);
    let mut csv =
        String::from("map,model,region,coefficients,rmse_w,r_squared,efficiency_rmse_pct_points,error\n");
    let mut html = evld_report::Table::new(
        "Calibration of every map",
        &["map", "model", "region", "coefficients", "RMSE [W]", "R²", "efficiency RMSE [pp]", "report"],
    );
    let mut failed = 0;
    for s in summaries {
        // The map's own name where it is unique, else its output folder's (a_map.csv, b_map.csv).
        let file_name = s
            .map
            .file_name()
            .map_or_else(|| s.map.display().to_string(), |n| n.to_string_lossy().into_owned());
        let unique = summaries.iter().filter(|o| o.map.file_name() == s.map.file_name()).count() == 1;
        let name = if unique { file_name } else { format!("{} ({})", s.map.display(), s.folder) };
        match &s.outcome {
            Ok((model, regions)) => {
                for (region, coefficients, rmse, r2, eff) in regions {
                    let row = vec![
                        name.clone(),
                        model.clone(),
                        region.clone(),
                        coefficients.clone(),
                        format!("{rmse:.3}"),
                        format!("{r2:.6}"),
                        format!("{eff:.4}"),
                    ];
                    let _ = writeln!(csv, "{name},{model},{region},\"{coefficients}\",{rmse},{r2},{eff},");
                    let mut html_row = row.clone();
                    html_row.push(format!("{}/index.html", s.folder));
                    table.row(row);
                    html.row(html_row);
                }
            }
            Err(e) => {
                failed += 1;
                let first = e.lines().next().unwrap_or("").to_owned();
                table.row(vec![
                    name.clone(),
                    "—".into(),
                    "—".into(),
                    format!("failed: {first}"),
                    String::new(),
                    String::new(),
                    String::new(),
                ]);
                let _ = writeln!(csv, "{name},,,,,,,\"{}\"", e.replace('"', "'").replace('\n', " "));
                html.row(vec![
                    name.clone(),
                    "—".into(),
                    "—".into(),
                    format!("failed: {e}"),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                ]);
            }
        }
    }
    crate::say!("{}", table.render().trim_end());
    let mut out = OutputSet::new();
    out.add(base.join("summary.csv"), csv.into_bytes());
    out.add(base.join("summary.html"), evld_report::summary_page("Calibration summary", &html).into_bytes());
    for p in out.commit()? {
        crate::say!("wrote {}", p.display());
    }
    if failed > 0 {
        bail!("{failed} of {} maps could not be calibrated (see the table)", summaries.len());
    }
    Ok(())
}

/// Calibrate one map into `out`; `quiet` leaves the console to the multi-map summary.
fn calibrate_one(args: &CalibrateArgs, map: &MapFile, out: PathBuf, quiet: bool) -> Result<Headline> {
    let (envelope, map) = (map.envelope.as_deref(), map.path.as_path());
    // The input's SHA-256 (for fit.json and the report) is computed while the map is read
    // and fitted.
    let hashing = {
        let path = map.to_owned();
        std::thread::spawn(move || sha256_hex(&path))
    };
    let run = CalibrationRun::load(args, map, envelope, out)?;
    for n in &run.map.notes {
        eprintln!("note: {n}");
    }
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    let (fit, searches) = fit_model(&run, args).map_err(|e| {
        // Point errors name the map index: give the file location instead.
        let at = match &e {
            evld_fit::FitError::NonFinite { map_index, .. } => {
                run.map.sources.get(*map_index).map(|l| l.to_string())
            }
            _ => None,
        };
        let at = at.unwrap_or_else(|| run.map_path.display().to_string());
        anyhow::Error::new(e).context(format!("calibrating {at}"))
    })?;
    for c in &searches.caveats {
        eprintln!("warning: {c}");
    }
    if !quiet {
        print_searches(&searches);
        print_fit(&run, &fit);
    }
    let sha = hashing.join().map_err(|_| anyhow::anyhow!("hashing {} failed", run.map_path.display()))??;
    let mut out = OutputSet::new();
    // The report first: its cycle check is recorded in fit.json.
    let report = if args.no_report {
        None
    } else {
        let (mut report, check) =
            crate::calibrate_report::build(&run, &fit, &sha, args.cycle.as_deref(), args.vehicle.as_deref())?;
        report.selection = selection_table(&searches);
        report.warnings.extend(searches.caveats.iter().cloned());
        Some((report, check))
    };
    let mut json =
        serde_json::to_vec_pretty(&fit_json(&run, &fit, &sha, &searches, report.as_ref().map(|(_, c)| c)))?;
    json.push(b'\n');
    out.add(run.out.join("fit.json"), json);
    out.add_stream(run.out.join("loss_map.csv"), loss_map_csv(&run, &fit));
    let (efficiency, loss) = datasheets(&run, &fit, args);
    let e_path = run.out.join("efficiency_map.xlsx");
    out.add(&e_path, grid_xlsx(&e_path, &[efficiency])?);
    let l_path = run.out.join("loss_map.xlsx");
    out.add(&l_path, grid_xlsx(&l_path, &[loss])?);
    if let Some((report, _)) = &report {
        for (name, bytes) in evld_report::calibrate_report(report).context("drawing the report")? {
            out.add(run.out.join(name), bytes);
        }
    }
    let written = out.commit()?;
    if !quiet {
        for path in &written {
            crate::say!("wrote {}", path.display());
        }
        if let Some(index) = written.iter().find(|p| p.ends_with("index.html")) {
            crate::say!("report: {}", index.display());
        }
    }
    let names: Vec<&str> = fit.basis.terms.iter().map(|t| t.name.as_str()).collect();
    let regions = fit
        .regions
        .iter()
        .map(|r| {
            let c: Vec<String> = names
                .iter()
                .zip(&r.coefficients)
                .map(|(n, v)| format!("{n}={}", format_coefficient(*v)))
                .collect();
            (r.region.as_str().to_owned(), c.join(" "), r.rmse_w, r.r_squared, r.efficiency_rmse_pct_points)
        })
        .collect();
    Ok((fit.basis.name.clone(), regions))
}
