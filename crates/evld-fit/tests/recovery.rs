//! Coefficient recovery on generated maps, solver agreement, and rejected inputs.

use approx::assert_relative_eq;
use evld_fit::{
    FitError, FitSettings, LossBasis, LossMap, Quadrants, Reduction, Regions, SolvePath, Solver, Weighting,
    calibrate, cross_check_objectives,
};
use evld_sim::{EfficiencyMap, MapPoint};
use proptest::prelude::*;

/// Envelope of a traction motor like the stand-in: 80 N·m up to 28 kW, 1250 rad/s top.
fn max_torque_nm(w: f64) -> f64 {
    80.0_f64.min(28_000.0 / w)
}

/// A map on 12 speeds × 10 loads per quadrant from a loss function; efficiencies optionally
/// rounded to `round_pct` percentage points, optionally multiplied by (1 + noise).
fn generate(
    loss: impl Fn(f64, f64) -> f64,
    quadrants: &[f64],
    round_pct: Option<f64>,
    mut noise: impl FnMut() -> f64,
) -> EfficiencyMap {
    let mut points = Vec::new();
    for &sign in quadrants {
        for i in 1..=12 {
            let w = 1250.0 * f64::from(i) / 12.0;
            for l in 1..=10 {
                let t = sign * max_torque_nm(w) * f64::from(l) / 10.0;
                let p = (t * w).abs();
                let mut loss_w = loss(t.abs(), w) * (1.0 + noise());
                if sign < 0.0 {
                    loss_w = loss_w.min(0.9 * p);
                }
                let mut eta = if sign > 0.0 { p / (p + loss_w) } else { (p - loss_w) / p };
                if let Some(step) = round_pct {
                    eta = (eta * 100.0 / step).round() * step / 100.0;
                }
                if eta > 0.0 && eta < 1.0 {
                    points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: eta });
                }
            }
        }
    }
    EfficiencyMap::new(points).unwrap()
}

fn thesis_loss(t: f64, w: f64) -> f64 {
    300.0 + 0.35 * t * t + 1.5 * w
}

/// A seeded normal generator (xorshift64* + Box–Muller), so tests are reproducible.
struct Normal(u64);
impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sample(&mut self) -> f64 {
        let (u1, u2) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn two_regions(continuity: bool) -> FitSettings {
    FitSettings {
        regions: Regions::Two { base_speed_radps: 350.0, continuity },
        weighting: Weighting::Uniform,
        ..FitSettings::default()
    }
}

fn assert_objectives_agree(loss_map: &LossMap, basis: &LossBasis, settings: &FitSettings) {
    let (auto, polished, active) = cross_check_objectives(loss_map, basis, settings).unwrap();
    // Objectives are sums of squared W; compare relative to the data's scale where the fit is exact.
    let scale: f64 = loss_map.points.iter().map(|p| p.loss_w * p.loss_w).sum();
    for (name, value) in [("clarabel (polished)", polished), ("the default solver path", auto)] {
        assert!(
            (value - active).abs() <= 1e-8 * value.max(active) + 1e-18 * scale,
            "{name} {value} vs active set {active}"
        );
    }
}

#[test]
fn exact_data_is_recovered_to_1e9_in_every_mode() {
    for quadrants in [&[1.0][..], &[1.0, -1.0][..]] {
        let map = generate(thesis_loss, quadrants, None, || 0.0);
        let loss_map = LossMap::from_map(&map, Quadrants::Both);
        let basis = LossBasis::thesis(1.0);
        for base in [FitSettings::default(), two_regions(true), two_regions(false)] {
            // Both solver paths: the KKT-certified least squares (K_W lands on its bound
            // exactly) and clarabel polished on its active set.
            for solver in [Solver::Auto, Solver::Clarabel] {
                let settings = FitSettings { solver, ..base.clone() };
                let fit = calibrate(&loss_map, &basis, &settings).unwrap();
                for region in &fit.regions {
                    let c = &region.coefficients;
                    assert_relative_eq!(c[0], 300.0, max_relative = 1e-9);
                    assert_relative_eq!(c[1], 0.35, max_relative = 1e-9);
                    assert_relative_eq!(c[2], 1.5, max_relative = 1e-9);
                    assert!(c[3].abs() < 1e-15, "K_W = {}", c[3]);
                    assert!(region.rmse_w < 1e-6);
                }
                match solver {
                    Solver::Auto => assert_eq!(fit.diagnostics.path, SolvePath::KktCertified),
                    Solver::Clarabel => {
                        assert!(matches!(fit.diagnostics.path, SolvePath::Clarabel { polished: true, .. }));
                    }
                }
                assert_eq!(fit.diagnostics.reduction, Reduction::Gram);
                assert_objectives_agree(&loss_map, &basis, &settings);
            }
        }
    }
}

#[test]
fn one_percent_noise_recovers_within_one_percent() {
    let mut rng = Normal(0x5EED_1234_ABCD_0001);
    let map = generate(thesis_loss, &[1.0, -1.0], None, || 0.01 * rng.sample());
    let loss_map = LossMap::from_map(&map, Quadrants::Both);
    let basis = LossBasis::thesis(1.0);
    let fit = calibrate(&loss_map, &basis, &uniform()).unwrap();
    let c = &fit.regions[0].coefficients;
    assert_relative_eq!(c[0], 300.0, max_relative = 0.01);
    assert_relative_eq!(c[1], 0.35, max_relative = 0.01);
    assert_relative_eq!(c[2], 1.5, max_relative = 0.01);
    // The truth lies inside the 95 % intervals.
    let ci = &fit.regions[0].ci95;
    for (j, truth) in [300.0, 0.35, 1.5].iter().enumerate() {
        let half = ci[j].unwrap();
        assert!((c[j] - truth).abs() <= half, "coefficient {j}: {} ± {half} misses {truth}", c[j]);
    }
    assert_objectives_agree(&loss_map, &basis, &uniform());
    assert_objectives_agree(&loss_map, &basis, &two_regions(true));
}

#[test]
fn two_region_truth_needs_two_regions() {
    // Constant-power region: K_I = 1.0, K_W = 2e-7, P_base chosen for continuity at 350 rad/s.
    let wb: f64 = 350.0;
    let p2 = 300.0 + 1.5 * wb - 1.0 * wb - 2e-7 * wb.powi(3);
    let loss = move |t: f64, w: f64| {
        if w <= wb { thesis_loss(t, w) } else { p2 + 0.35 * t * t + w + 2e-7 * w.powi(3) }
    };
    let map = generate(loss, &[1.0, -1.0], Some(0.01), || 0.0);
    let loss_map = LossMap::from_map(&map, Quadrants::Both);
    let basis = LossBasis::thesis(1.0);
    let two = calibrate(&loss_map, &basis, &two_regions(true)).unwrap();
    let (ct, cp) = (&two.regions[0].coefficients, &two.regions[1].coefficients);
    for (got, want) in ct.iter().zip([300.0, 0.35, 1.5]) {
        assert_relative_eq!(*got, want, max_relative = 0.01);
    }
    for (got, want) in cp.iter().zip([p2, 0.35, 1.0, 2e-7]) {
        assert_relative_eq!(*got, want, max_relative = 0.01);
    }
    assert!(two.diagnostics.continuity_max_gap_w.unwrap() < 1e-6);
    let one = calibrate(&loss_map, &basis, &FitSettings::default()).unwrap();
    let rmse_two = (two.regions.iter().map(|r| r.rmse_w.powi(2) * r.points as f64).sum::<f64>()
        / loss_map.points.len() as f64)
        .sqrt();
    assert!(one.regions[0].rmse_w >= 3.0 * rmse_two, "one {} vs two {rmse_two}", one.regions[0].rmse_w);
    assert_objectives_agree(&loss_map, &basis, &two_regions(true));
    assert_objectives_agree(&loss_map, &basis, &two_regions(false));
    assert_objectives_agree(&loss_map, &basis, &FitSettings::default());
}

#[test]
fn relative_weighting_recovers_exact_data() {
    let map = generate(thesis_loss, &[1.0], None, || 0.0);
    let loss_map = LossMap::from_map(&map, Quadrants::Both);
    let settings =
        FitSettings { regions: Regions::One, weighting: Weighting::Relative, ..FitSettings::default() };
    let fit = calibrate(&loss_map, &LossBasis::thesis(1.0), &settings).unwrap();
    assert_relative_eq!(fit.regions[0].coefficients[0], 300.0, max_relative = 1e-9);
    assert_objectives_agree(&loss_map, &LossBasis::thesis(1.0), &settings);
}

#[test]
fn unidentifiable_and_too_small_problems_are_errors() {
    let basis = LossBasis::thesis(1.0);
    let p = |w, t| MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: 0.9 };
    // All at one speed: the constant, ω and ω³ cannot be told apart.
    let map = EfficiencyMap::new((1..=10).map(|l| p(300.0, f64::from(l) * 5.0)).collect()).unwrap();
    let e =
        calibrate(&LossMap::from_map(&map, Quadrants::Both), &basis, &FitSettings::default()).unwrap_err();
    assert!(matches!(e, FitError::Unidentifiable { .. }), "{e}");
    assert!(
        e.to_string().contains("1 distinct speeds")
            && e.to_string().contains("need at least 3 distinct speeds"),
        "{e}"
    );
    // Fewer points than unknowns.
    let map = EfficiencyMap::new(vec![p(100.0, 10.0), p(200.0, 20.0), p(0.0, 5.0)]).unwrap();
    let e =
        calibrate(&LossMap::from_map(&map, Quadrants::Both), &basis, &FitSettings::default()).unwrap_err();
    assert!(e.to_string().contains("2 usable points for 4 unknown"), "{e}");
    // A region with no points.
    let map = generate(thesis_loss, &[1.0], None, || 0.0);
    let settings = FitSettings {
        regions: Regions::Two { base_speed_radps: 5000.0, continuity: true },
        weighting: Weighting::Uniform,
        ..FitSettings::default()
    };
    let e = calibrate(&LossMap::from_map(&map, Quadrants::Both), &basis, &settings).unwrap_err();
    assert!(e.to_string().starts_with("region 'constant_power': 0 usable points"), "{e}");
    let settings = FitSettings {
        regions: Regions::Two { base_speed_radps: f64::NAN, continuity: true },
        weighting: Weighting::Uniform,
        ..FitSettings::default()
    };
    assert!(calibrate(&LossMap::from_map(&map, Quadrants::Both), &basis, &settings).is_err());
}

/// A dense map of `side` × `side` exact points (thesis losses), for the large-map paths.
fn dense_map(side: u32) -> LossMap {
    let mut points = Vec::new();
    for i in 1..=side {
        let w = 1250.0 * f64::from(i) / f64::from(side);
        for l in 1..=side {
            let t = max_torque_nm(w) * f64::from(l) / f64::from(side);
            let p = t * w;
            points.push(MapPoint {
                shaft_speed_radps: w,
                torque_nm: t,
                efficiency_frac: p / (p + thesis_loss(t, w)),
            });
        }
    }
    LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Both)
}

#[test]
fn an_ill_conditioned_design_is_reduced_by_qr_and_still_recovered() {
    // ω, ω^1.25 and ω^1.5 are nearly collinear over the map's speeds: the scaled design's
    // condition number is far above the 1e3 up to which the one-pass Gram reduction is used.
    let truth = [300.0, 0.35, 1.5, 0.2, 0.02];
    let loss = |t: f64, w: f64| {
        truth[0] + truth[1] * t * t + truth[2] * w + truth[3] * w.powf(1.25) + truth[4] * w.powf(1.5)
    };
    let map = generate(loss, &[1.0], None, || 0.0);
    let loss_map = LossMap::from_map(&map, Quadrants::Both);
    let basis = LossBasis::custom("1, T^2, w, w^1.25, w^1.5").unwrap();
    let fit = calibrate(&loss_map, &basis, &uniform()).unwrap();
    assert_eq!(fit.diagnostics.reduction, Reduction::Qr, "condition {}", fit.regions[0].condition_number);
    assert!(fit.regions[0].condition_number > 1e3);
    for (got, want) in fit.regions[0].coefficients.iter().zip(truth) {
        assert_relative_eq!(*got, want, max_relative = 1e-6);
    }
}

#[test]
fn shuffled_points_mix_regions_within_blocks_and_change_nothing() {
    // Sorted by speed, almost every block of 64 points lies in one region; shuffled, every
    // block mixes both, and the masked path must give the same fit.
    let sorted = dense_map(60);
    let mut shuffled = sorted.clone();
    let mut rng = Normal(0xB10C_5EED);
    for i in (1..shuffled.points.len()).rev() {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let j = (rng.uniform() * (i + 1) as f64) as usize;
        shuffled.points.swap(i, j.min(i));
    }
    let basis = LossBasis::thesis(1.0);
    let settings = two_regions(true);
    let a = calibrate(&sorted, &basis, &settings).unwrap();
    let b = calibrate(&shuffled, &basis, &settings).unwrap();
    for (ra, rb) in a.regions.iter().zip(&b.regions) {
        assert_eq!(ra.points, rb.points);
        for (x, y) in ra.coefficients.iter().zip(&rb.coefficients) {
            // K_W is 0 in truth: compare at the scale of its loss, K_W·ω_max³ < 1e-9 W.
            assert!((x - y).abs() <= 1e-10 * x.abs() + 1e-18, "{x} vs {y}");
        }
        assert_relative_eq!(ra.rmse_w, rb.rmse_w, epsilon = 1e-9);
    }
}

#[test]
fn a_large_map_is_reduced_in_parallel_chunks_and_recovered_exactly() {
    // 400² = 160 000 points: above the parallel threshold, three chunks merged in order.
    let loss_map = dense_map(400);
    let basis = LossBasis::thesis(1.0);
    for settings in [FitSettings::default(), two_regions(true)] {
        let fit = calibrate(&loss_map, &basis, &settings).unwrap();
        let total: usize = fit.regions.iter().map(|r| r.points).sum();
        assert_eq!(total, 160_000);
        for region in &fit.regions {
            let c = &region.coefficients;
            assert_relative_eq!(c[0], 300.0, max_relative = 1e-9);
            assert_relative_eq!(c[1], 0.35, max_relative = 1e-9);
            assert_relative_eq!(c[2], 1.5, max_relative = 1e-9);
            assert!(region.rmse_w < 1e-6 && region.max_abs_residual_w < 1e-5);
        }
        // Twice the same input, the same bits (the chunks are fixed, not per thread).
        let again = calibrate(&loss_map, &basis, &settings).unwrap();
        assert_eq!(fit.regions, again.regions);
    }
}

#[test]
fn kkt_certified_and_clarabel_agree_where_a_bound_is_active() {
    // Rounded to 0.01 pp like a datasheet: K_W's unconstrained estimate is negative, so the
    // certified path must hold it at 0 and match clarabel.
    let map = generate(thesis_loss, &[1.0, -1.0], Some(0.01), || 0.0);
    let loss_map = LossMap::from_map(&map, Quadrants::Both);
    let basis = LossBasis::thesis(1.0);
    let mut bound_active = false;
    for base in [FitSettings::default(), two_regions(true), two_regions(false)] {
        let auto = calibrate(&loss_map, &basis, &base).unwrap();
        let forced =
            calibrate(&loss_map, &basis, &FitSettings { solver: Solver::Clarabel, ..base.clone() }).unwrap();
        assert!(matches!(forced.diagnostics.path, SolvePath::Clarabel { .. }));
        bound_active |= auto.regions.iter().any(|r| r.at_bound.iter().any(|b| *b));
        for (ra, rc) in auto.regions.iter().zip(&forced.regions) {
            // Coefficients agree to 1e-9 of their contribution at the top speed (K_W sits at
            // a degenerate bound: clarabel may leave it at 1e-18 instead of 0).
            for (x, y) in ra.coefficients.iter().zip(&rc.coefficients) {
                assert!((x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-15, "{x} vs {y}");
            }
        }
        assert_relative_eq!(auto.diagnostics.objective, forced.diagnostics.objective, max_relative = 1e-9);
    }
    assert!(bound_active, "no setting had an active bound: the test would not test the certificate");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_coefficients_are_recovered_and_scale(
        p_base in 10.0..2000.0_f64,
        k_t in 0.01..2.0_f64,
        k_i in 0.0..5.0_f64,
        k_w in 0.0..5e-7_f64,
        s in 0.1..10.0_f64,
    ) {
        let truth = [p_base, k_t, k_i, k_w];
        let loss = |t: f64, w: f64| p_base + k_t * t * t + k_i * w + k_w * w.powi(3);
        let map = generate(loss, &[1.0], None, || 0.0);
        let loss_map = LossMap::from_map(&map, Quadrants::Both);
        let basis = LossBasis::thesis(1.0);
        let fit = calibrate(&loss_map, &basis, &FitSettings::default()).unwrap();
        for (got, want) in fit.regions[0].coefficients.iter().zip(truth) {
            prop_assert!((got - want).abs() <= 1e-7 * want.abs() + 1e-9 * p_base / 1250.0_f64.powi(3) * 1e3, "{got} vs {want}");
        }
        // Scaling every loss by s scales every coefficient by s.
        let mut scaled = loss_map.clone();
        for p in &mut scaled.points { p.loss_w *= s; }
        let fit_s = calibrate(&scaled, &basis, &FitSettings::default()).unwrap();
        for (a, b) in fit_s.regions[0].coefficients.iter().zip(&fit.regions[0].coefficients) {
            prop_assert!((a - s * b).abs() <= 1e-8 * (s * b).abs() + 1e-12, "{a} vs {}", s * b);
        }
        // Point order does not matter.
        let mut reversed = loss_map.clone();
        reversed.points.reverse();
        let fit_r = calibrate(&reversed, &basis, &FitSettings::default()).unwrap();
        for (a, b) in fit_r.regions[0].coefficients.iter().zip(&fit.regions[0].coefficients) {
            prop_assert!((a - b).abs() <= 1e-9 * b.abs() + 1e-15, "{a} vs {b}");
        }
    }
}

/// Uniform weights: the loss error in W, the premise of the noise and conditioning tests
/// (the library's default weights each point's efficiency error).
fn uniform() -> FitSettings {
    FitSettings { weighting: Weighting::Uniform, ..FitSettings::default() }
}
