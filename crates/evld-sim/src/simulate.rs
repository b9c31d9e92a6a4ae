//! The thesis's EV Model 1 (pedal) and EV Model 2 (force), and the motor evaluation after them.

// One sample's step is inlined into the loops it is peeled into.
#![allow(clippy::inline_always)]

use crate::cycle::DriveCycle;
use crate::envelope::{LimitLines, MotorEnvelope};
use crate::error::SimError;
use crate::evaluation::motor_and_battery;
use crate::losses::LossModel;
use crate::pid::{Pid, PidTerms, StepGain};
use crate::powertrain::{Choices, Powertrain, STANDSTILL_SPEED_MPS, TractionCursor};
use crate::trace::{AT_REST, Limit, SimTrace, TraceColumns};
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
/// the transmission; v_{k+1} = max(0, v_k + (F − F_res(v_k))/m_tot·(t_{k+1} − t_k)), a
/// speed at or below [`crate::STANDSTILL_SPEED_MPS`] counting as 0 in physics mode (in the
/// usual physics sample the same update is evaluated re-associated: equal up to rounding).
/// Then the loss model, efficiency, battery power and state of charge at every sample, and
/// the run's summary ([`SimTrace::summary`]).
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
        (Mode::Physics, DriverModel::Pedal) => {
            simulate_as::<false, true, false>(vehicle, motor, cycle, *settings)
        }
        (Mode::Physics, DriverModel::Force) => {
            simulate_as::<false, false, false>(vehicle, motor, cycle, *settings)
        }
        (Mode::Thesis, DriverModel::Pedal) => {
            simulate_as::<true, true, false>(vehicle, motor, cycle, *settings)
        }
        (Mode::Thesis, DriverModel::Force) => {
            simulate_as::<true, false, false>(vehicle, motor, cycle, *settings)
        }
    }
}

/// The driver-and-vehicle pass of [`simulate`] alone (no motor, battery or summary), for
/// the benchmark that splits a run's time between the two passes. Returns the last
/// sample's speed [m/s]. Not part of the supported API.
#[doc(hidden)]
pub fn simulate_dynamics_only(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: &SimSettings,
) -> f64 {
    let pt = Powertrain::new(vehicle, motor, *settings);
    let mut columns = TraceColumns::zeroed(cycle.len());
    match (settings.mode, settings.driver) {
        (Mode::Physics, DriverModel::Pedal) => dynamics::<false, true, false>(&pt, cycle, &mut columns),
        (Mode::Physics, DriverModel::Force) => dynamics::<false, false, false>(&pt, cycle, &mut columns),
        (Mode::Thesis, DriverModel::Pedal) => dynamics::<true, true, false>(&pt, cycle, &mut columns),
        (Mode::Thesis, DriverModel::Force) => dynamics::<true, false, false>(&pt, cycle, &mut columns),
    }
    columns.speed_mps.last().copied().unwrap_or(0.0)
}

/// [`simulate`] for one mode (`THESIS`) and model (`PEDAL`: Model 1); `EXACT` sends every
/// sample through the exact step (for the tests that compare the two paths).
fn simulate_as<const THESIS: bool, const PEDAL: bool, const EXACT: bool>(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: SimSettings,
) -> Result<SimTrace, SimError> {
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
    let mut pt = Powertrain::new(vehicle, motor, settings);
    let time = cycle.time_s();
    let reference = cycle.speed_mps();
    let n = cycle.len();
    let mut columns = TraceColumns::zeroed(n);
    dynamics::<THESIS, PEDAL, EXACT>(&pt, cycle, &mut columns);
    let summary = motor_and_battery(&pt, time, reference, &mut columns);
    let top_speed_sample = if THESIS {
        // The thesis builds its limit lines from the cycle's own maxima: T_max = max T,
        // P_max = max P_mech, constant torque up to P_max/T_max, constant power above, and
        // both zero at the top-speed sample (the first, if several).
        pt.lines = LimitLines {
            torque_nm: summary.max_tractive_torque_nm,
            power_w: summary.max_motor_power_w,
            max_speed_radps: f64::INFINITY,
        };
        let mut top = (f64::NEG_INFINITY, 0);
        for (k, &v) in columns.speed_mps.iter().enumerate() {
            let w = pt.shaft_speed_radps(pt.choices(), v);
            if w > top.0 {
                top = (w, k);
            }
        }
        Some(top.1)
    } else {
        None
    };
    Ok(SimTrace::new(settings, pt, cycle.shared_samples(), columns, top_speed_sample, summary))
}

/// The driver and the vehicle: speed, command, integral term, applied force and flags of
/// every sample.
fn dynamics<const THESIS: bool, const PEDAL: bool, const EXACT: bool>(
    pt: &Powertrain,
    cycle: &DriveCycle,
    columns: &mut TraceColumns,
) {
    // Compiled for the CPU's instruction set by pulp's runtime dispatch: three-operand
    // encodings and blends make the loop shorter; no fused multiply-add is used, so the
    // arithmetic (and every result) is the same on every CPU.
    pulp::Arch::new().dispatch(DynamicsPass::<THESIS, PEDAL, EXACT> { pt, cycle, columns });
}

/// [`dynamics`] as a pulp dispatch target.
struct DynamicsPass<'a, const THESIS: bool, const PEDAL: bool, const EXACT: bool> {
    pt: &'a Powertrain,
    cycle: &'a DriveCycle,
    columns: &'a mut TraceColumns,
}

impl<const THESIS: bool, const PEDAL: bool, const EXACT: bool> pulp::WithSimd
    for DynamicsPass<'_, THESIS, PEDAL, EXACT>
{
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Self { pt, cycle, columns } = self;
        let (time, reference) = (cycle.time_s(), cycle.speed_mps());
        // A fixed step (every bundled cycle) makes the step, its inverse, the PID's
        // per-step gain and the speed update's gain constants of the loop; the same
        // numbers as computed from the times, so the same results. The printed thesis's
        // loop takes the exact step at every sample and is not specialised.
        let uniform = cycle
            .uniform_step_s()
            .filter(|_| !THESIS)
            .map(|step_s| UniformSteps(Step::new(pt, step_s, 1.0 / step_s, step_s)));
        match (pt.choices().inertia, uniform) {
            (true, Some(steps)) => {
                dynamics_as::<THESIS, PEDAL, true, EXACT, _>(pt, steps, time, reference, columns);
            }
            (false, Some(steps)) => {
                dynamics_as::<THESIS, PEDAL, false, EXACT, _>(pt, steps, time, reference, columns);
            }
            (true, None) => {
                dynamics_as::<THESIS, PEDAL, true, EXACT, _>(pt, StepsOf(pt), time, reference, columns);
            }
            (false, None) => {
                dynamics_as::<THESIS, PEDAL, false, EXACT, _>(pt, StepsOf(pt), time, reference, columns);
            }
        }
    }
}

/// The time steps around one sample and what the loop makes of them alone.
#[derive(Clone, Copy)]
struct Step {
    /// t_k − t_{k−1} (0 for the first sample) and its inverse (0 for the first sample).
    dt_back_s: f64,
    inverse_dt_back: f64,
    /// t_{k+1} − t_k (0 for the last sample).
    dt_s: f64,
    /// The PID's c = Kp + Ki·dt + Kd/dt and Kd/dt over the step back.
    pid: StepGain,
    /// Δt/m_tot: the speed change per newton over the step ahead [m/s/N].
    speed_gain: f64,
    /// 0.01·Δt/m_tot: the same per percent of pedal per newton of full force.
    pedal_gain: f64,
}

impl Step {
    #[inline(always)]
    fn new(pt: &Powertrain, dt_back_s: f64, inverse_dt_back: f64, dt_s: f64) -> Self {
        let speed_gain = pt.inverse_mass_per_kg * dt_s;
        Self {
            dt_back_s,
            inverse_dt_back,
            dt_s,
            pid: pt.gains.step_gain(dt_back_s, inverse_dt_back),
            speed_gain,
            pedal_gain: 0.01 * speed_gain,
        }
    }
}

/// The steps around an inner sample (0 < k < n − 1) of a run.
trait InnerSteps: Copy {
    /// The step around sample `k` of the cycle whose times are `time`.
    fn around(self, time: &[f64], k: usize) -> Step;
}

/// The steps as the differences of the cycle's times.
#[derive(Clone, Copy)]
struct StepsOf<'a>(&'a Powertrain);

impl InnerSteps for StepsOf<'_> {
    #[inline(always)]
    fn around(self, time: &[f64], k: usize) -> Step {
        let dt_back_s = time[k] - time[k - 1];
        Step::new(self.0, dt_back_s, 1.0 / dt_back_s, time[k + 1] - time[k])
    }
}

/// The steps of a cycle whose every step is the same number ([`DriveCycle::uniform_step_s`]):
/// one [`Step`] for every inner sample, the same numbers as [`StepsOf`] computes.
#[derive(Clone, Copy)]
struct UniformSteps(Step);

impl InnerSteps for UniformSteps {
    #[inline(always)]
    fn around(self, _time: &[f64], _k: usize) -> Step {
        self.0
    }
}

/// The columns the dynamics fill, cut to the run's length `n`, so that an index below `n`
/// needs no bounds check in the loop.
struct ColumnsOf<'a> {
    speed_mps: &'a mut [f64],
    command: &'a mut [f64],
    integral: &'a mut [f64],
    applied_force_n: &'a mut [f64],
    flags: &'a mut [u8],
}

impl<'a> ColumnsOf<'a> {
    fn new(columns: &'a mut TraceColumns, n: usize) -> Self {
        let cut = |x: &'a mut [f64]| {
            let len = x.len().min(n);
            &mut x[..len]
        };
        let flags_len = columns.flags.len().min(n);
        Self {
            speed_mps: cut(&mut columns.speed_mps),
            command: cut(&mut columns.command),
            integral: cut(&mut columns.integral),
            applied_force_n: cut(&mut columns.applied_force_n),
            flags: &mut columns.flags[..flags_len],
        }
    }
}

/// The state the driver and the vehicle carry from sample to sample.
struct DriveState {
    pid: Pid,
    cursor: TractionCursor,
    speed_mps: f64,
}

/// The cycle around one sample.
#[derive(Clone, Copy)]
struct SampleTimes {
    reference_mps: f64,
    next_reference_mps: Option<f64>,
    step: Step,
}

/// [`dynamics`] with the feed-forward known at compile time. The first and last samples
/// are peeled off, so that the loop over the others tests nothing about its position.
#[inline(always)]
fn dynamics_as<
    const THESIS: bool,
    const PEDAL: bool,
    const INERTIA: bool,
    const EXACT: bool,
    S: InnerSteps,
>(
    pt: &Powertrain,
    steps: S,
    time: &[f64],
    reference: &[f64],
    columns: &mut TraceColumns,
) {
    let n = time.len().min(reference.len()).min(columns.speed_mps.len());
    if n < 2 {
        return;
    }
    let columns = &mut ColumnsOf::new(columns, n);
    let mut state =
        DriveState { pid: Pid::new(pt.gains), cursor: TractionCursor::new(), speed_mps: reference[0] };
    let first = SampleTimes {
        reference_mps: reference[0],
        next_reference_mps: Some(reference[1]),
        step: Step::new(pt, 0.0, 0.0, time[1] - time[0]),
    };
    drive_sample::<THESIS, PEDAL, INERTIA, EXACT>(pt, &mut state, first, columns, 0);
    for k in 1..n - 1 {
        let times = SampleTimes {
            reference_mps: reference[k],
            next_reference_mps: Some(reference[k + 1]),
            step: steps.around(time, k),
        };
        drive_sample::<THESIS, PEDAL, INERTIA, EXACT>(pt, &mut state, times, columns, k);
    }
    let dt_back_s = time[n - 1] - time[n - 2];
    let last = SampleTimes {
        reference_mps: reference[n - 1],
        next_reference_mps: None,
        step: Step::new(pt, dt_back_s, 1.0 / dt_back_s, 0.0),
    };
    drive_sample::<THESIS, PEDAL, INERTIA, EXACT>(pt, &mut state, last, columns, n - 1);
}

/// One sample of the driver and the vehicle, written to `columns` at `k`.
#[inline(always)]
fn drive_sample<const THESIS: bool, const PEDAL: bool, const INERTIA: bool, const EXACT: bool>(
    pt: &Powertrain,
    state: &mut DriveState,
    x: SampleTimes,
    columns: &mut ColumnsOf<'_>,
    k: usize,
) {
    let c = Choices { thesis: THESIS, pedal: PEDAL, inertia: INERTIA };
    let speed_mps = state.speed_mps;
    let speed_error_mps = x.reference_mps - speed_mps;
    let shaft_speed_radps = pt.shaft_speed_radps(c, speed_mps);
    let traction_limit_n = pt.traction_limit_n(c, speed_mps, shaft_speed_radps, &mut state.cursor);
    let (_, braking_limit_n) = pt.torque_and_braking_limit(traction_limit_n);
    let road_load_n = pt.road_load_n(speed_mps);
    let inertia_force_n = pt.inertia_force_n(c, x.reference_mps, x.next_reference_mps, x.step.dt_s);
    let feed_forward_n = Powertrain::feed_forward_n(road_load_n, inertia_force_n);
    let at_rest = Powertrain::at_rest(c, speed_mps, x.reference_mps, x.next_reference_mps);

    // The usual sample: the pedal inside ±100 %, the force inside the motor's reach and the
    // vehicle moving on. Then v_{k+1} = v_k + (F − F_res)/m_tot·Δt with F − F_res =
    // (u/100)·F_scale + F_inertia (Model 1) or u + F_inertia (Model 2), re-associated so that
    // the speed feedback path is the PID's multiply and subtract, one multiply, a select and
    // an add, instead of about twelve operations; everything else goes through the exact step.
    let fast = if THESIS || EXACT || at_rest {
        None
    } else {
        let u = state.pid.command_at(x.reference_mps, speed_mps, x.step.pid);
        let step_gain = x.step.speed_gain;
        let (demanded_force_n, du) = if PEDAL {
            // The pedal's speed change per percent, from the cursor's envelope line with
            // 0.01·Δt/m_tot folded into its coefficients: v → line → u·gain, without the
            // traction limit's own multiplies on the path. The sign of u picks traction or
            // braking.
            let pedal_gain = x.step.pedal_gain;
            let traction_gain = state.cursor.scaled_line(speed_mps, pedal_gain);
            let braking_gain = state.cursor.scaled_line(speed_mps, pedal_gain * pt.braking_per_traction);
            let du = u * if u >= 0.0 { traction_gain } else { braking_gain };
            let scale_n = if u >= 0.0 { traction_limit_n } else { braking_limit_n };
            (Powertrain::pedal_force_n(u, scale_n, feed_forward_n), du)
        } else {
            (u + feed_forward_n, u * step_gain)
        };
        let next_speed_mps = match inertia_force_n {
            Some(f) if INERTIA => (speed_mps + f * step_gain) + du,
            _ => speed_mps + du,
        };
        let pedal_inside = !PEDAL || (-100.0..=100.0).contains(&u);
        let force_inside = demanded_force_n <= traction_limit_n && demanded_force_n >= -braking_limit_n;
        (pedal_inside && force_inside && next_speed_mps > STANDSTILL_SPEED_MPS).then_some((
            u,
            demanded_force_n,
            next_speed_mps,
        ))
    };
    let (step, next_speed_mps) = match fast {
        // Standing still (physics): the exact step's answer, without its arithmetic.
        None if !THESIS && !EXACT && at_rest => {
            state.pid.hold(speed_error_mps);
            (ExactStep { command: 0.0, integral: 0.0, applied_force_n: 0.0, limit: Limit::None }, 0.0)
        }
        Some((u, applied_force_n, next_speed_mps)) => {
            let terms = state.pid.update(speed_error_mps, x.step.dt_back_s, x.step.inverse_dt_back);
            (
                ExactStep { command: u, integral: terms.integral, applied_force_n, limit: Limit::None },
                next_speed_mps,
            )
        }
        None => exact_step::<THESIS, PEDAL>(
            pt,
            &mut state.pid,
            ExactInputs {
                speed_mps,
                speed_error_mps,
                step: x.step,
                traction_limit_n,
                braking_limit_n,
                road_load_n,
                feed_forward_n,
                at_rest,
            },
        ),
    };
    if let (Some(v), Some(c), Some(i), Some(a), Some(f)) = (
        columns.speed_mps.get_mut(k),
        columns.command.get_mut(k),
        columns.integral.get_mut(k),
        columns.applied_force_n.get_mut(k),
        columns.flags.get_mut(k),
    ) {
        // (Slices of the run's length: the bounds checks fold away in the loop.)
        *v = speed_mps;
        *c = step.command;
        *i = step.integral;
        *a = step.applied_force_n;
        *f = step.limit.bits() | if at_rest { AT_REST } else { 0 };
    }
    state.speed_mps = next_speed_mps;
}

/// What the exact step reads of a sample.
#[derive(Clone, Copy)]
struct ExactInputs {
    speed_mps: f64,
    speed_error_mps: f64,
    step: Step,
    traction_limit_n: f64,
    braking_limit_n: f64,
    road_load_n: f64,
    feed_forward_n: f64,
    at_rest: bool,
}

/// The driver's part of one sample.
struct ExactStep {
    command: f64,
    /// The integral term before any back-calculation.
    integral: f64,
    applied_force_n: f64,
    limit: Limit,
}

/// One sample as the equations read, step for step: standstill, the pedal clamp with its
/// back-calculation, the force saturation and its anti-windup, v_{k+1} = max(0, v_k +
/// (F − F_res)/m_tot·Δt), and the thesis's speed clamp. Every thesis-mode sample and every
/// unusual physics-mode sample goes here. Inlined: a call would take the controller's
/// address and keep its state in memory for every sample (measured 3 µs slower a run).
#[inline(always)]
fn exact_step<const THESIS: bool, const PEDAL: bool>(
    pt: &Powertrain,
    pid: &mut Pid,
    x: ExactInputs,
) -> (ExactStep, f64) {
    let (terms, command, demanded_force_n) = if x.at_rest {
        pid.hold(x.speed_error_mps);
        (PidTerms { proportional: 0.0, integral: 0.0, derivative: 0.0 }, 0.0, 0.0)
    } else {
        let u = pid.command_with(x.speed_error_mps, x.step.pid);
        let terms = pid.update(x.speed_error_mps, x.step.dt_back_s, x.step.inverse_dt_back);
        let command = if PEDAL {
            let pedal = u.clamp(-100.0, 100.0);
            if pedal.total_cmp(&u).is_ne() {
                pid.back_calculate(&terms, pedal);
            }
            pedal
        } else {
            u
        };
        (
            terms,
            command,
            Powertrain::demanded_force_n(
                Choices { thesis: THESIS, pedal: PEDAL, inertia: false },
                command,
                x.traction_limit_n,
                x.braking_limit_n,
                x.feed_forward_n,
            ),
        )
    };
    let (applied_force_n, limit) = if demanded_force_n > x.traction_limit_n {
        (x.traction_limit_n, Limit::Traction)
    } else if demanded_force_n < -x.braking_limit_n {
        (-x.braking_limit_n, Limit::Braking)
    } else {
        (demanded_force_n, Limit::None)
    };
    if limit != Limit::None {
        // Anti-windup at the force limit. The thesis does it for Model 2 only.
        if !PEDAL {
            pid.back_calculate(&terms, applied_force_n - x.feed_forward_n);
        } else if !THESIS {
            let scale_n = if limit == Limit::Traction { x.traction_limit_n } else { x.braking_limit_n };
            if scale_n > 0.0 {
                pid.back_calculate(&terms, (applied_force_n - x.feed_forward_n) / scale_n * 100.0);
            }
        }
    }
    let mut next_speed_mps =
        (x.speed_mps + (applied_force_n - x.road_load_n) * pt.inverse_mass_per_kg * x.step.dt_s).max(0.0);
    // Physics: a speed below the standstill speed is the rounding of a stop.
    if x.at_rest || (!THESIS && next_speed_mps <= STANDSTILL_SPEED_MPS) {
        next_speed_mps = 0.0;
    }
    if THESIS {
        next_speed_mps = next_speed_mps.min(THESIS_MAX_SPEED_MPS);
    }
    (ExactStep { command, integral: terms.integral, applied_force_n, limit }, next_speed_mps)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::thesis_city_car;

    fn rows(text: &str) -> Vec<(f64, f64)> {
        text.lines()
            .skip(1)
            .filter_map(|l| {
                let (a, b) = l.split_once(',')?;
                Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
            })
            .collect()
    }

    /// The stand-in motor, the thesis car and four bundled cycles.
    fn fixtures() -> (Motor, Vehicle, Vec<DriveCycle>) {
        let (w, t): (Vec<f64>, Vec<f64>) =
            rows(include_str!("../../../data/motors/s3m3_standin_envelope.csv"))
                .into_iter()
                .map(|(n, t)| (n * std::f64::consts::PI / 30.0, t))
                .unzip();
        let motor = Motor { envelope: MotorEnvelope::new(w, t).unwrap(), losses: LossModel::THESIS };
        let vehicle = Vehicle::new(thesis_city_car()).unwrap();
        let cycles = [
            include_str!("../../../data/cycles/wltc_class3b.csv"),
            include_str!("../../../data/cycles/udds.csv"),
            include_str!("../../../data/cycles/us06.csv"),
            include_str!("../../../data/cycles/nedc.csv"),
        ]
        .into_iter()
        .map(|text| {
            let (t, v): (Vec<f64>, Vec<f64>) = rows(text).into_iter().map(|(t, v)| (t, v / 3.6)).unzip();
            DriveCycle::new("c", t, v).unwrap()
        })
        .collect();
        (motor, vehicle, cycles)
    }

    /// The columns of the physics loop for one model and feed-forward, with the steps
    /// given as the cycle's fixed step or read from its times, as bits.
    fn loop_columns<const PEDAL: bool, const INERTIA: bool>(
        pt: &Powertrain,
        cycle: &DriveCycle,
        fixed_step: bool,
    ) -> (Vec<Vec<u64>>, Vec<u8>) {
        let mut columns = TraceColumns::zeroed(cycle.len());
        let (time, reference) = (cycle.time_s(), cycle.speed_mps());
        match cycle.uniform_step_s().filter(|_| fixed_step) {
            Some(step_s) => {
                let steps = UniformSteps(Step::new(pt, step_s, 1.0 / step_s, step_s));
                dynamics_as::<false, PEDAL, INERTIA, false, _>(pt, steps, time, reference, &mut columns);
            }
            None => {
                dynamics_as::<false, PEDAL, INERTIA, false, _>(
                    pt,
                    StepsOf(pt),
                    time,
                    reference,
                    &mut columns,
                );
            }
        }
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let c = &columns;
        (
            vec![bits(&c.speed_mps), bits(&c.command), bits(&c.integral), bits(&c.applied_force_n)],
            columns.flags,
        )
    }

    /// The loop specialised for a fixed step against the loop that reads every step from
    /// the times: the same columns, bit for bit, on every fixed-step bundled cycle, both
    /// models, both feed-forwards.
    #[test]
    fn the_fixed_step_loop_is_the_general_loop_bit_for_bit() {
        let (motor, vehicle, cycles) = fixtures();
        for cycle in &cycles {
            assert_eq!(cycle.uniform_step_s(), Some(1.0), "the bundled cycles are sampled at 1 Hz");
            for feed_forward in [FeedForward::RoadLoad, FeedForward::RoadLoadAndInertia] {
                for driver in [DriverModel::Pedal, DriverModel::Force] {
                    let settings = SimSettings { driver, mode: Mode::Physics, feed_forward };
                    let pt = Powertrain::new(&vehicle, &motor, settings);
                    let run = match (driver, feed_forward) {
                        (DriverModel::Pedal, FeedForward::RoadLoad) => loop_columns::<true, false>,
                        (DriverModel::Pedal, FeedForward::RoadLoadAndInertia) => loop_columns::<true, true>,
                        (DriverModel::Force, FeedForward::RoadLoad) => loop_columns::<false, false>,
                        (DriverModel::Force, FeedForward::RoadLoadAndInertia) => loop_columns::<false, true>,
                    };
                    assert!(run(&pt, cycle, true) == run(&pt, cycle, false), "{settings:?}");
                }
            }
        }
    }

    /// The re-associated speed update of the usual sample against the exact step on every
    /// sample: the same trajectory to rounding, on every bundled cycle, both models, both
    /// feed-forwards.
    #[test]
    fn the_usual_sample_path_follows_the_exact_step() {
        let (motor, vehicle, cycles) = fixtures();
        for cycle in &cycles {
            for feed_forward in [FeedForward::RoadLoad, FeedForward::RoadLoadAndInertia] {
                for pedal in [true, false] {
                    let driver = if pedal { DriverModel::Pedal } else { DriverModel::Force };
                    let settings = SimSettings { driver, mode: Mode::Physics, feed_forward };
                    let (usual, exact) = if pedal {
                        (
                            simulate_as::<false, true, false>(&vehicle, &motor, cycle, settings).unwrap(),
                            simulate_as::<false, true, true>(&vehicle, &motor, cycle, settings).unwrap(),
                        )
                    } else {
                        (
                            simulate_as::<false, false, false>(&vehicle, &motor, cycle, settings).unwrap(),
                            simulate_as::<false, false, true>(&vehicle, &motor, cycle, settings).unwrap(),
                        )
                    };
                    let context = format!("{driver:?} {feed_forward:?}");
                    let limits = |t: &SimTrace| t.limits().collect::<Vec<_>>();
                    assert_eq!(limits(&usual), limits(&exact), "{context}");
                    for (a, b) in usual.speed_mps().iter().zip(exact.speed_mps()) {
                        assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{context}: {a} vs {b}");
                    }
                    let (a, b) = (usual.summary().battery_energy_j, exact.summary().battery_energy_j);
                    assert!((a - b).abs() <= 1e-9 * a.abs(), "{context}: {a} vs {b}");
                }
            }
        }
    }
}
