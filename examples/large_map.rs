//! Write a large synthetic CSV motor map (thesis losses) for the large-input benchmarks:
//! `cargo run --release --example large_map -- OUT.csv [SPEEDS] [LOADS] [full|scattered]`
//! (default 1000 × 1000 = 1 000 000 points on a grid, 4-decimal efficiencies; `full`: every
//! number with 17 significant digits, as numpy's `savetxt` writes them, about 55 MB;
//! `scattered`: SPEEDS × LOADS points at random speeds and torques under the envelope, as a
//! dyno logger writes them (every point its own speed), 17 significant digits, reproducible:
//! the same seed every run). Its torque envelope is written beside it, `OUT_envelope.csv`
//! (`speed_rpm,max_torque_nm`, 121 points).

use std::io::Write;

/// The stand-in's envelope: 80.874 N·m up to its corner, then 27.273 kW.
fn max_torque_nm(speed_radps: f64) -> f64 {
    80.874_f64.min(27_273.0 / speed_radps)
}

/// The thesis losses' efficiency [%] at a motoring point.
fn efficiency_pct(torque_nm: f64, speed_radps: f64) -> f64 {
    let p = torque_nm * speed_radps;
    100.0 * p / (p + 300.0 + 0.35 * torque_nm * torque_nm + 1.5 * speed_radps)
}

/// splitmix64: a fixed, dependency-free stream of uniform numbers in (0, 1].
struct Uniform(u64);

impl Uniform {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
}

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let out = args.get(1).map_or("target/map_1m.csv", String::as_str);
    let speeds: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let loads: u32 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let layout = args.get(4).map_or("", String::as_str);
    let mut f = std::io::BufWriter::new(std::fs::File::create(out)?);
    writeln!(f, "speed_rpm,torque_nm,efficiency_pct")?;
    if layout == "scattered" {
        let mut uniform = Uniform(0x5EED_2026_1225);
        for _ in 0..u64::from(speeds) * u64::from(loads) {
            let n = 12_000.0 * uniform.next();
            let w = n * std::f64::consts::PI / 30.0;
            let t = max_torque_nm(w) * uniform.next();
            writeln!(f, "{n:.16e},{t:.16e},{:.16e}", efficiency_pct(t, w))?;
        }
    } else {
        for i in 1..=speeds {
            let n = 12_000.0 * f64::from(i) / f64::from(speeds);
            let w = n * std::f64::consts::PI / 30.0;
            for l in 1..=loads {
                let t = max_torque_nm(w) * f64::from(l) / f64::from(loads);
                let eta = efficiency_pct(t, w);
                if layout == "full" {
                    writeln!(f, "{n:.16e},{t:.16e},{eta:.16e}")?;
                } else {
                    writeln!(f, "{n},{t:.5},{eta:.4}")?;
                }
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
        writeln!(e, "{n},{:.6}", if i == 0 { 80.874 } else { max_torque_nm(w) })?;
    }
    e.flush()
}
