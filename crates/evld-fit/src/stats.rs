//! Small statistics helpers.

/// Two-sided 95 % Student-t quantile t_{0.975, ν}: the t with P(|T| ≤ t) = 0.95 for ν degrees
/// of freedom.
///
/// Up to 1000 degrees of freedom it inverts the exact finite series of P(|T| ≤ t) for
/// integer ν (Abramowitz & Stegun 26.7.3–4) by bisection to the last bit (the series' own
/// rounding grows with its ν/2 terms: 2e-13 at ν = 20 000); above, the Cornish–Fisher
/// expansion to 1/ν⁴ (A&S 26.7.5), within 4e-16 of scipy there. Equal to scipy's
/// `t.ppf(0.975, ν)` to 1e-13 (test).
pub fn student_t_975(dof: usize) -> f64 {
    if dof == 0 {
        return f64::INFINITY;
    }
    if dof > 1000 {
        return cornish_fisher_975(dof as f64);
    }
    let (mut low, mut high) = (0.0_f64, 1.0e3_f64);
    // P(|T| ≤ t) rises with t: halve the bracket until it holds no double between its ends.
    loop {
        let middle = 0.5 * (low + high);
        if middle <= low || middle >= high {
            return middle;
        }
        if probability_within(middle, dof) < 0.95 {
            low = middle;
        } else {
            high = middle;
        }
    }
}

/// P(|T| ≤ t) for Student's t with `dof` degrees of freedom, by the finite series in
/// θ = atan(t/√ν) (A&S 26.7.3 for odd ν, 26.7.4 for even ν).
fn probability_within(t: f64, dof: usize) -> f64 {
    let theta = (t / (dof as f64).sqrt()).atan();
    let (sin, cos) = theta.sin_cos();
    let cos2 = cos * cos;
    if dof % 2 == 1 {
        // (2/π)·(θ + sinθ·cosθ·(1 + (2/3)cos²θ + (2·4)/(3·5)cos⁴θ + … up to cos^{ν−3}θ)).
        let mut sum = 0.0;
        if dof > 1 {
            let (mut term, mut k) = (1.0, 1);
            sum = 1.0;
            while k + 2 < dof {
                term *= cos2 * (k + 1) as f64 / (k + 2) as f64;
                sum += term;
                k += 2;
            }
        }
        std::f64::consts::FRAC_2_PI * (theta + sin * cos * sum)
    } else {
        // sinθ·(1 + (1/2)cos²θ + (1·3)/(2·4)cos⁴θ + … up to cos^{ν−2}θ).
        let (mut term, mut sum, mut k) = (1.0, 1.0, 0);
        while k + 2 < dof {
            term *= cos2 * (k + 1) as f64 / (k + 2) as f64;
            sum += term;
            k += 2;
        }
        sin * sum
    }
}

/// The Cornish–Fisher expansion of t_{0.975, ν} in 1/ν about the normal quantile, to 1/ν⁴.
fn cornish_fisher_975(n: f64) -> f64 {
    let z: f64 = 1.959_963_984_540_054;
    let (z3, z5, z7, z9) = (z.powi(3), z.powi(5), z.powi(7), z.powi(9));
    z + (z3 + z) / (4.0 * n)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * n.powi(3))
        + (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z) / (92_160.0 * n.powi(4))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scipy 1.x `scipy.stats.t.ppf(0.975, ν)`, printed with repr.
    const SCIPY: [(usize, f64); 20] = [
        (1, 12.706_204_736_174_694),
        (2, 4.302_652_729_749_462),
        (3, 3.182_446_305_283_707_8),
        (4, 2.776_445_105_197_793_4),
        (5, 2.570_581_835_636_314_6),
        (7, 2.364_624_251_592_784),
        (10, 2.228_138_851_986_274),
        (29, 2.045_229_642_132_703),
        (30, 2.042_272_456_301_237_8),
        (31, 2.039_513_446_396_408),
        (50, 2.008_559_112_100_761),
        (100, 1.983_971_518_523_551_8),
        (241, 1.969_856_212_596_099),
        (1000, 1.962_339_080_826_408_3),
        (1500, 1.961_546_753_895_018_4),
        (2000, 1.961_150_826_099_437_7),
        (2001, 1.961_150_232_622_441_3),
        (20_000, 1.960_082_605_158_134_8),
        (20_001, 1.960_082_599_227_047_6),
        (1_000_000, 1.959_966_356_814_107),
    ];

    #[test]
    fn t_quantiles_equal_scipy_to_1e_13() {
        for (dof, expected) in SCIPY {
            let t = student_t_975(dof);
            assert!((t - expected).abs() <= 1e-13 * expected, "ν = {dof}: {t} against scipy's {expected}");
        }
        assert!(student_t_975(0).is_infinite());
    }
}
