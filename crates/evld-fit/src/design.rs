//! The design matrix of a basis, evaluated for blocks of points at a time.
//!
//! A row-by-row evaluation spends most of its time deciding, per term and per point, which
//! power to take. Here each term's power is chosen once per block of [`BLOCK`] points and
//! applied in a tight loop over contiguous arrays, which the compiler vectorises; the Gram
//! update is then a set of fixed-length dot products.
#![allow(clippy::needless_range_loop)]

use crate::basis::{LossBasis, Term};
use crate::sem::LossPoint;
use evld_sim::exact::same_bits;

/// Points per block.
pub const BLOCK: usize = 64;

/// One column of a block (entries beyond the block's length are 0).
pub type Column = [f64; BLOCK];

/// Up to [`BLOCK`] consecutive points of the loss map, structure-of-arrays. Entries beyond
/// `len` are 0.
#[derive(Debug, Clone)]
pub struct Block {
    /// Points held.
    pub len: usize,
    /// Torque T [N·m].
    pub torque_nm: Column,
    /// Shaft speed ω [rad/s].
    pub speed_radps: Column,
    /// SEM loss [W].
    pub loss_w: Column,
    /// Mechanical power T·ω [W].
    pub mechanical_power_w: Column,
    /// Map efficiency [fraction].
    pub efficiency_frac: Column,
    /// Least-squares weight.
    pub weight: Column,
    /// Factor multiplying every column: √w for the weighted design, 1 for plain values.
    pub factor: Column,
}

impl Default for Block {
    fn default() -> Self {
        Self {
            len: 0,
            torque_nm: [0.0; BLOCK],
            speed_radps: [0.0; BLOCK],
            loss_w: [0.0; BLOCK],
            mechanical_power_w: [0.0; BLOCK],
            efficiency_frac: [0.0; BLOCK],
            weight: [0.0; BLOCK],
            factor: [0.0; BLOCK],
        }
    }
}

impl Block {
    /// Load up to [`BLOCK`] points, with `weight(k)` the weight of the k-th of them.
    #[inline]
    pub fn load(&mut self, points: &[LossPoint], weight: impl Fn(usize, &LossPoint) -> f64) {
        if points.len() < BLOCK {
            *self = Self::default();
        }
        self.len = points.len().min(BLOCK);
        for (i, point) in points.iter().take(BLOCK).enumerate() {
            self.torque_nm[i] = point.torque_nm;
            self.speed_radps[i] = point.shaft_speed_radps;
            self.loss_w[i] = point.loss_w;
            self.mechanical_power_w[i] = point.mechanical_power_w;
            self.efficiency_frac[i] = point.efficiency_frac;
            self.weight[i] = weight(i, point);
        }
    }

    /// Set the column factor to √w (the weighted design).
    #[inline]
    pub fn weighted(&mut self) {
        for (f, w) in self.factor.iter_mut().zip(&self.weight) {
            *f = w.sqrt();
        }
    }

    /// Set the column factor to 1 for the points held (plain term values).
    #[inline]
    pub fn unweighted(&mut self) {
        self.factor[..self.len].fill(1.0);
        self.factor[self.len..].fill(0.0);
    }

    /// The region of every point held when they all share one (`region_of(speed)`).
    #[inline]
    pub fn single_region(&self, region_of: impl Fn(f64) -> usize) -> Option<usize> {
        if self.len == 0 {
            return None;
        }
        let first = region_of(self.speed_radps[0]);
        self.speed_radps[1..self.len].iter().all(|&w| region_of(w) == first).then_some(first)
    }

    /// 1 for the points held whose speed puts them in region `region` (of
    /// `region_of(speed)`), else 0.
    #[inline]
    pub fn mask(&self, region: usize, region_of: impl Fn(f64) -> usize) -> Column {
        let mut mask = [0.0; BLOCK];
        for (i, m) in mask.iter_mut().enumerate().take(self.len) {
            *m = if region_of(self.speed_radps[i]) == region { 1.0 } else { 0.0 };
        }
        mask
    }

    /// factor ⊙ term(T, ω) for every term of `basis`, into `columns` (one per term).
    #[inline]
    pub fn columns(&self, basis: &LossBasis, columns: &mut [Column]) {
        let abs_torque = self.torque_nm.map(f64::abs);
        for (column, term) in columns.iter_mut().zip(&basis.terms) {
            let torque = if term.signed_torque { &self.torque_nm } else { &abs_torque };
            if same_bits(term.torque_scale_nm, 1.0) && same_bits(term.speed_scale_radps, 1.0) {
                column_of(term, &self.factor, torque, &self.speed_radps, column);
            } else {
                let x = torque.map(|t| t / term.torque_scale_nm);
                let y = self.speed_radps.map(|w| w / term.speed_scale_radps);
                column_of(term, &self.factor, &x, &y, column);
            }
        }
    }
}

/// out = f·(x^a·y^b), evaluated as `f * term.value(T, ω)` (bit for bit): one loop per
/// combination of powers, so that no power is chosen inside a loop.
#[inline]
fn column_of(term: &Term, f: &Column, x: &Column, y: &Column, out: &mut Column) {
    match Power::of(term.torque_exponent) {
        Power::Zero => with_speed_power(P0, term.speed_exponent, f, x, y, out),
        Power::One => with_speed_power(P1, term.speed_exponent, f, x, y, out),
        Power::Two => with_speed_power(P2, term.speed_exponent, f, x, y, out),
        Power::Three => with_speed_power(P3, term.speed_exponent, f, x, y, out),
        Power::Real(e) => with_speed_power(PReal(e), term.speed_exponent, f, x, y, out),
    }
}

#[inline]
fn with_speed_power<A: Pow>(a: A, speed_exponent: f64, f: &Column, x: &Column, y: &Column, out: &mut Column) {
    match Power::of(speed_exponent) {
        Power::Zero => fill(a, P0, f, x, y, out),
        Power::One => fill(a, P1, f, x, y, out),
        Power::Two => fill(a, P2, f, x, y, out),
        Power::Three => fill(a, P3, f, x, y, out),
        Power::Real(e) => fill(a, PReal(e), f, x, y, out),
    }
}

#[inline]
fn fill<A: Pow, B: Pow>(a: A, b: B, f: &Column, x: &Column, y: &Column, out: &mut Column) {
    for i in 0..BLOCK {
        out[i] = f[i] * (a.pow(x[i]) * b.pow(y[i]));
    }
}

/// A term's exponent, with the common integer powers exact and fast (as `Term::value`).
#[derive(Debug, Clone, Copy)]
enum Power {
    Zero,
    One,
    Two,
    Three,
    Real(f64),
}

impl Power {
    #[inline]
    fn of(e: f64) -> Self {
        match e.to_bits() {
            b if b == 0.0_f64.to_bits() => Self::Zero,
            b if b == 1.0_f64.to_bits() => Self::One,
            b if b == 2.0_f64.to_bits() => Self::Two,
            b if b == 3.0_f64.to_bits() => Self::Three,
            _ => Self::Real(e),
        }
    }
}

/// x^e for one exponent, known at compile time where it is an integer.
trait Pow: Copy {
    fn pow(self, x: f64) -> f64;
}

#[derive(Clone, Copy)]
struct P0;
#[derive(Clone, Copy)]
struct P1;
#[derive(Clone, Copy)]
struct P2;
#[derive(Clone, Copy)]
struct P3;
#[derive(Clone, Copy)]
struct PReal(f64);

impl Pow for P0 {
    #[inline]
    fn pow(self, _: f64) -> f64 {
        1.0
    }
}
impl Pow for P1 {
    #[inline]
    fn pow(self, x: f64) -> f64 {
        x
    }
}
impl Pow for P2 {
    #[inline]
    fn pow(self, x: f64) -> f64 {
        x * x
    }
}
impl Pow for P3 {
    #[inline]
    fn pow(self, x: f64) -> f64 {
        x * x * x
    }
}
impl Pow for PReal {
    #[inline]
    fn pow(self, x: f64) -> f64 {
        x.powf(self.0)
    }
}

/// Σ a_i·b_i over a block, in eight lanes.
#[inline]
pub fn dot(a: &Column, b: &Column) -> f64 {
    let mut lanes = [0.0; 8];
    for (a, b) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        for l in 0..8 {
            lanes[l] += a[l] * b[l];
        }
    }
    ((lanes[0] + lanes[4]) + (lanes[1] + lanes[5])) + ((lanes[2] + lanes[6]) + (lanes[3] + lanes[7]))
}

/// Largest |value| of a column, ignoring NaN (a NaN shows in the dot products instead).
#[inline]
pub fn max_abs(a: &Column) -> f64 {
    let mut lanes = [0.0_f64; 8];
    for chunk in a.chunks_exact(8) {
        for l in 0..8 {
            lanes[l] = lanes[l].max(chunk[l].abs());
        }
    }
    lanes.iter().fold(0.0, |m, v| m.max(*v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_columns_equal_the_term_values() {
        let basis = LossBasis::custom("1, T^2, w, w^1.5, ~T*w, T^3*w^2").unwrap();
        let mut block = Block::default();
        let points = [(12.5, 100.0), (-30.0, 800.0), (0.5, 3.0)];
        let loss_points: Vec<LossPoint> = points
            .iter()
            .map(|&(t, w)| LossPoint {
                map_index: 0,
                shaft_speed_radps: w,
                torque_nm: t,
                efficiency_frac: 0.9,
                mechanical_power_w: t * w,
                loss_w: 1.0,
            })
            .collect();
        block.load(&loss_points, |_, _| 4.0);
        block.weighted();
        let mut columns = vec![[0.0; BLOCK]; basis.len()];
        block.columns(&basis, &mut columns);
        for (j, term) in basis.terms.iter().enumerate() {
            for (i, &(t, w)) in points.iter().enumerate() {
                assert_eq!(columns[j][i].to_bits(), (2.0 * term.value(t, w)).to_bits(), "term {j} point {i}");
            }
            assert!(columns[j][points.len()..].iter().all(|v| *v == 0.0));
        }
        let mask = block.mask(1, |w| usize::from(w > 50.0));
        assert_eq!(&mask[..4], &[1.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn dot_in_lanes() {
        let a: Column = std::array::from_fn(|i| i as f64);
        let b: Column = [0.5; BLOCK];
        assert!((dot(&a, &b) - 0.5 * (63.0 * 64.0 / 2.0)).abs() < 1e-12);
    }
}
