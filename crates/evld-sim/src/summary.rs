//! The thesis's Table 5 and consumption figures, as a pure function of a trace.

use crate::limit::Limit;
use crate::trace::{SimTrace, StepRecord};
use serde::Serialize;

/// Maxima and totals of one run (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Highest vehicle speed [m/s].
    pub max_speed_mps: f64,
    /// Largest signed tracking error max(v_ref − v) [m/s] (the thesis's max(err)).
    pub max_pid_error_mps: f64,
    /// RMS tracking error over the samples without a limit flag [m/s].
    pub rms_error_unlimited_mps: f64,
    /// Highest motor efficiency [fraction].
    pub max_efficiency_frac: f64,
    /// Highest tractive force [N].
    pub max_tractive_force_n: f64,
    /// Highest motor torque [N·m].
    pub max_tractive_torque_nm: f64,
    /// Highest battery power [W].
    pub max_battery_power_w: f64,
    /// Highest mechanical motor power [W].
    pub max_motor_power_w: f64,
    /// Highest copper loss [W].
    pub max_copper_loss_w: f64,
    /// Highest iron loss [W].
    pub max_iron_loss_w: f64,
    /// Highest windage loss [W].
    pub max_windage_loss_w: f64,
    /// Highest total loss [W].
    pub max_total_loss_w: f64,
    /// Net battery energy Σ P_batt·dt [J].
    pub battery_energy_j: f64,
    /// Energy returned to the battery Σ min(P_batt, 0)·dt, as a positive number [J].
    pub regenerated_energy_j: f64,
    /// Motor loss energy Σ P_loss·dt [J].
    pub loss_energy_j: f64,
    /// Distance driven, trapezoid rule [m].
    pub distance_m: f64,
    /// Net battery energy per distance [J/m].
    pub consumption_j_per_m: f64,
    /// Samples with a limit flag.
    pub limited_steps: usize,
    /// Samples at the traction limit.
    pub traction_limited_steps: usize,
    /// Samples at the braking limit.
    pub braking_limited_steps: usize,
    /// Time of the first traction-limited sample [s], if any.
    pub first_traction_limit_s: Option<f64>,
    /// State of charge after the last sample [fraction].
    pub final_soc_frac: f64,
    /// Range on a full battery at this consumption [m]; `None` when the cycle charges it.
    pub range_m: Option<f64>,
}

impl Summary {
    /// The maxima and totals of a run's records.
    ///
    /// Maxima start at 0 (the PID error's at −∞); energies are rectangle-rule sums
    /// Σ x_k·(t_{k+1} − t_k), the distance the trapezoid rule; the RMS error is over the
    /// samples without a limit flag (0 when there are none). Every maximum and sum runs over
    /// four interleaved lanes (sample k in lane k mod 4, lanes combined as
    /// (l_0 + l_1) + (l_2 + l_3)): the order the simulation's results were first recorded
    /// in, kept so that they stay the same numbers to the bit.
    pub fn of(trace: &SimTrace) -> Self {
        let r = trace.records();
        let n = r.len();
        let dt_s = |k: usize| if k + 1 < n { r[k + 1].time_s - r[k].time_s } else { 0.0 };
        let max = |start: f64, f: fn(&StepRecord) -> f64| lane_max(r, start, |_, x| f(x));
        let energy = |f: fn(&StepRecord) -> f64| lane_sum(r, |k, x| f(x) * dt_s(k));
        let traction_limited_steps = r.iter().filter(|x| x.limit == Limit::Traction).count();
        let braking_limited_steps = r.iter().filter(|x| x.limit == Limit::Braking).count();
        let limited_steps = traction_limited_steps + braking_limited_steps;
        let unlimited = n - limited_steps;
        let squared_error =
            lane_sum(
                r,
                |_, x| {
                    if x.limit == Limit::None { x.speed_error_mps * x.speed_error_mps } else { 0.0 }
                },
            );
        let distance_m =
            lane_sum(
                r,
                |k, x| if k + 1 < n { 0.5 * (x.speed_mps + r[k + 1].speed_mps) * dt_s(k) } else { 0.0 },
            );
        let battery_energy_j = energy(|x| x.battery_power_w);
        let consumption_j_per_m = if distance_m > 0.0 { battery_energy_j / distance_m } else { 0.0 };
        let capacity_j = trace.battery().capacity_j();
        Self {
            max_speed_mps: max(0.0, |x| x.speed_mps),
            max_pid_error_mps: max(f64::NEG_INFINITY, |x| x.speed_error_mps),
            rms_error_unlimited_mps: if unlimited > 0 {
                (squared_error / unlimited as f64).sqrt()
            } else {
                0.0
            },
            max_efficiency_frac: max(0.0, |x| x.efficiency_frac.unwrap_or(0.0)),
            max_tractive_force_n: max(0.0, |x| x.applied_force_n),
            max_tractive_torque_nm: max(0.0, |x| x.torque_nm),
            max_battery_power_w: max(0.0, |x| x.battery_power_w),
            max_motor_power_w: max(0.0, |x| x.mechanical_power_w),
            max_copper_loss_w: max(0.0, |x| x.losses.copper_w),
            max_iron_loss_w: max(0.0, |x| x.losses.iron_w),
            max_windage_loss_w: max(0.0, |x| x.losses.windage_w),
            max_total_loss_w: max(0.0, |x| x.losses.total_w),
            battery_energy_j,
            regenerated_energy_j: -energy(|x| x.battery_power_w.min(0.0)),
            loss_energy_j: energy(|x| x.losses.total_w),
            distance_m,
            consumption_j_per_m,
            limited_steps,
            traction_limited_steps,
            braking_limited_steps,
            first_traction_limit_s: r.iter().find(|x| x.limit == Limit::Traction).map(|x| x.time_s),
            // Each sample records the state of charge at its start, and the last sample has
            // no duration: the final state of charge is the last sample's.
            final_soc_frac: r.last().map_or(trace.battery().initial_soc_frac, |x| x.soc_frac),
            range_m: (consumption_j_per_m > 0.0).then(|| capacity_j / consumption_j_per_m),
        }
    }
}

/// Lanes of the interleaved reductions.
const LANES: usize = 4;

/// max over the samples of `f(k, record)`, from `start`, over [`LANES`] interleaved lanes. A
/// trace holds finite numbers: a plain comparison is the maximum.
fn lane_max(records: &[StepRecord], start: f64, f: impl Fn(usize, &StepRecord) -> f64) -> f64 {
    let mut lanes = [start; LANES];
    for (k, record) in records.iter().enumerate() {
        let (x, m) = (f(k, record), &mut lanes[k % LANES]);
        if x > *m {
            *m = x;
        }
    }
    lanes.iter().fold(start, |m, &x| if x > m { x } else { m })
}

/// Σ over the samples of `f(k, record)`, over [`LANES`] interleaved lanes.
fn lane_sum(records: &[StepRecord], f: impl Fn(usize, &StepRecord) -> f64) -> f64 {
    let mut lanes = [0.0; LANES];
    for (k, record) in records.iter().enumerate() {
        lanes[k % LANES] += f(k, record);
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// Battery energy of a trace re-evaluated with another loss function `loss_w(T, ω)` [J]:
/// Σ (P_mech + P_loss)·Δt, with no loss where the machine neither turns nor carries torque.
/// The dynamics do not depend on the losses, so one trace serves any loss model.
pub fn battery_energy_with(trace: &SimTrace, loss_w: impl Fn(f64, f64) -> f64) -> f64 {
    trace
        .steps()
        .zip(trace.step_durations_s())
        .map(|(s, dt)| {
            let turning = s.shaft_speed_radps > 0.0 || s.torque_nm.abs() > 0.0;
            let loss = if turning { loss_w(s.torque_nm, s.shaft_speed_radps) } else { 0.0 };
            (s.mechanical_power_w + loss) * dt
        })
        .sum()
}
