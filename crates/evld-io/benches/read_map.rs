//! Reading a 1 000 000-point CSV map with 17 significant digits a number (about 63 MB, as
//! numpy's `savetxt` writes), and the same map with `;` and decimal commas.
//!
//! `cargo bench -p evld-io --bench read_map` (criterion medians of 10 samples).

use criterion::{Criterion, criterion_group, criterion_main};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// 1000 speeds × 1000 loads of the thesis's loss model, every number as `{:.16e}`.
fn write_map(dir: &Path, name: &str, delimiter: char, decimal_comma: bool) -> PathBuf {
    let path = dir.join(name);
    if path.exists() {
        return path;
    }
    let mut text = format!("speed_rpm{delimiter}torque_nm{delimiter}efficiency_pct\n");
    for i in 1..=1000 {
        let n = 12.0 * f64::from(i);
        let w = n * std::f64::consts::PI / 30.0;
        let t_max = 80.874_f64.min(27_273.0 / w);
        for l in 1..=1000 {
            let t = t_max * f64::from(l) / 1000.0;
            let p = t * w;
            let eta = 100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w);
            let line = format!("{n:.16e}{delimiter}{t:.16e}{delimiter}{eta:.16e}");
            let _ = writeln!(text, "{}", if decimal_comma { line.replace('.', ",") } else { line });
        }
    }
    std::fs::write(&path, text).unwrap();
    path
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join("evld-bench-read");
    std::fs::create_dir_all(&dir).unwrap();
    let comma = write_map(&dir, "map_1m_17digits.csv", ',', false);
    let semicolon = write_map(&dir, "map_1m_17digits_semicolon.csv", ';', true);
    let mut group = c.benchmark_group("read_map");
    group.sample_size(10);
    group.bench_function("csv_1m_points_17_digits", |b| b.iter(|| evld_io::read_motor_map(&comma).unwrap()));
    group.bench_function("csv_1m_points_17_digits_semicolon_decimal_comma", |b| {
        b.iter(|| evld_io::read_motor_map(&semicolon).unwrap());
    });
    group.finish();
    // The number parser alone, on the same kind of cells: fast-float2 (what the reader uses)
    // against std's `str::parse` (the same Eisel–Lemire algorithm), 300 000 cells a sample.
    let cells: Vec<String> = (0..300_000_u32)
        .map(|i| {
            let x = 1.0 + f64::from(i) * 0.012_345_678_9;
            if i % 3 == 0 { format!("{x:.16e}") } else { format!("{:.4}", x * 7.0) }
        })
        .collect();
    let mut group = c.benchmark_group("parse_f64");
    group.sample_size(30);
    group.bench_function("fast_float2", |b| {
        b.iter(|| cells.iter().map(|c| fast_float2::parse::<f64, _>(c.as_bytes()).unwrap()).sum::<f64>());
    });
    group.bench_function("std", |b| b.iter(|| cells.iter().map(|c| c.parse::<f64>().unwrap()).sum::<f64>()));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
