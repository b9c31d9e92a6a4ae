//! One calibration, two regions with continuity, on maps of 123, 10 000 and 1 000 000 points
//! (and 123 points forced through clarabel); and the SEM loss-map assembly.
//!
//! `cargo bench -p evld-fit --bench fit`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use evld_fit::{FitSettings, LossBasis, LossMap, Quadrants, Regions, Solver, Weighting, calibrate};
use evld_sim::{EfficiencyMap, MapPoint};
use std::hint::black_box;

/// A map of about `n` points inside a stand-in-like envelope, thesis losses, rounded to 0.01 pp.
fn map(n: usize) -> EfficiencyMap {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut points = Vec::with_capacity(side * side);
    for i in 1..=side {
        let w = 1250.0 * i as f64 / side as f64;
        let t_max = 80.874_f64.min(27_273.0 / w);
        for l in 1..=side {
            if points.len() == n {
                break;
            }
            let t = t_max * l as f64 / side as f64;
            let p = t * w;
            let loss = 300.0 + 0.35 * t * t + 1.5 * w;
            let eta = ((p / (p + loss)) * 10_000.0).round() / 10_000.0;
            points.push(MapPoint {
                shaft_speed_radps: w,
                torque_nm: t,
                efficiency_frac: eta.clamp(1e-4, 0.9999),
            });
        }
    }
    EfficiencyMap::new(points).unwrap()
}

fn bench(c: &mut Criterion) {
    let basis = LossBasis::thesis(1.0);
    let settings = FitSettings {
        regions: Regions::Two { base_speed_radps: 337.23, continuity: true },
        weighting: Weighting::Uniform,
        ..FitSettings::default()
    };
    let mut group = c.benchmark_group("fit_two_regions_continuity");
    for n in [123_usize, 10_000, 1_000_000] {
        let loss_map = LossMap::from_map(&map(n), Quadrants::Both);
        if n >= 1_000_000 {
            group.sample_size(10);
        }
        group.bench_with_input(BenchmarkId::from_parameter(n), &loss_map, |b, lm| {
            b.iter(|| calibrate(black_box(lm), &basis, &settings).unwrap());
        });
    }
    group.finish();
    // The same small fit forced through clarabel (then polished), for comparison.
    let forced = FitSettings { solver: Solver::Clarabel, ..settings.clone() };
    let small = LossMap::from_map(&map(123), Quadrants::Both);
    c.bench_function("fit_two_regions_continuity_clarabel/123", |b| {
        b.iter(|| calibrate(black_box(&small), &basis, &forced).unwrap());
    });
    let m = map(10_000);
    c.bench_function("sem_loss_map_10000", |b| b.iter(|| LossMap::from_map(black_box(&m), Quadrants::Both)));
}

criterion_group!(benches, bench);
criterion_main!(benches);
