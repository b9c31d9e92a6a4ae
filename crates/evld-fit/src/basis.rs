//! Loss-model families as lists of basis terms c·T^a·ω^b.

use crate::error::FitError;
use evld_sim::exact::{is_nonzero, is_zero, same_bits};
use serde::{Deserialize, Serialize};

fn one() -> f64 {
    1.0
}

/// One basis term c·(T/T_s)^a·(ω/ω_s)^b of the loss model (|T| unless `signed_torque`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// Coefficient name in outputs (`p_base_w`, `k_t`, ...).
    pub name: String,
    /// Torque exponent a.
    pub torque_exponent: f64,
    /// Speed exponent b.
    pub speed_exponent: f64,
    /// Whether physics requires the coefficient to be ≥ 0.
    pub non_negative: bool,
    /// Use the signed torque (odd powers then tell motoring from generating); else |T|.
    #[serde(default)]
    pub signed_torque: bool,
    /// Torque normalisation T_s [N·m] (1 for the physical families).
    #[serde(default = "one")]
    pub torque_scale_nm: f64,
    /// Speed normalisation ω_s [rad/s] (1 for the physical families).
    #[serde(default = "one")]
    pub speed_scale_radps: f64,
}

impl Term {
    /// A physical, non-negative term |T|^a·ω^b.
    pub fn physical(name: &str, torque_exponent: f64, speed_exponent: f64) -> Self {
        Self {
            name: name.to_owned(),
            torque_exponent,
            speed_exponent,
            non_negative: true,
            signed_torque: false,
            torque_scale_nm: 1.0,
            speed_scale_radps: 1.0,
        }
    }

    /// Value of the term's monomial at (T, ω), coefficient excluded.
    #[inline]
    pub fn value(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        let t = if self.signed_torque { torque_nm } else { torque_nm.abs() } / self.torque_scale_nm;
        power(t, self.torque_exponent)
            * power(shaft_speed_radps / self.speed_scale_radps, self.speed_exponent)
    }

    /// True when the term does not depend on torque.
    pub fn speed_only(&self) -> bool {
        is_zero(self.torque_exponent)
    }

    /// True when the term does not depend on speed.
    pub fn torque_only(&self) -> bool {
        is_zero(self.speed_exponent)
    }

    /// The torque dependence as a key: terms with the same key add along ω = const.
    pub fn torque_key(&self) -> (u64, bool, u64) {
        let odd_signed = self.signed_torque && (self.torque_exponent.rem_euclid(2.0) - 1.0).abs() < 1e-12;
        (self.torque_exponent.to_bits(), odd_signed, self.torque_scale_nm.to_bits())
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

/// The shipped loss-model families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// P_base + K_T·T² + K_I·ω^i + K_W·ω³ (the thesis).
    Thesis,
    /// P_base + K_T·T² + K_I·ω + K_E·ω^1.5 (hysteresis plus eddy-current-like iron loss).
    Auckland,
    /// P_base + K_T·T² + K_2·ω² + K_TW·(T·ω)² + K_W·ω³.
    Polito,
    /// The thesis plus K_FW·(T·ω)², field-weakening copper loss that grows with power.
    ThesisFw,
    /// The full cubic in T/T_max and ω/ω_max (10 terms, free signs; held physical by the
    /// shape constraints).
    Poly3,
}

impl Family {
    /// Every shipped family, simplest first.
    pub const ALL: [Self; 5] = [Self::Thesis, Self::Auckland, Self::ThesisFw, Self::Polito, Self::Poly3];

    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Thesis => "thesis",
            Self::Auckland => "auckland",
            Self::Polito => "polito",
            Self::ThesisFw => "thesis+fw",
            Self::Poly3 => "poly3",
        }
    }

    /// The basis; `iron_exponent` is the thesis's i, `torque_scale_nm` and `speed_scale_radps`
    /// normalise poly3 (the map's peak torque and top speed).
    pub fn basis(self, iron_exponent: f64, torque_scale_nm: f64, speed_scale_radps: f64) -> LossBasis {
        let p = Term::physical;
        let terms = match self {
            Self::Thesis => vec![
                p("p_base_w", 0.0, 0.0),
                p("k_t", 2.0, 0.0),
                p("k_i", 0.0, iron_exponent),
                p("k_w", 0.0, 3.0),
            ],
            Self::Auckland => {
                vec![p("p_base_w", 0.0, 0.0), p("k_t", 2.0, 0.0), p("k_i", 0.0, 1.0), p("k_e", 0.0, 1.5)]
            }
            Self::Polito => {
                vec![
                    p("p_base_w", 0.0, 0.0),
                    p("k_t", 2.0, 0.0),
                    p("k_2", 0.0, 2.0),
                    p("k_tw", 2.0, 2.0),
                    p("k_w", 0.0, 3.0),
                ]
            }
            Self::ThesisFw => vec![
                p("p_base_w", 0.0, 0.0),
                p("k_t", 2.0, 0.0),
                p("k_i", 0.0, iron_exponent),
                p("k_w", 0.0, 3.0),
                p("k_fw", 2.0, 2.0),
            ],
            Self::Poly3 => {
                let mut terms = Vec::with_capacity(10);
                for total in 0..=3_u8 {
                    for a in (0..=total).rev() {
                        let b = total - a;
                        terms.push(Term {
                            name: format!("c_t{a}_w{b}"),
                            torque_exponent: f64::from(a),
                            speed_exponent: f64::from(b),
                            non_negative: false,
                            signed_torque: true,
                            torque_scale_nm,
                            speed_scale_radps,
                        });
                    }
                }
                terms
            }
        };
        LossBasis { name: self.name().to_owned(), terms }
    }
}

/// A loss model: P_loss = Σ c_j·term_j(T, ω).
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
        Family::Thesis.basis(iron_exponent, 1.0, 1.0)
    }

    /// A custom basis from a term list such as `"1, T^2, w, w^1.5, ~T*w, T^2*w^2"`:
    /// `1` the constant, `T^a` and `w^b` (ω) factors joined by `*`, a leading `~` for a
    /// coefficient of free sign (all others are ≥ 0).
    pub fn custom(spec: &str) -> Result<Self, FitError> {
        let mut terms = Vec::new();
        for raw in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (free, body) = raw.strip_prefix('~').map_or((false, raw), |b| (true, b.trim()));
            let (mut a, mut b) = (0.0, 0.0);
            for factor in body.split('*').map(str::trim) {
                let (symbol, exponent) =
                    factor.split_once('^').map_or((factor, "1"), |(s, e)| (s.trim(), e.trim()));
                let e: f64 = exponent.parse().map_err(|_| FitError::BadTerm {
                    term: raw.to_owned(),
                    reason: format!("exponent \"{exponent}\" is not a number"),
                })?;
                if !e.is_finite() || e < 0.0 {
                    return Err(FitError::BadTerm {
                        term: raw.to_owned(),
                        reason: "exponents must be finite and ≥ 0".to_owned(),
                    });
                }
                match symbol {
                    "1" => {}
                    "T" | "t" => a += e,
                    "w" | "W" | "ω" => b += e,
                    other => {
                        return Err(FitError::BadTerm {
                            term: raw.to_owned(),
                            reason: format!("unknown symbol \"{other}\": use 1, T (torque) and w (speed)"),
                        });
                    }
                }
            }
            let name = format!("c_t{a}_w{b}").replace('.', "p");
            let mut term = Term::physical(&name, a, b);
            term.non_negative = !free;
            terms.push(term);
        }
        let basis = Self { name: "custom".to_owned(), terms };
        basis.validate()?;
        Ok(basis)
    }

    /// Check the terms: at least one, finite exponents, positive scales, no duplicates.
    pub fn validate(&self) -> Result<(), FitError> {
        if self.terms.is_empty() {
            return Err(FitError::BadTerm {
                term: String::new(),
                reason: "the model needs at least one term".to_owned(),
            });
        }
        for (i, t) in self.terms.iter().enumerate() {
            let ok = t.torque_exponent.is_finite()
                && t.speed_exponent.is_finite()
                && t.torque_exponent >= 0.0
                && t.speed_exponent >= 0.0
                && t.torque_scale_nm.is_finite()
                && t.torque_scale_nm > 0.0
                && t.speed_scale_radps.is_finite()
                && t.speed_scale_radps > 0.0;
            if !ok {
                return Err(FitError::BadTerm {
                    term: t.name.clone(),
                    reason: "exponents must be finite and ≥ 0, scales finite and > 0".to_owned(),
                });
            }
            if self.terms[..i].iter().any(|u| {
                same_bits(u.torque_exponent, t.torque_exponent)
                    && same_bits(u.speed_exponent, t.speed_exponent)
                    && u.signed_torque == t.signed_torque
            }) {
                return Err(FitError::BadTerm {
                    term: t.name.clone(),
                    reason: "the same term appears twice".to_owned(),
                });
            }
        }
        Ok(())
    }

    /// The model as a formula, e.g. "p_base_w + k_t·T² + k_i·ω + k_w·ω³".
    pub fn formula(&self) -> String {
        self.formula_of(|t| t.name.clone(), false)
    }

    /// The fitted model with its numbers, to evaluate by hand: each coefficient in place of
    /// its name and the normalisations as numbers, e.g.
    /// "300.03 + 0.35·T² + 1.4998·ω + 8.3e-11·ω³" (T [N·m], ω [rad/s], P_loss [W]).
    pub fn formula_with(&self, coefficients: &[f64]) -> String {
        let mut values = coefficients.iter();
        self.formula_of(
            |_| {
                values.next().map_or_else(
                    || "?".to_owned(),
                    |&c| if is_nonzero(c) { format!("{c:.6e}") } else { "0".to_owned() },
                )
            },
            true,
        )
    }

    fn formula_of(&self, mut coefficient: impl FnMut(&Term) -> String, numeric_scales: bool) -> String {
        let factor = |symbol: &str, e: f64, scale: f64, scale_name: &str| -> String {
            if is_zero(e) {
                return String::new();
            }
            let base = if is_nonzero(scale - 1.0) {
                if numeric_scales {
                    format!("({symbol}/{scale})")
                } else {
                    format!("({symbol}/{scale_name})")
                }
            } else {
                symbol.to_owned()
            };
            let power = match e.to_bits() {
                b if b == 1.0_f64.to_bits() => String::new(),
                b if b == 2.0_f64.to_bits() => "²".to_owned(),
                b if b == 3.0_f64.to_bits() => "³".to_owned(),
                _ => {
                    let text = format!("{e:.4}");
                    format!("^{}", text.trim_end_matches('0').trim_end_matches('.'))
                }
            };
            format!("·{base}{power}")
        };
        let terms: Vec<String> = self
            .terms
            .iter()
            .map(|t| {
                let tq = if t.signed_torque { "T" } else { "|T|" };
                let tq = if is_zero(t.torque_exponent.rem_euclid(2.0)) { "T" } else { tq };
                format!(
                    "{}{}{}",
                    coefficient(t),
                    factor(tq, t.torque_exponent, t.torque_scale_nm, "T_max"),
                    factor("ω", t.speed_exponent, t.speed_scale_radps, "ω_max")
                )
            })
            .collect();
        terms.join(" + ")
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
        let speed = self.terms.iter().filter(|t| !t.torque_only()).count();
        let torque = self.terms.iter().filter(|t| !t.speed_only()).count();
        (speed, torque)
    }

    /// Loss predicted with `coefficients` at (T, ω) [W].
    pub fn loss_w(&self, coefficients: &[f64], torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        self.terms.iter().zip(coefficients).map(|(t, c)| c * t.value(torque_nm, shaft_speed_radps)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_and_custom_terms() {
        assert_eq!(Family::Poly3.basis(1.0, 80.0, 1250.0).len(), 10);
        assert_eq!(Family::ThesisFw.basis(1.0, 1.0, 1.0).terms[4].name, "k_fw");
        let c = LossBasis::custom("1, T^2, w, ~T*w, w^1.5").unwrap();
        assert_eq!(c.len(), 5);
        assert!(!c.terms[3].non_negative && c.terms[3].torque_exponent > 0.0);
        assert!((c.terms[4].value(3.0, 4.0) - 8.0).abs() < 1e-12);
        assert!(LossBasis::custom("1, T^x").unwrap_err().to_string().contains("\"x\" is not a number"));
        assert!(LossBasis::custom("1, q").unwrap_err().to_string().contains("unknown symbol"));
        assert!(LossBasis::custom("T^2, T^2").unwrap_err().to_string().contains("twice"));
    }
}
