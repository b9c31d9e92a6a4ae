//! Whole-process timings of the `evld` binary on the bundled data (outputs written).
//!
//! `cargo bench --bench cli` (criterion medians; the binary is the release build cargo made
//! for this bench).

use criterion::{Criterion, criterion_group, criterion_main};
use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(env!("CARGO_BIN_EXE_evld"))
        .args(args)
        .current_dir(root)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
}

/// A 1000-point CSV map (40 speeds × 25 loads) made with the thesis's loss model.
fn map_1000(dir: &Path) -> String {
    use std::fmt::Write as _;
    let mut text = String::from("speed_rpm,torque_nm,efficiency_pct\n");
    for i in 1..=40 {
        let n = 300.0 * f64::from(i);
        let w = n * std::f64::consts::PI / 30.0;
        let t_max = 80.874_f64.min(27_273.0 / w);
        for l in 1..=25 {
            let t = t_max * f64::from(l) / 25.0;
            let p = t * w;
            let eta = 100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w);
            let _ = writeln!(text, "{n},{t:.4},{eta:.2}");
        }
    }
    let path = dir.join("map1000.csv");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn bench(c: &mut Criterion) {
    let out = std::env::temp_dir().join("evld-bench");
    std::fs::create_dir_all(&out).unwrap();
    let sim = out.join("simulate").display().to_string();
    let cal = out.join("calibrate").display().to_string();
    let mut group = c.benchmark_group("process");
    group.sample_size(30);
    group.bench_function("simulate_wltc3b_model1", |b| b.iter(|| run(&["simulate", "--out", &sim])));
    group.bench_function("calibrate_standin_no_report", |b| {
        b.iter(|| run(&["calibrate", "--no-report", "--out", &cal]));
    });
    group.bench_function("calibrate_standin_with_report", |b| b.iter(|| run(&["calibrate", "--out", &cal])));
    group.bench_function("simulate_wltc3b_no_report", |b| {
        b.iter(|| run(&["simulate", "--no-report", "--out", &sim]));
    });
    group.bench_function("calibrate_standin_two_regions_no_report", |b| {
        b.iter(|| run(&["calibrate", "--regions", "2", "--no-report", "--out", &cal]));
    });
    let map = map_1000(&out);
    let auto = out.join("auto").display().to_string();
    group.bench_function("calibrate_auto_1000_points_no_report", |b| {
        b.iter(|| run(&["calibrate", &map, "--model", "auto", "--no-report", "--out", &auto]));
    });
    let tune = out.join("tune.toml").display().to_string();
    group.bench_function("tune_model1_wltc3b", |b| b.iter(|| run(&["tune", "--out", &tune])));
    group.finish();
    // The whole million-point path (read → fit → loss_map.csv written), on the maps
    // `just bench-vs-scipy` writes (or `cargo run --release --example large_map --
    // target/map_1m_full.csv 1000 1000 full`, and `… target/map_1m_scattered.csv 1000 1000
    // scattered`): 17-digit numbers, their envelope, two regions; a grid and a scattered log.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("million");
    group.sample_size(10);
    for (layout, file) in [("grid", "map_1m_full"), ("scattered", "map_1m_scattered")] {
        let (big, envelope) =
            (root.join(format!("target/{file}.csv")), root.join(format!("target/{file}_envelope.csv")));
        if !(big.exists() && envelope.exists()) {
            eprintln!(
                "million: {layout} skipped, {} is not there (see `just bench-vs-scipy`)",
                big.display()
            );
            continue;
        }
        let (big, envelope) = (big.display().to_string(), envelope.display().to_string());
        let out = out.join(file).display().to_string();
        group.bench_function(format!("calibrate_1m_points_{layout}_envelope_two_regions_no_report"), |b| {
            b.iter(|| {
                run(&[
                    "calibrate",
                    &big,
                    "--envelope",
                    &envelope,
                    "--regions",
                    "2",
                    "--no-report",
                    "--out",
                    &out,
                ]);
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
