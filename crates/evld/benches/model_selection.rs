//! `--model auto --regions 2` (every family with two regions, 5-fold and leave-one-speed-out
//! cross-validation) on every public ADVISOR map with its envelope and on both digitized
//! exports, the calibration alone (no report, nothing written): the issue's ≤ 1 s a map.
//!
//! `cargo bench -p evld --bench model_selection` (criterion, 10 samples a map).

use criterion::{Criterion, criterion_group, criterion_main};
use evld::calibrate::{CalibrateSettings, MapInput, ModelChoice, ReaderSettings, RegionCount, calibrate};
use std::path::{Path, PathBuf};

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative)
}

fn selection(c: &mut Criterion) {
    let auto = CalibrateSettings {
        model: ModelChoice::Auto,
        regions: Some(RegionCount::Two),
        report: false,
        ..CalibrateSettings::default()
    };
    let mut maps: Vec<(String, PathBuf, CalibrateSettings)> = Vec::new();
    for name in ["ac25", "ac59", "pm100_uqm", "pm25", "pm32", "prius_jpn"] {
        let settings = CalibrateSettings {
            envelope: Some(data(&format!("data/motors/public/advisor_mc_{name}_envelope.csv"))),
            ..auto.clone()
        };
        maps.push((
            name.to_owned(),
            data(&format!("data/motors/public/advisor_mc_{name}_grid.csv")),
            settings,
        ));
    }
    for name in ["advisor_mc_pm25_wpd", "advisor_mc_prius_jpn_wpd_named"] {
        let reader =
            ReaderSettings { units: Some("speed=rpm,torque=Nm".into()), ..ReaderSettings::default() };
        let settings = CalibrateSettings { reader, ..auto.clone() };
        maps.push((name.to_owned(), data(&format!("data/motors/digitized/{name}.csv")), settings));
    }
    let mut group = c.benchmark_group("model_auto_two_regions");
    group.sample_size(10);
    for (name, map, settings) in &maps {
        group.bench_function(name.as_str(), |b| {
            b.iter(|| calibrate(&MapInput::file(map), settings).unwrap());
        });
    }
    group.finish();
}

criterion_group!(benches, selection);
criterion_main!(benches);
