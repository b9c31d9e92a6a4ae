//! A 10 000-point design sweep: the bundled car's gear ratio over WLTC class 3b with the
//! stand-in motor and the thesis's losses, every point a full simulation (rayon, all cores).
//!
//! `cargo bench -p evld --bench sweep` (criterion; runs per second = 10 000 / the median).

use criterion::{Criterion, criterion_group, criterion_main};
use evld::simulate::SimulateSettings;
use evld::sweep::{SweepAxis, SweepVariable, sweep};

fn sweep_10k(c: &mut Criterion) {
    // 5 to 9.5: the stand-in (12 000 rpm) reaches WLTC 3b's top speed up to about 9.7.
    let ratios: Vec<f64> = (0..10_000).map(|i| 5.0 + 4.5 * f64::from(i) / 10_000.0).collect();
    let axes = [SweepAxis { variable: SweepVariable::GearRatio, values: ratios }];
    let base = SimulateSettings { report: false, ..SimulateSettings::default() };
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("wltc_3b_10000_gear_ratios", |b| {
        b.iter(|| {
            let (_, points) = sweep(&base, &axes, &|| {}).unwrap();
            assert_eq!(points.iter().filter(|p| p.outcome.is_ok()).count(), 10_000);
        });
    });
    group.finish();
}

criterion_group!(benches, sweep_10k);
criterion_main!(benches);
