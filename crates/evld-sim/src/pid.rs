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

/// The parts of the command law that depend on the step alone: c = Kp + Ki·dt + Kd/dt and
/// Kd/dt (constants of the loop when the cycle's step is).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepGain {
    c: f64,
    kd_per_dt: f64,
}

impl PidGains {
    /// The step's part of the command law, for a step `dt_s` and its inverse.
    #[inline]
    pub(crate) fn step_gain(&self, dt_s: f64, inverse_dt_per_s: f64) -> StepGain {
        StepGain {
            c: self.kp + self.ki * dt_s + self.kd * inverse_dt_per_s,
            kd_per_dt: self.kd * inverse_dt_per_s,
        }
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

    /// Advance by one sample: ∫e += e·dt, ė = (e − e_prev)/dt (0 when dt = 0).
    /// `inverse_dt_per_s` is 1/dt (0 for the first sample), passed in so that the division
    /// stays off the speed feedback path.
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

    /// The command this sample will give, as u = c·e + K with c = Kp + Ki·dt + Kd/dt (the
    /// step's part of the law, [`PidGains::step_gain`]) and K = Ki·∫e_prev − Kd·e_prev/dt:
    /// both computable before the error is known, which takes the PID's arithmetic off the
    /// simulation's speed feedback path. Equal to [`Self::update`]'s P + I + D up to rounding.
    #[inline]
    pub(crate) fn command_with(&self, error: f64, step: StepGain) -> f64 {
        step.c * error + self.offset(step)
    }

    /// K = Ki·∫e_prev − Kd·e_prev/dt, the part of the command u = c·e + K that the state
    /// gives.
    #[inline]
    fn offset(&self, step: StepGain) -> f64 {
        self.gains.ki * self.error_integral - step.kd_per_dt * self.previous_error
    }

    /// [`Self::command_with`] with e = v_ref − v, re-associated as u = (c·v_ref + K) − c·v, so
    /// that the speed enters through one multiply and one subtract. Equal up to rounding.
    #[inline]
    pub(crate) fn command_at(&self, reference_mps: f64, speed_mps: f64, step: StepGain) -> f64 {
        (step.c * reference_mps + self.offset(step)) - step.c * speed_mps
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

    /// The folded forms give P + I + D of the same sample, before the state is advanced.
    #[test]
    fn the_folded_command_forms_equal_p_plus_i_plus_d() {
        let mut pid = Pid::new(GAINS);
        pid.update(1.0, 0.0, 0.0);
        let step = GAINS.step_gain(0.5, 2.0);
        // c = 20 + 4·0.5 + 2·2 = 26; K = Ki·0 − Kd·1/0.5 = −4: u(e = 3) = 74 = 60 + 6 + 8.
        assert!(close(pid.command_with(3.0, step), 74.0));
        assert!(close(pid.command_at(10.0, 7.0, step), 74.0));
        let terms = pid.update(3.0, 0.5, 2.0);
        assert!(close(terms.proportional + terms.integral + terms.derivative, 74.0));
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
