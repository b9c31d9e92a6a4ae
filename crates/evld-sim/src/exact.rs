//! Exact comparisons of floating-point numbers, named: where a value is a rule (a torque that
//! is exactly zero is a no-load point, an exponent that is exactly 1 skips `powf`), not a
//! measurement to compare within a tolerance.

/// `x` is exactly zero (of either sign); false for NaN.
#[inline]
#[allow(clippy::float_cmp, reason = "an exact zero is the rule being tested")]
pub fn is_zero(x: f64) -> bool {
    x == 0.0
}

/// `x` is a number other than zero; false for NaN.
#[inline]
pub fn is_nonzero(x: f64) -> bool {
    !is_zero(x) && !x.is_nan()
}

/// `a` and `b` are the same number to the bit (so +0 and −0 differ, and a NaN equals itself).
#[inline]
pub fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_comparisons() {
        assert!(is_zero(0.0) && is_zero(-0.0) && !is_zero(1e-300) && !is_zero(f64::NAN));
        assert!(is_nonzero(-1e-300) && !is_nonzero(0.0) && !is_nonzero(f64::NAN));
        assert!(same_bits(1.0, 1.0) && !same_bits(0.0, -0.0) && !same_bits(1.0, 1.0 + f64::EPSILON));
    }
}
