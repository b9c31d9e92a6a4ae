//! Arbitrary point sets through the whole calibration: an error, or finite coefficients that
//! respect their bounds — never a panic, never NaN.
#![no_main]
use evld_fit::{FitSettings, LossBasis, LossMap, Quadrants, Regions, Weighting, calibrate};
use evld_sim::{EfficiencyMap, MapPoint};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let words: Vec<f64> = data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
    let Some((&mode, rest)) = words.split_first() else { return };
    let points: Vec<MapPoint> = rest
        .chunks_exact(3)
        .map(|c| MapPoint { shaft_speed_radps: c[0], torque_nm: c[1], efficiency_frac: c[2] })
        .collect();
    let Ok(map) = EfficiencyMap::new(points) else { return };
    let loss_map = LossMap::from_map(&map, Quadrants::Both);
    let regions = if mode.is_finite() && mode > 0.0 {
        Regions::Two { base_speed_radps: mode, continuity: mode.fract() < 0.5 }
    } else {
        Regions::One
    };
    let weighting = if mode.is_sign_negative() { Weighting::Relative } else { Weighting::Uniform };
    if let Ok(fit) = calibrate(&loss_map, &LossBasis::thesis(1.0), &FitSettings { regions, weighting, ..FitSettings::default() }) {
        for r in &fit.regions {
            for c in &r.coefficients {
                assert!(c.is_finite() && *c >= 0.0, "coefficient {c}");
            }
        }
    }
});
