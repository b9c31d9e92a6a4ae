//! The thesis's Table 5 and consumption figures, as pure functions of a trace.

use crate::powertrain::MotorState;
use crate::trace::{Limit, SimTrace};
use crate::vehicle::BatteryParams;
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

/// The summary of a run, accumulated sample by sample (by the simulation loop, and by the
/// tests that recount a trace's records).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SummaryBuilder {
    s: Summary,
    squared_error: f64,
    unlimited: usize,
    capacity_j: f64,
}

/// What the summary reads of one sample.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SampleFacts {
    pub(crate) time_s: f64,
    pub(crate) speed_mps: f64,
    /// The next sample's speed, `None` for the last sample.
    pub(crate) next_speed_mps: Option<f64>,
    pub(crate) dt_s: f64,
    pub(crate) speed_error_mps: f64,
    pub(crate) applied_force_n: f64,
    pub(crate) torque_nm: f64,
    pub(crate) limit: Limit,
    pub(crate) soc_frac: f64,
}

impl SummaryBuilder {
    pub(crate) fn new(battery: &BatteryParams) -> Self {
        Self {
            s: Summary {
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
                final_soc_frac: battery.initial_soc_frac,
                range_m: None,
            },
            squared_error: 0.0,
            unlimited: 0,
            capacity_j: battery.capacity_j(),
        }
    }

    /// Add one sample.
    #[inline]
    pub(crate) fn add(&mut self, f: &SampleFacts, motor: &MotorState) {
        // A trace holds finite numbers: a plain comparison is the maximum (one instruction,
        // where f64::max also handles NaN).
        let raise = |m: &mut f64, x: f64| {
            if x > *m {
                *m = x;
            }
        };
        let s = &mut self.s;
        let dt_s = f.dt_s;
        raise(&mut s.max_speed_mps, f.speed_mps);
        raise(&mut s.max_pid_error_mps, f.speed_error_mps);
        raise(&mut s.max_efficiency_frac, motor.efficiency_frac.unwrap_or(0.0));
        raise(&mut s.max_tractive_force_n, f.applied_force_n);
        raise(&mut s.max_tractive_torque_nm, f.torque_nm);
        raise(&mut s.max_battery_power_w, motor.battery_power_w);
        raise(&mut s.max_motor_power_w, motor.mechanical_power_w);
        raise(&mut s.max_copper_loss_w, motor.losses.copper_w);
        raise(&mut s.max_iron_loss_w, motor.losses.iron_w);
        raise(&mut s.max_windage_loss_w, motor.losses.windage_w);
        raise(&mut s.max_total_loss_w, motor.losses.total_w);
        s.battery_energy_j += motor.battery_power_w * dt_s;
        s.regenerated_energy_j -= motor.battery_power_w.min(0.0) * dt_s;
        s.loss_energy_j += motor.losses.total_w * dt_s;
        if let Some(next) = f.next_speed_mps {
            s.distance_m += 0.5 * (f.speed_mps + next) * dt_s;
        }
        match f.limit {
            Limit::None => {
                self.squared_error += f.speed_error_mps * f.speed_error_mps;
                self.unlimited += 1;
            }
            Limit::Traction => {
                s.traction_limited_steps += 1;
                s.first_traction_limit_s.get_or_insert(f.time_s);
            }
            Limit::Braking => s.braking_limited_steps += 1,
        }
        // Each sample records the state of charge at its start, and the last sample has no
        // duration: the final state of charge is the last sample's.
        s.final_soc_frac = f.soc_frac;
    }

    /// The limit counts, the count of unlimited samples and the first traction limit, read
    /// off the flags, and the unlimited samples' squared error (the lane pass's parts of
    /// [`Self::add`]).
    pub(crate) fn set_limits(&mut self, time: &[f64], flags: &[u8], squared_error: f64) {
        let s = &mut self.s;
        s.traction_limited_steps = flags.iter().filter(|&&f| Limit::from_bits(f) == Limit::Traction).count();
        s.braking_limited_steps = flags.iter().filter(|&&f| Limit::from_bits(f) == Limit::Braking).count();
        s.first_traction_limit_s = flags
            .iter()
            .position(|&f| Limit::from_bits(f) == Limit::Traction)
            .and_then(|k| time.get(k).copied());
        self.squared_error = squared_error;
        // Every sample is unlimited, traction-limited or braking-limited.
        self.unlimited = flags.len() - s.traction_limited_steps - s.braking_limited_steps;
    }

    /// The maxima (in [`Summary`] field order, max_speed_mps … max_total_loss_w), the
    /// energies and distance (battery, regenerated, loss, distance) and the final state of
    /// charge, reduced by the lane pass.
    pub(crate) fn set_from_lanes(&mut self, maxima: [f64; 11], sums: [f64; 4], final_soc_frac: Option<f64>) {
        let s = &mut self.s;
        [
            s.max_speed_mps,
            s.max_pid_error_mps,
            s.max_efficiency_frac,
            s.max_tractive_force_n,
            s.max_tractive_torque_nm,
            s.max_battery_power_w,
            s.max_motor_power_w,
            s.max_copper_loss_w,
            s.max_iron_loss_w,
            s.max_windage_loss_w,
            s.max_total_loss_w,
        ] = maxima;
        [s.battery_energy_j, s.regenerated_energy_j, s.loss_energy_j, s.distance_m] = sums;
        if let Some(soc) = final_soc_frac {
            s.final_soc_frac = soc;
        }
    }

    /// The summary of the samples added.
    pub(crate) fn finish(self) -> Summary {
        let mut s = self.s;
        s.limited_steps = s.traction_limited_steps + s.braking_limited_steps;
        if self.unlimited > 0 {
            s.rms_error_unlimited_mps = (self.squared_error / self.unlimited as f64).sqrt();
        }
        if s.distance_m > 0.0 {
            s.consumption_j_per_m = s.battery_energy_j / s.distance_m;
            if s.consumption_j_per_m > 0.0 {
                s.range_m = Some(self.capacity_j / s.consumption_j_per_m);
            }
        }
        s
    }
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
