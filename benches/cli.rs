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

fn bench(c: &mut Criterion) {
    let out = std::env::temp_dir().join("evld-bench");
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
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
