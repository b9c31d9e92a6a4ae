//! What `simulate` reads: the vehicle, the motor's envelope and loss model, the cycle.

use super::fit_motor::{FitRead, FitStanding, belongs, fit_read, map_match, standing_of};
use super::motor_map::MapOnce;
use super::settings::{Gains, GearRatio, Losses, MissingQuadrant, SimulateSettings};
use crate::bundled::{STANDIN_MAP, THESIS_CAR, WLTC_3B, bundled, or_bundled};
use crate::error::{Context, Result, refuse};
use crate::reference_drive::gear_bundled_car;
use crate::text::file_name;
use crate::warning::{Warning, WarningKind};
use evld_fit::InterpolatedLosses;
use evld_io::{read_cycle, read_envelope, read_vehicle, read_vehicle_and_machines};
use evld_sim::{
    DriveCycle, DriverGains, DriverModel, GainSource, LossModel, Mode, Motor, MotorEnvelope, MotorLosses,
    SimSettings, TuneSettings, Vehicle, driver_gains, tune_pid,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Everything a simulation needs, loaded and validated.
#[derive(Debug)]
pub struct SimInputs {
    /// The vehicle (with tuned gains when they were tuned).
    pub vehicle: Vehicle,
    /// The motor: envelope and losses.
    pub motor: Motor,
    /// The cycle.
    pub cycle: DriveCycle,
    /// The simulation's settings.
    pub settings: SimSettings,
    /// The cycle's file (or name, for one in memory).
    pub cycle_path: PathBuf,
    /// The vehicle's file (or name).
    pub vehicle_path: PathBuf,
    /// The motor map's file.
    pub motor_path: PathBuf,
    /// Where the envelope came from, in words.
    pub envelope_source: String,
    /// The driver's gains and where they come from.
    pub gains: DriverGains,
    /// The thesis's setup: its Table 5 applies.
    pub thesis_setup: bool,
    /// Where the losses come from: `coefficients`, `fit.json` or `map`.
    pub losses_source: &'static str,
    /// What reading the inputs found, in order: notes and warnings (the report repeats the
    /// warnings).
    pub warnings: Vec<Warning>,
    /// The quadrant whose losses are the other's mirror image (a one-quadrant fit.json).
    pub mirrored_quadrant: Option<&'static str>,
    /// The winding temperature of the run and its map's [°C], and the copper terms' factor.
    pub winding: Option<Winding>,
    /// Whether the gear ratio is not the vehicle file's: set (`--gear-ratio`), or the bundled car geared
    /// for the motor (the reference drive); summary.json then records it.
    pub gear_ratio_set: bool,
    /// The motor in words: its map's file name, and for a scaled motor its factors
    /// (`advisor_mc_pm100_uqm_grid.csv × 0.6470 torque × 3.6400 speed`).
    pub motor_name: String,
    /// Whether [`SimInputs::motor_path`] is a map (a scaled motor whose source map could not
    /// be read has none).
    pub motor_has_map: bool,
    /// The SHA-256 fit.json records for [`SimInputs::motor_path`] when the map is the one
    /// it names: the file is read only when its bytes are those.
    pub motor_sha256: Option<String>,
    /// The fitted model's family, regions and standing, when the losses are a fit.json.
    pub fit: Option<FitStanding>,
    /// Every file the run read (the cycle, vehicle, motor map, envelope, fit.json): no output
    /// may replace one.
    pub input_files: Vec<PathBuf>,
    /// The vehicle file's own machines (`[[motors]]`), when the motor is theirs.
    pub machines: Option<evld_io::DriveSpec>,
}

/// The file name of a motor map (a bundled one by its name).
fn motor_path_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The winding temperature of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Winding {
    /// The run's [°C].
    pub temp_c: f64,
    /// The map's, as fit.json records it [°C].
    pub map_temp_c: f64,
    /// The winding resistance ratio the copper terms are multiplied by.
    pub resistance_ratio: f64,
    /// α [1/K].
    pub alpha_per_k: f64,
}

/// What reading the losses found beyond the losses themselves.
#[derive(Default)]
struct LossNotes {
    warnings: Vec<Warning>,
    mirrored_quadrant: Option<&'static str>,
    winding: Option<Winding>,
}

impl SimInputs {
    /// Read and validate the simulation's inputs.
    pub fn load(args: &SimulateSettings) -> Result<Self> {
        let mut cycle_note = None;
        let (cycle_path, cycle) = if let Some(c) = &args.given_cycle {
            (PathBuf::from(c.name()), c.clone())
        } else {
            let path = or_bundled(args.cycle.as_deref(), WLTC_3B);
            let (cycle, note) = evld_io::read_cycle_noted(&path).context("reading the driving cycle")?;
            cycle_note = note;
            (path, cycle)
        };
        let (vehicle_path, vehicle, drive) = if let Some(spec) = &args.given_vehicle {
            let (vehicle, drive) = spec.vehicle_and_machines().context("reading the vehicle")?;
            (spec.path().to_owned(), vehicle, drive)
        } else {
            let path = or_bundled(args.vehicle.as_deref(), THESIS_CAR);
            let (vehicle, drive) = read_vehicle_and_machines(&path).context("reading the vehicle")?;
            (path, vehicle, drive)
        };
        let m = match &drive {
            Some(spec) => machines_motor(args, spec, &vehicle_path)?,
            None => single_motor(args, &vehicle)?,
        };
        let MotorInputs {
            motor_path,
            envelope,
            envelope_source,
            losses,
            losses_source,
            motor_name,
            motor_has_map,
            motor_sha256,
            fit_standing,
            files,
            mut notes,
        } = m;
        notes.warnings.splice(0..0, cycle_note.map(Warning::note));
        let bundled_car = args.vehicle.is_none() && args.given_vehicle.is_none() && drive.is_none();
        let mut gear_ratio_set = args.gear_ratio.is_some();
        let vehicle = match args.gear_ratio {
            // The reference drive's policy: the bundled car geared for the motor where it must be.
            None if bundled_car => {
                let (geared, note) = gear_bundled_car(vehicle, &cycle, &envelope)?;
                if let Some(note) = note {
                    gear_ratio_set = true;
                    notes.warnings.push(Warning::note(format!(
                        "the bundled car: {note} (--gear-ratio R drives another ratio, --vehicle another car)"
                    )));
                }
                geared
            }
            None => vehicle,
            Some(GearRatio::Given(ratio)) => crate::gearing::with_gear_ratio(&vehicle, ratio)?,
            Some(GearRatio::Auto) => {
                if let Some((geared, note)) = crate::gearing::geared_for(&vehicle, &cycle, &envelope)? {
                    notes.warnings.push(Warning::note(format!("--gear-ratio auto: {note}")));
                    geared
                } else {
                    notes.warnings.push(Warning::note(format!(
                        "--gear-ratio auto: the vehicle's own ratio {:.2} covers the cycle's top speed with a 5 % margin",
                        vehicle.params().gear_ratio
                    )));
                    vehicle
                }
            }
        };
        let settings = args.sim();
        let motor_name = motor_name.unwrap_or_else(|| motor_path_name(&motor_path));
        let input_files =
            [cycle_path.clone(), vehicle_path.clone(), motor_path.clone()].into_iter().chain(files).collect();
        let motor = Motor { envelope, losses };
        let thesis_setup = is_thesis_setup(args, &vehicle, &motor, &cycle)?;
        let (vehicle, gains) = match args.gains {
            Gains::Vehicle => {
                let gains = driver_gains(&vehicle, &motor.envelope, settings.driver, settings.mode);
                (vehicle, gains)
            }
            Gains::Tune => tuned(&vehicle, &motor, &cycle, settings, &mut notes.warnings)?,
        };
        Ok(Self {
            vehicle,
            motor,
            cycle,
            settings,
            cycle_path,
            vehicle_path,
            motor_path,
            envelope_source,
            gains,
            thesis_setup,
            losses_source,
            warnings: notes.warnings,
            mirrored_quadrant: notes.mirrored_quadrant,
            winding: notes.winding,
            gear_ratio_set,
            motor_name,
            motor_has_map,
            motor_sha256,
            fit: fit_standing,
            input_files,
            machines: drive,
        })
    }

    /// One line naming the motor, its map and its envelope: `motor: MAP; envelope: …`, with
    /// the motor's name first where it is not the map's file name (a scaled motor's factors).
    pub fn motor_line(&self) -> String {
        let path = self.motor_path.display();
        if self.motor_name == motor_path_name(&self.motor_path) {
            format!("motor: {path}; envelope: {}", self.envelope_source)
        } else if self.motor_has_map {
            format!("motor: {} (map {path}); envelope: {}", self.motor_name, self.envelope_source)
        } else {
            format!("motor: {} (no map); envelope: {}", self.motor_name, self.envelope_source)
        }
    }

    /// One line saying which gains drive the run.
    pub fn gains_line(&self) -> String {
        let (g, n) = (self.gains.gains, self.gains.normalised());
        let source = match self.gains.source {
            GainSource::VehicleFile => "the vehicle file's gains",
            GainSource::Default if self.settings.mode == Mode::Thesis => "the printed thesis program's gains",
            GainSource::Default => "evld's default driver for this car and motor",
            GainSource::Tuned => "gains tuned on this cycle (--gains tune)",
        };
        let unit = match self.settings.driver {
            DriverModel::Pedal => "%",
            DriverModel::Force => "N",
        };
        format!(
            "driver: {source}, Kp {:.4}, Ki {:.4}, Kd {:.4} ({unit} per m/s, m, m/s²); per unit of acceleration authority g·Kp {:.4} 1/s, g·Ki {:.4} 1/s², g·Kd {:.4}",
            g.kp, g.ki, g.kd, n.kp, n.ki, n.kd
        )
    }
}

/// The motor a run drives, from the command's flags or the vehicle's machines, and what
/// reading it found.
struct MotorInputs {
    motor_path: PathBuf,
    envelope: MotorEnvelope,
    envelope_source: String,
    losses: MotorLosses,
    losses_source: &'static str,
    motor_name: Option<String>,
    motor_has_map: bool,
    motor_sha256: Option<String>,
    fit_standing: Option<FitStanding>,
    /// Files read beyond the motor's path (an envelope, a fit.json).
    files: Vec<PathBuf>,
    notes: LossNotes,
}

/// The motor of the vehicle file's `[[motors]]`: the flags that name another are refused.
fn machines_motor(
    args: &SimulateSettings,
    spec: &evld_io::DriveSpec,
    vehicle_path: &Path,
) -> Result<MotorInputs> {
    let flags = [
        (args.motor.is_some(), "--motor"),
        (args.envelope.is_some(), "--envelope"),
        (args.losses != Losses::Default, "--losses"),
        (args.winding_temp_c.is_some(), "--winding-temp-c"),
        (args.gear_ratio.is_some(), "--gear-ratio"),
        (args.efficiency_from == super::settings::EfficiencySource::Map, "--efficiency-from map"),
    ];
    if let Some((_, flag)) = flags.iter().find(|(given, _)| *given) {
        refuse!(
            "{}: the vehicle gives its own machines ([[motors]], each with its losses, envelope and gear ratio): {flag} would name another; change the file's [[motors]] instead",
            vehicle_path.display()
        );
    }
    let vm = crate::machines::vehicle_motor(spec)?;
    let driven = spec.driven_machines();
    let any = |f: fn(&evld_io::MachineSource) -> bool| driven.iter().any(|m| f(&m.source));
    let notes = LossNotes { warnings: vm.warnings, ..LossNotes::default() };
    Ok(MotorInputs {
        motor_path: vehicle_path.to_path_buf(),
        envelope: vm.motor.envelope,
        envelope_source: if driven.len() == 1 {
            "the vehicle's [[motors]]".to_owned()
        } else {
            "the vehicle's [[motors]], summed on the first's shaft".to_owned()
        },
        losses: vm.motor.losses,
        losses_source: if any(|s| matches!(s, evld_io::MachineSource::Fit(_))) {
            "fit.json"
        } else if any(|s| matches!(s, evld_io::MachineSource::PowerCurve { .. })) {
            "power curve"
        } else {
            "coefficients"
        },
        motor_name: Some(vm.name),
        motor_has_map: false,
        motor_sha256: None,
        fit_standing: None,
        files: vm.files,
        notes,
    })
}

/// The motor the command's flags name (a map, an envelope, a fit.json, coefficients).
fn single_motor(args: &SimulateSettings, vehicle: &Vehicle) -> Result<MotorInputs> {
    let mut motor_path = or_bundled(args.motor.as_deref(), STANDIN_MAP);
    let mut notes = LossNotes::default();
    let fit = fit_read(&args.losses)?;
    let fit_file = fit.as_ref().map(|f| (f.file.as_ref(), &f.name));
    let maps = MapOnce::default();
    let mut motor_name = None;
    let mut motor_has_map = true;
    let mut motor_sha256 = None;
    // A --motor given with a fit.json: hashed (and read for its points) once.
    let motor_match = match (&fit_file, &args.motor) {
        (Some((Ok(file), name)), Some(_)) => Some(map_match(file, name, &motor_path)?),
        _ => None,
    };
    let (envelope, envelope_source) = match (&fit_file, &args.motor, &args.envelope) {
        // A fit.json records its motor's envelope (and its map): without --motor or
        // --envelope, that motor.
        (Some((Ok(file), name)), None, None) => {
            let envelope = file.model.motor_envelope().context("the fitted model's envelope")?;
            if let Some(map) = file.motor_map(name) {
                motor_path = map.path;
                motor_sha256 = Some(map.sha256);
            } else {
                motor_path.clone_from(name);
                motor_has_map = false;
            }
            motor_name = Some(file.motor_name());
            (envelope, format!("recorded in {}", name.display()))
        }
        // A fit.json of before schema version 1 records no envelope (the losses' reader
        // says what else is wrong with it): the stand-in's, said so.
        (Some((Err(_), name)), None, None) => {
            notes.warnings.push(Warning::new(
                    WarningKind::Fallback,
                    format!(
                        "{} records no envelope (written before fit.json schema version 1): the stand-in's is used; give --motor or --envelope",
                        name.display()
                    ),
                ));
            envelope_of(&maps, &motor_path, None, &mut notes.warnings)?
        }
        // --motor with a fit.json of that map, no --envelope: the envelope the fit records.
        (Some((Ok(file), name)), Some(_), None) if motor_match.as_ref().is_some_and(|m| m.belongs) => {
            let envelope = file.model.motor_envelope().context("the fitted model's envelope")?;
            motor_name = Some(file.motor_name());
            (envelope, format!("recorded in {}", name.display()))
        }
        (fitted, _, _) => {
            let loaded = envelope_of(&maps, &motor_path, args.envelope.as_deref(), &mut notes.warnings)?;
            if let Some((Ok(file), name)) = fitted {
                belongs(args, file, name, &motor_path, motor_match.as_ref(), &loaded.0, &mut notes.warnings)?;
            }
            loaded
        }
    };
    let alpha_per_k =
        vehicle.params().copper_temp_coefficient_per_k.unwrap_or(evld_fit::COPPER_TEMP_COEFFICIENT_PER_K);
    let (losses, losses_source) =
        motor_losses(args, fit.as_ref(), &motor_path, &maps, alpha_per_k, &mut notes)?;
    let fit_standing = match &fit_file {
        Some((Ok(file), name)) => Some(standing_of(file, name, &mut notes.warnings)),
        _ => None,
    };
    let files = [args.envelope.clone(), fit.as_ref().map(|f| f.name.clone())].into_iter().flatten().collect();
    Ok(MotorInputs {
        motor_path,
        envelope,
        envelope_source,
        losses,
        losses_source,
        motor_name,
        motor_has_map,
        motor_sha256,
        fit_standing,
        files,
        notes,
    })
}

/// The vehicle with gains tuned on `cycle` (`--gains tune`), and those gains.
fn tuned(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    sim: SimSettings,
    warnings: &mut Vec<Warning>,
) -> Result<(Vehicle, DriverGains)> {
    let start = driver_gains(vehicle, &motor.envelope, sim.driver, sim.mode);
    let settings = TuneSettings { sim, ..TuneSettings::default() };
    let result = tune_pid(vehicle, motor, std::slice::from_ref(cycle), &settings)
        .with_context(|| format!("--gains tune: tuning on {}", cycle.name()))?;
    warnings.push(Warning::note(format!(
        "--gains tune: RMS speed error over unlimited steps {:.4} → {:.4} m/s ({} Nelder–Mead iterations)",
        result.start_score.rms_error_mps, result.tuned_score.rms_error_mps, result.iterations
    )));
    let vehicle = vehicle.with_gains(sim.driver, result.tuned).context("the tuned gains")?;
    Ok((vehicle, DriverGains { gains: result.tuned, source: GainSource::Tuned, ..start }))
}

/// Whether the run is the thesis's setup (the bundled car, the stand-in motor with the
/// thesis's losses, WLTC 3b), where its Table 5 applies. Files given explicitly count when
/// their content is the bundled one.
fn is_thesis_setup(
    args: &SimulateSettings,
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
) -> Result<bool> {
    if motor.losses != MotorLosses::THESIS || args.gains == Gains::Tune {
        return Ok(false);
    }
    if args.vehicle.is_some() || args.given_vehicle.is_some() {
        let bundled = read_vehicle(&bundled(THESIS_CAR)).context("reading the bundled vehicle")?;
        let same = |a: &Vehicle, b: &Vehicle| {
            let (mut a, mut b) = (a.params().clone(), b.params().clone());
            a.name.clear();
            b.name.clear();
            a == b
        };
        if !same(vehicle, &bundled) {
            return Ok(false);
        }
    }
    if args.cycle.is_some() || args.given_cycle.is_some() {
        let bundled = read_cycle(&bundled(WLTC_3B)).context("reading the bundled cycle")?;
        if bundled.time_s() != cycle.time_s() || bundled.speed_mps() != cycle.speed_mps() {
            return Ok(false);
        }
    }
    if args.motor.is_some() || args.envelope.is_some() {
        let (standin, _) = load_envelope(&bundled(STANDIN_MAP), None, &mut Vec::new())?;
        if standin != motor.envelope {
            return Ok(false);
        }
    }
    Ok(true)
}

/// An envelope and where it came from, or why there is none.
type Envelope = Result<(MotorEnvelope, String)>;

/// The envelope: `--envelope`, else the motor file's own, else the upper hull of its map.
pub fn load_envelope(motor_path: &Path, envelope: Option<&Path>, warnings: &mut Vec<Warning>) -> Envelope {
    envelope_of(&MapOnce::default(), motor_path, envelope, warnings)
}

/// [`load_envelope`], the map read through `maps`.
fn envelope_of(
    maps: &MapOnce,
    motor: &Path,
    envelope: Option<&Path>,
    warnings: &mut Vec<Warning>,
) -> Envelope {
    let motor_path = motor;
    if let Some(path) = envelope {
        let e = read_envelope(path).context("reading the torque envelope")?;
        return Ok((e, path.display().to_string()));
    }
    let map = maps.get(motor_path, "reading the motor map")?;
    warnings.extend(map.warnings.iter().map(|w| Warning::new(WarningKind::Input, w.clone())));
    if let Some(e) = &map.envelope {
        return Ok((e.clone(), format!("{} (sheet '{}')", motor_path.display(), evld_io::ENVELOPE_SHEET)));
    }
    warnings.push(Warning::note(format!(
        "{} has no envelope; using the upper hull of its map points (give --envelope to set one)",
        motor_path.display()
    )));
    let e = MotorEnvelope::upper_hull(&map.map)
        .with_context(|| format!("{}: the map's points give no usable envelope", motor_path.display()))?;
    Ok((e, format!("upper hull of {}", motor_path.display())))
}

/// The losses `--losses` names (a fit.json, `map`, four coefficients), or by default the
/// `--motor` map's own (the thesis's model without `--motor`), and which source that is.
fn motor_losses(
    args: &SimulateSettings,
    fit: Option<&FitRead>,
    motor_path: &Path,
    maps: &MapOnce,
    alpha_per_k: f64,
    notes: &mut LossNotes,
) -> Result<(MotorLosses, &'static str)> {
    if args.winding_temp_c.is_some() && fit.is_none() {
        refuse!(
            "--winding-temp-c needs a fitted model whose fit.json records its map's winding temperature: give --losses FIT.json from `calibrate --map-winding-temp-c θ_map`"
        );
    }
    let losses = match (&args.losses, &args.motor) {
        (Losses::Default, Some(_)) => &Losses::Map,
        (Losses::Default, None) => return Ok((LossModel::THESIS.into(), "coefficients")),
        (given, _) => given,
    };
    let (fitted, spec) = match losses {
        Losses::Default | Losses::Map => {
            let map = maps.get(motor_path, "reading the motor map for its own losses")?;
            let loss_map = evld_fit::LossMap::from_map(&map.map, evld_fit::Quadrants::Both);
            let interpolator = evld_fit::LossInterpolator::new(&loss_map).with_context(|| {
                format!(
                    "{}: too few map points to interpolate its losses (give --losses)",
                    motor_path.display()
                )
            })?;
            let label = format!("{} (map losses, interpolated)", file_name(motor_path));
            return Ok((
                MotorLosses::Function(Arc::new(InterpolatedLosses::new(interpolator, label))),
                "map",
            ));
        }
        Losses::Coefficients(model) => return Ok(((*model).into(), "coefficients")),
        Losses::FitFile(_) | Losses::Fitted { .. } => {
            let Some(read) = fit else { refuse!("the fitted loss model was not read") };
            let name = &read.name;
            let context = if matches!(losses, Losses::FitFile(_)) {
                "reading the fitted loss model (--losses)"
            } else {
                "reading the fitted loss model"
            };
            let fitted = match args.winding_temp_c {
                None => read.losses().context(context)?,
                Some(temp_c) => {
                    let file = read.fit_file().context(context)?;
                    let (model, resistance_ratio) =
                        file.model.at_winding_temp(temp_c, alpha_per_k).map_err(crate::Error::Invalid)?;
                    let map_temp_c = file.model.map_winding_temp_c.unwrap_or(f64::NAN);
                    notes.winding = Some(Winding { temp_c, map_temp_c, resistance_ratio, alpha_per_k });
                    let label = format!(
                        "{}: {}, {} region{}, copper terms at {temp_c} °C (× {resistance_ratio:.4} from the map's {map_temp_c} °C)",
                        crate::text::file_name(name),
                        model.family,
                        model.regions.len(),
                        if model.regions.len() == 1 { "" } else { "s" }
                    );
                    model
                        .losses(label)
                        .map_err(|e| crate::Error::Invalid(format!("{}: `model`: {e}", name.display())))?
                }
            };
            (fitted, name.display().to_string())
        }
    };
    let measured = fitted.measured();
    if measured != evld_fit::Quadrants::Both {
        let (fitted_on, other) = match measured {
            evld_fit::Quadrants::Generating => ("generating", "motoring"),
            _ => ("motoring", "generating"),
        };
        if args.on_missing_quadrant == MissingQuadrant::Error {
            refuse!(
                "--losses {spec}: the model was fitted on {fitted_on} points only and says nothing measured about {other}; refit with both quadrants, or give --on-missing-quadrant mirror to take the {other} loss at −T as the {fitted_on} loss at T"
            );
        }
        notes.warnings.push(Warning::new(
            WarningKind::Quadrant,
            format!(
                "--losses {spec} was fitted on {fitted_on} points only: the {other} losses are its mirror image (loss at −T = loss at T, ADVISOR's convention; --on-missing-quadrant error refuses)"
            ),
        ));
        notes.mirrored_quadrant = Some(other);
    }
    Ok((MotorLosses::Function(Arc::new(fitted)), "fit.json"))
}
