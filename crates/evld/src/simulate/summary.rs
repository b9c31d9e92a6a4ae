//! The run's summary in output units: the console table beside the thesis's Table 5, and
//! summary.json.

use super::inputs::SimInputs;
use evld_io::units::{frac_to_pct, j_to_wh, mps_to_kmh};
use evld_sim::{DriverModel, FeedForward, GainSource, Mode, Summary, TraceCheck, TraceMiss};
use serde::Serialize;
use std::collections::BTreeMap;

/// The thesis's Table 5 figures that evld can be compared with, by summary key.
pub fn thesis_table_5(driver: DriverModel) -> &'static [(&'static str, f64)] {
    match driver {
        DriverModel::Pedal => &[
            ("max_vehicle_speed_kmh", 117.1),
            ("max_pid_error_mps", 3.96),
            ("max_tractive_force_n", 2448.9),
            ("max_tractive_torque_nm", 80.874),
            ("max_battery_power_w", 30_700.0),
            ("max_motor_power_w", 28_000.0),
            ("max_copper_loss_w", 2289.2),
            ("max_iron_loss_w", 1508.6),
            ("max_total_loss_w", 2984.0),
        ],
        DriverModel::Force => &[("max_total_loss_w", 2864.7)],
    }
}

/// The summary in output units, keyed as summary.json.
pub fn summary_rows(s: &Summary) -> Vec<(&'static str, &'static str, f64)> {
    let u = super::figures::SummaryUnits::of(s);
    vec![
        ("max_vehicle_speed_kmh", "max vehicle speed [km/h]", mps_to_kmh(s.max_speed_mps)),
        ("max_pid_error_mps", "max PID error v_ref − v [m/s]", s.max_pid_error_mps),
        ("rms_error_unlimited_mps", "RMS error, unlimited steps [m/s]", s.rms_error_unlimited_mps),
        ("max_efficiency_pct", "max motor efficiency [%]", frac_to_pct(s.max_efficiency_frac)),
        ("max_tractive_force_n", "max tractive force [N]", s.max_tractive_force_n),
        ("max_tractive_torque_nm", "max tractive torque [N·m]", s.max_tractive_torque_nm),
        ("max_battery_power_w", "max battery power [W]", s.max_battery_power_w),
        ("max_motor_power_w", "max motor power [W]", s.max_motor_power_w),
        ("max_copper_loss_w", "max copper loss [W]", s.max_copper_loss_w),
        ("max_iron_loss_w", "max iron loss [W]", s.max_iron_loss_w),
        ("max_windage_loss_w", "max windage loss [W]", s.max_windage_loss_w),
        ("max_total_loss_w", "max total loss [W]", s.max_total_loss_w),
        ("battery_energy_wh", "battery energy [Wh]", u.battery_energy_wh),
        ("regenerated_energy_wh", "regenerated energy [Wh]", u.regenerated_energy_wh),
        ("distance_km", "distance [km]", u.distance_km),
        ("consumption_wh_per_km", "consumption [Wh/km]", u.consumption_wh_per_km),
        ("final_soc_pct", "final state of charge [%]", u.final_soc_pct),
    ]
}

/// A summary figure for people: 1, 3 or 4 decimals by its size.
pub fn format_value(v: f64) -> String {
    let a = v.abs();
    if a >= 1000.0 {
        format!("{v:.1}")
    } else if a >= 10.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}

/// The summary rows with the thesis's value where Table 5 gives one.
pub fn summary_with_thesis(
    s: &Summary,
    driver: DriverModel,
) -> Vec<(&'static str, &'static str, f64, Option<f64>)> {
    let reference = thesis_table_5(driver);
    summary_rows(s)
        .into_iter()
        .map(|(key, label, value)| {
            (key, label, value, reference.iter().find(|(k, _)| *k == key).map(|(_, v)| *v))
        })
        .collect()
}

/// The columns of the summary table: with the thesis's Table 5 where it applies.
pub fn summary_columns(thesis_setup: bool) -> &'static [&'static str] {
    if thesis_setup { &["quantity", "evld", "thesis Table 5", "difference"] } else { &["quantity", "evld"] }
}

/// The summary keys of the loss terms a split loss model has.
const TERM_KEYS: [&str; 3] = ["max_copper_loss_w", "max_iron_loss_w", "max_windage_loss_w"];

/// What the table and summary.json say of losses not split into terms.
const NOT_SPLIT: &str = "total only: not split into base, copper, iron and windage (a map's own losses, or a free-signed family's)";

/// The summary, one row a quantity, beside the thesis's Table 5 where the run is the
/// thesis's setup, and the limited steps: the console's table and the report's. Without
/// `split` losses (a map's, or a free-signed family's total) there are no copper, iron and
/// windage rows, one "loss terms" row saying why: those losses are not known apart. A run
/// that did not `moved` the car has no consumption.
pub fn table_5_rows(
    s: &Summary,
    driver: DriverModel,
    thesis_setup: bool,
    split: bool,
    moved: bool,
) -> Vec<Vec<String>> {
    let mut rows: Vec<Vec<String>> = summary_with_thesis(s, driver)
        .into_iter()
        .filter_map(|(key, label, value, thesis)| {
            // Losses not split into terms (a map's, a free-signed family's) have no copper,
            // iron or windage row: one row says why.
            if !split && TERM_KEYS.contains(&key) {
                return (key == TERM_KEYS[0]).then(|| {
                    let mut row = vec!["loss terms".to_owned(), NOT_SPLIT.to_owned()];
                    if thesis_setup {
                        row.extend([String::new(), String::new()]);
                    }
                    row
                });
            }
            // A state of charge below 0 % is not a result: the battery ran empty (the
            // warning says when).
            let shown = if key == "final_soc_pct" && value < 0.0 {
                "empty (below 0 %)".to_owned()
            } else if key == "consumption_wh_per_km" && !moved {
                "— (the car did not move)".to_owned()
            } else {
                format_value(value)
            };
            let mut row = vec![label.to_owned(), shown];
            if thesis_setup {
                row.push(thesis.map(format_value).unwrap_or_default());
                row.push(thesis.map(|r| format!("{:+.2} %", (value - r) / r * 100.0)).unwrap_or_default());
            }
            Some(row)
        })
        .collect();
    let mut limited = vec![
        "limited steps (traction/braking)".into(),
        format!("{}/{}", s.traction_limited_steps, s.braking_limited_steps),
    ];
    if thesis_setup {
        limited.extend([String::new(), String::new()]);
    }
    rows.push(limited);
    rows
}

/// summary.json: the summary in output units (the console table's keys), the limit counts,
/// and the run's settings.
#[derive(Debug, Serialize)]
pub struct SummaryJson<'a> {
    evld_version: &'static str,
    #[serde(flatten)]
    figures: BTreeMap<&'static str, f64>,
    limited_steps: usize,
    traction_limited_steps: usize,
    braking_limited_steps: usize,
    first_traction_limit_s: Option<f64>,
    range_km: Option<f64>,
    /// Where the battery's energy went, and the cells' and the wall's figures.
    energy: EnergyJson,
    settings: RunSettings<'a>,
    /// `--efficiency-from map`: the battery energy with the map's own losses [Wh].
    #[serde(skip_serializing_if = "Option::is_none")]
    battery_energy_map_wh: Option<f64>,
    /// Did the run drive the cycle?
    trace_check: TraceCheckJson,
    /// The driver's gains.
    driver: DriverJson,
    /// Whether the run is the thesis's setup (its Table 5 applies).
    thesis_setup: bool,
    /// Time with torque outside the points the losses were made from (a map's measured
    /// points; a formula covers everywhere).
    losses_outside_points: CoverageJson,
    /// The motor: its map, its scaling, and the fit its losses come from.
    motor: MotorJson,
    /// Whether the losses come split into terms (else the term figures are null).
    #[serde(skip)]
    losses_split: bool,
    /// Whether the run moved the car (else consumption and range are null).
    #[serde(skip)]
    moved: bool,
    /// Why the run has no consumption, when it has none.
    #[serde(skip_serializing_if = "Option::is_none")]
    no_consumption: Option<String>,
}

/// summary.json's `energy`: the books beside "consumption" (the net energy at the battery's
/// terminals), each in Wh.
#[derive(Debug, Serialize)]
struct EnergyJson {
    /// What `consumption_wh_per_km` is, in words.
    consumption_is: &'static str,
    /// Net energy drawn from the cells: the terminal energy plus the battery's internal loss.
    cells_wh: f64,
    /// The energy at the wall that recharges the cells' draw, through the charger.
    ac_wh: f64,
    /// AC energy per km (null where the run did not move the car).
    ac_consumption_wh_per_km: Option<f64>,
    /// The accessory load's energy (inside the terminal energy).
    accessory_wh: f64,
    /// Braking work the friction brakes took beyond regeneration's limits.
    friction_brake_wh: f64,
    /// The battery's internal (resistive) loss.
    battery_internal_loss_wh: f64,
    /// Work against the road's grade, m·g·Δh (0 on a level road).
    grade_wh: f64,
    /// The motor's efficiency over the cycle while motoring, Σ T·ω / Σ (T·ω + P_loss) [%]
    /// (the verdict's; null without motoring).
    motor_motoring_efficiency_pct: Option<f64>,
    /// The motor's efficiency over the cycle while generating [%] (null without braking).
    motor_generating_efficiency_pct: Option<f64>,
}

impl EnergyJson {
    fn of(s: &Summary, energy: &evld_sim::EnergyBreakdown, moved: bool) -> Self {
        Self {
            motor_motoring_efficiency_pct: energy.motoring_efficiency_frac().map(frac_to_pct),
            motor_generating_efficiency_pct: energy.generating_efficiency_frac().map(frac_to_pct),
            consumption_is: "the net battery energy at its terminals (motor input P_mech + P_loss, plus the accessory load) per km",
            cells_wh: j_to_wh(s.cells_energy_j),
            ac_wh: j_to_wh(s.ac_energy_j),
            ac_consumption_wh_per_km: moved.then(|| j_to_wh(s.ac_consumption_j_per_m) * 1000.0),
            accessory_wh: j_to_wh(s.accessory_energy_j),
            friction_brake_wh: j_to_wh(s.friction_brake_energy_j),
            battery_internal_loss_wh: j_to_wh(s.battery_internal_loss_j),
            grade_wh: j_to_wh(s.grade_energy_j),
        }
    }
}

/// summary.json's `motor`.
#[derive(Debug, Serialize)]
struct MotorJson {
    /// The motor in words (the measured map's name, and a scaled motor's factors).
    name: String,
    /// Its map's file (for a scaled motor, the scaled map beside its fit.json).
    source: String,
    /// A scaled motor's factors from the measured map, else null.
    scaled: Option<ScaledJson>,
    /// The fit its losses come from, else null.
    fit: Option<FitJson>,
}

/// summary.json's `motor.scaled`.
#[derive(Debug, Serialize)]
struct ScaledJson {
    torque: f64,
    speed: f64,
}

/// summary.json's `motor.fit`.
#[derive(Debug, Serialize)]
struct FitJson {
    family: String,
    regions: usize,
    /// `good`, `usable` or `poor`, as calibrate judged it.
    standing: &'static str,
    /// Its caveats' kinds.
    caveats: Vec<String>,
}

/// summary.json's `losses_outside_points`.
#[derive(Debug, Serialize)]
struct CoverageJson {
    /// Time with torque outside the points [s].
    time_s: f64,
    /// Its share of the time with torque [%].
    share_pct: f64,
    /// Time with torque [s].
    with_torque_s: f64,
    /// Motor loss energy outside the points [Wh].
    loss_energy_wh: f64,
    /// Its share of the loss energy over the time with torque [%].
    loss_energy_share_pct: f64,
    /// Whose points: `map` (the map's measured points), `fit` (the points fitted), `curve`
    /// (an efficiency-against-power curve's) or `none` (coefficients given by hand cover
    /// everywhere).
    points: &'static str,
}

/// The trace-miss figures in output units.
#[derive(Debug, Serialize)]
struct TraceCheckJson {
    cycle_distance_km: f64,
    distance_km: f64,
    distance_error_pct: f64,
    max_speed_error_mps: f64,
    time_off_trace_s: f64,
    time_off_trace_pct: f64,
    unlimited_time_s: f64,
    misses: Vec<TraceMiss>,
    battery_empty_at_s: Option<f64>,
    /// Time the battery could not deliver the power asked [s].
    battery_undeliverable_s: f64,
    tolerance_distance_pct: f64,
    tolerance_speed_kmh: f64,
    tolerance_time_off_pct: f64,
}

/// The gains as used, and in vehicle-independent form.
#[derive(Debug, Serialize)]
struct DriverJson {
    source: &'static str,
    kp: f64,
    ki: f64,
    kd: f64,
    acceleration_per_command: f64,
    kp_per_s: f64,
    ki_per_s2: f64,
    kd_normalised: f64,
}

/// What the run was asked to do.
#[derive(Debug, Serialize)]
struct RunSettings<'a> {
    model: u8,
    mode: &'static str,
    feed_forward: FeedForward,
    cycle: String,
    vehicle: String,
    motor: String,
    envelope: &'a str,
    losses: Losses,
    #[serde(skip_serializing_if = "Option::is_none")]
    gear_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    winding_temp_c: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    map_winding_temp_c: Option<f64>,
}

/// The losses: the thesis family's coefficients, or the fitted model or map used.
#[derive(Debug, Serialize)]
#[serde(untagged)]
enum Losses {
    Coefficients { p_base_w: f64, k_t: f64, k_i: f64, k_w: f64 },
    Function { source: &'static str, description: String },
}

impl<'a> SummaryJson<'a> {
    /// summary.json's content; `battery_energy_map_j` with `--efficiency-from map`.
    pub fn new(
        inputs: &'a SimInputs,
        s: &Summary,
        energy: &evld_sim::EnergyBreakdown,
        check: &TraceCheck,
        battery_energy_map_j: Option<f64>,
        coverage: &evld_sim::LossCoverage,
    ) -> Self {
        let l = &inputs.motor.losses;
        let (g, n) = (inputs.gains.gains, inputs.gains.normalised());
        Self {
            evld_version: env!("CARGO_PKG_VERSION"),
            figures: summary_rows(s).into_iter().map(|(key, _, value)| (key, value)).collect(),
            limited_steps: s.limited_steps,
            traction_limited_steps: s.traction_limited_steps,
            braking_limited_steps: s.braking_limited_steps,
            first_traction_limit_s: s.first_traction_limit_s,
            range_km: super::figures::SummaryUnits::of(s).range_km,
            energy: EnergyJson::of(s, energy, check.moved()),
            settings: RunSettings {
                model: inputs.settings.driver.number(),
                mode: match inputs.settings.mode {
                    Mode::Physics => "physics",
                    Mode::Thesis => "thesis",
                },
                feed_forward: inputs.settings.feed_forward,
                cycle: inputs.cycle_path.display().to_string(),
                vehicle: inputs.vehicle_path.display().to_string(),
                motor: inputs.motor_path.display().to_string(),
                envelope: &inputs.envelope_source,
                losses: match l.model() {
                    Some(m) => {
                        Losses::Coefficients { p_base_w: m.p_base_w, k_t: m.k_t, k_i: m.k_i, k_w: m.k_w }
                    }
                    None => Losses::Function { source: inputs.losses_source, description: l.describe() },
                },
                gear_ratio: inputs.gear_ratio_set.then(|| inputs.vehicle.params().gear_ratio),
                winding_temp_c: inputs.winding.map(|w| w.temp_c),
                map_winding_temp_c: inputs.winding.map(|w| w.map_temp_c),
            },
            battery_energy_map_wh: battery_energy_map_j.map(j_to_wh),
            trace_check: TraceCheckJson {
                cycle_distance_km: check.cycle_distance_m / 1000.0,
                distance_km: check.distance_m / 1000.0,
                distance_error_pct: frac_to_pct(check.distance_error_frac),
                max_speed_error_mps: check.max_speed_error_mps,
                time_off_trace_s: check.time_off_trace_s,
                time_off_trace_pct: frac_to_pct(check.time_off_trace_frac()),
                unlimited_time_s: check.unlimited_time_s,
                misses: check.misses(),
                battery_empty_at_s: check.battery_empty_at_s,
                battery_undeliverable_s: check.undeliverable_s,
                tolerance_distance_pct: frac_to_pct(check.tolerances.distance_frac),
                tolerance_speed_kmh: mps_to_kmh(check.tolerances.speed_mps),
                tolerance_time_off_pct: frac_to_pct(check.tolerances.time_off_frac),
            },
            driver: DriverJson {
                source: match inputs.gains.source {
                    GainSource::VehicleFile => "vehicle_file",
                    GainSource::Default => "default",
                    GainSource::Tuned => "tuned",
                },
                kp: g.kp,
                ki: g.ki,
                kd: g.kd,
                acceleration_per_command: inputs.gains.acceleration_per_command,
                kp_per_s: n.kp,
                ki_per_s2: n.ki,
                kd_normalised: n.kd,
            },
            thesis_setup: inputs.thesis_setup,
            losses_split: l.is_split(),
            moved: check.moved(),
            no_consumption: check.not_moved_text(),
            motor: MotorJson {
                name: inputs.motor_name.clone(),
                source: inputs.motor_path.display().to_string(),
                scaled: inputs
                    .fit
                    .as_ref()
                    .and_then(|f| f.scaled)
                    .map(|(torque, speed)| ScaledJson { torque, speed }),
                fit: inputs.fit.as_ref().map(|f| FitJson {
                    family: f.family.clone(),
                    regions: f.regions,
                    standing: f.standing.name(),
                    caveats: f.caveats.clone(),
                }),
            },
            losses_outside_points: CoverageJson {
                time_s: coverage.outside_s,
                share_pct: frac_to_pct(coverage.outside_frac()),
                with_torque_s: coverage.with_torque_s,
                loss_energy_wh: j_to_wh(coverage.outside_loss_j),
                loss_energy_share_pct: frac_to_pct(coverage.outside_loss_frac()),
                points: match inputs.losses_source {
                    "map" => "map",
                    "fit.json" => "fit",
                    "power curve" => "curve",
                    _ => "none",
                },
            },
        }
    }

    /// The file's bytes: pretty-printed, keys sorted at every level, a final newline.
    pub fn to_vec_pretty(&self) -> serde_json::Result<Vec<u8>> {
        let mut value = serde_json::to_value(self)?;
        // A battery that ran empty has no final state of charge to report (null), only the
        // time it ran empty (trace_check.battery_empty_at_s).
        if self.trace_check.battery_empty_at_s.is_some() {
            value["final_soc_pct"] = serde_json::Value::Null;
        }
        // A run that did not move the car has no consumption, nor range.
        if !self.moved {
            value["consumption_wh_per_km"] = serde_json::Value::Null;
            value["range_km"] = serde_json::Value::Null;
        }
        // Losses not split into terms have no copper, iron or windage figure.
        if !self.losses_split {
            for key in TERM_KEYS {
                value[key] = serde_json::Value::Null;
            }
        }
        let mut bytes = serde_json::to_vec_pretty(&value)?;
        bytes.push(b'\n');
        Ok(bytes)
    }
}
