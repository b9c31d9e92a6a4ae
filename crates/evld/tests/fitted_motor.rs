//! A fitted motor used honestly: a scaled motor is one self-contained motor (its model,
//! envelope and map scaled alike, and every consumer uses them), a fit.json refuses a map
//! or envelope it does not belong to, the time and loss energy outside the fitted points are
//! counted, and the fit's standing travels with it.

use evld::WarningKind;
use evld::calibrate::{CalibrateSettings, MapInput, calibrate};
use evld::scale::{ScaleTargets, scale};
use evld::sim::{LossCoverage, battery_energy_with};
use evld::simulate::{EfficiencySource, GearRatio, Losses, SimulateSettings, all_cycles, simulate};
use std::path::{Path, PathBuf};

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative)
}

/// Calibrate `map` (with its envelope) into `dir/name/fit.json`.
fn fit(dir: &Path, name: &str, map: &str, envelope: &str) -> PathBuf {
    let settings = CalibrateSettings::default().report(false).envelope(data(envelope));
    let done = calibrate(&MapInput::file(data(map)), &settings).unwrap();
    let path = dir.join(name).join("fit.json");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, done.fit_json().unwrap()).unwrap();
    path
}

/// ADVISOR's public map `advisor_mc_{name}_grid.csv` calibrated with its envelope, into
/// `dir/name/fit.json`.
fn public_fit(dir: &Path, name: &str) -> PathBuf {
    let map = format!("data/motors/public/advisor_mc_{name}_grid.csv");
    fit(dir, name, &map, &format!("data/motors/public/advisor_mc_{name}_envelope.csv"))
}

/// Scale `fit` by `targets` into `out`; the scaled motor's files.
fn scaled(fit: &Path, targets: &ScaleTargets, out: &Path) -> evld::scale::Scaled {
    let s = scale(fit, targets).unwrap();
    s.outputs(out, false).unwrap().commit().unwrap();
    s
}

/// ADVISOR's pm25 calibrated with its envelope and scaled × 1.3 torque, × 1.5 speed: the
/// folder, the source fit.json and the scaled motor's folder.
fn pm25_scaled() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let source = public_fit(dir.path(), "pm25");
    let out = dir.path().join("scaled");
    scaled(
        &source,
        &ScaleTargets { torque_factor: Some(1.3), speed_factor: Some(1.5), ..ScaleTargets::default() },
        &out,
    );
    (dir, source, out)
}

fn run(settings: &SimulateSettings) -> evld::simulate::SimRun {
    simulate(&SimulateSettings { report: false, ..settings.clone() }).unwrap()
}

/// The scaled motor's map-based energy is the source map's losses scaled,
/// s_T·s_ω·L(T/s_T, ω/s_ω), at the run's own operating points (an evaluation that does not
/// read the scaled map), to 1e-9; `--cycle all`'s map column is the same figure.
#[test]
fn a_scaled_motors_map_energy_is_the_source_map_scaled() {
    let dir = tempfile::tempdir().unwrap();
    let source = public_fit(dir.path(), "pm25");
    let (s_t, s_w) = (1.3, 1.5);
    let out = dir.path().join("pm25_scaled");
    let s = scaled(
        &source,
        &ScaleTargets { torque_factor: Some(s_t), speed_factor: Some(s_w), ..ScaleTargets::default() },
        &out,
    );
    assert!(s.notes.is_empty(), "{:?}", s.notes);
    assert!(out.join("map.csv").is_file() && out.join("envelope.csv").is_file());
    let mut settings = SimulateSettings {
        losses: Losses::FitFile(out.join("fit.json")),
        efficiency_from: EfficiencySource::Map,
        gear_ratio: Some(GearRatio::Auto),
        ..SimulateSettings::default()
    };
    // `--cycle all` gears the car for the fastest cycle: the single run takes that ratio.
    let (geared, rows, _) = all_cycles(&settings).unwrap();
    settings.gear_ratio = Some(GearRatio::Given(geared.vehicle.params().gear_ratio));
    settings.cycle = Some(data("data/cycles/udds.csv"));
    let r = run(&settings);
    assert_eq!(r.inputs.motor_path, out.join("map.csv"));
    assert!(r.inputs.motor_name.contains("× 1.3000 torque × 1.5000 speed"), "{}", r.inputs.motor_name);
    // The envelope is the scaled one: peak torque and top speed × the factors.
    let source_envelope =
        evld::io::read_envelope(&data("data/motors/public/advisor_mc_pm25_envelope.csv")).unwrap();
    let e = &r.inputs.motor.envelope;
    assert!((e.peak_torque_nm() - s_t * source_envelope.peak_torque_nm()).abs() < 1e-9 * e.peak_torque_nm());
    assert!(
        (e.max_speed_radps() - s_w * source_envelope.max_speed_radps()).abs() < 1e-9 * e.max_speed_radps()
    );
    let map = evld::io::read_motor_map(&data("data/motors/public/advisor_mc_pm25_grid.csv")).unwrap().map;
    let loss_map = evld::fit::LossMap::from_map(&map, evld::fit::Quadrants::Both);
    let interp = evld::fit::LossInterpolator::new(&loss_map).unwrap();
    let want_j = battery_energy_with(&r.trace, |t, w| s_t * s_w * interp.loss_w(t / s_t, w / s_w));
    let got_j = r.map_energy_j.unwrap();
    assert!((got_j - want_j).abs() <= 1e-9 * want_j.abs(), "{got_j} J against {want_j} J");
    // The unscaled source map at the scaled motor's points is another number.
    let source_j = battery_energy_with(&r.trace, |t, w| interp.loss_w(t, w));
    assert!((source_j - want_j).abs() > 1e-3 * want_j.abs(), "{source_j} {want_j}");
    let udds = rows.iter().find(|(name, _)| name == "udds").unwrap().1.as_ref().unwrap();
    let (_, wh_per_km) = r.map_energy_wh().unwrap();
    let column = udds.map_consumption_wh_per_km.unwrap();
    assert!((column - wh_per_km).abs() <= 1e-9 * wh_per_km, "{column} against {wh_per_km}");
}

/// A scaled fit.json with its source's map or envelope is refused, saying which is whose; with
/// `mix_motor` it runs, warned; the scaled motor's own map runs.
#[test]
fn a_fit_and_a_motor_that_do_not_belong_together_are_refused() {
    let (_dir, source, out) = pm25_scaled();
    let mixed = SimulateSettings {
        losses: Losses::FitFile(out.join("fit.json")),
        motor: Some(data("data/motors/public/advisor_mc_pm25_grid.csv")),
        envelope: Some(data("data/motors/public/advisor_mc_pm25_envelope.csv")),
        gear_ratio: Some(GearRatio::Auto),
        report: false,
        ..SimulateSettings::default()
    };
    let e = simulate(&mixed).unwrap_err().chain_text();
    for needle in ["is the measured map the scaled motor", "the envelope given", "map.csv", "--mix-motor"] {
        assert!(e.contains(needle), "{needle}: {e}");
    }
    // The source fit with another map: refused too.
    let other = SimulateSettings {
        losses: Losses::FitFile(source.clone()),
        motor: Some(data("data/motors/public/advisor_mc_pm32_grid.csv")),
        ..mixed.clone()
    };
    let e = simulate(&other).unwrap_err().chain_text();
    assert!(e.contains("is not the map") && e.contains("advisor_mc_pm25_grid.csv"), "{e}");
    let warned = run(&SimulateSettings { mix_motor: true, ..mixed.clone() });
    assert!(
        warned
            .inputs
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::Fallback && w.text.contains("--mix-motor"))
    );
    // The scaled motor's own map with the fit: the envelope it records, no warning.
    let own = run(&SimulateSettings { motor: Some(out.join("map.csv")), envelope: None, ..mixed.clone() });
    assert!(own.inputs.envelope_source.starts_with("recorded in"), "{}", own.inputs.envelope_source);
    // And the source fit with its own map and envelope runs as before.
    run(&SimulateSettings { losses: Losses::FitFile(source), ..mixed });
}

/// A run's share of time and loss energy outside the fitted points is a recount of its trace
/// against fit.json's coverage; above a quarter of the loss energy it warns. The source map
/// starts at 50 N·m: a light car on HWFET runs below it most of the time.
#[test]
fn time_and_loss_energy_outside_the_fitted_points_are_counted() {
    let dir = tempfile::tempdir().unwrap();
    let source = public_fit(dir.path(), "pm100_uqm");
    let file = evld::fit_file::read_fit_file(&source).unwrap();
    let coverage = file.model.coverage.clone().unwrap();
    let r = run(&SimulateSettings {
        losses: Losses::FitFile(source),
        cycle: Some(data("data/cycles/hwfet.csv")),
        gear_ratio: Some(GearRatio::Auto),
        ..SimulateSettings::default()
    });
    // The recount: every record with torque, its time weight and its booked loss.
    let records = r.trace.records();
    let mut want = LossCoverage::default();
    for (k, rec) in records.iter().enumerate() {
        let dt = records.get(k + 1).map_or(0.0, |next| next.time_s - rec.time_s);
        if rec.torque_nm != 0.0 {
            want.with_torque_s += dt;
            want.loss_j += rec.losses.total_w * dt;
            let (t, w) = (rec.torque_nm, rec.shaft_speed_radps);
            // The motoring speed lines: on a line within its torques, or between two lines
            // within both; the generating quadrant (mirrored) is outside.
            let evld::fit::PointCoverage::SpeedLines { motoring, generating } = &coverage else { panic!() };
            assert!(generating.is_empty());
            let within = |l: &[f64; 3]| t >= l[1] && t <= l[2];
            let inside = t > 0.0
                && (motoring.iter().any(|l| (l[0] - w).abs() <= 1e-9 * w.max(1.0) && within(l))
                    || motoring
                        .windows(2)
                        .any(|p| p[0][0] < w && w < p[1][0] && within(&p[0]) && within(&p[1])));
            if !inside {
                want.outside_s += dt;
                want.outside_loss_j += rec.losses.total_w * dt;
            }
        }
    }
    let got = r.coverage;
    assert!(
        (got.outside_s - want.outside_s).abs() < 1e-9
            && (got.with_torque_s - want.with_torque_s).abs() < 1e-9
    );
    assert!((got.outside_loss_j - want.outside_loss_j).abs() <= 1e-9 * want.loss_j);
    assert!(got.outside_loss_frac() > 0.5, "{got:?}");
    assert!(
        r.warnings
            .iter()
            .any(|w| w.kind == WarningKind::Extrapolated && w.text.contains("outside the fitted points"))
    );
    let summary: serde_json::Value = serde_json::from_slice(&r.summary_json().unwrap()).unwrap();
    let share = summary["losses_outside_points"]["loss_energy_share_pct"].as_f64().unwrap();
    assert!((share - 100.0 * want.outside_loss_j / want.loss_j).abs() < 1e-9, "{share}");
    assert_eq!(summary["losses_outside_points"]["points"], "fit");
    // The fit's standing travels: calibrate called this fit poor.
    assert_eq!(summary["motor"]["fit"]["standing"], "poor");
    assert!(r.inputs.warnings.iter().any(|w| w.text.contains("calibrate's verdict on this fit is poor")));
    // The thesis's coefficients are a formula: they cover everywhere, and say nothing.
    let thesis = run(&SimulateSettings::default());
    assert!(
        thesis.coverage.outside_s == 0.0
            && thesis.warnings.iter().all(|w| w.kind != WarningKind::Extrapolated)
    );
}

/// Scaled motors run in a batch: two cars, one scaled fit.json, no motor given.
#[test]
fn a_batch_of_two_cars_runs_a_scaled_motor() {
    let (dir, _source, out) = pm25_scaled();
    let car = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    let heavy = dir.path().join("heavy.toml");
    std::fs::write(&heavy, car.replace("vehicle_kg = 700.0", "vehicle_kg = 1100.0")).unwrap();
    let base =
        SimulateSettings { gear_ratio: Some(GearRatio::Auto), report: false, ..SimulateSettings::default() };
    let runs = evld::simulate::simulate_batch(
        &base,
        &[],
        &[data("data/vehicles/thesis_city_car.toml"), heavy],
        &[out.join("fit.json")],
        &|| (),
    )
    .unwrap();
    assert_eq!(runs.len(), 2);
    let wh: Vec<f64> = runs
        .iter()
        .map(|r| {
            let run = r.outcome.as_ref().unwrap();
            assert_eq!(run.inputs.motor_path, out.join("map.csv"));
            run.summary.consumption_j_per_m
        })
        .collect();
    assert!(wh[1] > wh[0], "{wh:?}");
}

/// Peak torque, top speed and peak power give exactly those on the scaled envelope (the
/// corner moves to peak power / peak torque); proportional targets keep the corner; targets
/// that are no motor are refused.
#[test]
fn scale_targets_are_met_exactly_and_inconsistent_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let source = public_fit(dir.path(), "pm100_uqm");
    let rpm = evld::io::units::radps_to_rpm;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    let targets = ScaleTargets {
        peak_torque_nm: Some(420.0),
        top_speed_rpm: Some(16000.0),
        peak_power_kw: Some(239.0),
        ..ScaleTargets::default()
    };
    let s = scale(&source, &targets).unwrap();
    let e = s.model.motor_envelope().unwrap();
    assert!(close(e.peak_torque_nm(), 420.0), "{}", e.peak_torque_nm());
    assert!(close(rpm(e.max_speed_radps()), 16000.0), "{}", rpm(e.max_speed_radps()));
    assert!(close(e.max_power_w(), 239_000.0), "{}", e.max_power_w());
    let corner = s.law.corner.unwrap();
    assert!(close(corner.to_radps, 239_000.0 / 420.0));
    assert!(s.model.coverage.is_some() && s.fit_json["scaled_from"]["corner_radps"].is_array());
    // The scaled map keeps each point's efficiency; its power is s_P × the source point's.
    let map = scale_map(&s);
    let source_map =
        evld::io::read_motor_map(&data("data/motors/public/advisor_mc_pm100_uqm_grid.csv")).unwrap().map;
    let s_p = s.law.power_factor();
    for (a, b) in source_map.points().iter().zip(map.points()) {
        assert!(a.efficiency_frac.to_bits() == b.efficiency_frac.to_bits());
        let (pa, pb) = (a.torque_nm * a.shaft_speed_radps, b.torque_nm * b.shaft_speed_radps);
        assert!((pb - s_p * pa).abs() <= 1e-9 * (s_p * pa).abs().max(1.0), "{pa} {pb}");
    }
    // Two of torque and power keep the envelope's shape: the corner moves with s_ω.
    let two = scale(&source, &ScaleTargets { top_speed_rpm: None, ..targets }).unwrap();
    assert!(two.law.corner.is_none());
    let e2 = two.model.motor_envelope().unwrap();
    assert!(close(e2.peak_torque_nm(), 420.0) && close(e2.max_power_w(), 239_000.0));
    // --base-speed-rpm moves the corner alone.
    let moved =
        scale(&source, &ScaleTargets { base_speed_rpm: Some(2500.0), ..ScaleTargets::default() }).unwrap();
    let e3 = moved.model.motor_envelope().unwrap();
    assert!(close(rpm(e3.base_speed_radps()), 2500.0), "{}", rpm(e3.base_speed_radps()));
    let e0 = evld::fit_file::read_fit_file(&source).unwrap().model.motor_envelope().unwrap();
    assert!(
        close(e3.peak_torque_nm(), e0.peak_torque_nm()) && close(e3.max_speed_radps(), e0.max_speed_radps())
    );
    for (bad, needle) in [
        (
            ScaleTargets { peak_power_kw: Some(900.0), top_speed_rpm: Some(4000.0), ..targets },
            "at or above the top speed",
        ),
        (ScaleTargets { base_speed_rpm: Some(5000.0), ..targets }, "peak power is peak torque × base speed"),
        (
            ScaleTargets {
                base_speed_rpm: Some(20000.0),
                top_speed_rpm: None,
                peak_power_kw: None,
                ..targets
            },
            "at or above the top speed",
        ),
    ] {
        let e = scale(&source, &bad).unwrap_err().to_string();
        assert!(e.contains(needle), "{bad:?}: {e}");
    }
}

/// The scaled motor's map as written.
fn scale_map(s: &evld::scale::Scaled) -> evld::sim::EfficiencyMap {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.csv");
    std::fs::write(&path, s.map_csv.as_ref().unwrap()).unwrap();
    evld::io::read_motor_map(&path).unwrap().map
}

/// With two regions, the refit's regions split at the new base speed.
#[test]
fn a_moved_corner_moves_the_regions_boundary() {
    let dir = tempfile::tempdir().unwrap();
    let settings = CalibrateSettings::default()
        .report(false)
        .envelope(data("data/motors/public/advisor_mc_pm100_uqm_envelope.csv"))
        .regions(evld::calibrate::RegionCount::Two);
    let done =
        calibrate(&MapInput::file(data("data/motors/public/advisor_mc_pm100_uqm_grid.csv")), &settings)
            .unwrap();
    let source = dir.path().join("fit.json");
    std::fs::write(&source, done.fit_json().unwrap()).unwrap();
    let s =
        scale(&source, &ScaleTargets { base_speed_rpm: Some(2500.0), ..ScaleTargets::default() }).unwrap();
    let base = s.model.base_speed_radps.unwrap();
    assert!((evld::io::units::radps_to_rpm(base) - 2500.0).abs() < 1e-6, "{base}");
    assert_eq!(s.model.regions.len(), 2);
}

/// A free-signed family's terms are not losses apart: the run books its total only.
#[test]
fn a_poly3_fit_books_its_total_loss_only() {
    let dir = tempfile::tempdir().unwrap();
    let settings = CalibrateSettings::default()
        .report(false)
        .envelope(data("data/motors/public/advisor_mc_pm25_envelope.csv"))
        .model(evld::calibrate::ModelChoice::Family(evld::fit::Family::Poly3));
    let done =
        calibrate(&MapInput::file(data("data/motors/public/advisor_mc_pm25_grid.csv")), &settings).unwrap();
    let path = dir.path().join("fit.json");
    std::fs::write(&path, done.fit_json().unwrap()).unwrap();
    let r = run(&SimulateSettings {
        losses: Losses::FitFile(path),
        gear_ratio: Some(GearRatio::Auto),
        ..SimulateSettings::default()
    });
    assert!(!r.inputs.motor.losses.is_split());
    assert!(
        r.summary.max_copper_loss_w == 0.0
            && r.summary.max_iron_loss_w == 0.0
            && r.summary.max_windage_loss_w == 0.0
    );
    assert!(r.summary.max_total_loss_w > 0.0);
    let rows = evld::simulate::summary::table_5_rows(
        &r.summary,
        r.inputs.settings.driver,
        false,
        r.inputs.motor.losses.is_split(),
        true,
    );
    assert!(
        rows.iter()
            .all(|row| !row[0].contains("copper") && !row[0].contains("iron") && !row[0].contains("windage"))
    );
    assert!(rows.iter().any(|row| row[0] == "loss terms" && row[1].contains("not split")), "{rows:?}");
    let summary: serde_json::Value = serde_json::from_slice(&r.summary_json().unwrap()).unwrap();
    assert!(summary["max_copper_loss_w"].is_null() && summary["max_windage_loss_w"].is_null());
}
