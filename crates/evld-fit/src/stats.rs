//! Small statistics helpers.

/// Two-sided 95 % Student-t quantile t_{0.975, ν}.
///
/// Table for ν ≤ 30 (3 decimals), Cornish–Fisher expansion (Abramowitz & Stegun 26.7.5)
/// above, which is accurate to better than 1e-4 there.
pub fn student_t_975(dof: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042,
    ];
    if dof == 0 {
        return f64::INFINITY;
    }
    if let Some(&t) = TABLE.get(dof - 1) {
        return t;
    }
    let z: f64 = 1.959_963_984_540_054;
    let n = dof as f64;
    let (z3, z5, z7, z9) = (z.powi(3), z.powi(5), z.powi(7), z.powi(9));
    z + (z3 + z) / (4.0 * n)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * n.powi(3))
        + (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z) / (92_160.0 * n.powi(4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles() {
        assert!((student_t_975(10) - 2.228).abs() < 1e-9);
        assert!((student_t_975(31) - 2.0395).abs() < 2e-4);
        assert!((student_t_975(120) - 1.9799).abs() < 1e-4);
        assert!((student_t_975(1_000_000) - 1.96).abs() < 1e-3);
    }
}
