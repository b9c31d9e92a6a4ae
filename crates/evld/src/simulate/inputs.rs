//! What `simulate` reads: the vehicle, the motor's envelope and loss model, the cycle.

use super::settings::{Gains, Losses, MissingQuadrant, SimulateSettings};
use crate::bundled::{STANDIN_MAP, THESIS_CAR, WLTC_3B, bundled, or_bundled};
use crate::error::{Context, Result, refuse};
use crate::text::file_name;
use crate::warning::{Warning, WarningKind};
use evld_fit::InterpolatedLosses;
use evld_io::{parse_fit_json, read_cycle, read_envelope, read_fit_json, read_motor_map, read_vehicle};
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
}

/// What reading the losses found beyond the losses themselves.
#[derive(Default)]
struct LossNotes {
    warnings: Vec<Warning>,
    mirrored_quadrant: Option<&'static str>,
}

impl SimInputs {
    /// Read and validate the simulation's inputs.
    pub fn load(args: &SimulateSettings) -> Result<Self> {
        let (cycle_path, cycle) = if let Some(c) = &args.given_cycle {
            (PathBuf::from(c.name()), c.clone())
        } else {
            let path = or_bundled(args.cycle.as_deref(), WLTC_3B);
            let cycle = read_cycle(&path).context("reading the driving cycle")?;
            (path, cycle)
        };
        let (vehicle_path, vehicle) = if let Some(v) = &args.given_vehicle {
            (PathBuf::from(v.params().name.clone()), v.clone())
        } else {
            let path = or_bundled(args.vehicle.as_deref(), THESIS_CAR);
            let vehicle = read_vehicle(&path).context("reading the vehicle")?;
            (path, vehicle)
        };
        let motor_path = or_bundled(args.motor.as_deref(), STANDIN_MAP);
        let mut notes = LossNotes::default();
        let (envelope, envelope_source) =
            load_envelope(&motor_path, args.envelope.as_deref(), &mut notes.warnings)?;
        let (losses, losses_source) = motor_losses(args, &motor_path, &mut notes)?;
        let settings = args.sim();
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
        })
    }

    /// One line saying which gains drive the run.
    pub fn gains_line(&self) -> String {
        let (g, n) = (self.gains.gains, self.gains.normalised());
        let source = match self.gains.source {
            GainSource::VehicleFile => "the vehicle file's gains",
            GainSource::Default if self.settings.mode == Mode::Thesis => "the printed thesis program's gains",
            GainSource::Default => "evld's default driver for this car and motor",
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
    Ok((vehicle, DriverGains { gains: result.tuned, source: GainSource::VehicleFile, ..start }))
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

/// The envelope: `--envelope`, else the motor file's own, else the upper hull of its map.
pub fn load_envelope(
    motor_path: &Path,
    envelope: Option<&Path>,
    warnings: &mut Vec<Warning>,
) -> Result<(MotorEnvelope, String)> {
    if let Some(path) = envelope {
        let e = read_envelope(path).context("reading the torque envelope")?;
        return Ok((e, path.display().to_string()));
    }
    let map = read_motor_map(motor_path).context("reading the motor map")?;
    warnings.extend(map.warnings.iter().map(|w| Warning::new(WarningKind::Input, w.clone())));
    if let Some(e) = map.envelope {
        return Ok((e, format!("{} (sheet '{}')", motor_path.display(), evld_io::ENVELOPE_SHEET)));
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
    motor_path: &Path,
    notes: &mut LossNotes,
) -> Result<(MotorLosses, &'static str)> {
    let losses = match (&args.losses, &args.motor) {
        (Losses::Default, Some(_)) => &Losses::Map,
        (Losses::Default, None) => return Ok((LossModel::THESIS.into(), "coefficients")),
        (given, _) => given,
    };
    let (fitted, spec) = match losses {
        Losses::Default | Losses::Map => {
            let map = read_motor_map(motor_path).context("reading the motor map for its own losses")?;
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
        Losses::FitFile(path) => (
            read_fit_json(path).context("reading the fitted loss model (--losses)")?,
            path.display().to_string(),
        ),
        Losses::FitJson { text, name } => {
            (parse_fit_json(text, Path::new(name)).context("reading the fitted loss model")?, name.clone())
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
