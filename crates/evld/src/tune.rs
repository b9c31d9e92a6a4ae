//! `tune`: PID gains by Nelder–Mead on tracking error and command oscillation, and the
//! vehicle-file fragment that holds them.

use crate::bundled::{STANDIN_MAP, THESIS_CAR, WLTC_3B, or_bundled};
use crate::error::{Context, Result, refuse};
use crate::reference_drive::gear_bundled_car;
use crate::simulate::load_envelope;
use crate::warning::Warning;
use evld_io::{read_cycle, read_vehicle};
use evld_sim::{DriveCycle, DriverModel, LossModel, Motor, TuneResult, TuneSettings, tune_pid};
use std::path::PathBuf;

/// Every decision of a tuning run.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneRequest {
    /// EV Model 1 (pedal) or 2 (force).
    pub model: DriverModel,
    /// The cycle; `None`: WLTC class 3b.
    pub cycle: Option<PathBuf>,
    /// The vehicle, whose gains are the starting point; `None`: the thesis city car.
    pub vehicle: Option<PathBuf>,
    /// The motor map whose envelope is used; `None`: the stand-in.
    pub motor: Option<PathBuf>,
    /// A torque envelope overriding the motor file's.
    pub envelope: Option<PathBuf>,
    /// The weight of the command-oscillation penalty.
    pub oscillation_weight: f64,
    /// Tune the printed thesis program's behaviour.
    pub thesis: bool,
}

impl Default for TuneRequest {
    fn default() -> Self {
        Self {
            model: DriverModel::Pedal,
            cycle: None,
            vehicle: None,
            motor: None,
            envelope: None,
            oscillation_weight: 1.0,
            thesis: false,
        }
    }
}

/// A tuning run's result.
#[derive(Debug)]
pub struct Tuned {
    /// The cycle tuned on.
    pub cycle: DriveCycle,
    /// The driver model.
    pub driver: DriverModel,
    /// The optimiser's result: start and tuned gains, their scores.
    pub result: TuneResult,
    /// What reading the inputs found.
    pub warnings: Vec<Warning>,
}

/// Tune the gains of `request`.
pub fn tune(request: &TuneRequest) -> Result<Tuned> {
    if !(request.oscillation_weight.is_finite() && request.oscillation_weight >= 0.0) {
        refuse!("--oscillation-weight {}: must be a finite number, 0 or above", request.oscillation_weight);
    }
    let cycle_path = or_bundled(request.cycle.as_deref(), WLTC_3B);
    let cycle = read_cycle(&cycle_path).context("reading the driving cycle")?;
    let vehicle =
        read_vehicle(&or_bundled(request.vehicle.as_deref(), THESIS_CAR)).context("reading the vehicle")?;
    let mut warnings = Vec::new();
    let (envelope, _) = load_envelope(
        &or_bundled(request.motor.as_deref(), STANDIN_MAP),
        request.envelope.as_deref(),
        &mut warnings,
    )?;
    // The reference drive's gearing: the bundled car geared for this motor where it must be.
    let (vehicle, note) = if request.vehicle.is_none() {
        gear_bundled_car(vehicle, &cycle, &envelope)?
    } else {
        (vehicle, None)
    };
    if let Some(note) = note {
        warnings.push(Warning::note(format!("tune: the bundled car's {note}: the gains suit that ratio")));
    }
    let motor = Motor { envelope, losses: LossModel::THESIS.into() };
    let sim = evld_sim::SimSettings {
        driver: request.model,
        mode: if request.thesis { evld_sim::Mode::Thesis } else { evld_sim::Mode::Physics },
        ..evld_sim::SimSettings::default()
    };
    let settings =
        TuneSettings { sim, oscillation_weight: request.oscillation_weight, ..TuneSettings::default() };
    let result = tune_pid(&vehicle, &motor, std::slice::from_ref(&cycle), &settings)
        .with_context(|| format!("tuning on {}", cycle_path.display()))?;
    Ok(Tuned { cycle, driver: request.model, result, warnings })
}

impl Tuned {
    /// The vehicle file's section this driver's gains go in: `pedal` or `force`.
    pub fn section(&self) -> &'static str {
        match self.driver {
            DriverModel::Pedal => "pedal",
            DriverModel::Force => "force",
        }
    }

    /// The tuned gains as a vehicle-file fragment (TOML).
    pub fn fragment(&self) -> String {
        let section = self.section();
        let r = &self.result;
        format!(
            "# Tuned by `evld tune --model {}` on {} (RMS error {:.4} -> {:.4} m/s).\n# Paste over the [driver.{section}] section of the vehicle file.\n[driver.{section}]\nkp = {}\nki = {}\nkd = {}\n",
            self.driver.number(),
            self.cycle.name(),
            r.start_score.rms_error_mps,
            r.tuned_score.rms_error_mps,
            r.tuned.kp,
            r.tuned.ki,
            r.tuned.kd
        )
    }
}
