//! The driver: a discrete PID controller in the thesis's parallel form.

use crate::error::SimError;
use serde::{Deserialize, Serialize};

/// Parallel PID gains: u = Kp·e + Ki·∫e dt + Kd·de/dt.
///
/// The thesis writes the same law as Kp·(e + ∫e/Ti + Td·ė), so Ti = Kp/Ki and Td = Kd/Kp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    /// Proportional gain [command unit per m/s].
    pub kp: f64,
    /// Integral gain [command unit per m].
    pub ki: f64,
    /// Derivative gain [command unit per m/s²].
    pub kd: f64,
}

impl PidGains {
    /// Check that every gain is finite and not negative.
    pub fn validate(&self, which: &'static str) -> Result<(), SimError> {
        for (name, value) in [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::BadParameter {
                    name: match (which, name) {
                        ("pedal", "kp") => "driver.pedal.kp",
                        ("pedal", "ki") => "driver.pedal.ki",
                        ("pedal", _) => "driver.pedal.kd",
                        (_, "kp") => "driver.force.kp",
                        (_, "ki") => "driver.force.ki",
                        _ => "driver.force.kd",
                    },
                    value,
                    unit: "-",
                    rule: "must be a finite number, 0 or above",
                });
            }
        }
        Ok(())
    }
}

/// The three terms of one PID evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidTerms {
    /// Proportional term Kp·e.
    pub proportional: f64,
    /// Integral term Ki·∫e.
    pub integral: f64,
    /// Derivative term Kd·ė.
    pub derivative: f64,
}

impl PidTerms {
    /// The controller's output u = P + I + D, summed in that order (the command before the
    /// pedal's clamp: a trace's three columns add up to it exactly).
    #[inline]
    pub fn command(&self) -> f64 {
        self.proportional + self.integral + self.derivative
    }
}

/// State of the discrete PID: backward-difference derivative, rectangle-rule integral.
#[derive(Debug, Clone, Copy)]
pub struct Pid {
    gains: PidGains,
    inverse_ki: f64,
    error_integral: f64,
    previous_error: f64,
}

impl Pid {
    /// A controller at rest: zero integral, zero previous error.
    pub fn new(gains: PidGains) -> Self {
        let inverse_ki = if gains.ki > 0.0 { 1.0 / gains.ki } else { 0.0 };
        Self { gains, inverse_ki, error_integral: 0.0, previous_error: 0.0 }
    }

    /// Advance by one sample: ∫e += e·dt, ė = (e − e_prev)/dt (0 when dt = 0), and the
    /// three terms; the command is their sum ([`PidTerms::command`]). `inverse_dt_per_s` is
    /// 1/dt (0 for the first sample), computed once while the cycle's step does not change.
    #[inline]
    pub fn update(&mut self, error: f64, dt_s: f64, inverse_dt_per_s: f64) -> PidTerms {
        self.error_integral += error * dt_s;
        let derivative = (error - self.previous_error) * inverse_dt_per_s;
        self.previous_error = error;
        PidTerms {
            proportional: self.gains.kp * error,
            integral: self.gains.ki * self.error_integral,
            derivative: self.gains.kd * derivative,
        }
    }

    /// Hold the controller (no wind-up) while recording the current error for the derivative.
    #[inline]
    pub fn hold(&mut self, error: f64) {
        self.previous_error = error;
    }

    /// Back-calculate the integral so that P + I + D equals `command` (anti-windup).
    ///
    /// With Ki = 0 there is no integral to correct and nothing changes.
    #[inline]
    pub fn back_calculate(&mut self, terms: &PidTerms, command: f64) {
        if self.gains.ki > 0.0 {
            self.error_integral = (command - terms.proportional - terms.derivative) * self.inverse_ki;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GAINS: PidGains = PidGains { kp: 20.0, ki: 4.0, kd: 2.0 };

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    /// Two samples by hand: dt = 0.5 s, e = 1 then 3 m/s.
    #[test]
    fn update_is_the_rectangle_rule_integral_and_the_backward_difference() {
        let mut pid = Pid::new(GAINS);
        let first = pid.update(1.0, 0.0, 0.0);
        // The first sample has no step back: no integral, no derivative.
        assert!(
            close(first.proportional, 20.0) && close(first.integral, 0.0) && close(first.derivative, 0.0)
        );
        let second = pid.update(3.0, 0.5, 2.0);
        assert!(close(second.proportional, 60.0), "{second:?}");
        // ∫e = 3·0.5 = 1.5 m, Ki·∫e = 6; ė = (3 − 1)/0.5 = 4 m/s², Kd·ė = 8.
        assert!(close(second.integral, 6.0), "{second:?}");
        assert!(close(second.derivative, 8.0), "{second:?}");
    }

    /// The command is P + I + D exactly, bit for bit.
    #[test]
    fn the_command_is_the_sum_of_the_three_terms() {
        let mut pid = Pid::new(GAINS);
        pid.update(1.0, 0.0, 0.0);
        let terms = pid.update(3.0, 0.5, 2.0);
        // 60 + 6 + 8.
        assert!(close(terms.command(), 74.0));
        assert_eq!(
            terms.command().to_bits(),
            (terms.proportional + terms.integral + terms.derivative).to_bits()
        );
    }

    /// Back-calculation sets the integral so that the next P + I + D is the clamped command,
    /// and hold records the error without integrating.
    #[test]
    fn back_calculation_and_hold() {
        let mut pid = Pid::new(GAINS);
        pid.update(1.0, 0.0, 0.0);
        let terms = pid.update(3.0, 0.5, 2.0);
        pid.back_calculate(&terms, 70.0);
        // ∫e = (70 − 60 − 8)/Ki = 0.5 m: the next sample's integral term starts from Ki·0.5 = 2.
        let next = pid.update(0.0, 0.5, 2.0);
        assert!(close(next.integral, 2.0), "{next:?}");
        pid.hold(5.0);
        let after_hold = pid.update(5.0, 0.5, 2.0);
        assert!(close(after_hold.derivative, 0.0), "{after_hold:?}");
        assert!(close(after_hold.integral, 4.0 * (0.5 + 2.5)), "{after_hold:?}");
        // Without an integral gain there is nothing to correct.
        let mut pd = Pid::new(PidGains { ki: 0.0, ..GAINS });
        let terms = pd.update(3.0, 0.5, 2.0);
        pd.back_calculate(&terms, 0.0);
        assert!(close(pd.update(3.0, 0.5, 2.0).integral, 0.0));
    }

    #[test]
    fn gains_must_be_finite_and_not_negative() {
        assert!(GAINS.validate("pedal").is_ok());
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            for gains in
                [PidGains { kp: bad, ..GAINS }, PidGains { ki: bad, ..GAINS }, PidGains { kd: bad, ..GAINS }]
            {
                let err = gains.validate("force").unwrap_err().to_string();
                assert!(err.contains("driver.force."), "{err}");
            }
        }
    }
}
