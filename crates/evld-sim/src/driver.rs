//! The driver's gains for a given car and motor: the vehicle file's, or the thesis's driver
//! stated per unit of what the PID controls, and the check that the discrete loop is stable
//! at the cycle's step.
//!
//! The PID's command u moves the car through an acceleration per unit of command g: for EV
//! Model 1 the pedal's force authority over the equivalent mass, g = T_peak·τ·η/(100·m_tot)
//! [m/s² per %]; for EV Model 2, g = 1/m_tot [m/s² per N]. The loop the driver closes is the
//! same for every car when g·Kp [1/s], g·Ki [1/s²] and g·Kd [-] are: those are the
//! vehicle-independent gains. evld's default driver keeps the thesis's values of them, so on
//! the thesis car with the stand-in motor it is the thesis's driver, gain for gain.

use crate::envelope::MotorEnvelope;
use crate::error::SimError;
use crate::pid::PidGains;
use crate::settings::{DriverModel, Mode};
use crate::vehicle::{Vehicle, thesis_city_car};

/// The stand-in motor's peak torque [N·m] (`data/motors/s3m3_standin_envelope.csv`), for the
/// reference authority of the thesis's EV Model 1 driver.
pub const STANDIN_PEAK_TORQUE_NM: f64 = 80.874;

/// The printed thesis program's EV Model 1 gains [% per m/s, % per m, % per m/s²].
pub const THESIS_PEDAL_GAINS: PidGains = PidGains { kp: 20.0, ki: 20.0, kd: 2.0 };

/// The printed thesis program's EV Model 2 gains, as multiples of the car's τ = i/r:
/// Kp = 30·τ, Ki = 20·τ, Kd = τ [N per m/s, N per m, N per m/s² over 1/m].
pub const THESIS_FORCE_GAINS_PER_TAU: PidGains = PidGains { kp: 30.0, ki: 20.0, kd: 1.0 };

/// Where a run's gains come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainSource {
    /// The vehicle file's `[driver.pedal]` / `[driver.force]` (or gains given to the library).
    VehicleFile,
    /// The thesis's driver in vehicle-independent form, for this car and motor.
    Default,
    /// Tuned on the cycle (Nelder–Mead) before the run.
    Tuned,
}

/// The gains of one run and where they come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverGains {
    /// Parallel PID gains in the command's unit.
    pub gains: PidGains,
    /// Where they come from.
    pub source: GainSource,
    /// Acceleration per unit of command g [m/s² per % (Model 1) or per N (Model 2)].
    pub acceleration_per_command: f64,
}

impl DriverGains {
    /// The vehicle-independent gains (g·Kp [1/s], g·Ki [1/s²], g·Kd [-]).
    pub fn normalised(&self) -> PidGains {
        let g = self.acceleration_per_command;
        PidGains { kp: g * self.gains.kp, ki: g * self.gains.ki, kd: g * self.gains.kd }
    }
}

/// Acceleration per unit of command [m/s² per % or per N]: the pedal's traction authority
/// T_peak·τ·η/(100·m_tot) (Model 1), or 1/m_tot (Model 2).
pub fn acceleration_per_command(vehicle: &Vehicle, peak_torque_nm: f64, driver: DriverModel) -> f64 {
    let m = vehicle.equivalent_mass_kg();
    match driver {
        DriverModel::Pedal => {
            peak_torque_nm * vehicle.tau_per_m() * vehicle.transmission_efficiency_frac() / (100.0 * m)
        }
        DriverModel::Force => 1.0 / m,
    }
}

/// The gains of `driver` for `vehicle` with `envelope`: the vehicle file's when it gives
/// them; otherwise (physics) the thesis's gains scaled by the thesis car's acceleration per
/// command over this car's, so that g·K stays the thesis's, or (`--thesis`, the printed
/// program) the thesis's gains as printed, Model 2's as multiples of this car's τ.
pub fn driver_gains(
    vehicle: &Vehicle,
    envelope: &MotorEnvelope,
    driver: DriverModel,
    mode: Mode,
) -> DriverGains {
    let g = acceleration_per_command(vehicle, envelope.peak_torque_nm(), driver);
    let given = match driver {
        DriverModel::Pedal => vehicle.params().pedal_gains,
        DriverModel::Force => vehicle.params().force_gains,
    };
    if let Some(gains) = given {
        return DriverGains { gains, source: GainSource::VehicleFile, acceleration_per_command: g };
    }
    let gains = match (driver, mode) {
        (DriverModel::Pedal, Mode::Thesis) => THESIS_PEDAL_GAINS,
        (DriverModel::Force, Mode::Thesis) => thesis_force_gains(vehicle.tau_per_m()),
        (DriverModel::Pedal, Mode::Physics) => scaled(THESIS_PEDAL_GAINS, authority_ratio(driver, g)),
        (DriverModel::Force, Mode::Physics) => {
            scaled(thesis_force_gains(thesis_reference_car().tau_per_m()), authority_ratio(driver, g))
        }
    };
    DriverGains { gains, source: GainSource::Default, acceleration_per_command: g }
}

/// The thesis car's acceleration per command over `g`: 1 exactly for the thesis car itself
/// (within 1e-12, the rounding of its parameters as a vehicle file spells them), so that its
/// default gains are the thesis's to the bit.
fn authority_ratio(driver: DriverModel, g: f64) -> f64 {
    let ratio = reference_acceleration_per_command(driver) / g;
    if (ratio - 1.0).abs() <= 1e-12 { 1.0 } else { ratio }
}

/// The thesis's EV Model 2 gains for a car of speed ratio `tau_per_m`.
fn thesis_force_gains(tau_per_m: f64) -> PidGains {
    scaled(THESIS_FORCE_GAINS_PER_TAU, tau_per_m)
}

/// Every gain times `factor`.
fn scaled(gains: PidGains, factor: f64) -> PidGains {
    PidGains { kp: gains.kp * factor, ki: gains.ki * factor, kd: gains.kd * factor }
}

/// The thesis car (its parameters are valid by construction; a test holds it).
fn thesis_reference_car() -> Vehicle {
    // `thesis_city_car` is a constant set of valid parameters: `Vehicle::new` cannot refuse it.
    Vehicle::new(thesis_city_car()).unwrap_or_else(|_| unreachable!("the thesis car is valid"))
}

/// The thesis car's acceleration per command with the stand-in motor.
fn reference_acceleration_per_command(driver: DriverModel) -> f64 {
    acceleration_per_command(&thesis_reference_car(), STANDIN_PEAK_TORQUE_NM, driver)
}

/// Check that the discrete loop of `gains` closed over a car of acceleration per command
/// `g` (the largest, braking included) is stable at every step in `steps_s`.
///
/// With the speed update v_{k+1} = v_k + g·u_k·Δt and u the parallel PID (rectangle
/// integral including the current error, backward-difference derivative), the closed loop's
/// characteristic polynomial is z³ + a₂z² + a₁z + a₀ with p = g·Kp·Δt, i = g·Ki·Δt²,
/// d = g·Kd: a₂ = p + i + d − 2, a₁ = 1 − p − 2d, a₀ = d (with Ki = 0, the quadratic
/// z² + (p + d − 1)·z − d). Jury's conditions say whether every root lies inside the unit
/// circle.
///
/// # Errors
/// [`SimError::UnstableDriver`] at the first step where the loop is not stable.
pub fn check_loop_stability(
    gains: &PidGains,
    g: f64,
    steps_s: impl IntoIterator<Item = f64>,
    driver: DriverModel,
) -> Result<(), SimError> {
    for dt_s in steps_s {
        if dt_s > 0.0 && !loop_is_stable(gains, g, dt_s) {
            return Err(SimError::UnstableDriver {
                model: driver.number(),
                dt_s,
                place: String::new(),
                kp_per_s: g * gains.kp,
                ki_per_s2: g * gains.ki,
                kd: g * gains.kd,
            });
        }
    }
    Ok(())
}

/// Whether the discrete PID loop is stable at step `dt_s` (Jury's test).
pub(crate) fn loop_is_stable(gains: &PidGains, g: f64, dt_s: f64) -> bool {
    let p = g * gains.kp * dt_s;
    let i = g * gains.ki * dt_s * dt_s;
    let d = g * gains.kd;
    if i > 0.0 {
        let (a2, a1, a0) = (p + i + d - 2.0, 1.0 - p - 2.0 * d, d);
        1.0 + a2 + a1 + a0 > 0.0
            && 1.0 - a2 + a1 - a0 > 0.0
            && a0.abs() < 1.0
            && (a0 * a0 - 1.0).abs() > (a0 * a2 - a1).abs()
    } else {
        // z² + b·z + c: stable iff |c| < 1 and |b| < 1 + c.
        let (b, c) = (p + d - 1.0, -d);
        c.abs() < 1.0 && b.abs() < 1.0 + c && p > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest root magnitude of the loop, by running the recurrence from a kick:
    /// e_k = −v_k, u_k = Kp·e_k + Ki·Δt·Σe + Kd·(e_k − e_{k−1})/Δt.
    fn decays(gains: &PidGains, g: f64, dt: f64) -> bool {
        let (mut v, mut sum, mut previous) = (1.0_f64, 0.0, -1.0);
        let mut late = 0.0_f64;
        for k in 0..4000 {
            let e = -v;
            sum += e * dt;
            let u = gains.kp * e + gains.ki * sum + gains.kd * (e - previous) / dt;
            previous = e;
            v += g * u * dt;
            if !v.is_finite() {
                return false;
            }
            if k >= 3000 {
                late = late.max(v.abs());
            }
        }
        late < 1e-6
    }

    /// Jury's test agrees with the recurrence on a grid of loops, stable and unstable.
    #[test]
    fn jury_agrees_with_the_recurrence() {
        let mut seen = (0, 0);
        for kp in [0.0, 0.2, 0.5, 1.0, 1.6, 1.95, 2.1, 3.0] {
            for ki in [0.0, 0.1, 0.5, 1.0, 2.0] {
                for kd in [0.0, 0.05, 0.3, 0.6, 0.9, 1.1] {
                    let gains = PidGains { kp, ki, kd };
                    let stable = loop_is_stable(&gains, 1.0, 1.0);
                    // Skip the marginal cases, where 4000 steps cannot tell.
                    let margin = [0.0, 0.02].iter().all(|&eps| {
                        let nudged = PidGains { kp: kp * (1.0 + eps), ..gains };
                        loop_is_stable(&nudged, 1.0, 1.0) == stable
                    });
                    if kp > 0.0 && margin {
                        assert_eq!(stable, decays(&gains, 1.0, 1.0), "{gains:?}");
                        if stable { seen.0 += 1 } else { seen.1 += 1 }
                    }
                }
            }
        }
        assert!(seen.0 > 20 && seen.1 > 20, "{seen:?}");
    }

    /// On the thesis car with the stand-in motor the default driver is the thesis's, gain
    /// for gain, in both modes.
    #[test]
    fn the_default_driver_on_the_thesis_car_is_the_thesis_driver() {
        let mut p = thesis_city_car();
        p.pedal_gains = None;
        p.force_gains = None;
        let car = Vehicle::new(p).unwrap();
        let envelope =
            MotorEnvelope::new(vec![0.0, 500.0, 1300.0], vec![STANDIN_PEAK_TORQUE_NM, 60.0, 20.0]).unwrap();
        let tau = car.tau_per_m();
        for mode in [Mode::Physics, Mode::Thesis] {
            let pedal = driver_gains(&car, &envelope, DriverModel::Pedal, mode);
            let force = driver_gains(&car, &envelope, DriverModel::Force, mode);
            assert_eq!(pedal.source, GainSource::Default);
            for (got, want) in [
                (pedal.gains.kp, 20.0),
                (pedal.gains.ki, 20.0),
                (pedal.gains.kd, 2.0),
                (force.gains.kp, 30.0 * tau),
                (force.gains.ki, 20.0 * tau),
                (force.gains.kd, tau),
            ] {
                assert!((got - want).abs() <= 1e-12 * want, "{mode:?}: {got} against {want}");
            }
        }
    }

    /// A four times stronger motor gets a quarter of the pedal gains; twice the mass, twice
    /// the force gains: the vehicle-independent gains stay the thesis's.
    #[test]
    fn the_default_driver_keeps_the_loop_of_the_thesis_driver() {
        let mut p = thesis_city_car();
        p.pedal_gains = None;
        p.force_gains = None;
        let thesis = Vehicle::new(p.clone()).unwrap();
        p.mass_kg *= 2.0;
        let heavy = Vehicle::new(p).unwrap();
        let small =
            MotorEnvelope::new(vec![0.0, 1300.0], vec![STANDIN_PEAK_TORQUE_NM, STANDIN_PEAK_TORQUE_NM])
                .unwrap();
        let big = MotorEnvelope::new(vec![0.0, 1300.0], vec![4.0 * STANDIN_PEAK_TORQUE_NM, 100.0]).unwrap();
        for driver in [DriverModel::Pedal, DriverModel::Force] {
            let reference = driver_gains(&thesis, &small, driver, Mode::Physics).normalised();
            for (car, envelope) in [(&thesis, &big), (&heavy, &small), (&heavy, &big)] {
                let n = driver_gains(car, envelope, driver, Mode::Physics).normalised();
                for (a, b) in [(n.kp, reference.kp), (n.ki, reference.ki), (n.kd, reference.kd)] {
                    assert!((a - b).abs() <= 1e-12 * b, "{driver:?}: {a} against {b}");
                }
            }
        }
        let strong = driver_gains(&thesis, &big, DriverModel::Pedal, Mode::Physics).gains;
        assert!((strong.kp - 5.0).abs() < 1e-12, "{strong:?}");
    }

    /// The thesis's driver is stable at 1 Hz; four times its loop gain (a 325 N·m motor with
    /// the thesis's pedal gains) is not, and the error says where and how much.
    #[test]
    fn an_unstable_loop_is_refused_with_its_gains() {
        let car = Vehicle::new(thesis_city_car()).unwrap();
        let g = acceleration_per_command(&car, STANDIN_PEAK_TORQUE_NM, DriverModel::Pedal);
        assert!(check_loop_stability(&THESIS_PEDAL_GAINS, g, [1.0, 0.1, 0.01], DriverModel::Pedal).is_ok());
        let e =
            check_loop_stability(&THESIS_PEDAL_GAINS, 4.0 * g, [0.1, 1.0], DriverModel::Pedal).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("EV Model 1") && text.contains("Δt = 1 s"), "{text}");
    }
}
