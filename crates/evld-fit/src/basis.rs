//! Loss-model families as lists of basis terms T^a·ω^b.

use serde::{Deserialize, Serialize};

/// One basis term c·|T|^a·ω^b of the loss model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// Coefficient name in outputs (`p_base_w`, `k_t`, ...).
    pub name: String,
    /// Torque exponent a (applied to |T|).
    pub torque_exponent: f64,
    /// Speed exponent b.
    pub speed_exponent: f64,
    /// Whether physics requires the coefficient to be ≥ 0.
    pub non_negative: bool,
}

impl Term {
    /// Value of the term's monomial at (T, ω), coefficient excluded.
    #[inline]
    pub fn value(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        power(torque_nm.abs(), self.torque_exponent) * power(shaft_speed_radps, self.speed_exponent)
    }
}

/// x^e with the common integer exponents exact and fast.
#[inline]
fn power(x: f64, e: f64) -> f64 {
    match e.to_bits() {
        b if b == 0.0_f64.to_bits() => 1.0,
        b if b == 1.0_f64.to_bits() => x,
        b if b == 2.0_f64.to_bits() => x * x,
        b if b == 3.0_f64.to_bits() => x * x * x,
        _ => x.powf(e),
    }
}

/// A loss model: P_loss = Σ c_j·|T|^a_j·ω^b_j.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LossBasis {
    /// Family name.
    pub name: String,
    /// The terms.
    pub terms: Vec<Term>,
}

impl LossBasis {
    /// The thesis's model P_base + K_T·T² + K_I·ω^i + K_W·ω³, all coefficients ≥ 0.
    pub fn thesis(iron_exponent: f64) -> Self {
        let t = |name: &str, a, b| Term {
            name: name.to_owned(),
            torque_exponent: a,
            speed_exponent: b,
            non_negative: true,
        };
        Self {
            name: "thesis".to_owned(),
            terms: vec![
                t("p_base_w", 0.0, 0.0),
                t("k_t", 2.0, 0.0),
                t("k_i", 0.0, iron_exponent),
                t("k_w", 0.0, 3.0),
            ],
        }
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// True when there are no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Number of terms that depend on speed / on torque.
    pub fn speed_and_torque_terms(&self) -> (usize, usize) {
        let speed = self.terms.iter().filter(|t| t.speed_exponent.abs() > 0.0).count();
        let torque = self.terms.iter().filter(|t| t.torque_exponent.abs() > 0.0).count();
        (speed, torque)
    }

    /// Loss predicted with `coefficients` at (T, ω) [W].
    pub fn loss_w(&self, coefficients: &[f64], torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        self.terms.iter().zip(coefficients).map(|(t, c)| c * t.value(torque_nm, shaft_speed_radps)).sum()
    }
}
