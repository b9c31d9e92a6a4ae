//! One sample of the simulation, as the thesis's equations read: the driver (PID on
//! e = v_ref − v), the force it asks for (pedal or force, plus the feed-forward), the
//! saturation at what the motor can give, the speed update, and the motor's state at the
//! sample. Every run, in either mode and model, goes through [`sample`].
// One sample is inlined into the simulation loop, where the run's constants stay in registers.
#![allow(clippy::inline_always)]

use crate::exact::same_bits;
use crate::limit::Limit;
use crate::losses::LossBreakdown;
use crate::pid::{Pid, PidTerms};
use crate::powertrain::{Powertrain, STANDSTILL_SPEED_MPS, TractionCursor};
use crate::settings::{Choices, THESIS_MAX_SPEED_MPS};
use crate::trace::StepRecord;

/// The time steps around one sample and what the loop makes of them alone.
#[derive(Clone, Copy)]
pub(crate) struct Step {
    /// t_k − t_{k−1} (0 for the first sample) and its inverse (0 for the first sample).
    dt_back_s: f64,
    inverse_dt_back: f64,
    /// t_{k+1} − t_k (0 for the last sample).
    dt_s: f64,
}

impl Step {
    /// The steps around sample `k` of a cycle whose times are `time`, given the steps
    /// around sample k − 1 (`previous`): where the step back is the previous sample's
    /// (bit for bit, as on a cycle of one step) its inverse is the previous sample's, not
    /// computed again.
    #[inline(always)]
    pub(crate) fn around(time: &[f64], k: usize, previous: Option<Self>) -> Self {
        let dt_s = if k + 1 < time.len() { time[k + 1] - time[k] } else { 0.0 };
        if k == 0 {
            return Self { dt_back_s: 0.0, inverse_dt_back: 0.0, dt_s };
        }
        let dt_back_s = time[k] - time[k - 1];
        match previous {
            Some(p) if same_bits(p.dt_back_s, dt_back_s) => Self { dt_s, ..p },
            _ => Self { dt_back_s, inverse_dt_back: 1.0 / dt_back_s, dt_s },
        }
    }
}

/// The state the driver and the vehicle carry from sample to sample.
pub(crate) struct DriveState {
    pub(crate) pid: Pid,
    pub(crate) cursor: TractionCursor,
    pub(crate) speed_mps: f64,
}

impl DriveState {
    /// At the start of a run: the PID at rest, the vehicle at the cycle's first speed.
    pub(crate) fn new<C: Choices>(pt: &Powertrain<C>, initial_speed_mps: f64) -> Self {
        Self { pid: Pid::new(pt.gains), cursor: TractionCursor::new(), speed_mps: initial_speed_mps }
    }
}

/// The cycle at one sample.
#[derive(Clone, Copy)]
pub(crate) struct SampleTimes {
    pub(crate) time_s: f64,
    pub(crate) reference_mps: f64,
    pub(crate) next_reference_mps: Option<f64>,
    pub(crate) step: Step,
    /// The grade's force over the step, m·g·sin θ (0 on a level road) [N].
    pub(crate) grade_force_n: f64,
}

/// What the driver did in one sample.
struct Drive {
    terms: PidTerms,
    command: f64,
    demanded_force_n: f64,
    applied_force_n: f64,
    limit: Limit,
}

/// One sample's dynamics: its record (the motor and battery state, the state of charge and
/// the limit lines filled in by the run, [`Powertrain::motor_at`]) and the next sample's
/// speed.
#[inline(always)]
pub(crate) fn sample<C: Choices>(
    pt: &Powertrain<C>,
    state: &mut DriveState,
    x: SampleTimes,
) -> (StepRecord, f64) {
    let speed_mps = state.speed_mps;
    let speed_error_mps = x.reference_mps - speed_mps;
    let shaft_speed_radps = pt.shaft_speed_radps(speed_mps);
    let traction_limit_n = pt.traction_limit_n(speed_mps, shaft_speed_radps, &mut state.cursor);
    let (_, braking_limit_n) = pt.torque_and_braking_limit(traction_limit_n);
    // The road load the car drives against: the coast-down's, plus the grade's.
    let road_load_n = pt.road_load_n(speed_mps) + x.grade_force_n;
    let inertia_force_n = pt.inertia_force_n(x.reference_mps, x.next_reference_mps, x.step.dt_s);
    let feed_forward_n = Powertrain::<C>::feed_forward_n(road_load_n, inertia_force_n);
    let at_rest = pt.at_rest(speed_mps, x.reference_mps, x.next_reference_mps);
    let forces = Forces { traction_limit_n, braking_limit_n, road_load_n, feed_forward_n };
    let (mut drive, mut update) = drive_and_update(pt, state, x, &forces, at_rest);
    let mut traction_limit_n = forces.traction_limit_n;
    if pt.choices().motor_at_step_mean && drive.limit == Limit::Traction && x.step.dt_s > 0.0 {
        (traction_limit_n, update) =
            traction_limit_over_the_step(pt, state, x, &forces, drive.demanded_force_n);
        // A rising envelope can give the demand at the mean speed after all.
        drive.applied_force_n = traction_limit_n.min(drive.demanded_force_n);
        if drive.demanded_force_n <= traction_limit_n {
            drive.limit = Limit::None;
        }
    }
    let available_torque_nm = traction_limit_n * pt.inverse_tau_eta;
    let step_mean_speed_mps =
        update.step_mean_speed_mps(speed_mps, x.step.dt_s, pt.choices().motor_at_step_mean);
    let mut torque_nm = pt.torque_nm(drive.applied_force_n);
    let motor_shaft_radps = if pt.choices().motor_at_step_mean {
        pt.shaft_speed_radps(step_mean_speed_mps)
    } else {
        shaft_speed_radps
    };
    // Regeneration's limits: the motor takes what it may of a braking torque, the friction
    // brakes the rest of the wheel force.
    let mut friction_brake_force_n = 0.0;
    if torque_nm < 0.0 && pt.regeneration.limits() {
        let motor_torque_nm =
            pt.regeneration.motor_torque_nm(torque_nm, motor_shaft_radps, step_mean_speed_mps);
        friction_brake_force_n = pt.wheel_force_n(motor_torque_nm) - drive.applied_force_n;
        torque_nm = motor_torque_nm;
    }
    let record = StepRecord {
        time_s: x.time_s,
        reference_speed_mps: x.reference_mps,
        speed_mps,
        speed_error_mps,
        step_mean_speed_mps,
        proportional: drive.terms.proportional,
        integral: drive.terms.integral,
        derivative: drive.terms.derivative,
        command: drive.command,
        feed_forward_n: forces.feed_forward_n,
        shaft_speed_radps: motor_shaft_radps,
        road_load_n,
        grade_force_n: x.grade_force_n,
        traction_limit_n,
        braking_limit_n,
        demanded_force_n: drive.demanded_force_n,
        applied_force_n: drive.applied_force_n,
        available_torque_nm,
        torque_nm,
        limit: drive.limit,
        torque_limit_line_nm: 0.0,
        power_limit_line_w: 0.0,
        losses: LossBreakdown::default(),
        efficiency_frac: None,
        mechanical_power_w: 0.0,
        battery_power_w: 0.0,
        friction_brake_force_n,
        battery_current_a: 0.0,
        battery_deliverable: true,
        soc_frac: 0.0,
    };
    (record, update.next_speed_mps)
}

/// A traction-limited step's limit at its mean speed (physics), and the step's update with
/// the force it allows (at most the demand): the force the motor gives at v̄ moves the car to v_{k+1}, whose mean with v_k is v̄. Solved by fixed-point iteration from
/// the start speed's limit; it contracts by (dF_lim/dv)·Δt/(2·m_tot), about 0.15 at 1 Hz in
/// the thesis car's constant-power region, so a few iterations reach the rounding. Without
/// it, an accelerating step's torque would exceed the envelope at its mean speed by up to
/// 8 % on the bundled cycles.
#[inline(never)]
fn traction_limit_over_the_step<C: Choices>(
    pt: &Powertrain<C>,
    state: &mut DriveState,
    x: SampleTimes,
    f: &Forces,
    demanded_force_n: f64,
) -> (f64, SpeedUpdate) {
    const MAX_ITERATIONS: usize = 30;
    let speed_mps = state.speed_mps;
    let update_with = |force_n: f64| {
        let free_speed_mps = pt.free_speed_mps(speed_mps, force_n, f.road_load_n, x.step.dt_s);
        let mut next_speed_mps = free_speed_mps.max(0.0);
        if next_speed_mps <= STANDSTILL_SPEED_MPS {
            next_speed_mps = 0.0;
        }
        SpeedUpdate { next_speed_mps, free_speed_mps }
    };
    let mut force_n = f.traction_limit_n;
    let mut update = update_with(force_n.min(demanded_force_n));
    for _ in 0..MAX_ITERATIONS {
        let mean_mps = update.step_mean_speed_mps(speed_mps, x.step.dt_s, true);
        let at_mean_n = pt.traction_limit_n(mean_mps, pt.shaft_speed_radps(mean_mps), &mut state.cursor);
        let converged = (at_mean_n - force_n).abs() <= 1e-12 * force_n.abs().max(1.0);
        force_n = at_mean_n;
        update = update_with(force_n.min(demanded_force_n));
        if converged {
            break;
        }
    }
    (force_n, update)
}

/// The speed update of one step: the next sample's speed, and the update before the stop
/// (v_k + (F − F_res)/m_tot·Δt, below 0 when the car stops inside the step).
#[derive(Clone, Copy)]
struct SpeedUpdate {
    next_speed_mps: f64,
    free_speed_mps: f64,
}

impl SpeedUpdate {
    /// The mean speed over the step, distance/Δt [m/s]. Under the constant net force of a
    /// step the speed is linear in time, so the distance is (v_k + v_free)/2·Δt; when the
    /// free update ends below 0 the car stops at t* = v_k/(v_k − v_free)·Δt and covers
    /// v_k·t*/2, so v̄ = v_k²/(2·(v_k − v_free)). Either way (F − F_res)·v̄·Δt is the step's
    /// change of kinetic energy: the books close (`exact_stop`, physics mode; a free update
    /// inside the standstill speed, which the mode rounds to a stop, changes the kinetic
    /// energy by under 1e-15 J). Otherwise (the thesis) the trapezoid of the sample speeds,
    /// (v_k + v_{k+1})/2. The last sample, with no step after it, has its own speed.
    #[inline(always)]
    fn step_mean_speed_mps(self, speed_mps: f64, dt_s: f64, exact_stop: bool) -> f64 {
        if dt_s <= 0.0 {
            speed_mps
        } else if !exact_stop {
            0.5 * (speed_mps + self.next_speed_mps)
        } else if self.free_speed_mps < 0.0 {
            speed_mps * speed_mps / (2.0 * (speed_mps - self.free_speed_mps))
        } else {
            0.5 * (speed_mps + self.free_speed_mps)
        }
    }
}

/// The forces at the sample's speed [N] (the unit is the fields' common suffix).
#[allow(clippy::struct_field_names, reason = "the suffix is the unit")]
struct Forces {
    traction_limit_n: f64,
    braking_limit_n: f64,
    road_load_n: f64,
    feed_forward_n: f64,
}

/// The driver and the vehicle in one sample, as the equations read: standstill, the PID's
/// command u = P + I + D, the pedal clamp with its back-calculation, the force saturation and
/// its anti-windup, v_{k+1} = max(0, v_k + (F − F_res)/m_tot·Δt), and the mode's speed clamp.
#[inline(always)]
fn drive_and_update<C: Choices>(
    pt: &Powertrain<C>,
    state: &mut DriveState,
    x: SampleTimes,
    f: &Forces,
    at_rest: bool,
) -> (Drive, SpeedUpdate) {
    let speed_mps = state.speed_mps;
    let speed_error_mps = x.reference_mps - speed_mps;
    let pid = &mut state.pid;
    let (terms, command, demanded_force_n) = if at_rest {
        pid.hold(speed_error_mps);
        (PidTerms { proportional: 0.0, integral: 0.0, derivative: 0.0 }, 0.0, 0.0)
    } else {
        let terms = pid.update(speed_error_mps, x.step.dt_back_s, x.step.inverse_dt_back);
        let u = terms.command();
        let command = if pt.pedal {
            let pedal = u.clamp(-100.0, 100.0);
            if !same_bits(pedal, u) {
                pid.back_calculate(&terms, pedal);
            }
            pedal
        } else {
            u
        };
        (
            terms,
            command,
            pt.demanded_force_n(command, f.traction_limit_n, f.braking_limit_n, f.feed_forward_n),
        )
    };
    let (applied_force_n, limit) = if demanded_force_n > f.traction_limit_n {
        (f.traction_limit_n, Limit::Traction)
    } else if demanded_force_n < -f.braking_limit_n {
        (-f.braking_limit_n, Limit::Braking)
    } else {
        (demanded_force_n, Limit::None)
    };
    if limit != Limit::None {
        // Anti-windup at the force limit.
        if !pt.pedal {
            pid.back_calculate(&terms, applied_force_n - f.feed_forward_n);
        } else if pt.choices().pedal_anti_windup_at_force_limit {
            let scale_n = if limit == Limit::Traction { f.traction_limit_n } else { f.braking_limit_n };
            if scale_n > 0.0 {
                pid.back_calculate(&terms, (applied_force_n - f.feed_forward_n) / scale_n * 100.0);
            }
        }
    }
    // A car at rest is held by its brakes: a grade that would roll it away does no work.
    let free_speed_mps =
        if at_rest { 0.0 } else { pt.free_speed_mps(speed_mps, applied_force_n, f.road_load_n, x.step.dt_s) };
    let mut next_speed_mps = free_speed_mps.max(0.0);
    // A speed below the standstill speed is the rounding of a stop.
    if at_rest || (pt.choices().hold_at_standstill && next_speed_mps <= STANDSTILL_SPEED_MPS) {
        next_speed_mps = 0.0;
    }
    if pt.choices().clamp_speeds {
        next_speed_mps = next_speed_mps.min(THESIS_MAX_SPEED_MPS);
    }
    (
        Drive { terms, command, demanded_force_n, applied_force_n, limit },
        SpeedUpdate { next_speed_mps, free_speed_mps },
    )
}
