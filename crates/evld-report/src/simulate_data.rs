//! What the simulate report shows, in display units: the run's series, its tables, the
//! motor's map and the energy budget (filled by the caller from the libraries' values).

use crate::field::Field;
use crate::table::Table;

/// One run's series, in display units (one entry per sample).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimSeries {
    /// Time [s].
    pub time_s: Vec<f64>,
    /// Reference speed [km/h].
    pub reference_kmh: Vec<f64>,
    /// Vehicle speed [km/h].
    pub speed_kmh: Vec<f64>,
    /// +1 traction limit, −1 braking limit, 0 none.
    pub limit_flag: Vec<i8>,
    /// Applied tractive force [N].
    pub applied_force_n: Vec<f64>,
    /// Traction limit [N].
    pub traction_limit_n: Vec<f64>,
    /// Braking limit (magnitude) [N].
    pub braking_limit_n: Vec<f64>,
    /// Shaft speed [rpm].
    pub shaft_rpm: Vec<f64>,
    /// Motor torque [N·m].
    pub torque_nm: Vec<f64>,
    /// Motor (mechanical) power [kW].
    pub motor_power_kw: Vec<f64>,
    /// Battery power [kW].
    pub battery_power_kw: Vec<f64>,
    /// Motor efficiency [%]; `None` when no power flows.
    pub efficiency_pct: Vec<Option<f64>>,
    /// Copper loss [W].
    pub copper_loss_w: Vec<f64>,
    /// Iron loss [W].
    pub iron_loss_w: Vec<f64>,
    /// Total loss [W].
    pub total_loss_w: Vec<f64>,
    /// Speed error v_ref − v [km/h].
    pub speed_error_kmh: Vec<f64>,
    /// Battery state of charge [%].
    pub soc_pct: Vec<f64>,
    /// Battery energy drawn since the start [Wh].
    pub battery_energy_wh: Vec<f64>,
}

/// Everything the simulate report shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimulateReport {
    /// Page title.
    pub title: String,
    /// The answer the page opens with: consumption, range, efficiency, the trace verdict.
    pub verdict: crate::Verdict,
    /// Inputs and settings.
    pub header: Table,
    /// The summary (beside the thesis's Table 5 where it applies).
    pub summary: Table,
    /// The trace-miss figures: did the run drive the cycle?
    pub trace: Table,
    /// The series.
    pub series: SimSeries,
    /// Torque limit line (speed [rpm], torque [N·m]).
    pub torque_limit: Vec<(f64, f64)>,
    /// Power limit line (speed [rpm], power [kW]).
    pub power_limit: Vec<(f64, f64)>,
    /// The motor's envelope (speed [rpm], max torque [N·m]).
    pub envelope: Vec<(f64, f64)>,
    /// The motor's efficiency [%] over the torque–speed plane (both quadrants, beyond the
    /// envelope too: drawing masks it), for the operating-point map; empty: no map.
    pub efficiency_field: Field,
    /// Where the cycle's energy went.
    pub energy: EnergyBudget,
    /// The losses come split into terms (copper, iron, windage); else the total only.
    pub losses_split: bool,
    /// The quadrant whose losses mirror the other's (`generating` for a motoring-only fit),
    /// labelled on the operating-point maps.
    pub mirrored_quadrant: Option<String>,
}

/// A run's energies over the cycle [Wh], as the library's breakdown gives them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyBudget {
    /// Wheel work while driving [Wh].
    pub wheel_traction_wh: f64,
    /// Wheel work while braking (a magnitude) [Wh].
    pub wheel_braking_wh: f64,
    /// Net mechanical work at the motor shaft [Wh].
    pub shaft_work_wh: f64,
    /// Shaft work while motoring [Wh].
    pub motoring_shaft_wh: f64,
    /// Shaft work while generating (a magnitude) [Wh].
    pub generating_shaft_wh: f64,
    /// The transmission's loss, both directions [Wh].
    pub transmission_loss_wh: f64,
    /// The motor's loss while motoring [Wh].
    pub motoring_loss_wh: f64,
    /// The motor's loss while generating [Wh].
    pub generating_loss_wh: f64,
    /// The motor's loss with no mechanical power (standing, coasting) [Wh].
    pub idle_loss_wh: f64,
    /// Base loss [Wh].
    pub base_loss_wh: f64,
    /// Copper loss [Wh].
    pub copper_loss_wh: f64,
    /// Iron loss [Wh].
    pub iron_loss_wh: f64,
    /// Windage loss [Wh].
    pub windage_loss_wh: f64,
    /// Loss not split into terms [Wh].
    pub other_loss_wh: f64,
    /// Drawn from the battery [Wh].
    pub battery_drawn_wh: f64,
    /// Returned to the battery (a magnitude) [Wh].
    pub battery_regenerated_wh: f64,
}

/// A figure's title naming the run: `Power — EV Model 1 on WLTC class 3b, s3m3_standin.xlsx`.
pub(crate) fn titled(title: &str, r: &SimulateReport) -> String {
    if r.title.is_empty() { title.to_owned() } else { format!("{title} — {}", r.title) }
}
