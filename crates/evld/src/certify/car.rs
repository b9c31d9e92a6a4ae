//! One car through the procedure from its vehicle file: the motor the file gives
//! (`[[motors]]`), the generic motor at a rated power, or a fit.json with its map or
//! envelope, read as `simulate` reads them.

use super::{Certification, certify, generic, procedure_cycles};
use crate::error::{Result, refuse};
use crate::simulate::{Losses, SimInputs, SimulateSettings};
use crate::warning::Warning;
use std::path::PathBuf;

/// Which car, and which motor.
#[derive(Debug, Clone, Default)]
pub struct CarSettings {
    /// The vehicle file.
    pub vehicle: PathBuf,
    /// The generic motor at this rated power [kW].
    pub rated_power_kw: Option<f64>,
    /// A fit.json.
    pub losses: Option<PathBuf>,
    /// A motor map.
    pub motor: Option<PathBuf>,
    /// An envelope.
    pub envelope: Option<PathBuf>,
}

/// One car certified.
#[derive(Debug, Clone)]
pub struct CarCertification {
    /// The procedure's results.
    pub certification: Certification,
    /// The car as run.
    pub vehicle: evld_sim::Vehicle,
    /// The motor in words.
    pub motor_text: String,
    /// Every file read (no output may replace one).
    pub input_files: Vec<PathBuf>,
    /// What reading the inputs found.
    pub warnings: Vec<Warning>,
}

/// Certify the car of `settings`.
///
/// # Errors
/// An unreadable input; a generic motor beside a motor the file or flags give; a run that
/// fails.
pub fn certify_car(settings: &CarSettings) -> Result<CarCertification> {
    let (vehicle, motor, motor_text, input_files, warnings) = if let Some(kw) = settings.rated_power_kw {
        if settings.losses.is_some() || settings.motor.is_some() || settings.envelope.is_some() {
            refuse!(
                "a rated power names the generic motor: give it, or a motor (--losses, --motor, --envelope), not both"
            );
        }
        let (vehicle, machines) = evld_io::read_vehicle_and_machines(&settings.vehicle)?;
        if machines.is_some() {
            refuse!(
                "{}: the vehicle gives its own machines ([[motors]]): a rated power would name another",
                settings.vehicle.display()
            );
        }
        let motor = generic::generic_motor(kw * 1000.0, vehicle.tau_per_m())?;
        (vehicle, motor, generic::describe(kw), vec![settings.vehicle.clone()], Vec::new())
    } else {
        // The procedure's UDDS stands in for the cycle: no bundled file is needed.
        let [(_, udds), _] = procedure_cycles()?;
        let inputs = SimInputs::load(&SimulateSettings {
            vehicle: Some(settings.vehicle.clone()),
            given_cycle: Some(udds),
            motor: settings.motor.clone(),
            envelope: settings.envelope.clone(),
            losses: settings.losses.clone().map_or(Losses::Default, Losses::FitFile),
            report: false,
            ..SimulateSettings::default()
        })?;
        let line = inputs.motor_line();
        let text = line.strip_prefix("motor: ").unwrap_or(&line).to_owned();
        (inputs.vehicle, inputs.motor, text, inputs.input_files, inputs.warnings)
    };
    let certification = certify(&vehicle, &motor)?;
    Ok(CarCertification { certification, vehicle, motor_text, input_files, warnings })
}

impl CarCertification {
    /// The files one car writes under `out`: certify.json; its inputs are protected.
    ///
    /// # Errors
    /// Serialising (never in practice).
    pub fn outputs(&self, out: &std::path::Path) -> Result<evld_io::OutputSet<'static>> {
        let mut set = evld_io::OutputSet::new();
        for p in &self.input_files {
            set.protect(p);
        }
        set.add(out.join("certify.json"), self.certification.json()?);
        Ok(set)
    }
}
