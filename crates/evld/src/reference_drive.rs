//! The reference drive: the cycle and the car a motor is driven on wherever a workflow needs
//! its operating points — `calibrate --weights cycle`, the cycle check, the FASTSim export's
//! use weighting, `tune`, and `simulate` on the bundled car. The user's cycle and vehicle, or
//! the bundled WLTC class 3b and thesis city car; and one gearing policy (docs/model.md): the
//! bundled car is geared for the motor when its own ratio cannot reach the cycle's top speed
//! with a 5 % margin (a note says so), a user's car is driven as given.

use crate::bundled::{THESIS_CAR, WLTC_3B, or_bundled};
use crate::error::{Context, Result};
use crate::text::file_name;
use evld_sim::{DriveCycle, Motor, MotorEnvelope, SimSettings, SimTrace, Vehicle};
use std::path::{Path, PathBuf};

/// The bundled car's name in outputs.
pub const BUNDLED_CAR_NAME: &str = "thesis city car (bundled)";

/// A cycle and a car, resolved and geared for one motor.
#[derive(Debug, Clone)]
pub struct ReferenceDrive {
    /// The cycle's file (the bundled one's path when none was given).
    pub cycle_path: PathBuf,
    /// The cycle.
    pub cycle: DriveCycle,
    /// The car as driven (the bundled one geared for the motor where needed).
    pub vehicle: Vehicle,
    /// The car's name: its file name, or [`BUNDLED_CAR_NAME`].
    pub vehicle_name: String,
    /// Whether the car is the user's (driven as given).
    pub user_vehicle: bool,
    /// The car's own gear ratio, before any gearing for the motor.
    pub gear_ratio_of_vehicle: f64,
    /// When the bundled car was geared for the motor: the line saying so
    /// (`gear ratio 7.94 → 5.10 so that …`).
    pub gear_note: Option<String>,
}

/// The gearing policy alone, for a bundled car already read: `vehicle` geared for `envelope`
/// when its own ratio cannot reach `cycle`'s top speed with the 5 % margin, with the line
/// saying so; as it is otherwise.
///
/// # Errors
/// When the geared car is not a car.
pub fn gear_bundled_car(
    vehicle: Vehicle,
    cycle: &DriveCycle,
    envelope: &MotorEnvelope,
) -> Result<(Vehicle, Option<String>)> {
    Ok(match crate::gearing::geared_for(&vehicle, cycle, envelope)? {
        Some((geared, note)) => (geared, Some(note)),
        None => (vehicle, None),
    })
}

impl ReferenceDrive {
    /// The drive of `cycle` and `vehicle` (the bundled ones when `None`) for a motor of
    /// `envelope`; `purpose` says in errors what it is for (`--weights cycle`).
    ///
    /// # Errors
    /// When the cycle or the vehicle cannot be read, or the geared car is not a car.
    pub fn resolve(
        cycle: Option<&Path>,
        vehicle: Option<&Path>,
        envelope: &MotorEnvelope,
        purpose: &str,
    ) -> Result<Self> {
        let cycle_path = or_bundled(cycle, WLTC_3B);
        let cycle_read = evld_io::read_cycle(&cycle_path)
            .with_context(|| format!("reading the driving cycle for {purpose}"))?;
        let vehicle_read = evld_io::read_vehicle(&or_bundled(vehicle, THESIS_CAR))
            .with_context(|| format!("reading the vehicle for {purpose}"))?;
        Self::of(cycle_path, cycle_read, vehicle_read, vehicle.map(file_name), envelope)
    }

    /// The drive of a cycle and a car already read; `vehicle_name` is `None` for the bundled
    /// car (geared for the motor where needed), the user's car's name otherwise.
    ///
    /// # Errors
    /// When the geared car is not a car.
    pub fn of(
        cycle_path: PathBuf,
        cycle: DriveCycle,
        vehicle: Vehicle,
        vehicle_name: Option<String>,
        envelope: &MotorEnvelope,
    ) -> Result<Self> {
        let gear_ratio_of_vehicle = vehicle.params().gear_ratio;
        let user_vehicle = vehicle_name.is_some();
        let (vehicle, gear_note) =
            if user_vehicle { (vehicle, None) } else { gear_bundled_car(vehicle, &cycle, envelope)? };
        Ok(Self {
            cycle_path,
            cycle,
            vehicle,
            vehicle_name: vehicle_name.unwrap_or_else(|| BUNDLED_CAR_NAME.to_owned()),
            user_vehicle,
            gear_ratio_of_vehicle,
            gear_note,
        })
    }

    /// The cycle's file name, as outputs name it.
    pub fn cycle_name(&self) -> String {
        file_name(&self.cycle_path)
    }

    /// `motor` driven on the cycle in the car with `settings`.
    ///
    /// # Errors
    /// When the run fails (a cycle the car cannot start, a motor that cannot move it),
    /// naming the cycle and `purpose`.
    pub fn simulate(&self, motor: &Motor, settings: &SimSettings, purpose: &str) -> Result<SimTrace> {
        evld_sim::simulate(&self.vehicle, motor, &self.cycle, settings)
            .with_context(|| format!("simulating {} for {purpose}", self.cycle_path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slow_motor() -> MotorEnvelope {
        // 3000 rpm at most: the thesis car's own ratio cannot reach WLTC's 131 km/h with it.
        MotorEnvelope::new(vec![0.0, 150.0, 314.0], vec![200.0, 200.0, 90.0]).unwrap()
    }

    #[test]
    fn the_bundled_car_is_geared_for_the_motor_and_a_users_car_is_not() {
        let bundled = ReferenceDrive::resolve(None, None, &slow_motor(), "a test").unwrap();
        let note = bundled.gear_note.as_deref().expect("the bundled car geared");
        assert!(note.starts_with("gear ratio") && note.contains("5 % margin"), "{note}");
        assert!(bundled.vehicle.params().gear_ratio < bundled.gear_ratio_of_vehicle);
        assert_eq!(bundled.vehicle_name, BUNDLED_CAR_NAME);
        assert!(!bundled.user_vehicle && bundled.cycle_name().contains("wltc"));
        let car = crate::bundled::bundled(THESIS_CAR);
        let user = ReferenceDrive::resolve(None, Some(&car), &slow_motor(), "a test").unwrap();
        assert!(user.gear_note.is_none() && user.user_vehicle);
        assert!((user.vehicle.params().gear_ratio - user.gear_ratio_of_vehicle).abs() < 1e-15);
    }

    #[test]
    fn a_motor_that_reaches_the_top_speed_leaves_the_bundled_car_as_it_is() {
        let fast = MotorEnvelope::new(vec![0.0, 400.0, 1300.0], vec![200.0, 200.0, 60.0]).unwrap();
        let drive = ReferenceDrive::resolve(None, None, &fast, "a test").unwrap();
        assert!(drive.gear_note.is_none());
        assert!((drive.vehicle.params().gear_ratio - drive.gear_ratio_of_vehicle).abs() < 1e-15);
    }

    #[test]
    fn an_unreadable_cycle_names_the_purpose() {
        let e =
            ReferenceDrive::resolve(Some(Path::new("no/such.csv")), None, &slow_motor(), "--weights cycle")
                .unwrap_err()
                .chain_text();
        assert!(e.contains("--weights cycle") && e.contains("no/such.csv"), "{e}");
    }
}
