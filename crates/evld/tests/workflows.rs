//! The workflows as a library user calls them: typed settings in, typed results, errors and
//! warnings out, nothing printed.

use evld::calibrate::{CalibrateSettings, MapInput, ModelChoice, RegionCount, calibrate};
use evld::simulate::{Losses, SimulateSettings, simulate};
use evld::{Error, WarningKind};
use std::path::{Path, PathBuf};

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative)
}

fn quiet() -> CalibrateSettings {
    CalibrateSettings::default().report(false)
}

#[test]
fn the_stand_in_calibrates_to_the_thesis_coefficients() {
    let done = calibrate(&MapInput::file(data("data/motors/s3m3_standin.xlsx")), &quiet()).unwrap();
    let c = &done.fit.regions[0].coefficients;
    for (got, want) in c.iter().zip([300.0, 0.35, 1.5]) {
        assert!((got - want).abs() < 1e-3 * want, "{c:?}");
    }
    // The one caveat of the stand-in: K_W's interval contains 0.
    assert!(done.warnings.iter().any(|w| w.kind == WarningKind::Caveat && w.text.contains("k_w")));
    assert!(done.report.is_none());
    let json: serde_json::Value = serde_json::from_slice(&done.fit_json().unwrap()).unwrap();
    assert_eq!(json["model"]["regions"][0]["coefficients"]["p_base_w"].as_f64(), Some(c[0]));
}

/// Points in memory follow the file's rules and give the file's fit, to the last bit.
#[test]
fn arrays_in_memory_give_the_files_fit() {
    let path = data("data/motors/public/advisor_mc_pm25_long.csv");
    let envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv");
    let settings = quiet()
        .envelope(envelope)
        .model(ModelChoice::Family(evld::fit::Family::Thesis))
        .regions(RegionCount::Two);
    let from_file = calibrate(&MapInput::file(&path), &settings).unwrap();
    let read = evld::io::read_motor_map(&path).unwrap();
    let points = read.map.points();
    let rpm: Vec<f64> = points.iter().map(|p| evld::io::units::radps_to_rpm(p.shaft_speed_radps)).collect();
    let torque: Vec<f64> = points.iter().map(|p| p.torque_nm).collect();
    let eta: Vec<f64> = points.iter().map(|p| p.efficiency_frac).collect();
    let map =
        evld::io::motor_map_from_arrays(&rpm, &torque, &eta, false, evld::io::Duplicates::Error).unwrap();
    let input = MapInput::Read { map: Box::new(map), name: "arrays".into() };
    let from_arrays = calibrate(&input, &settings).unwrap();
    for (a, b) in from_file.fit.regions.iter().zip(&from_arrays.fit.regions) {
        for (x, y) in a.coefficients.iter().zip(&b.coefficients) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(1e-300), "{x} vs {y}");
        }
    }
    assert_ne!(from_file.sha256, from_arrays.sha256);
}

#[test]
fn settings_are_refused_before_any_file_is_read_and_errors_locate_the_cell() {
    let bad = CalibrateSettings { envelope_tolerance_pct: -1.0, ..quiet() };
    let e = calibrate(&MapInput::file("/no/such/map.csv"), &bad).unwrap_err();
    assert!(matches!(e, Error::Invalid(_)) && e.to_string().contains("--envelope-tolerance -1"), "{e}");
    let e = CalibrateSettings::default().model(ModelChoice::Custom).validate().unwrap_err();
    assert!(e.to_string().contains("--terms"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("bad.csv");
    std::fs::write(&map, "speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n2000,x,91\n").unwrap();
    let e = calibrate(&MapInput::file(&map), &quiet()).unwrap_err();
    let text = e.chain_text();
    assert!(text.starts_with("reading the motor map: "), "{text}");
    assert!(text.contains("bad.csv") && text.contains("row 3"), "{text}");
    // In memory, a row is the array index + 1.
    let e = evld::io::motor_map_from_arrays(
        &[1000.0, 2000.0],
        &[10.0, 20.0],
        &[0.9, 1.7],
        false,
        evld::io::Duplicates::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains(evld::io::ARRAYS_LABEL) && e.to_string().contains("row 2"), "{e}");
}

#[test]
fn the_default_simulation_is_the_thesis_setup_and_a_given_cycle_is_the_file() {
    let run = simulate(&SimulateSettings { report: false, ..SimulateSettings::default() }).unwrap();
    assert!(run.inputs.thesis_setup);
    // The printed program's mode gives the thesis's Table 5: max speed 117.1 km/h.
    let thesis =
        simulate(&SimulateSettings { thesis: true, report: false, ..SimulateSettings::default() }).unwrap();
    let speed_kmh = thesis.summary.max_speed_mps * 3.6;
    assert!((speed_kmh - 117.1).abs() < 0.05, "{speed_kmh}");
    let cycle = evld::io::read_cycle(&data("data/cycles/wltc_class3b.csv")).unwrap();
    let given = SimulateSettings { given_cycle: Some(cycle), report: false, ..SimulateSettings::default() };
    let again = simulate(&given).unwrap();
    assert_eq!(again.trace_csv(), run.trace_csv());
    assert!(again.inputs.thesis_setup, "a cycle equal to the bundled one is the thesis's setup");
    let e = Losses::parse("300,0.35").unwrap_err();
    assert!(e.to_string().contains("four numbers"), "{e}");
}

/// Scaling keeps the efficiency at corresponding points, to 1e-12, for every family (poly3's
/// normalised terms and two regions among them); the copper terms alone follow the winding.
#[test]
fn a_scaled_model_keeps_the_efficiency_at_corresponding_points() {
    let map = data("data/motors/public/advisor_mc_pm25_grid.csv");
    let envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv");
    for (family, regions) in
        [("thesis", RegionCount::Two), ("poly3", RegionCount::One), ("polito", RegionCount::Two)]
    {
        let settings = quiet()
            .envelope(envelope.clone())
            .regions(regions)
            .model(ModelChoice::from_name(family).unwrap());
        let done = calibrate(&MapInput::file(&map), &settings).unwrap();
        let text = String::from_utf8(done.fit_json().unwrap()).unwrap();
        let model = evld::fit_file::parse_fit_file(&text, Path::new("fit.json")).unwrap().model;
        let (s_t, s_w) = (1.3, 0.7);
        let (a, b) = (model.losses("a").unwrap(), model.scaled(s_t, s_w).losses("b").unwrap());
        let mut worst: f64 = 0.0;
        for i in 1..=20 {
            for j in -10..=10 {
                let (t, w) = (f64::from(j) * 9.0, f64::from(i) * 30.0);
                if j == 0 {
                    continue;
                }
                let eta = |l: &evld::fit::FittedLosses, t: f64, w: f64| {
                    evld::sim::motor_efficiency_frac(t * w, l.loss_w(t, w)).unwrap()
                };
                let (e, e_scaled) = (eta(&a, t, w), eta(&b, s_t * t, s_w * w));
                worst = worst.max((e - e_scaled).abs());
            }
        }
        assert!(worst <= 1e-12, "{family}: {worst:e}");
    }
}

/// Issue 38: the report changes no number — fit.json and the warnings are the same with and
/// without it (the cycle check runs in `calibrate` either way).
#[test]
fn a_report_changes_nothing_in_fit_json_or_the_warnings() {
    let pm25 = data("data/motors/public/advisor_mc_pm25_grid.csv");
    let envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv");
    let runs = [
        (MapInput::file(data("data/motors/s3m3_standin.xlsx")), CalibrateSettings::default()),
        (
            MapInput::file(&pm25),
            CalibrateSettings { envelope: Some(envelope), ..CalibrateSettings::default() },
        ),
    ];
    for (input, settings) in runs {
        let with = calibrate(&input, &settings.clone().report(true)).unwrap();
        let without = calibrate(&input, &settings.report(false)).unwrap();
        assert!(with.report.is_some() && without.report.is_none());
        let json: serde_json::Value = serde_json::from_slice(&without.fit_json().unwrap()).unwrap();
        assert!(json["cycle_check"]["energy_deviation_frac"].is_number(), "{}", json["cycle_check"]);
        assert!(with.fit_json().unwrap() == without.fit_json().unwrap(), "fit.json differs");
        let texts =
            |c: &evld::calibrate::Calibrated| c.warnings.iter().map(|w| w.text.clone()).collect::<Vec<_>>();
        assert_eq!(texts(&with), texts(&without));
    }
}

/// `standin`: the three stand-in files, regenerated, are the committed ones byte for byte
/// (nothing is written before the set is committed).
#[test]
fn the_stand_in_is_regenerated_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let set = evld::standin::standin_outputs(dir.path()).unwrap();
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing written before the commit");
    let written = set.commit().unwrap();
    assert_eq!(written.len(), 3);
    for name in ["s3m3_standin.xlsx", "s3m3_standin_map.csv", "s3m3_standin_envelope.csv"] {
        let fresh = std::fs::read(dir.path().join(name)).unwrap();
        let committed = std::fs::read(data(&format!("data/motors/{name}"))).unwrap();
        assert!(
            fresh == committed,
            "{name} differs from the committed file: run `cargo run --release -- standin`"
        );
    }
}

/// `bundled --extract`: every bundled file under its path in the repository's `data/`, with
/// that file's bytes.
#[test]
fn the_bundled_files_extract_to_their_data_paths() {
    let dir = tempfile::tempdir().unwrap();
    let written = evld::bundled::extract_outputs(dir.path()).commit().unwrap();
    assert_eq!(written.len(), evld::io::source::BUNDLED_FILES.len());
    for file in evld::io::source::BUNDLED_FILES {
        let path = file.relative_path();
        let extracted = std::fs::read(dir.path().join(path)).unwrap();
        assert!(extracted == std::fs::read(data(&format!("data/{path}"))).unwrap(), "{path}");
    }
}
