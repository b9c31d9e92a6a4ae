//! The thesis's Table 5 and consumption figures, as a pure function of a trace.

use crate::energy_breakdown::EnergyBreakdown;
use crate::limit::Limit;
use crate::losses::has_losses;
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
    /// Distance driven, Σ v̄·Δt with each step's mean speed [m].
    pub distance_m: f64,
    /// Net battery energy at the terminals per distance [J/m]: "consumption" in evld's
    /// outputs, the motor's P_mech + P_loss plus the accessory load.
    pub consumption_j_per_m: f64,
    /// Net energy drawn from the cells, the terminal energy plus the battery's internal
    /// loss Σ R·I²·Δt [J].
    pub cells_energy_j: f64,
    /// The energy at the wall that recharges the cells' net draw, through the charger
    /// (E_cells / η_charger) [J].
    pub ac_energy_j: f64,
    /// AC energy per distance [J/m] (0 without distance).
    pub ac_consumption_j_per_m: f64,
    /// The accessory load's energy [J].
    pub accessory_energy_j: f64,
    /// Braking work the friction brakes took beyond regeneration's limits [J].
    pub friction_brake_energy_j: f64,
    /// The battery's internal loss [J].
    pub battery_internal_loss_j: f64,
    /// The work against the grade, m·g·Δh over the distance driven (0 on a level road,
    /// negative for a net descent) [J].
    pub grade_energy_j: f64,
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
    /// Range on the usable window of the pack (the whole pack by default) at this cycle's
    /// energy drawn from the cells per distance [m]; `None` when the cycle charges it.
    pub range_m: Option<f64>,
}

impl Summary {
    /// The maxima and totals of a run's records.
    ///
    /// Maxima start at 0 (the PID error's at −∞); the energies are the run's
    /// [`EnergyBreakdown`] (rectangle-rule sums Σ x_k·(t_{k+1} − t_k) in sample order), the
    /// distance Σ v̄_k·(t_{k+1} − t_k) with each step's mean speed; the RMS error is over the
    /// samples without a limit flag (0 when there are none).
    pub fn of(trace: &SimTrace) -> Self {
        let r = trace.records();
        let energy = EnergyBreakdown::of(trace);
        let mut m = Maxima::default();
        let distance_m = trace.integral(|x| x.step_mean_speed_mps);
        let (mut squared_error, mut unlimited) = (0.0, 0_usize);
        let (mut traction_limited_steps, mut braking_limited_steps) = (0, 0);
        for x in r {
            m.raise(x);
            match x.limit {
                Limit::None => {
                    squared_error += x.speed_error_mps * x.speed_error_mps;
                    unlimited += 1;
                }
                Limit::Traction => traction_limited_steps += 1,
                Limit::Braking => braking_limited_steps += 1,
            }
        }
        // Energies per distance are 0 for a cycle that goes nowhere.
        let per_m = |e: f64| if distance_m > 0.0 { e / distance_m } else { 0.0 };
        let battery_energy_j = energy.battery_net_j();
        let consumption_j_per_m = per_m(battery_energy_j);
        let equipment = trace.equipment();
        let usable_j = trace.battery().capacity_j() * equipment.usable_soc.width_frac();
        let cells_energy_j = energy.cells_net_j();
        let ac_energy_j = cells_energy_j / equipment.charger_efficiency_frac;
        let cells_j_per_m = per_m(cells_energy_j);
        Self {
            max_speed_mps: m.speed_mps,
            max_pid_error_mps: if r.is_empty() { f64::NEG_INFINITY } else { m.pid_error_mps },
            rms_error_unlimited_mps: if unlimited > 0 {
                (squared_error / unlimited as f64).sqrt()
            } else {
                0.0
            },
            max_efficiency_frac: m.efficiency_frac,
            max_tractive_force_n: m.tractive_force_n,
            max_tractive_torque_nm: m.tractive_torque_nm,
            max_battery_power_w: m.battery_power_w,
            max_motor_power_w: m.motor_power_w,
            max_copper_loss_w: m.copper_loss_w,
            max_iron_loss_w: m.iron_loss_w,
            max_windage_loss_w: m.windage_loss_w,
            max_total_loss_w: m.total_loss_w,
            battery_energy_j,
            regenerated_energy_j: energy.battery_regenerated_j,
            loss_energy_j: energy.loss_j(),
            distance_m,
            consumption_j_per_m,
            cells_energy_j,
            ac_energy_j,
            ac_consumption_j_per_m: per_m(ac_energy_j),
            accessory_energy_j: energy.accessory_j,
            friction_brake_energy_j: energy.friction_brake_j,
            battery_internal_loss_j: energy.battery_internal_loss_j,
            grade_energy_j: energy.grade_j,
            limited_steps: traction_limited_steps + braking_limited_steps,
            traction_limited_steps,
            braking_limited_steps,
            first_traction_limit_s: r.iter().find(|x| x.limit == Limit::Traction).map(|x| x.time_s),
            // Each sample records the state of charge at its start, and the last sample has
            // no duration: the final state of charge is the last sample's.
            final_soc_frac: r.last().map_or(trace.battery().initial_soc_frac, |x| x.soc_frac),
            range_m: (cells_j_per_m > 0.0).then(|| usable_j / cells_j_per_m),
        }
    }
}

/// The running maxima of a run's records (each from 0; the PID error's from the first
/// record's).
#[derive(Default)]
#[allow(clippy::struct_field_names, reason = "the suffix is the unit")]
struct Maxima {
    speed_mps: f64,
    pid_error_mps: f64,
    efficiency_frac: f64,
    tractive_force_n: f64,
    tractive_torque_nm: f64,
    battery_power_w: f64,
    motor_power_w: f64,
    copper_loss_w: f64,
    iron_loss_w: f64,
    windage_loss_w: f64,
    total_loss_w: f64,
    seen: bool,
}

impl Maxima {
    fn raise(&mut self, x: &StepRecord) {
        let up = |m: &mut f64, v: f64| *m = m.max(v);
        up(&mut self.speed_mps, x.speed_mps);
        if self.seen {
            up(&mut self.pid_error_mps, x.speed_error_mps);
        } else {
            self.pid_error_mps = x.speed_error_mps;
            self.seen = true;
        }
        up(&mut self.efficiency_frac, x.efficiency_frac.unwrap_or(0.0));
        up(&mut self.tractive_force_n, x.applied_force_n);
        up(&mut self.tractive_torque_nm, x.torque_nm);
        up(&mut self.battery_power_w, x.battery_power_w);
        up(&mut self.motor_power_w, x.mechanical_power_w);
        up(&mut self.copper_loss_w, x.losses.copper_w);
        up(&mut self.iron_loss_w, x.losses.iron_w);
        up(&mut self.windage_loss_w, x.losses.windage_w);
        up(&mut self.total_loss_w, x.losses.total_w);
    }
}

/// Battery energy of a trace re-evaluated with another loss function `loss_w(T, ω)` [J]:
/// Σ (P_mech + P_loss + P_acc)·Δt, with no loss where the machine neither turns nor carries torque.
/// The dynamics do not depend on the losses, so one trace serves any loss model.
pub fn battery_energy_with(trace: &SimTrace, loss_w: impl Fn(f64, f64) -> f64) -> f64 {
    let accessory_w = trace.equipment().accessory_power_w;
    trace.integral(|s| {
        let turning = has_losses(s.shaft_speed_radps, s.torque_nm);
        let loss = if turning { loss_w(s.torque_nm, s.shaft_speed_radps) } else { 0.0 };
        s.mechanical_power_w + loss + accessory_w
    })
}
