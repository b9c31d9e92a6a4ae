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

/// An integer whose order is `f64::total_cmp`'s order of `x` (for sorting by plain keys).
#[inline]
pub fn total_order_key(x: f64) -> i64 {
    #[allow(clippy::cast_possible_wrap, reason = "the bit pattern is reinterpreted, as total_cmp does")]
    let bits = x.to_bits() as i64;
    #[allow(clippy::cast_sign_loss, clippy::cast_possible_wrap, reason = "bit manipulation")]
    let flip = (((bits >> 63) as u64) >> 1) as i64;
    bits ^ flip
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

    #[test]
    fn total_order_keys_order_as_total_cmp() {
        let values =
            [f64::NEG_INFINITY, -1e300, -1.0, -1e-300, -0.0, 0.0, 1e-300, 1.0, 2.5, f64::INFINITY, f64::NAN];
        for a in values {
            for b in values {
                assert_eq!(total_order_key(a).cmp(&total_order_key(b)), a.total_cmp(&b), "{a} {b}");
            }
        }
    }
}
