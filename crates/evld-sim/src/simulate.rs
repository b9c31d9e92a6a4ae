//! The thesis's EV Model 1 (pedal) and EV Model 2 (force), and the motor evaluation after them.

use crate::battery::battery_current;
use crate::cycle::DriveCycle;
use crate::envelope::{Interpolation, LimitLines, MotorEnvelope, segment_from};
use crate::error::SimError;
use crate::losses::{LossBreakdown, LossModel, motor_efficiency_frac, thesis_efficiency_frac};
use crate::pid::{Pid, PidTerms};
use crate::trace::{Limit, SimTrace, StepRecord};
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};

/// The printed thesis program clamps the vehicle speed to this value [m/s].
pub const THESIS_MAX_SPEED_MPS: f64 = 38.0;

/// What the PID controller's output means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriverModel {
    /// EV Model 1: a pedal position in ±100 % of the full torque at the current speed.
    #[default]
    Pedal,
    /// EV Model 2: the tractive force feedback itself [N].
    Force,
}

impl DriverModel {
    /// The thesis's model number (1 or 2).
    pub fn number(self) -> u8 {
        match self {
            Self::Pedal => 1,
            Self::Force => 2,
        }
    }
}

/// Which set of modelling choices to use. The README lists every difference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// evld's physics: linear envelope lookup, η_trans in the direction of power flow,
    /// anti-windup in both models, no creeping at standstill.
    #[default]
    Physics,
    /// The printed thesis program, reproduced step for step.
    Thesis,
}

/// What the driver adds to the PID output before the force saturation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedForward {
    /// The road load C_0 + C_1·v + C_2·v² at the current speed (the thesis).
    #[default]
    RoadLoad,
    /// The road load plus the force that gives the reference's next acceleration,
    /// m_tot·(v_ref,k+1 − v_ref,k)/Δt_k: a driver who reads the speed trace ahead, as on a
    /// chassis dynamometer's driver aid. Not in the thesis.
    RoadLoadAndInertia,
}

/// Settings of one simulation run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SimSettings {
    /// EV Model 1 or 2.
    pub driver: DriverModel,
    /// Physics or printed-thesis behaviour.
    pub mode: Mode,
    /// The driver's feed-forward.
    #[serde(default)]
    pub feed_forward: FeedForward,
}

/// The electric machine: its torque envelope and its loss model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Motor {
    /// Maximum-torque envelope.
    pub envelope: MotorEnvelope,
    /// Loss model used for efficiency and battery power.
    pub losses: LossModel,
}

/// Simulate `vehicle` with `motor` following `cycle`.
///
/// Per sample k (time t_k, reference v_ref,k, actual v_k):
/// e = v_ref − v; the PID gives u; ω = v·τ; T_full = envelope(ω);
/// Model 1: F = (u/100)·F_ach + FF, Model 2: F = u + FF, with FF = C_0 + C_1·v + C_2·v²
/// (plus m_tot·Δv_ref/Δt with [`FeedForward::RoadLoadAndInertia`]);
/// F is saturated to the achievable force and the step flagged; T follows from F through
/// the transmission; v_{k+1} = max(0, v_k + (F − F_res(v_k))/m_tot·(t_{k+1} − t_k)).
/// Then the loss model, efficiency, battery power and state of charge at every sample.
///
/// # Errors
/// [`SimError::EnvelopeTooShort`] when the motor cannot reach the shaft speed of the
/// cycle's top speed.
pub fn simulate(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: &SimSettings,
) -> Result<SimTrace, SimError> {
    // One compiled loop per (mode, model): with the choices known at compile time the loop
    // carries fewer live values and branches (same arithmetic, same results).
    match (settings.mode, settings.driver) {
        (Mode::Physics, DriverModel::Pedal) => simulate_as::<false, true>(vehicle, motor, cycle, *settings),
        (Mode::Physics, DriverModel::Force) => simulate_as::<false, false>(vehicle, motor, cycle, *settings),
        (Mode::Thesis, DriverModel::Pedal) => simulate_as::<true, true>(vehicle, motor, cycle, *settings),
        (Mode::Thesis, DriverModel::Force) => simulate_as::<true, false>(vehicle, motor, cycle, *settings),
    }
}

/// [`simulate`] for one mode (`THESIS`) and model (`PEDAL`: Model 1).
fn simulate_as<const THESIS: bool, const PEDAL: bool>(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: SimSettings,
) -> Result<SimTrace, SimError> {
    let driver = if PEDAL { DriverModel::Pedal } else { DriverModel::Force };
    let tau = vehicle.tau_per_m();
    let envelope = &motor.envelope;
    let cycle_max_radps = cycle.max_speed_mps() * tau;
    if cycle_max_radps > envelope.max_speed_radps() {
        return Err(SimError::EnvelopeTooShort {
            envelope_max_radps: envelope.max_speed_radps(),
            cycle_max_radps,
            cycle_max_speed_mps: cycle.max_speed_mps(),
            tau_per_m: tau,
        });
    }
    let thesis = THESIS;
    let inertia_feed_forward = settings.feed_forward == FeedForward::RoadLoadAndInertia;
    let eta = vehicle.transmission_efficiency_frac();
    let mass_kg = vehicle.equivalent_mass_kg();
    let road = *vehicle.road_load();
    let c1 = if thesis { 0.0 } else { road.c1_n_per_mps };
    let battery = *vehicle.battery();
    let battery_charge_as = battery.capacity_ah * 3600.0;
    let gains = match driver {
        DriverModel::Pedal => vehicle.params().pedal_gains,
        DriverModel::Force => vehicle.params().force_gains,
    };
    let interpolation = if thesis { Interpolation::Nearest } else { Interpolation::Linear };
    let envelope_lines = LimitLines::from_envelope(envelope);
    let max_shaft_radps = envelope.max_speed_radps();
    let time = cycle.time_s();
    let reference = cycle.speed_mps();
    let n = cycle.len();

    let inverse_mass_per_kg = 1.0 / mass_kg;
    let tau_eta = tau * eta;
    // The thesis divides by η_trans in both directions; physics multiplies when braking.
    let braking_tau = if thesis { tau_eta } else { tau / eta };
    let inverse_tau_eta = 1.0 / tau_eta;
    let eta_over_tau = eta / tau;
    let inverse_charge_per_as = 1.0 / battery_charge_as;
    let mut segment = 0;
    // Physics mode reads the traction limit straight off the vehicle speed: the envelope's
    // segments become force-against-speed lines F = a + b·v (one multiply-add on the
    // feedback path instead of ω = τ·v, the torque interpolation and T·τ·η).
    let force_lines = (!thesis).then(|| ForceEnvelope::new(envelope, tau, tau_eta));
    let mut pid = Pid::new(gains);
    let mut speed_mps = reference[0];
    let mut steps = Vec::with_capacity(n);
    for k in 0..n {
        let time_s = time[k];
        let reference_speed_mps = reference[k];
        let dt_back_s = if k > 0 { time_s - time[k - 1] } else { 0.0 };
        let inverse_dt_back = if k > 0 { 1.0 / dt_back_s } else { 0.0 };
        let dt_s = if k + 1 < n { time[k + 1] - time_s } else { 0.0 };
        let speed_error_mps = reference_speed_mps - speed_mps;
        let mut shaft_speed_radps = speed_mps * tau;
        if thesis {
            shaft_speed_radps = shaft_speed_radps.clamp(0.0, max_shaft_radps);
        }
        let traction_limit_n = match &force_lines {
            Some(lines) => lines.force_at(speed_mps, &mut segment),
            None => envelope.torque_at_from(shaft_speed_radps, interpolation, &mut segment) * tau_eta,
        };
        let available_torque_nm = traction_limit_n * inverse_tau_eta;
        let road_load_n = road.c0_n + (c1 + road.c2_n_per_mps2 * speed_mps) * speed_mps;
        let feed_forward_n = if inertia_feed_forward && k + 1 < n && dt_s > 0.0 {
            road_load_n + mass_kg * (reference[k + 1] - reference_speed_mps) / dt_s
        } else {
            road_load_n
        };
        let braking_limit_n = available_torque_nm * braking_tau;

        // Standing still with nothing to do. A driver who reads the trace ahead (inertial
        // feed-forward) already pushes in the sample before the launch.
        let launching = inertia_feed_forward && k + 1 < n && reference[k + 1] > 0.0;
        let at_rest = !thesis && speed_mps <= 0.0 && reference_speed_mps <= 0.0 && !launching;
        let (terms, command, demanded_force_n) = if at_rest {
            pid.hold(speed_error_mps);
            (PidTerms { proportional: 0.0, integral: 0.0, derivative: 0.0 }, 0.0, 0.0)
        } else {
            let u = pid.command_for(speed_error_mps, dt_back_s, inverse_dt_back);
            let terms = pid.update(speed_error_mps, dt_back_s, inverse_dt_back);
            match driver {
                DriverModel::Pedal => {
                    let pedal = u.clamp(-100.0, 100.0);
                    if pedal.total_cmp(&u).is_ne() {
                        pid.back_calculate(&terms, pedal);
                    }
                    let scale_n = if pedal >= 0.0 { traction_limit_n } else { braking_limit_n };
                    (terms, pedal, pedal * 0.01 * scale_n + feed_forward_n)
                }
                DriverModel::Force => (terms, u, u + feed_forward_n),
            }
        };
        let (applied_force_n, limit) = if demanded_force_n > traction_limit_n {
            (traction_limit_n, Limit::Traction)
        } else if demanded_force_n < -braking_limit_n {
            (-braking_limit_n, Limit::Braking)
        } else {
            (demanded_force_n, Limit::None)
        };
        if limit != Limit::None {
            // Anti-windup at the force limit. The thesis does it for Model 2 only.
            match (driver, thesis) {
                (DriverModel::Force, _) => pid.back_calculate(&terms, applied_force_n - feed_forward_n),
                (DriverModel::Pedal, false) => {
                    let scale_n = if limit == Limit::Traction { traction_limit_n } else { braking_limit_n };
                    if scale_n > 0.0 {
                        pid.back_calculate(&terms, (applied_force_n - feed_forward_n) / scale_n * 100.0);
                    }
                }
                (DriverModel::Pedal, true) => {}
            }
        }
        let torque_nm = if thesis || applied_force_n >= 0.0 {
            applied_force_n * inverse_tau_eta
        } else {
            applied_force_n * eta_over_tau
        };

        steps.push(StepRecord {
            time_s,
            reference_speed_mps,
            speed_mps,
            speed_error_mps,
            proportional: terms.proportional,
            integral: terms.integral,
            derivative: terms.derivative,
            command,
            shaft_speed_radps,
            road_load_n,
            traction_limit_n,
            braking_limit_n,
            demanded_force_n,
            applied_force_n,
            available_torque_nm,
            torque_nm,
            limit,
            torque_limit_line_nm: 0.0,
            power_limit_line_w: 0.0,
            losses: LossBreakdown::default(),
            efficiency_frac: None,
            mechanical_power_w: 0.0,
            battery_power_w: 0.0,
            battery_current_a: 0.0,
            battery_deliverable: true,
            soc_frac: 0.0,
        });

        speed_mps += (applied_force_n - road_load_n) * inverse_mass_per_kg * dt_s;
        speed_mps = speed_mps.max(0.0);
        if thesis {
            speed_mps = speed_mps.min(THESIS_MAX_SPEED_MPS);
        }
    }
    // The motor evaluation reads the dynamics but never feeds back into them: a second pass
    // keeps its long-latency square roots and divisions off the speed feedback path.
    let mut soc_frac = battery.initial_soc_frac;
    for k in 0..n {
        let dt_s = if k + 1 < n { time[k + 1] - time[k] } else { 0.0 };
        let s = &mut steps[k];
        let (w, torque_nm) = (s.shaft_speed_radps, s.torque_nm);
        let turning = if thesis { s.speed_mps > 0.0 } else { w > 0.0 || torque_nm.abs() > 0.0 };
        if turning {
            s.losses = motor.losses.breakdown(torque_nm, w);
        }
        s.mechanical_power_w = torque_nm * w;
        s.efficiency_frac = if thesis {
            thesis_efficiency_frac(s.mechanical_power_w, s.losses.total_w)
        } else {
            motor_efficiency_frac(s.mechanical_power_w, s.losses.total_w)
        };
        s.battery_power_w = s.mechanical_power_w + s.losses.total_w;
        let draw = battery_current(&battery, s.battery_power_w);
        s.battery_current_a = draw.current_a;
        s.battery_deliverable = draw.deliverable;
        s.soc_frac = soc_frac;
        soc_frac -= draw.current_a * dt_s * inverse_charge_per_as;
        (s.torque_limit_line_nm, s.power_limit_line_w) = envelope_lines.at(w);
    }
    if thesis {
        apply_thesis_limit_lines(&mut steps);
    }
    Ok(SimTrace { settings, steps })
}

/// The envelope as traction force against vehicle speed: on segment i,
/// F(v) = force_n[i] + slope[i]·(v − speed_mps[i]), zero beyond the last point.
struct ForceEnvelope {
    speed_mps: Vec<f64>,
    force_n: Vec<f64>,
    slope_n_per_mps: Vec<f64>,
}

impl ForceEnvelope {
    fn new(envelope: &MotorEnvelope, tau_per_m: f64, tau_eta: f64) -> Self {
        let speed_mps: Vec<f64> = envelope.shaft_speed_radps().iter().map(|w| w / tau_per_m).collect();
        let force_n: Vec<f64> = envelope.max_torque_nm().iter().map(|t| t * tau_eta).collect();
        let slope_n_per_mps = speed_mps
            .windows(2)
            .zip(force_n.windows(2))
            .map(|(v, f)| (f[1] - f[0]) / (v[1] - v[0]))
            .collect();
        Self { speed_mps, force_n, slope_n_per_mps }
    }

    /// Traction limit at `speed_mps` [N], searching from `segment` (the previous answer).
    #[inline]
    fn force_at(&self, speed_mps: f64, segment: &mut usize) -> f64 {
        let v = speed_mps.max(0.0);
        let Some(i) = segment_from(&self.speed_mps, v, segment) else {
            return 0.0;
        };
        self.slope_n_per_mps[i] * (v - self.speed_mps[i]) + self.force_n[i]
    }
}

/// The thesis builds its limit lines from the cycle's own maxima: T_max = max T,
/// P_max = max P_mech, constant torque up to P_max/T_max, constant power above, and both
/// zero at the top-speed sample.
fn apply_thesis_limit_lines(steps: &mut [StepRecord]) {
    let torque_max_nm = steps.iter().map(|s| s.torque_nm).fold(0.0, f64::max);
    let power_max_w = steps.iter().map(|s| s.mechanical_power_w).fold(0.0, f64::max);
    let top = steps
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.shaft_speed_radps.total_cmp(&b.1.shaft_speed_radps).then(b.0.cmp(&a.0)))
        .map_or(0, |(i, _)| i);
    let lines = LimitLines { torque_nm: torque_max_nm, power_w: power_max_w, max_speed_radps: f64::INFINITY };
    for (i, s) in steps.iter_mut().enumerate() {
        let (t, p) = if i == top { (0.0, 0.0) } else { lines.at(s.shaft_speed_radps) };
        s.torque_limit_line_nm = t;
        s.power_limit_line_w = p;
    }
}

/// Coast down from `initial_speed_mps` with no traction, by the same explicit integration
/// as [`simulate`]: returns the speed at every multiple of `dt_s` up to `duration_s` [m/s].
pub fn coast_down(vehicle: &Vehicle, initial_speed_mps: f64, dt_s: f64, duration_s: f64) -> Vec<f64> {
    let road = vehicle.road_load();
    let mass_kg = vehicle.equivalent_mass_kg();
    let steps = (duration_s / dt_s).round() as usize;
    let mut speed_mps = initial_speed_mps;
    let mut out = Vec::with_capacity(steps + 1);
    out.push(speed_mps);
    for _ in 0..steps {
        speed_mps = (speed_mps - road.force_n(speed_mps) / mass_kg * dt_s).max(0.0);
        out.push(speed_mps);
    }
    out
}
