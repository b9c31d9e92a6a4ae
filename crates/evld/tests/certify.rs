//! Certify as a library user calls it, on typed results: the car a certification sheet
//! describes (accessories, regeneration limits and friction brakes, the charger, negative
//! target coefficients) and a certification of EPA's 2022 test car list (the development
//! subset's battery-electric rows, bundled). The command's files and errors: tests/certify.rs.

use evld::certify::calibration::Calibration;
use evld::certify::fleet::{build_car, run_list};
use evld::certify::list::{ListSettings, certify_list};
use evld::certify::{certify_on, procedure_cycles, procedure_settings};
use evld::io::{EpaCycle, read_test_car_list};
use evld::sim::{EnergyBreakdown, RegenFade, Regeneration, Summary, Vehicle, simulate};
use std::path::{Path, PathBuf};

const LIST: &str = "data/vehicles/epa/22-tstcar-dev-electric.csv";

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative)
}

/// A real car of the list (its first configuration: a Ford Mach-E) with `calibration`.
fn car(calibration: &Calibration) -> evld::certify::fleet::BuiltCar {
    let list = read_test_car_list(&data(LIST)).unwrap();
    build_car(&list.rows[0], calibration).unwrap()
}

fn with_equipment(vehicle: &Vehicle, f: impl FnOnce(&mut evld::sim::Equipment)) -> Vehicle {
    let mut p = vehicle.params().clone();
    f(&mut p.equipment);
    Vehicle::new(p).unwrap()
}

/// The accessory load adds exactly P·t to the terminal energy; the drive is unchanged.
#[test]
fn accessory_energy_is_power_times_time() {
    let built = car(&Calibration::NONE);
    let [(_, udds), _] = procedure_cycles().unwrap();
    let settings = procedure_settings();
    let plain = simulate(&built.vehicle, &built.motor, &udds, &settings).unwrap();
    let loaded_car = with_equipment(&built.vehicle, |e| e.accessory_power_w = 275.0);
    let loaded = simulate(&loaded_car, &built.motor, &udds, &settings).unwrap();
    let duration_s = udds.time_s().last().unwrap() - udds.time_s()[0];
    let (a, b) = (Summary::of(&plain), Summary::of(&loaded));
    assert!((b.accessory_energy_j - 275.0 * duration_s).abs() < 1e-6, "{}", b.accessory_energy_j);
    let added = b.battery_energy_j - a.battery_energy_j;
    assert!((added - 275.0 * duration_s).abs() < 1e-6 * added, "{added}");
    assert_eq!(a.distance_m.to_bits(), b.distance_m.to_bits());
}

/// A regeneration limit caps what the motor takes back; the friction brakes take the rest,
/// booked, and the car drives the same.
#[test]
fn a_regeneration_limit_books_the_rest_as_friction_braking() {
    let built = car(&Calibration::NONE);
    let [(_, udds), _] = procedure_cycles().unwrap();
    let settings = procedure_settings();
    // The list's cars fade regeneration at walking pace: this one regenerates everything.
    let free_car = with_equipment(&built.vehicle, |e| e.regeneration = Regeneration::default());
    let free = simulate(&free_car, &built.motor, &udds, &settings).unwrap();
    let limited_car = with_equipment(&built.vehicle, |e| {
        e.regeneration = Regeneration {
            max_power_w: Some(15_000.0),
            max_torque_nm: None,
            fade: Some(RegenFade { zero_speed_mps: 1.0, full_speed_mps: 4.0 }),
        };
    });
    let limited = simulate(&limited_car, &built.motor, &udds, &settings).unwrap();
    for (a, b) in free.steps().zip(limited.steps()) {
        assert_eq!(a.speed_mps.to_bits(), b.speed_mps.to_bits());
        assert!(b.mechanical_power_w >= -15_000.0 * (1.0 + 1e-12), "{}", b.mechanical_power_w);
    }
    let (e_free, e_limited) = (EnergyBreakdown::of(&free), EnergyBreakdown::of(&limited));
    assert!(e_free.friction_brake_j.abs() < 1e-9);
    assert!(e_limited.friction_brake_j > 0.0);
    assert!(e_limited.battery_regenerated_j < e_free.battery_regenerated_j);
    // The wheels' braking work is the friction brakes' plus what reached the motor's side
    // of the transmission: the same total as without the limit.
    let electric_braking = |e: &EnergyBreakdown| e.wheel_braking_j - e.friction_brake_j;
    assert!(electric_braking(&e_limited) < electric_braking(&e_free));
    assert!((e_limited.wheel_braking_j - e_free.wheel_braking_j).abs() < 1e-6 * e_free.wheel_braking_j);
}

/// The AC energy is the cells' over the charger's efficiency, exactly.
#[test]
fn the_charger_divides_the_ac_figure() {
    let built = car(&Calibration { charger_efficiency_frac: 0.85, ..Calibration::NONE });
    let [(_, udds), (_, hwy)] = procedure_cycles().unwrap();
    let c = certify_on(&built.vehicle, &built.motor, &udds, &hwy).unwrap();
    for f in [&c.udds, &c.hwy] {
        assert!((f.ac_j - f.cells_j / 0.85).abs() <= 1e-12 * f.ac_j, "{} {}", f.ac_j, f.cells_j);
    }
}

/// A negative B row (the Kia Niro's −0.19110 lbf/mph) runs; a road load that turns negative
/// within a cycle's speeds is refused, saying where.
#[test]
fn negative_target_coefficients_run_where_the_road_load_stays_positive() {
    let list = read_test_car_list(&data(LIST)).unwrap();
    let niro = list.rows.iter().find(|r| r.b_lbf_per_mph < 0.0).unwrap();
    let built = build_car(niro, &Calibration::NONE).unwrap();
    let [(_, udds), (_, hwy)] = procedure_cycles().unwrap();
    certify_on(&built.vehicle, &built.motor, &udds, &hwy).unwrap();
    let mut p = built.vehicle.params().clone();
    p.road_load.c1_n_per_mps = -40.0;
    let e = simulate(&Vehicle::new(p).unwrap(), &built.motor, &hwy, &procedure_settings()).unwrap_err();
    assert!(e.to_string().contains("road load") && e.to_string().contains("km/h"), "{e}");
}

/// The linear books the calibration fits on are the runs: a row's parts with a calibration
/// give the run with that calibration.
#[test]
fn the_calibrations_books_are_the_runs() {
    let list = read_test_car_list(&data(LIST)).unwrap();
    let c = Calibration { accessory_power_w: 420.0, charger_efficiency_frac: 0.9, motor_loss_scale: 0.7 };
    for r in run_list(&list, &c).unwrap().iter().filter(|r| r.counts()) {
        let predicted = r.features.predict(&c);
        assert!((predicted - r.evld_wh_per_km_ac).abs() <= 1e-9 * predicted, "{}: {predicted}", r.model);
    }
}

/// The bundled defaults on the development list: for each cycle the median |error| ≤ 5 %, at
/// least 80 % of the unflagged results within ±10 %, |bias| ≤ 2 %; kWh/100 mi under "MPG" is
/// flagged, never counted; the leave-one-car-out errors are reported; the variants' median
/// |error| ≤ 3 %.
#[test]
fn the_development_list_meets_the_issues_figures() {
    let settings = ListSettings { calibrate: false, calibration: None, variants: true };
    let done = certify_list(&data(LIST), &settings).unwrap();
    for (cycle, s) in &done.stats {
        assert!(s.count >= 40, "{cycle:?}: {s:?}");
        assert!(s.median_abs_error_pct <= 5.0, "{cycle:?}: {s:?}");
        assert!(s.within_10_pct >= 80.0, "{cycle:?}: {s:?}");
        assert!(s.bias_pct.abs() <= 2.0, "{cycle:?}: {s:?}");
    }
    let kia: Vec<_> = done.rows.iter().filter(|r| r.make.eq_ignore_ascii_case("kia")).collect();
    assert!(!kia.is_empty() && kia.iter().all(|r| r.flags.contains(&"not_mpge")), "{kia:?}");
    assert!(done.rows.iter().filter(|r| r.make == "Tesla").all(evld::certify::fleet::CertifyRow::counts));
    let csv = String::from_utf8(done.csv().unwrap()).unwrap();
    let header = csv.lines().next().unwrap();
    for column in [
        "vehicle_id",
        "make",
        "model",
        "configuration",
        "cycle",
        "epa_wh_per_km_ac",
        "evld_wh_per_km_ac",
        "error_pct",
        "flag",
    ] {
        assert!(header.split(',').any(|h| h == column), "{header}");
    }
    // --variants: the median |variant error| ≤ 3 % on each cycle.
    let variants = done.variant_stats.as_ref().unwrap();
    assert_eq!(variants.len(), 2);
    for (cycle, s) in variants {
        assert!(s.count >= 10 && s.median_abs_error_pct <= 3.0, "variants {cycle:?}: {s:?}");
    }
    let calibrated =
        certify_list(&data(LIST), &ListSettings { calibrate: true, ..ListSettings::default() }).unwrap();
    let cv = calibrated.cv_stats.unwrap();
    assert!(cv.iter().all(|(_, s)| s.count >= 40 && s.median_abs_error_pct.is_finite()));
    assert!(cv.iter().any(|(c, _)| *c == EpaCycle::Highway));
}
