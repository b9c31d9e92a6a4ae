//! One reference drive: every workflow that drives a motor on the bundled car — calibrate's
//! `--weights cycle` and cycle check, the FASTSim export's use weighting, tune and simulate —
//! gears it alike for a motor that cannot reach the cycle's top speed, and says so; a car
//! given is driven as given.

use evld::calibrate::{CalibrateSettings, MapInput, Weights, calibrate};
use evld::export::{ExportFormat, ExportSettings, export};
use evld::simulate::{SimulateSettings, simulate};
use evld::tune::{TuneRequest, tune};
use std::path::{Path, PathBuf};

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative)
}

/// ADVISOR's ac59 tops out at 8000 rpm: the thesis car's 8.67 cannot reach WLTC class 3b's
/// 131.3 km/h with it; 6.14 does with the 5 % margin.
const NOTE: &str = "gear ratio 8.67 → 6.14 so that 8000 rpm covers 131.3 km/h with a 5 % margin";

#[test]
fn every_workflow_gears_the_bundled_car_alike_and_says_so() {
    let map = data("data/motors/public/advisor_mc_ac59_grid.csv");
    let envelope = data("data/motors/public/advisor_mc_ac59_envelope.csv");
    let settings =
        CalibrateSettings::default().report(false).envelope(envelope.clone()).weights(Weights::Cycle);
    let done = calibrate(&MapInput::file(&map), &settings).unwrap();
    let texts: Vec<&str> = done.run.warnings.iter().chain(&done.warnings).map(|w| w.text.as_str()).collect();
    assert!(texts.contains(&format!("--weights cycle: {NOTE}").as_str()), "{texts:?}");
    assert!(texts.contains(&format!("cycle check: {NOTE}").as_str()), "{texts:?}");
    let geared = done.cycle_check.gear_ratio;
    assert!((geared - 6.14).abs() < 0.005, "{geared}");
    assert!((done.cycle_check.gear_ratio_of_vehicle - 8.67).abs() < 0.005);
    assert_eq!(done.cycle_check.vehicle, "thesis city car (bundled)");

    let run = simulate(&SimulateSettings {
        motor: Some(map.clone()),
        envelope: Some(envelope.clone()),
        report: false,
        ..SimulateSettings::default()
    })
    .unwrap();
    assert!((run.inputs.vehicle.params().gear_ratio - geared).abs() < 1e-12);
    assert!(
        run.inputs
            .warnings
            .iter()
            .chain(&run.warnings)
            .any(|w| w.text.starts_with(&format!("the bundled car: {NOTE}")))
    );

    let tuned = tune(&TuneRequest {
        motor: Some(map.clone()),
        envelope: Some(envelope.clone()),
        ..TuneRequest::default()
    })
    .unwrap();
    assert!(tuned.warnings.iter().any(|w| w.text.contains(NOTE)), "{:?}", tuned.warnings);

    let dir = tempfile::tempdir().unwrap();
    let fit = dir.path().join("fit.json");
    std::fs::write(&fit, done.fit_json().unwrap()).unwrap();
    let out = dir.path().join("fastsim_mc.yaml");
    export(&ExportSettings { out: Some(out.clone()), ..ExportSettings::new(&fit, ExportFormat::Fastsim) })
        .unwrap()
        .commit()
        .unwrap();
    let yaml = std::fs::read_to_string(&out).unwrap();
    assert!(yaml.contains(&format!("({NOTE})")), "{yaml}");

    // The same car given as a file is the user's: driven as given, it cannot reach the top
    // speed (the cycle check is skipped, and says why; `--weights cycle` would be refused).
    let car = data("data/vehicles/thesis_city_car.toml");
    let given = calibrate(
        &MapInput::file(&map),
        &CalibrateSettings { vehicle: Some(car), weights: Weights::Uniform, ..settings },
    )
    .unwrap();
    assert!((given.cycle_check.gear_ratio - 8.67).abs() < 0.005);
    assert!(
        given.cycle_check.skipped.as_deref().is_some_and(|why| why.contains("envelope")),
        "{:?}",
        given.cycle_check
    );
    assert!(!given.run.warnings.iter().chain(&given.warnings).any(|w| w.text.contains(NOTE)));
}
