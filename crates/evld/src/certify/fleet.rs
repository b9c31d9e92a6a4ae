//! EPA's test car list through the procedure: the list's battery-electric tests grouped by
//! test vehicle configuration, each configuration built as a car (test weight → mass, target
//! A/B/C → road load, N/V → overall ratio at a stated wheel radius, rated power → the generic
//! motor), run, and held to the list's results. A result that cannot be what its unit says is
//! flagged with the reason, never reinterpreted; flagged results stay out of the statistics.

use super::calibration::Calibration;
use super::{CycleFigures, certify_on, generic, procedure_cycles, wh_per_km_of_mpge};
use crate::error::Result;
use evld_io::units::{KG_PER_LB, M_PER_MILE, MPS_PER_MPH, N_PER_LBF, gear_ratio_of_nv};
use evld_io::{EpaCycle, TestCarList, TestCarRow};
use evld_sim::{
    BatteryParams, Equipment, Motor, MotorLosses, RegenFade, Regeneration, RoadLoad, ScaledLosses, Vehicle,
    VehicleParams,
};
use serde::Serialize;
use std::sync::Arc;

/// The wheel radius the N/V ratio is turned into a gear ratio at [m] (the energy does not
/// depend on it: the generic motor's losses are a function of power).
pub const WHEEL_RADIUS_M: f64 = 0.33;
/// Inertia of one wheel [kg·m²] (FASTSim's default).
pub const WHEEL_INERTIA_KGM2: f64 = 0.815;
/// The drive's transmission efficiency [fraction] (FASTSim's).
pub const TRANSMISSION_EFFICIENCY_FRAC: f64 = 0.98;
/// The N/V ratios taken as what the column says [rpm/mph]; outside, the row is flagged and
/// [`STATED_NV_RPM_PER_MPH`] used.
pub const NV_RANGE_RPM_PER_MPH: (f64, f64) = (20.0, 400.0);
/// The N/V ratio used where the list's cannot be one [rpm/mph].
pub const STATED_NV_RPM_PER_MPH: f64 = 110.0;
/// The rated power used where the list gives none [hp].
pub const STATED_RATED_HP: f64 = 200.0;
/// Watts per mechanical horsepower.
pub const W_PER_HP: f64 = 745.699_871_582_270_2;
/// A result whose AC energy would put less than this share of it on the road (the road
/// load's work over the cycle) is not MPGe: flagged (kWh/100 mi written under "MPG" gives
/// about a tenth).
pub const MIN_ROAD_SHARE_OF_AC: f64 = 0.35;

/// The generic car's regeneration fade [km/h]: none at or below the first speed, all of it
/// from the second (a linear stand-in for FASTSim 2's logistic fade, half of it at 5 mph).
pub const REGEN_FADE_KMH: (f64, f64) = (3.0, 13.0);

/// One test vehicle configuration of the list: its tests, by cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    /// The first test row of the configuration (the car's description).
    pub car: TestCarRow,
    /// The configuration's tests: (cycle, result as stated, row).
    pub tests: Vec<(EpaCycle, f64, usize)>,
}

/// Group a list's rows by test vehicle configuration (make, model, test vehicle ID,
/// configuration number, test weight, target coefficients), in the list's order.
pub fn configurations(list: &TestCarList) -> Vec<Configuration> {
    let key = |r: &TestCarRow| {
        format!(
            "{}|{}|{}|{}|{}|{}|{}|{}",
            r.make,
            r.model,
            r.vehicle_id,
            r.configuration,
            r.test_weight_lb,
            r.a_lbf,
            r.b_lbf_per_mph,
            r.c_lbf_per_mph2
        )
    };
    let mut out: Vec<(String, Configuration)> = Vec::new();
    for r in &list.rows {
        let k = key(r);
        match out.iter_mut().find(|(kk, _)| *kk == k) {
            Some((_, c)) => c.tests.push((r.cycle, r.result, r.row)),
            None => out.push((k, Configuration { car: r.clone(), tests: vec![(r.cycle, r.result, r.row)] })),
        }
    }
    out.into_iter().map(|(_, c)| c).collect()
}

/// What the car's build had to state in place of the list's values, each with why.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BuildNotes {
    /// Flags (short codes) and their reasons.
    pub flags: Vec<(&'static str, String)>,
}

/// A configuration built as a car: its vehicle and its generic motor.
pub struct BuiltCar {
    /// The vehicle.
    pub vehicle: Vehicle,
    /// The motor.
    pub motor: Motor,
    /// The rated power the motor was given [W].
    pub rated_power_w: f64,
    /// What was stated in place of the list's values.
    pub notes: BuildNotes,
}

/// Build a configuration's car with `calibration`'s accessory load, charger and motor-loss
/// scale.
///
/// # Errors
/// Values no car can have (a test weight or road load out of range).
pub fn build_car(car: &TestCarRow, calibration: &Calibration) -> Result<BuiltCar> {
    let mut notes = BuildNotes::default();
    let nv = match car.nv_rpm_per_mph {
        Some(nv) if (NV_RANGE_RPM_PER_MPH.0..=NV_RANGE_RPM_PER_MPH.1).contains(&nv) => nv,
        other => {
            notes.flags.push((
                "nv",
                format!(
                    "N/V ratio {} is not a ratio of a car (taken within {}–{} rpm/mph): {STATED_NV_RPM_PER_MPH} rpm/mph used",
                    other.map_or_else(|| "missing".to_owned(), |v| v.to_string()),
                    NV_RANGE_RPM_PER_MPH.0,
                    NV_RANGE_RPM_PER_MPH.1
                ),
            ));
            STATED_NV_RPM_PER_MPH
        }
    };
    let rated_hp = match car.rated_hp {
        Some(hp) if hp > 0.0 => hp,
        _ => {
            notes.flags.push(("power", format!("no rated power: {STATED_RATED_HP} hp used")));
            STATED_RATED_HP
        }
    };
    let road_load = RoadLoad {
        c0_n: car.a_lbf * N_PER_LBF,
        c1_n_per_mps: car.b_lbf_per_mph * N_PER_LBF / MPS_PER_MPH,
        c2_n_per_mps2: car.c_lbf_per_mph2 * N_PER_LBF / (MPS_PER_MPH * MPS_PER_MPH),
    };
    let gear_ratio = gear_ratio_of_nv(nv, WHEEL_RADIUS_M);
    let params = VehicleParams {
        name: format!("{} {} ({}, configuration {})", car.make, car.model, car.vehicle_id, car.configuration),
        mass_kg: car.test_weight_lb * KG_PER_LB,
        wheel_radius_m: WHEEL_RADIUS_M,
        wheel_count: 4,
        wheel_inertia_kgm2: WHEEL_INERTIA_KGM2,
        motor_count: 1,
        motor_inertia_kgm2: 0.0,
        transmission_inertia_kgm2: 0.0,
        gear_ratio,
        transmission_efficiency_frac: TRANSMISSION_EFFICIENCY_FRAC,
        road_load,
        pedal_gains: None,
        force_gains: None,
        // The list gives no pack: an ideal one (its losses are inside the fitted charger
        // efficiency), large enough never to run out.
        battery: BatteryParams {
            capacity_ah: 500.0,
            open_circuit_voltage_v: 400.0,
            internal_resistance_ohm: 0.0,
            initial_soc_frac: 1.0,
        },
        copper_temp_coefficient_per_k: None,
        equipment: Equipment {
            accessory_power_w: calibration.accessory_power_w,
            charger_efficiency_frac: calibration.charger_efficiency_frac,
            regeneration: Regeneration {
                fade: Some(RegenFade {
                    zero_speed_mps: evld_sim::units::kmh_to_mps(REGEN_FADE_KMH.0),
                    full_speed_mps: evld_sim::units::kmh_to_mps(REGEN_FADE_KMH.1),
                }),
                ..Regeneration::default()
            },
            ..Equipment::default()
        },
    };
    let vehicle = Vehicle::new(params)?;
    let rated_power_w = rated_hp * W_PER_HP;
    let mut motor = generic::generic_motor(rated_power_w, vehicle.tau_per_m())?;
    if (calibration.motor_loss_scale - 1.0).abs() > 0.0 {
        motor.losses = MotorLosses::Function(Arc::new(ScaledLosses {
            losses: motor.losses,
            factor: calibration.motor_loss_scale,
        }));
    }
    Ok(BuiltCar { vehicle, motor, rated_power_w, notes })
}

/// One configuration × cycle of the list, run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertifyRow {
    /// `Test Vehicle ID`.
    pub vehicle_id: String,
    /// Make.
    pub make: String,
    /// Model.
    pub model: String,
    /// `Test Veh Configuration #`.
    pub configuration: String,
    /// `Drive System Description` (the car is run with one machine whatever it says).
    pub drive_system: String,
    /// The cycle.
    #[serde(serialize_with = "cycle_code")]
    pub cycle: EpaCycle,
    /// The list's rows of this configuration and cycle.
    pub rows: Vec<usize>,
    /// The stated results (mean of the tests, by energy per distance), as the file states
    /// them, and their unit.
    pub epa_result: f64,
    /// `FE_UNIT`.
    pub epa_unit: String,
    /// The stated result as AC energy per distance, read as MPGe [Wh/km].
    pub epa_wh_per_km_ac: f64,
    /// evld's [Wh/km].
    pub evld_wh_per_km_ac: f64,
    /// (evld − EPA)/EPA [%].
    pub error_pct: f64,
    /// The road load's work over the AC energy the list states [fraction].
    pub road_share_of_ac: f64,
    /// Flags (short codes), empty when none.
    pub flags: Vec<&'static str>,
    /// Why each flag.
    pub flag_reasons: Vec<String>,
    /// The rated power the motor was given [kW].
    pub rated_power_kw: f64,
    /// Test weight [kg].
    pub test_weight_kg: f64,
    /// The features the calibration fits on (per km): net shaft work and motor loss
    /// [Wh/km], duration [h/km], at the build's loss scale 1.
    #[serde(skip)]
    pub features: Features,
    /// Leave-one-car-out error [%], when calibrated.
    pub cv_error_pct: Option<f64>,
    /// The configuration whose car's own drive factor predicted this one (`--variants`).
    pub variant_of: Option<String>,
    /// The error of that prediction [%].
    pub variant_error_pct: Option<f64>,
}

#[allow(clippy::trivially_copy_pass_by_ref, reason = "serde's serialize_with passes a reference")]
fn cycle_code<S: serde::Serializer>(c: &EpaCycle, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(c.code())
}

/// A row's energy parts per km, at loss scale 1, no accessory, an ideal charger.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Features {
    /// Net shaft work [Wh/km].
    pub shaft_wh_per_km: f64,
    /// Motor loss [Wh/km].
    pub loss_wh_per_km: f64,
    /// Duration per distance [h/km].
    pub hours_per_km: f64,
}

impl Features {
    fn of(f: &CycleFigures) -> Self {
        let km = f.distance_m / 1000.0;
        Self {
            shaft_wh_per_km: evld_sim::units::j_to_wh(f.shaft_j) / km,
            loss_wh_per_km: evld_sim::units::j_to_wh(f.motor_loss_j) / km,
            hours_per_km: evld_sim::units::s_to_h(f.duration_s) / km,
        }
    }

    /// The AC energy per distance these parts give with `c` [Wh/km]: (shaft + s·loss +
    /// P_acc·t)/η.
    pub fn predict(&self, c: &Calibration) -> f64 {
        (self.shaft_wh_per_km
            + c.motor_loss_scale * self.loss_wh_per_km
            + c.accessory_power_w * self.hours_per_km)
            / c.charger_efficiency_frac
    }
}

/// Run every configuration of `list` with `calibration`; configurations whose car cannot
/// be built or run are flagged rows (`unrunnable`), not an error of the whole list.
///
/// # Errors
/// When the bundled cycles cannot be read.
pub fn run_list(list: &TestCarList, calibration: &Calibration) -> Result<Vec<CertifyRow>> {
    let [(_, udds), (_, hwy)] = procedure_cycles()?;
    let mut rows = Vec::new();
    for config in configurations(list) {
        let car = &config.car;
        let base = Calibration::NONE;
        let built = build_car(car, calibration).and_then(|b| {
            let plain = build_car(car, &base)?;
            let features = certify_on(&plain.vehicle, &plain.motor, &udds, &hwy)?;
            Ok((certify_on(&b.vehicle, &b.motor, &udds, &hwy)?, features, b))
        });
        for cycle in [EpaCycle::Udds, EpaCycle::Highway] {
            let tests: Vec<&(EpaCycle, f64, usize)> = config.tests.iter().filter(|t| t.0 == cycle).collect();
            if tests.is_empty() {
                continue;
            }
            // The mean by energy per distance: the harmonic mean of MPGe.
            let epa_wh_per_km_ac =
                tests.iter().map(|t| wh_per_km_of_mpge(t.1)).sum::<f64>() / tests.len() as f64;
            let epa_result = super::mpge_of(epa_wh_per_km_ac);
            let mut row = CertifyRow {
                vehicle_id: car.vehicle_id.clone(),
                make: car.make.clone(),
                model: car.model.clone(),
                configuration: car.configuration.clone(),
                drive_system: car.drive.clone(),
                cycle,
                rows: tests.iter().map(|t| t.2).collect(),
                epa_result,
                epa_unit: car.result_unit.clone(),
                epa_wh_per_km_ac,
                evld_wh_per_km_ac: f64::NAN,
                error_pct: f64::NAN,
                road_share_of_ac: f64::NAN,
                flags: Vec::new(),
                flag_reasons: Vec::new(),
                rated_power_kw: f64::NAN,
                test_weight_kg: car.test_weight_lb * KG_PER_LB,
                features: Features::default(),
                cv_error_pct: None,
                variant_of: None,
                variant_error_pct: None,
            };
            if !car.result_unit.eq_ignore_ascii_case("MPG") {
                row.flag(
                    "unit",
                    format!("FE_UNIT '{}' is not MPG(e): the result cannot be read", car.result_unit),
                );
            }
            match &built {
                Err(e) => row.flag("unrunnable", e.chain_text()),
                Ok((result, features, b)) => {
                    let (figures, plain) = match cycle {
                        EpaCycle::Udds => (&result.udds, &features.udds),
                        EpaCycle::Highway => (&result.hwy, &features.hwy),
                    };
                    row.evld_wh_per_km_ac = figures.ac_wh_per_km();
                    row.error_pct = 100.0 * (row.evld_wh_per_km_ac - epa_wh_per_km_ac) / epa_wh_per_km_ac;
                    row.features = Features::of(plain);
                    row.rated_power_kw = b.rated_power_w / 1000.0;
                    let road_wh_per_km =
                        evld_sim::units::j_per_m_to_wh_per_km(figures.road_load_j / figures.distance_m);
                    row.road_share_of_ac = road_wh_per_km / epa_wh_per_km_ac;
                    for (code, reason) in &b.notes.flags {
                        row.flag(code, reason.clone());
                    }
                    if row.road_share_of_ac > 1.0 {
                        row.flag(
                            "impossible",
                            format!(
                                "the car's own road load needs {road_wh_per_km:.1} Wh/km on the road, more than the {epa_wh_per_km_ac:.1} Wh/km of AC energy {epa_result:.1} MPGe gives"
                            ),
                        );
                    } else if row.road_share_of_ac < MIN_ROAD_SHARE_OF_AC {
                        row.flag(
                            "not_mpge",
                            format!(
                                "{:.1} read as MPGe is {epa_wh_per_km_ac:.0} Wh/km of AC energy, of which the road load takes {:.0} %: no electric drive loses that much (read as kWh/100 mi it would be {:.1} Wh/km)",
                                tests[0].1,
                                100.0 * row.road_share_of_ac,
                                tests[0].1 * 10.0 / M_PER_MILE * 1000.0
                            ),
                        );
                    }
                    if figures.time_off_trace_s > 0.0 {
                        row.flag(
                            "trace",
                            format!(
                                "the car left the ±2 mph trace for {:.0} s (largest miss {:.1} km/h): its {:.0} kW cannot follow the cycle",
                                figures.time_off_trace_s,
                                evld_sim::units::mps_to_kmh(figures.max_speed_error_mps),
                                row.rated_power_kw
                            ),
                        );
                    }
                }
            }
            rows.push(row);
        }
    }
    Ok(rows)
}

impl CertifyRow {
    fn flag(&mut self, code: &'static str, reason: String) {
        self.flags.push(code);
        self.flag_reasons.push(reason);
    }

    /// Whether the row counts in the statistics (no flag, a result).
    pub fn counts(&self) -> bool {
        self.flags.is_empty() && self.error_pct.is_finite()
    }

    /// The configuration's name: `vehicle_id/configuration`.
    pub fn configuration_key(&self) -> String {
        format!("{}/{}/{}", self.vehicle_id, self.configuration, self.model)
    }
}

/// The statistics of one cycle's unflagged rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleStats {
    /// Rows counted.
    pub count: usize,
    /// Median |error| [%].
    pub median_abs_error_pct: f64,
    /// Mean |error| [%].
    pub mean_abs_error_pct: f64,
    /// Mean signed error [%].
    pub bias_pct: f64,
    /// Share within ±5 % [%].
    pub within_5_pct: f64,
    /// Share within ±10 % [%].
    pub within_10_pct: f64,
}

impl CycleStats {
    /// The statistics of `errors_pct`.
    pub fn of(errors_pct: &[f64]) -> Self {
        let n = errors_pct.len();
        if n == 0 {
            return Self {
                count: 0,
                median_abs_error_pct: f64::NAN,
                mean_abs_error_pct: f64::NAN,
                bias_pct: f64::NAN,
                within_5_pct: f64::NAN,
                within_10_pct: f64::NAN,
            };
        }
        let mut abs: Vec<f64> = errors_pct.iter().map(|e| e.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let median = if n % 2 == 1 { abs[n / 2] } else { 0.5 * (abs[n / 2 - 1] + abs[n / 2]) };
        let share = |limit: f64| 100.0 * abs.iter().filter(|e| **e <= limit).count() as f64 / n as f64;
        Self {
            count: n,
            median_abs_error_pct: median,
            mean_abs_error_pct: abs.iter().sum::<f64>() / n as f64,
            bias_pct: errors_pct.iter().sum::<f64>() / n as f64,
            within_5_pct: share(5.0),
            within_10_pct: share(10.0),
        }
    }
}

/// The statistics per cycle of `rows`' counted rows, of the value `error` picks.
pub fn stats_by_cycle(
    rows: &[CertifyRow],
    error: impl Fn(&CertifyRow) -> Option<f64>,
) -> Vec<(EpaCycle, CycleStats)> {
    [EpaCycle::Udds, EpaCycle::Highway]
        .into_iter()
        .map(|cycle| {
            let errors: Vec<f64> =
                rows.iter().filter(|r| r.cycle == cycle && r.counts()).filter_map(&error).collect();
            (cycle, CycleStats::of(&errors))
        })
        .collect()
}
