//! The thesis's Table 5 and consumption figures, as pure functions of a trace.

use crate::trace::{Limit, SimTrace};
use crate::vehicle::Vehicle;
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

/// Summarise a trace.
pub fn summarize(trace: &SimTrace, vehicle: &Vehicle) -> Summary {
    let steps = &trace.steps;
    let mut s = Summary {
        max_speed_mps: 0.0,
        max_pid_error_mps: f64::NEG_INFINITY,
        rms_error_unlimited_mps: 0.0,
        max_efficiency_frac: 0.0,
        max_tractive_force_n: 0.0,
        max_tractive_torque_nm: 0.0,
        max_battery_power_w: 0.0,
        max_motor_power_w: 0.0,
        max_copper_loss_w: 0.0,
        max_iron_loss_w: 0.0,
        max_windage_loss_w: 0.0,
        max_total_loss_w: 0.0,
        battery_energy_j: 0.0,
        regenerated_energy_j: 0.0,
        loss_energy_j: 0.0,
        distance_m: 0.0,
        consumption_j_per_m: 0.0,
        limited_steps: 0,
        traction_limited_steps: 0,
        braking_limited_steps: 0,
        first_traction_limit_s: None,
        final_soc_frac: vehicle.battery().initial_soc_frac,
        range_m: None,
    };
    let mut squared_error = 0.0;
    let mut unlimited = 0_usize;
    // A trace holds finite numbers: a plain comparison is the maximum (one instruction,
    // where f64::max also handles NaN).
    let raise = |m: &mut f64, x: f64| {
        if x > *m {
            *m = x;
        }
    };
    for (k, (step, dt_s)) in steps.iter().zip(trace.step_durations_s()).enumerate() {
        raise(&mut s.max_speed_mps, step.speed_mps);
        raise(&mut s.max_pid_error_mps, step.speed_error_mps);
        raise(&mut s.max_efficiency_frac, step.efficiency_frac.unwrap_or(0.0));
        raise(&mut s.max_tractive_force_n, step.applied_force_n);
        raise(&mut s.max_tractive_torque_nm, step.torque_nm);
        raise(&mut s.max_battery_power_w, step.battery_power_w);
        raise(&mut s.max_motor_power_w, step.mechanical_power_w);
        raise(&mut s.max_copper_loss_w, step.losses.copper_w);
        raise(&mut s.max_iron_loss_w, step.losses.iron_w);
        raise(&mut s.max_windage_loss_w, step.losses.windage_w);
        raise(&mut s.max_total_loss_w, step.losses.total_w);
        s.battery_energy_j += step.battery_power_w * dt_s;
        s.regenerated_energy_j -= step.battery_power_w.min(0.0) * dt_s;
        s.loss_energy_j += step.losses.total_w * dt_s;
        if let Some(next) = steps.get(k + 1) {
            s.distance_m += 0.5 * (step.speed_mps + next.speed_mps) * dt_s;
        }
        match step.limit {
            Limit::None => {
                squared_error += step.speed_error_mps * step.speed_error_mps;
                unlimited += 1;
            }
            Limit::Traction => {
                s.traction_limited_steps += 1;
                s.first_traction_limit_s.get_or_insert(step.time_s);
            }
            Limit::Braking => s.braking_limited_steps += 1,
        }
    }
    // Each step records the state of charge at its start, and the last step has no
    // duration: the final state of charge is the last step's.
    if let Some(last) = steps.last() {
        s.final_soc_frac = last.soc_frac;
    }
    s.limited_steps = s.traction_limited_steps + s.braking_limited_steps;
    if unlimited > 0 {
        s.rms_error_unlimited_mps = (squared_error / unlimited as f64).sqrt();
    }
    if s.distance_m > 0.0 {
        s.consumption_j_per_m = s.battery_energy_j / s.distance_m;
        if s.consumption_j_per_m > 0.0 {
            s.range_m = Some(vehicle.battery().capacity_j() / s.consumption_j_per_m);
        }
    }
    s
}

/// Battery energy of a trace re-evaluated with another loss function `loss_w(T, ω)` [J]:
/// Σ (P_mech + P_loss)·Δt, with no loss where the machine neither turns nor carries torque.
/// The dynamics do not depend on the losses, so one trace serves any loss model.
pub fn battery_energy_with(trace: &SimTrace, loss_w: impl Fn(f64, f64) -> f64) -> f64 {
    trace
        .steps
        .iter()
        .zip(trace.step_durations_s())
        .map(|(s, dt)| {
            let turning = s.shaft_speed_radps > 0.0 || s.torque_nm.abs() > 0.0;
            let loss = if turning { loss_w(s.torque_nm, s.shaft_speed_radps) } else { 0.0 };
            (s.mechanical_power_w + loss) * dt
        })
        .sum()
}
