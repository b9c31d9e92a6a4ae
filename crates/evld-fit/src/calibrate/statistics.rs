//! One region's fit statistics, accumulated point by point.

// The lane loops index several arrays by the same lane: plain indices read best.
#![allow(clippy::needless_range_loop)]

use crate::design::{BLOCK, Block, Column};
use crate::sem::efficiency_from_loss;

/// Running sums for one region's fit statistics.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RegionAccumulator {
    pub(crate) count: usize,
    /// The region's first loss: a shift that keeps Σ(y − shift)² free of cancellation.
    pub(crate) shift: f64,
    pub(crate) loss_sum: f64,
    pub(crate) loss_sq: f64,
    pub(crate) residual_sq: f64,
    pub(crate) weighted_residual_sq: f64,
    pub(crate) residual_max: f64,
    pub(crate) efficiency_sq: f64,
    pub(crate) efficiency_max: f64,
}

impl RegionAccumulator {
    /// Add the points of a block where `mask` is 1, with their fitted losses, summed in
    /// four lanes (vectorised).
    #[inline]
    pub(crate) fn add_block(&mut self, block: &Block, fitted: &Column, mask: &Column) {
        const LANES: usize = 4;
        let mut lanes = [[0.0_f64; LANES]; 8];
        for c in 0..BLOCK / LANES {
            for l in 0..LANES {
                let i = c * LANES + l;
                let m = mask[i];
                let (p, f) = (block.mechanical_power_w[i], fitted[i]);
                let r = block.loss_w[i] - f;
                let e = (efficiency_from_loss(p, f) - block.efficiency_frac[i]) * 100.0;
                // Selected, not multiplied: outside the mask e may be NaN (P = 0).
                let (y, r, e) = if m > 0.0 { (block.loss_w[i] - self.shift, r, e) } else { (0.0, 0.0, 0.0) };
                lanes[0][l] += m;
                lanes[1][l] += y;
                lanes[2][l] += y * y;
                lanes[3][l] += r * r;
                lanes[4][l] += block.weight[i] * r * r;
                lanes[5][l] = lanes[5][l].max(r.abs());
                lanes[6][l] += e * e;
                lanes[7][l] = lanes[7][l].max(e.abs());
            }
        }
        let sum = |l: &[f64; LANES]| (l[0] + l[2]) + (l[1] + l[3]);
        let max = |l: &[f64; LANES]| l.iter().fold(0.0_f64, |m, v| m.max(*v));
        // The count is a sum of at most 64 ones: exact.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let count = sum(&lanes[0]) as usize;
        self.count += count;
        self.loss_sum += sum(&lanes[1]);
        self.loss_sq += sum(&lanes[2]);
        self.residual_sq += sum(&lanes[3]);
        self.weighted_residual_sq += sum(&lanes[4]);
        self.residual_max = self.residual_max.max(max(&lanes[5]));
        self.efficiency_sq += sum(&lanes[6]);
        self.efficiency_max = self.efficiency_max.max(max(&lanes[7]));
    }

    /// Add the sums of another part of the same region (same shift).
    pub(crate) fn merge(&mut self, other: &Self) {
        self.count += other.count;
        self.loss_sum += other.loss_sum;
        self.loss_sq += other.loss_sq;
        self.residual_sq += other.residual_sq;
        self.weighted_residual_sq += other.weighted_residual_sq;
        self.residual_max = self.residual_max.max(other.residual_max);
        self.efficiency_sq += other.efficiency_sq;
        self.efficiency_max = self.efficiency_max.max(other.efficiency_max);
    }

    /// 1 − SSE/SST, NaN when every loss is equal.
    pub(crate) fn r_squared(&self) -> f64 {
        let n = self.count as f64;
        let sst = self.loss_sq - self.loss_sum * self.loss_sum / n;
        if sst > 0.0 { 1.0 - self.residual_sq / sst } else { f64::NAN }
    }
}

/// Least squares squares every value: beyond ~1e150 that overflows double precision.
pub(crate) fn squarable(value: f64) -> bool {
    value.is_finite() && value.abs() < 1e150
}

/// How many distinct values (equal within 1e-9 relative): distinct speeds or torques.
pub fn distinct(mut values: Vec<f64>) -> usize {
    values.sort_unstable_by(f64::total_cmp);
    values.dedup_by(|a, b| within_rounding(*a, *b));
    values.len()
}

/// Two values one apart by no more than rounding (1e-9 relative): one value to [`distinct`].
pub(crate) fn within_rounding(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12)
}

/// How many distinct values `values` hold, counted only up to `limit`: one pass that keeps at
/// most `limit` values, each farther than rounding from the others. Below `limit`, the same
/// count as [`distinct`] except for chains of values each within rounding of the next.
pub(crate) fn distinct_up_to(values: impl Iterator<Item = f64>, limit: usize) -> usize {
    let mut kept: Vec<f64> = Vec::with_capacity(limit);
    for v in values {
        if kept.len() >= limit {
            break;
        }
        if !kept.iter().any(|&k| within_rounding(k, v)) {
            kept.push(v);
        }
    }
    kept.len()
}
