//! The sweep and the exports as a library: typed results, no binary.

use evld::calibrate::{CalibrateSettings, MapInput, calibrate};
use evld::export::{ExportFormat, ExportSettings, export};
use evld::simulate::{GearRatio, SimulateSettings, simulate};
use evld::sweep::{SweepAxis, SweepVariable, best, sweep};
use std::path::{Path, PathBuf};

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative)
}

/// A sweep's point is the simulation of its settings: the same figures (one RunFigures) as
/// `simulate` with that gear ratio, and the best is the lowest consumption that followed.
#[test]
fn a_sweep_point_is_the_simulation_of_its_settings() {
    let base = SimulateSettings { report: false, ..SimulateSettings::default() };
    let axes = [SweepAxis { variable: SweepVariable::GearRatio, values: vec![7.5, 8.67, 10.0] }];
    let (_, points) = sweep(&base, &axes, &|| ()).unwrap();
    assert_eq!(points.len(), 3);
    let run =
        simulate(&SimulateSettings { gear_ratio: Some(GearRatio::Given(8.67)), ..base.clone() }).unwrap();
    let point = points[1].outcome.as_ref().unwrap();
    assert_eq!(point, &run.figures);
    let (chosen, followed) = best(&points).unwrap();
    let ran: Vec<_> = points.iter().filter_map(|p| p.outcome.as_ref().ok()).collect();
    let candidates: Vec<_> = ran.iter().filter(|r| !followed || r.trace_misses.is_empty()).collect();
    assert_eq!(followed, ran.iter().any(|r| r.trace_misses.is_empty()));
    let lowest = candidates.iter().map(|r| r.consumption_wh_per_km).fold(f64::INFINITY, f64::min);
    assert!((chosen.outcome.as_ref().unwrap().consumption_wh_per_km - lowest).abs() < 1e-12);
}

/// Every export format of the stand-in's fit: files named by the format, each saying where
/// it comes from (the map's SHA-256), the JSON one the fit's model itself.
#[test]
fn every_export_format_writes_its_files_with_their_provenance() {
    let done = calibrate(
        &MapInput::file(data("data/motors/s3m3_standin.xlsx")),
        &CalibrateSettings::default().report(false),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let fit = dir.path().join("fit.json");
    let fit_json = done.fit_json().unwrap();
    std::fs::write(&fit, &fit_json).unwrap();
    let sha = serde_json::from_slice::<serde_json::Value>(&fit_json).unwrap()["input"]["sha256"]
        .as_str()
        .unwrap()
        .to_owned();
    for format in [
        ExportFormat::Matlab,
        ExportFormat::Python,
        ExportFormat::LutCsv,
        ExportFormat::LutXlsx,
        ExportFormat::Mat,
        ExportFormat::Fastsim,
        ExportFormat::Fastsim3,
        ExportFormat::Json,
    ] {
        let out = dir.path().join(format!("{format:?}")).join(format.default_name());
        let set =
            export(&ExportSettings { out: Some(out.clone()), ..ExportSettings::new(&fit, format) }).unwrap();
        let written = set.commit().unwrap();
        assert!(!written.is_empty(), "{format:?}");
        let text_like = !matches!(format, ExportFormat::LutXlsx | ExportFormat::Mat | ExportFormat::Json);
        if text_like {
            let first = std::fs::read_to_string(&written[0]).unwrap();
            assert!(first.contains(&sha), "{format:?}: {} lacks the map's SHA-256", written[0].display());
        }
        if format == ExportFormat::Json {
            let model: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&written[0]).unwrap()).unwrap();
            let fitted: serde_json::Value = serde_json::from_slice(&fit_json).unwrap();
            assert_eq!(model["regions"], fitted["model"]["regions"]);
        }
    }
}
