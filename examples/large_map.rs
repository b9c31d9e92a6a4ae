//! Write a large synthetic CSV motor map (thesis losses, 4-decimal efficiencies) for the
//! large-input benchmarks: `cargo run --release --example large_map -- OUT.csv [SPEEDS] [LOADS] [full]`
//! (default 1000 × 1000 = 1 000 000 points; `full`: every number with 17 significant digits,
//! as numpy's `savetxt` writes them, about 55 MB). Its torque envelope is written beside it,
//! `OUT_envelope.csv` (`speed_rpm,max_torque_nm`, 121 points).

use std::io::Write;

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let out = args.get(1).map_or("target/map_1m.csv", String::as_str);
    let speeds: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let loads: u32 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let full = args.get(4).is_some_and(|s| s == "full");
    let mut f = std::io::BufWriter::new(std::fs::File::create(out)?);
    writeln!(f, "speed_rpm,torque_nm,efficiency_pct")?;
    for i in 1..=speeds {
        let n = 12_000.0 * f64::from(i) / f64::from(speeds);
        let w = n * std::f64::consts::PI / 30.0;
        let t_max = 80.874_f64.min(27_273.0 / w);
        for l in 1..=loads {
            let t = t_max * f64::from(l) / f64::from(loads);
            let p = t * w;
            let eta = 100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w);
            if full {
                writeln!(f, "{n:.16e},{t:.16e},{eta:.16e}")?;
            } else {
                writeln!(f, "{n},{t:.5},{eta:.4}")?;
            }
        }
    }
    f.flush()?;
    let envelope = std::path::Path::new(out).with_extension("").display().to_string() + "_envelope.csv";
    let mut e = std::io::BufWriter::new(std::fs::File::create(envelope)?);
    writeln!(e, "speed_rpm,max_torque_nm")?;
    for i in 0..=120 {
        let n = 100.0 * f64::from(i);
        let w = n * std::f64::consts::PI / 30.0;
        writeln!(e, "{n},{:.6}", if i == 0 { 80.874 } else { 80.874_f64.min(27_273.0 / w) })?;
    }
    e.flush()
}
