//! What `calibrate` reads and decides before fitting: the map, the envelope, the points left
//! out, the reader's and the fit's settings from the command line.

use crate::cli::{CalibrateArgs, ModelFamilyArg, QuadrantsArg, RegionsArg, WeightsArg};
use crate::data::{THESIS_CAR, WLTC_3B, or_bundled};
use anyhow::{Context, Result, bail};
use evld_fit::{
    Family, FitSettings, LossBasis, LossMap, Quadrants, Regions, ShapeDomain, Weighting, cycle_dwell_weights,
};
use evld_io::units::{radps_to_rpm, rpm_to_radps};
use evld_io::{
    MapReadOptions, MotorMapInput, read_cycle, read_envelope_with, read_motor_map_with, read_vehicle,
};
use evld_sim::{LossModel, Motor, MotorEnvelope, SimSettings, simulate};
use std::path::{Path, PathBuf};
/// Everything `calibrate` read and decided before fitting.
pub(crate) struct CalibrationRun {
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
        let quadrants = args.quadrants.map_or(Quadrants::Both, Quadrants::from);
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
        // The model must be physical under the envelope in the quadrants it will be used in.
        let shape_domain = Some(ShapeDomain::new(envelope.clone(), quadrants != Quadrants::Motoring));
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
            WeightsArg::Efficiency => Weighting::Efficiency,
            WeightsArg::Cycle => {
                let path = or_bundled(args.cycle.as_deref(), WLTC_3B);
                let cycle = read_cycle(&path).context("reading the driving cycle for --weights cycle")?;
                let vehicle_path = or_bundled(args.vehicle.as_deref(), THESIS_CAR);
                let mut vehicle =
                    read_vehicle(&vehicle_path).context("reading the vehicle for --weights cycle")?;
                if args.vehicle.is_none()
                    && let Some((adapted, note)) = crate::gearing::geared_for(&vehicle, &cycle, &envelope)?
                {
                    vehicle = adapted;
                    map.notes.push(format!("--weights cycle: {note}"));
                }
                // The operating points do not depend on the loss model, only on the envelope.
                let motor = Motor { envelope: envelope.clone(), losses: LossModel::THESIS.into() };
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
                shape: args.shape.into(),
                shape_domain,
                solver: args.solver.into(),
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

/// The map reader's options from the command line.
pub(crate) fn map_read_options(args: &CalibrateArgs) -> Result<MapReadOptions> {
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
        duplicates: args.duplicates.into(),
    })
}

/// The shipped family of a command-line choice (custom and auto have none: thesis stands in).
pub(crate) fn family_of(model: ModelFamilyArg) -> Family {
    match model {
        ModelFamilyArg::Auckland => Family::Auckland,
        ModelFamilyArg::Polito => Family::Polito,
        ModelFamilyArg::ThesisFw => Family::ThesisFw,
        ModelFamilyArg::Poly3 => Family::Poly3,
        ModelFamilyArg::Thesis | ModelFamilyArg::Custom | ModelFamilyArg::Auto => Family::Thesis,
    }
}

/// Leave the map points well above the envelope out of the fit (or, with
/// `--keep-off-envelope`, keep them with a warning).
pub(crate) fn leave_out_off_envelope(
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
