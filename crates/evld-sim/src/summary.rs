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
    for (k, (step, dt_s)) in steps.iter().zip(trace.step_durations_s()).enumerate() {
        s.max_speed_mps = s.max_speed_mps.max(step.speed_mps);
        s.max_pid_error_mps = s.max_pid_error_mps.max(step.speed_error_mps);
        s.max_efficiency_frac = s.max_efficiency_frac.max(step.efficiency_frac.unwrap_or(0.0));
        s.max_tractive_force_n = s.max_tractive_force_n.max(step.applied_force_n);
        s.max_tractive_torque_nm = s.max_tractive_torque_nm.max(step.torque_nm);
        s.max_battery_power_w = s.max_battery_power_w.max(step.battery_power_w);
        s.max_motor_power_w = s.max_motor_power_w.max(step.mechanical_power_w);
        s.max_copper_loss_w = s.max_copper_loss_w.max(step.losses.copper_w);
        s.max_iron_loss_w = s.max_iron_loss_w.max(step.losses.iron_w);
        s.max_windage_loss_w = s.max_windage_loss_w.max(step.losses.windage_w);
        s.max_total_loss_w = s.max_total_loss_w.max(step.losses.total_w);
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
        s.final_soc_frac =
            step.soc_frac - step.battery_current_a * dt_s / (vehicle.battery().capacity_ah * 3600.0);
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
