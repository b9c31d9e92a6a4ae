//! The thesis's Table 5 and consumption figures, as a pure function of a trace.

use crate::exact::is_nonzero;
use crate::limit::Limit;
use crate::trace::SimTrace;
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
    /// Distance driven, Σ v̄·Δt with each step's mean speed [m].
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
    /// Σ x_k·(t_{k+1} − t_k), the distance Σ v̄_k·(t_{k+1} − t_k) with each step's mean speed; the RMS error is over the
    /// samples without a limit flag (0 when there are none). Every maximum and sum runs over
    /// four interleaved lanes (sample k in lane k mod 4, lanes combined as
    /// (l_0 + l_1) + (l_2 + l_3)): the order the simulation's results were first recorded
    /// in, kept so that they stay the same numbers to the bit.
    pub fn of(trace: &SimTrace) -> Self {
        let r = trace.records();
        let n = r.len();
        let mut max_speed = Lanes::new(0.0);
        let mut max_error = Lanes::new(f64::NEG_INFINITY);
        let mut max_efficiency = Lanes::new(0.0);
        let mut max_force = Lanes::new(0.0);
        let mut max_torque = Lanes::new(0.0);
        let mut max_battery_power = Lanes::new(0.0);
        let mut max_motor_power = Lanes::new(0.0);
        let mut max_copper = Lanes::new(0.0);
        let mut max_iron = Lanes::new(0.0);
        let mut max_windage = Lanes::new(0.0);
        let mut max_loss = Lanes::new(0.0);
        let mut battery_energy = Lanes::new(0.0);
        let mut negative_battery_energy = Lanes::new(0.0);
        let mut loss_energy = Lanes::new(0.0);
        let mut distance = Lanes::new(0.0);
        let mut squared_error = Lanes::new(0.0);
        let (mut traction_limited_steps, mut braking_limited_steps) = (0, 0);
        for (k, x) in r.iter().enumerate() {
            let lane = k % LANES;
            max_speed.raise(lane, x.speed_mps);
            max_error.raise(lane, x.speed_error_mps);
            max_efficiency.raise(lane, x.efficiency_frac.unwrap_or(0.0));
            max_force.raise(lane, x.applied_force_n);
            max_torque.raise(lane, x.torque_nm);
            max_battery_power.raise(lane, x.battery_power_w);
            max_motor_power.raise(lane, x.mechanical_power_w);
            max_copper.raise(lane, x.losses.copper_w);
            max_iron.raise(lane, x.losses.iron_w);
            max_windage.raise(lane, x.losses.windage_w);
            max_loss.raise(lane, x.losses.total_w);
            let dt_s = match r.get(k + 1) {
                Some(next) => next.time_s - x.time_s,
                None => 0.0,
            };
            battery_energy.add(lane, x.battery_power_w * dt_s);
            negative_battery_energy.add(lane, x.battery_power_w.min(0.0) * dt_s);
            loss_energy.add(lane, x.losses.total_w * dt_s);
            distance.add(lane, x.step_mean_speed_mps * dt_s);
            match x.limit {
                Limit::None => squared_error.add(lane, x.speed_error_mps * x.speed_error_mps),
                Limit::Traction => traction_limited_steps += 1,
                Limit::Braking => braking_limited_steps += 1,
            }
        }
        let limited_steps = traction_limited_steps + braking_limited_steps;
        let unlimited = n - limited_steps;
        let distance_m = distance.sum();
        let battery_energy_j = battery_energy.sum();
        let consumption_j_per_m = if distance_m > 0.0 { battery_energy_j / distance_m } else { 0.0 };
        let capacity_j = trace.battery().capacity_j();
        Self {
            max_speed_mps: max_speed.max(),
            max_pid_error_mps: max_error.max(),
            rms_error_unlimited_mps: if unlimited > 0 {
                (squared_error.sum() / unlimited as f64).sqrt()
            } else {
                0.0
            },
            max_efficiency_frac: max_efficiency.max(),
            max_tractive_force_n: max_force.max(),
            max_tractive_torque_nm: max_torque.max(),
            max_battery_power_w: max_battery_power.max(),
            max_motor_power_w: max_motor_power.max(),
            max_copper_loss_w: max_copper.max(),
            max_iron_loss_w: max_iron.max(),
            max_windage_loss_w: max_windage.max(),
            max_total_loss_w: max_loss.max(),
            battery_energy_j,
            regenerated_energy_j: -negative_battery_energy.sum(),
            loss_energy_j: loss_energy.sum(),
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

/// One maximum or sum over [`LANES`] interleaved lanes (sample k in lane k mod 4).
struct Lanes {
    start: f64,
    lanes: [f64; LANES],
}

impl Lanes {
    fn new(start: f64) -> Self {
        Self { start, lanes: [start; LANES] }
    }

    /// A trace holds finite numbers: a plain comparison is the maximum.
    #[inline]
    fn raise(&mut self, lane: usize, x: f64) {
        if x > self.lanes[lane] {
            self.lanes[lane] = x;
        }
    }

    #[inline]
    fn add(&mut self, lane: usize, x: f64) {
        self.lanes[lane] += x;
    }

    /// The lanes' maximum, from the start value.
    fn max(&self) -> f64 {
        self.lanes.iter().fold(self.start, |m, &x| if x > m { x } else { m })
    }

    /// The lanes' sum, as (l_0 + l_1) + (l_2 + l_3).
    fn sum(&self) -> f64 {
        let l = &self.lanes;
        (l[0] + l[1]) + (l[2] + l[3])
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
            let turning = s.shaft_speed_radps > 0.0 || is_nonzero(s.torque_nm);
            let loss = if turning { loss_w(s.torque_nm, s.shaft_speed_radps) } else { 0.0 };
            (s.mechanical_power_w + loss) * dt
        })
        .sum()
}
