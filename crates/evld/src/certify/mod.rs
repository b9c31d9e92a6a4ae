//! `evld certify`: EPA's procedure for battery-electric cars (SAE J1634), approximated as one
//! charge-depleting run of each cycle: the energy drawn from the cells over the cycle's
//! distance, through the charger to the wall (AC), for UDDS (city) and HWFET (highway);
//! MPGe at 33.705 kWh per gallon; the label values by EPA's 0.7 two-cycle adjustment; the
//! combined value 55 % city, 45 % highway (by energy per distance); the range from the usable
//! energy at the adjusted combined consumption. The driver follows the trace with the
//! road-load and inertial feed-forward (the procedure's ±2 mph tolerance is checked).
//!
//! [`fleet`] runs EPA's whole test car list; [`calibration`] fits the unknowns shared by every
//! car of a list.

pub mod calibration;
pub mod car;
pub mod fleet;
pub mod generic;
pub mod list;
pub mod report;
pub mod shared_fit;
pub mod text;

use crate::error::{Context, Result};
use evld_io::EpaCycle;
use evld_io::units::{M_PER_MILE, MPS_PER_MPH};
use evld_sim::{
    DriveCycle, DriverModel, EnergyBreakdown, FeedForward, Mode, Motor, SimSettings, SimTrace, Summary,
    TraceCheck, TraceTolerances, Vehicle, simulate,
};
use serde::Serialize;

/// Watt-hours of AC energy per gallon of gasoline equivalent (SAE J1634, EPA).
pub const WH_PER_GALLON_EQUIVALENT: f64 = 33_705.0;

/// EPA's two-cycle adjustment of battery-electric results to label values.
pub const LABEL_ADJUSTMENT: f64 = 0.7;

/// The city share of the combined value (by energy per distance).
pub const CITY_SHARE: f64 = 0.55;

/// The procedure's trace tolerance: ±2 mph [m/s].
pub const TRACE_TOLERANCE_MPS: f64 = 2.0 * MPS_PER_MPH;

/// The driver the procedure runs: EV Model 2 with the road-load and inertial feed-forward,
/// evld's physics (a certification driver reads the trace ahead).
pub fn procedure_settings() -> SimSettings {
    SimSettings {
        driver: DriverModel::Force,
        mode: Mode::Physics,
        feed_forward: FeedForward::RoadLoadAndInertia,
    }
}

/// The two cycles of the procedure, from evld's bundled data.
///
/// # Errors
/// Never for the bundled cycles (a test reads them).
pub fn procedure_cycles() -> Result<[(EpaCycle, DriveCycle); 2]> {
    // Compiled in (evld_io::source), so that `certify` runs wherever the program is.
    let read = |name: &str| {
        evld_io::read_cycle(&crate::bundled::bundled(name)).context(format!("reading the cycle {name}"))
    };
    Ok([
        (EpaCycle::Udds, read("bundled:cycles/udds.csv")?),
        (EpaCycle::Highway, read("bundled:cycles/hwfet.csv")?),
    ])
}

/// One cycle of the procedure for one car.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleFigures {
    /// Distance driven [m].
    pub distance_m: f64,
    /// Duration [s].
    pub duration_s: f64,
    /// Net energy drawn from the cells [J].
    pub cells_j: f64,
    /// The AC energy at the wall that recharges it [J].
    pub ac_j: f64,
    /// The road load's work over the cycle, Σ F_res·v̄·Δt [J]: the least energy any car
    /// with this road load needs (perfect drive, perfect regeneration).
    pub road_load_j: f64,
    /// The motor's shaft work, net [J].
    pub shaft_j: f64,
    /// The motor's loss [J].
    pub motor_loss_j: f64,
    /// Largest |v_ref − v| [m/s].
    pub max_speed_error_mps: f64,
    /// Time off the trace by more than ±2 mph [s].
    pub time_off_trace_s: f64,
}

impl CycleFigures {
    /// The figures of a run.
    pub fn of(trace: &SimTrace) -> Self {
        let summary = Summary::of(trace);
        let energy = EnergyBreakdown::of(trace);
        let tolerances = TraceTolerances { speed_mps: TRACE_TOLERANCE_MPS, ..TraceTolerances::default() };
        let check = TraceCheck::of(trace, tolerances);
        Self {
            distance_m: summary.distance_m,
            duration_s: trace.integral(|_| 1.0),
            cells_j: summary.cells_energy_j,
            ac_j: summary.ac_energy_j,
            road_load_j: energy.road_load_j,
            shaft_j: energy.shaft_work_j,
            motor_loss_j: energy.loss_j(),
            max_speed_error_mps: check.max_speed_error_mps,
            time_off_trace_s: check.time_off_trace_s,
        }
    }

    /// AC energy per distance [Wh/km].
    pub fn ac_wh_per_km(&self) -> f64 {
        evld_sim::units::j_per_m_to_wh_per_km(self.ac_j / self.distance_m)
    }

    /// DC energy (from the cells) per distance [Wh/km].
    pub fn dc_wh_per_km(&self) -> f64 {
        evld_sim::units::j_per_m_to_wh_per_km(self.cells_j / self.distance_m)
    }
}

/// MPGe of an AC energy per distance [Wh/km].
pub fn mpge_of(ac_wh_per_km: f64) -> f64 {
    WH_PER_GALLON_EQUIVALENT / (ac_wh_per_km * M_PER_MILE / 1000.0)
}

/// AC energy per distance [Wh/km] of an MPGe figure.
pub fn wh_per_km_of_mpge(mpge: f64) -> f64 {
    WH_PER_GALLON_EQUIVALENT / (mpge * M_PER_MILE / 1000.0)
}

/// The procedure's results for one car.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certification {
    /// The city cycle (UDDS).
    pub udds: CycleFigures,
    /// The highway cycle (HWFET).
    pub hwy: CycleFigures,
    /// The charger efficiency the AC figures went through [fraction].
    pub charger_efficiency_frac: f64,
    /// The usable energy of the pack [J].
    pub usable_energy_j: f64,
}

impl Certification {
    /// Label (adjusted) AC energy per distance of one cycle [Wh/km]: unadjusted / 0.7.
    pub fn label_wh_per_km(figures: &CycleFigures) -> f64 {
        figures.ac_wh_per_km() / LABEL_ADJUSTMENT
    }

    /// The combined label AC energy per distance, 55 % city and 45 % highway [Wh/km].
    pub fn combined_label_wh_per_km(&self) -> f64 {
        CITY_SHARE * Self::label_wh_per_km(&self.udds) + (1.0 - CITY_SHARE) * Self::label_wh_per_km(&self.hwy)
    }

    /// Range on the usable energy at the combined adjusted DC consumption [km].
    pub fn range_km(&self) -> f64 {
        let dc = CITY_SHARE * self.udds.dc_wh_per_km() + (1.0 - CITY_SHARE) * self.hwy.dc_wh_per_km();
        evld_sim::units::j_to_wh(self.usable_energy_j) / (dc / LABEL_ADJUSTMENT)
    }
}

/// Run the procedure on `vehicle` with `motor`: both cycles with [`procedure_settings`].
///
/// # Errors
/// When a bundled cycle cannot be read or a run fails (the motor cannot reach a cycle's
/// speed, a road load negative within a cycle's speeds).
pub fn certify(vehicle: &Vehicle, motor: &Motor) -> Result<Certification> {
    let [(_, udds), (_, hwy)] = procedure_cycles()?;
    certify_on(vehicle, motor, &udds, &hwy)
}

/// [`certify`] on cycles already read.
///
/// # Errors
/// As [`certify`].
pub fn certify_on(
    vehicle: &Vehicle,
    motor: &Motor,
    udds: &DriveCycle,
    hwy: &DriveCycle,
) -> Result<Certification> {
    let settings = procedure_settings();
    let run = |cycle: &DriveCycle| -> Result<CycleFigures> {
        let trace = simulate(vehicle, motor, cycle, &settings)
            .map_err(crate::Error::from)
            .context(format!("the procedure's {} run", cycle.name()))?;
        Ok(CycleFigures::of(&trace))
    };
    let equipment = vehicle.equipment();
    Ok(Certification {
        udds: run(udds)?,
        hwy: run(hwy)?,
        charger_efficiency_frac: equipment.charger_efficiency_frac,
        usable_energy_j: vehicle.battery().capacity_j() * equipment.usable_soc.width_frac(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mpge_and_energy_per_distance_invert() {
        // 33.705 kWh per gallon, 1.609344 km per mile: 100 MPGe is 209.43 Wh/km.
        assert!((wh_per_km_of_mpge(100.0) - 33_705.0 / 160.9344).abs() < 1e-9);
        assert!((mpge_of(wh_per_km_of_mpge(123.4)) - 123.4).abs() < 1e-9);
    }
}
