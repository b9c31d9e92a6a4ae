//! What `calibrate` reads and decides before fitting: the map, the envelope, the points left
//! out, the fit's settings.

use super::settings::{CalibrateSettings, ModelChoice, RegionCount, Weights};
use crate::error::{Context, Result, refuse};
use crate::reference_drive::ReferenceDrive;
use crate::warning::{Warning, WarningKind};
use evld_fit::{
    FitSettings, LossBasis, LossMap, Quadrants, Regions, ShapeDomain, Weighting, cycle_dwell_weights,
};
use evld_io::units::{radps_to_rpm, rpm_to_radps};
use evld_io::{MotorMapInput, read_envelope_with, read_motor_map_with};
use evld_sim::{EfficiencyMap, Interpolation, LossModel, Motor, MotorEnvelope, SimSettings};
use std::path::{Path, PathBuf};

/// The map to calibrate: a file, or points in memory.
#[derive(Debug, Clone)]
pub enum MapInput {
    /// A map file (any layout evld reads), with the envelope file paired with it in a folder.
    File {
        /// The map.
        path: PathBuf,
        /// The envelope file found beside it, used when the settings give none.
        paired_envelope: Option<PathBuf>,
    },
    /// Points already read, e.g. from arrays ([`evld_io::motor_map_from_arrays`]), with
    /// their envelope if known.
    Read {
        /// The points and what reading them found.
        map: Box<MotorMapInput>,
        /// A name for messages and outputs (the file it came from, "the map arrays").
        name: String,
    },
}

impl MapInput {
    /// A map file on its own.
    pub fn file(path: impl Into<PathBuf>) -> Self {
        Self::File { path: path.into(), paired_envelope: None }
    }

    /// The path (or name) messages name.
    pub fn path(&self) -> PathBuf {
        match self {
            Self::File { path, .. } => path.clone(),
            Self::Read { name, .. } => PathBuf::from(name),
        }
    }
}

/// Everything `calibrate` read and decided before fitting.
#[derive(Debug)]
pub struct CalibrationRun {
    /// The map file (or the name of the points in memory).
    pub map_path: PathBuf,
    /// The map as read.
    pub map: MotorMapInput,
    /// The envelope used.
    pub envelope: MotorEnvelope,
    /// Where it came from, in words.
    pub envelope_source: String,
    /// The losses fitted (SEM), points off the envelope left out.
    pub loss_map: LossMap,
    /// The model's terms.
    pub basis: LossBasis,
    /// The fit's settings.
    pub settings: FitSettings,
    /// The quadrants fitted.
    pub quadrants: Quadrants,
    /// The iron exponent of the thesis families.
    pub iron_exponent: f64,
    /// The model asked for.
    pub model: ModelChoice,
    /// The cycle of [`Weights::Cycle`], when used.
    pub cycle_path: Option<PathBuf>,
    /// What reading and deciding found, in order: notes and warnings.
    pub warnings: Vec<Warning>,
    /// The envelope tolerance [%] points above which are left out; `None` when
    /// they are kept.
    pub envelope_tolerance_pct: Option<f64>,
    /// The settings the run was loaded with.
    pub given: CalibrateSettings,
}

impl CalibrationRun {
    /// Read the inputs and decide the fit's settings.
    pub fn load(input: &MapInput, given: &CalibrateSettings) -> Result<Self> {
        let args = given;
        args.validate()?;
        let read_options = args.reader.options()?;
        let (map_path, mut map, paired) = match input {
            MapInput::File { path, paired_envelope } => (
                path.clone(),
                read_motor_map_with(path, &read_options).context("reading the motor map")?,
                paired_envelope.as_deref(),
            ),
            MapInput::Read { map, name } => (PathBuf::from(name), (**map).clone(), None),
        };
        let mut warnings: Vec<Warning> = map.notes.drain(..).map(Warning::note).collect();
        warnings.extend(map.warnings.iter().map(|w| Warning::new(WarningKind::Input, w.clone())));
        let (envelope, envelope_source) = if let Some(path) = args.envelope.as_deref().or(paired) {
            let envelope = read_envelope_with(
                path,
                &evld_io::MapReadOptions { sheet: args.envelope_sheet.clone(), ..read_options.clone() },
            )
            .context("reading the torque envelope")?;
            warnings.extend(unit_mix_hints(&map.map, &envelope, &map_path, path));
            (envelope, path.display().to_string())
        } else if let Some(e) = &map.envelope {
            let source = match input {
                MapInput::File { .. } if map.layout == evld_io::MapLayout::DigitizedContours => {
                    format!("{} (its envelope dataset)", map_path.display())
                }
                MapInput::File { .. } => {
                    format!("{} (sheet '{}')", map_path.display(), evld_io::ENVELOPE_SHEET)
                }
                MapInput::Read { name, .. } => format!("given with {name}"),
            };
            (e.clone(), source)
        } else {
            let e = MotorEnvelope::upper_hull(&map.map).with_context(|| {
                format!("{}: the map's points give no usable envelope", map_path.display())
            })?;
            warnings.push(Warning::new(
                WarningKind::Fallback,
                format!(
                    "{} has no envelope: using the upper hull of its map points (give --envelope to set one)",
                    map_path.display()
                ),
            ));
            (e, format!("upper hull of {}", map_path.display()))
        };
        if let Some(first_radps) = envelope.held_below_radps() {
            // Among the reader's notes, which the CLI prints before the warnings.
            let at = warnings.iter().take_while(|w| w.is_note()).count();
            warnings.insert(
                at,
                Warning::note(format!(
                    "the envelope starts at {:.0} rpm: below that it holds its first torque, {:.1} N·m",
                    radps_to_rpm(first_radps),
                    envelope.max_torque_nm()[0]
                )),
            );
        }
        let quadrants = args.quadrants.unwrap_or(Quadrants::Both);
        if quadrants == Quadrants::Generating && !map.map.has_generating_points() {
            refuse!(
                "{}: --quadrants generating, but the map has no generating (negative-torque) points",
                map_path.display()
            );
        }
        if args.quadrants == Some(Quadrants::Both) && !map.map.has_generating_points() {
            warnings.push(Warning::new(
                WarningKind::Input,
                format!("{}: --quadrants both, but the map has no generating quadrant", map_path.display()),
            ));
        }
        let mut loss_map = LossMap::from_map(&map.map, quadrants);
        leave_out_off_envelope(&mut loss_map, &map, &envelope, args, &mut warnings);
        let peak_torque_nm = envelope.peak_torque_nm();
        let top_speed_radps = envelope.max_speed_radps();
        let basis = match args.model {
            ModelChoice::Custom => {
                let Some(terms) = &args.terms else {
                    refuse!("--model custom needs --terms, e.g. --terms \"1, T^2, w, w^3\"");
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
                    warnings.push(ignored("--terms has effect only with --model custom"));
                }
                other.family().basis(args.iron_exponent, peak_torque_nm, top_speed_radps)
            }
        };
        // The model must be physical under the envelope in the quadrants it will be used in.
        let shape_domain = Some(ShapeDomain::new(envelope.clone(), quadrants != Quadrants::Motoring));
        if args.folds.is_some() && args.model != ModelChoice::Auto {
            warnings.push(ignored("--folds has effect only with --model auto (ignored)"));
        }
        let two_regions = args.regions == Some(RegionCount::Two)
            || (args.model == ModelChoice::Auto && args.regions.is_none());
        if !two_regions && args.continuity.is_some() {
            warnings
                .push(ignored("--continuity/--no-continuity have effect only with two regions (ignored)"));
        }
        let regions = match args.regions.unwrap_or(RegionCount::One) {
            RegionCount::One => {
                if args.base_speed_rpm.is_some() && !two_regions {
                    warnings.push(ignored("--base-speed-rpm has no effect with --regions 1"));
                }
                Regions::One
            }
            RegionCount::Two => {
                let base_speed_radps =
                    args.base_speed_rpm.map_or_else(|| envelope.base_speed_radps(), rpm_to_radps);
                Regions::Two { base_speed_radps, continuity: args.continuity.unwrap_or(true) }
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
                    warnings.push(Warning::new(WarningKind::Fallback, format!(
                        "--regions 2: the base speed {:.0} rpm leaves {below} points below it and {above} above, fewer than the model's {needed} coefficients on one side: fitted as one region",
                        radps_to_rpm(base_speed_radps)
                    )));
                    Regions::One
                } else {
                    regions
                }
            }
            other => other,
        };
        let mut cycle_path = None;
        let weighting = match args.weights {
            Weights::Uniform => Weighting::Uniform,
            Weights::Relative => Weighting::Relative,
            Weights::Efficiency => Weighting::Efficiency,
            Weights::Cycle => {
                let purpose = "--weights cycle";
                let drive = ReferenceDrive::resolve(
                    args.cycle.as_deref(),
                    args.vehicle.as_deref(),
                    &envelope,
                    purpose,
                )?;
                if let Some(note) = &drive.gear_note {
                    let at = warnings.iter().take_while(|w| w.is_note()).count();
                    warnings.insert(at, Warning::note(format!("{purpose}: {note}")));
                }
                // The operating points do not depend on the loss model, only on the envelope.
                let motor = Motor { envelope: envelope.clone(), losses: LossModel::THESIS.into() };
                let trace = drive.simulate(&motor, &SimSettings::default(), purpose)?;
                cycle_path = Some(drive.cycle_path);
                Weighting::Cycle(cycle_dwell_weights(&loss_map, &trace))
            }
        };
        let point_weights = map.point_weights.clone();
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
                shape: args.shape,
                shape_domain,
                solver: args.solver,
                point_weights,
            },
            quadrants,
            iron_exponent: args.iron_exponent,
            model: args.model,
            cycle_path,
            warnings,
            envelope_tolerance_pct: (!args.keep_off_envelope).then_some(args.envelope_tolerance_pct),
            given: given.clone(),
        })
    }
}

impl CalibrationRun {
    /// The warnings' texts, notes left out (fit.json's `warnings`, the verdict's caveats).
    pub fn warning_texts(&self) -> impl Iterator<Item = &String> {
        self.warnings.iter().filter(|w| !w.is_note()).map(|w| &w.text)
    }
}

/// A setting without effect.
fn ignored(text: &str) -> Warning {
    Warning::new(WarningKind::IgnoredSetting, text)
}

/// Leave the map points well above the envelope out of the fit (or, with
/// `--keep-off-envelope`, keep them with a warning).
pub(crate) fn leave_out_off_envelope(
    loss_map: &mut LossMap,
    map: &MotorMapInput,
    envelope: &MotorEnvelope,
    args: &CalibrateSettings,
    warnings: &mut Vec<Warning>,
) {
    let tolerance_frac = args.envelope_tolerance_pct / 100.0;
    let limit = |w: f64| envelope.torque_at(w, evld_sim::Interpolation::Linear);
    let above: Vec<usize> = if args.keep_off_envelope {
        let mut probe = loss_map.clone();
        probe.leave_out_above(tolerance_frac, limit)
    } else {
        loss_map.leave_out_above(tolerance_frac, limit)
    };
    if let Some(&first) = above.first() {
        let at = map.sources.get(first).map_or_else(String::new, |l| format!(" (first: {l})"));
        let tolerance = args.envelope_tolerance_pct;
        let text = if args.keep_off_envelope {
            format!(
                "{} map points lie more than {tolerance} % above the envelope and are fitted (--keep-off-envelope){at}",
                above.len()
            )
        } else {
            format!(
                "left out {} map points more than {tolerance} % above the envelope, as filler{at}; --keep-off-envelope fits them",
                above.len()
            )
        };
        warnings.push(Warning::new(WarningKind::LeftOut, text));
    }
}

/// A map and an envelope read from two files whose speeds or torques differ by a unit's factor
/// (rpm against rad/s, 30/π ≈ 9.55; N·m against lbf·ft, 1.356): a warning naming the likely
/// mix-up, before the points above the envelope are counted as filler.
fn unit_mix_hints(
    map: &EfficiencyMap,
    envelope: &MotorEnvelope,
    map_path: &Path,
    envelope_path: &Path,
) -> Vec<Warning> {
    let map_top_radps = map.points().iter().map(|p| p.shaft_speed_radps).fold(0.0, f64::max);
    let map_peak_nm = map.points().iter().map(|p| p.torque_nm.abs()).fold(0.0, f64::max);
    let near = |ratio: f64, factor: f64| (ratio / factor - 1.0).abs() <= 0.1;
    let mut hints = Vec::new();
    let rpm_per_radps = radps_to_rpm(1.0);
    if map_top_radps > 0.0 && envelope.max_speed_radps() > 0.0 {
        let ratio = envelope.max_speed_radps() / map_top_radps;
        let (which, of) = if near(ratio, 1.0 / rpm_per_radps) {
            ("the envelope's", "1/9.55")
        } else if near(ratio, rpm_per_radps) {
            ("the map's", "9.55")
        } else {
            ("", "")
        };
        if !which.is_empty() {
            hints.push(Warning::new(
                WarningKind::Input,
                format!(
                    "{}'s top speed, {:.0} rpm as read, is about {of} × that of {}'s points, {:.0} rpm: is {which} speed in rad/s under an rpm header (or rpm under rad/s)? Write its unit in the header ([rpm] or [rad/s])",
                    envelope_path.display(),
                    radps_to_rpm(envelope.max_speed_radps()),
                    map_path.display(),
                    radps_to_rpm(map_top_radps)
                ),
            ));
        }
    }
    // A torque unit mix-up lifts every speed line's top point by the same factor; filler cells
    // above the envelope (ADVISOR's rectangular grids) lift them by a factor that grows with
    // speed. So: the median over the map's speed lines of (top |T|)/(envelope there) within
    // 4 % of 1.356, and no line above it by more than 10 %.
    let lbf_ft_in_nm = evld_sim::units::NM_PER_LBF_FT;
    // A speed line's points share their speed to the bit (one cell, one conversion), so the
    // lines are keyed by its bits (positive speeds order as their bits do); a line's points
    // usually follow one another, so a run of them is one entry before the sort.
    let mut runs: Vec<(u64, f64)> = Vec::new();
    for p in map.points().iter().filter(|p| p.shaft_speed_radps > 0.0) {
        let bits = p.shaft_speed_radps.to_bits();
        match runs.last_mut() {
            Some((line, top)) if *line == bits => *top = top.max(p.torque_nm.abs()),
            _ => runs.push((bits, p.torque_nm.abs())),
        }
    }
    runs.sort_unstable_by_key(|r| r.0);
    let mut lines: Vec<(u64, f64)> = Vec::with_capacity(runs.len());
    for (bits, top) in runs {
        match lines.last_mut() {
            Some((line, kept)) if *line == bits => *kept = kept.max(top),
            _ => lines.push((bits, top)),
        }
    }
    let mut ratios: Vec<f64> = lines
        .iter()
        .map(|&(bits, top)| (f64::from_bits(bits), top))
        .filter(|&(w, _)| w <= envelope.max_speed_radps())
        .map(|(w, top)| top / envelope.torque_at(w, Interpolation::Linear))
        .filter(|r| r.is_finite())
        .collect();
    ratios.sort_by(f64::total_cmp);
    let lifted_alike = ratios.len() >= 3
        && (ratios[ratios.len() / 2] / lbf_ft_in_nm - 1.0).abs() <= 0.04
        && ratios.last().is_some_and(|&r| r <= 1.1 * lbf_ft_in_nm);
    if lifted_alike {
        hints.push(Warning::new(
            WarningKind::Input,
            format!(
                "{}'s points stand about 1.356 × above its envelope {} at every speed (peak {:.1} N·m against {:.1} N·m): is one of them in lbf·ft under an N·m header? Write its unit in the header ([Nm] or [lbf·ft])",
                map_path.display(),
                envelope_path.display(),
                map_peak_nm,
                envelope.peak_torque_nm()
            ),
        ));
    }
    hints
}

/// What a digitized contour map cannot say, added to the extrapolation caveat (or as one):
/// nothing below its lowest contour level, and an envelope the file gave or one inferred
/// from the contour points' upper hull, which runs under the true limit between contours.
pub(super) fn digitized_limits(run: &CalibrationRun, caveats: &mut Vec<evld_fit::Caveat>) {
    if run.map.layout != evld_io::MapLayout::DigitizedContours {
        return;
    }
    let lowest = run.loss_map.points.iter().map(|p| p.efficiency_frac).fold(f64::INFINITY, f64::min);
    if !lowest.is_finite() {
        return;
    }
    let envelope = if run.envelope_source.contains("upper hull") {
        "the envelope is inferred (the upper hull of the contour points, under the true limit between them: give --envelope)".to_owned()
    } else {
        format!("the envelope is given: {}", run.envelope_source)
    };
    let text = format!(
        "a digitized contour map: no point below its lowest contour, {} %, so the model is extrapolated where the efficiency is lower (low torque, low speed); {envelope}",
        (1000.0 * lowest).round() / 10.0
    );
    match caveats.iter_mut().find(|c| c.kind == evld_fit::CaveatKind::Extrapolated) {
        Some(c) => c.text = format!("{}; {text}", c.text),
        None => caveats.push(evld_fit::Caveat {
            kind: evld_fit::CaveatKind::Extrapolated,
            value: lowest,
            text,
            coefficient: None,
        }),
    }
}
