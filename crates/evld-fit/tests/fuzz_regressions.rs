//! Inputs the fuzzer (fuzz/fuzz_targets/calibrate_points.rs) found, kept as regression tests.
//! Each is named after the crash file; the bytes are the fuzzer's: one f64 setting the region
//! mode, then (ω, T, η) triples.

use evld_fit::{FitError, FitSettings, LossBasis, LossMap, Quadrants, Regions, Weighting, calibrate};
use evld_sim::{EfficiencyMap, MapPoint};

fn run(bytes: &[u8]) -> Result<Vec<f64>, FitError> {
    let words: Vec<f64> = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    let (&mode, rest) = words.split_first().unwrap();
    let points = rest
        .chunks_exact(3)
        .map(|c| MapPoint { shaft_speed_radps: c[0], torque_nm: c[1], efficiency_frac: c[2] })
        .collect();
    let map = EfficiencyMap::new(points).unwrap();
    let regions = if mode > 0.0 {
        Regions::Two { base_speed_radps: mode, continuity: mode.fract() < 0.5 }
    } else {
        Regions::One
    };
    let fit = calibrate(
        &LossMap::from_map(&map, Quadrants::Both),
        &LossBasis::thesis(1.0),
        &FitSettings { regions, weighting: Weighting::Uniform, ..FitSettings::default() },
    )?;
    Ok(fit.regions.iter().flat_map(|r| r.coefficients.clone()).collect())
}

/// A point with η = 2.5e-306: P·(1/η − 1) overflows to infinity. Found as "coefficient inf".
#[test]
fn crash_3cf900f0_tiny_efficiency_overflows_the_sem_loss() {
    let e = run(include_bytes!("crash-3cf900f0.bin")).unwrap_err();
    assert!(matches!(e, FitError::NonFinite { map_index: 11, .. }), "{e}");
    assert!(
        e.to_string().contains("SEM loss") && e.to_string().contains("beyond what double-precision"),
        "{e}"
    );
}

/// Finite but huge losses whose squares overflow in the QR reduction.
#[test]
fn losses_near_f64_max_are_refused_not_fitted() {
    let mut points = Vec::new();
    for n in 1..=5 {
        for l in 1..=5 {
            let (w, t) = (f64::from(n) * 1e100, f64::from(l) * 1e100);
            points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: 0.5 });
        }
    }
    let map = EfficiencyMap::new(points).unwrap();
    let e = calibrate(
        &LossMap::from_map(&map, Quadrants::Both),
        &LossBasis::thesis(1.0),
        &FitSettings { weighting: Weighting::Uniform, ..FitSettings::default() },
    )
    .unwrap_err();
    assert!(matches!(e, FitError::NonFinite { .. } | FitError::NonFiniteSolution(_)), "{e}");
}

/// Torques of 3·10⁶ N·m with η = 1.4e-5 (losses ~1e14 W beside ~1e3 W): clarabel met the
/// bound only to its tolerance and returned K = −3.5e-5. Found as "coefficient -0.0000347".
#[test]
fn crash_a1a12fce_bound_met_only_to_solver_tolerance() {
    // The violation is within clarabel's tolerance: it is projected onto the bound, so the
    // fit succeeds and every coefficient is finite and ≥ 0.
    let coefficients = run(include_bytes!("crash-a1a12fce.bin")).unwrap();
    assert_eq!(coefficients.len(), 8);
    for c in coefficients {
        assert!(c.is_finite() && c >= 0.0, "coefficient {c}");
    }
}
