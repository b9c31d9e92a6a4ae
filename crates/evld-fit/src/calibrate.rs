//! Calibration: assemble the weighted least-squares problem per region, solve it under the
//! bounds and continuity constraints, and measure the fit.

// The passes over the points are `#[inline(always)]` on purpose: they are compiled inside
// pulp's runtime SIMD dispatch, and only inlined code gets the wider instruction set.
#![allow(clippy::inline_always)]
// The lane loops index several arrays by the same lane: plain indices read best.
#![allow(clippy::needless_range_loop)]

use crate::basis::LossBasis;
use crate::design::{BLOCK, Block, Column, max_abs};
use crate::error::FitError;
use crate::linalg::{
    GramReduction, QrReduction, ScaledReduction, back_substitute, constrained_inverse_gram,
    equality_constrained_lstsq, null_space, rank, singular_values,
};
use crate::problem::{ReducedProblem, Solution};
use crate::sem::{LossMap, LossPoint, efficiency_from_loss};
use crate::stats::student_t_975;
use crate::{active_set, qp};
use faer::Mat;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One loss model for the whole map, or one per region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regions {
    /// One set of coefficients.
    One,
    /// Constant-torque (ω ≤ ω_base) and constant-power (ω > ω_base) regions, fitted as one
    /// problem.
    Two {
        /// Boundary ω_base [rad/s].
        base_speed_radps: f64,
        /// Make both regions' losses equal along ω = ω_base for every torque.
        continuity: bool,
    },
}

/// How map points are weighted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// Every point counts alike: minimise the loss error in W.
    Uniform,
    /// w = 1/P_loss²: every point's relative loss error counts alike.
    Relative,
    /// Weights given per loss point (e.g. cycle dwell from [`crate::cycle_dwell_weights`]).
    Cycle(Vec<f64>),
}

impl Weighting {
    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::Relative => "relative",
            Self::Cycle(_) => "cycle",
        }
    }
}

/// Which region a point or coefficient set belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RegionKind {
    /// The whole map (one region).
    All,
    /// ω ≤ ω_base.
    ConstantTorque,
    /// ω > ω_base.
    ConstantPower,
}

impl RegionKind {
    /// The name used in fit.json.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::All => "all",
            Self::ConstantTorque => "constant_torque",
            Self::ConstantPower => "constant_power",
        }
    }
}

/// Settings of one calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// One or two regions.
    pub regions: Regions,
    /// Point weighting.
    pub weighting: Weighting,
    /// Extra (torque [N·m], speed [rad/s]) points where a free-sign basis must give a loss
    /// ≥ 0, besides the map's own points (typically a grid inside the envelope).
    #[serde(default)]
    pub positivity_points: Vec<(f64, f64)>,
    /// How the QP is solved.
    #[serde(default)]
    pub solver: Solver,
}

/// How the calibration QP is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// First the least-squares solution on the equalities, then on the bounds it violates;
    /// a candidate that meets the KKT conditions (primal and dual feasible) is the QP's
    /// optimum and is returned; otherwise clarabel solves the QP. The default.
    #[default]
    Auto,
    /// Always clarabel (then polished on its active set).
    Clarabel,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            regions: Regions::One,
            weighting: Weighting::Uniform,
            positivity_points: Vec::new(),
            solver: Solver::Auto,
        }
    }
}

impl FitSettings {
    /// Check the settings against a loss map.
    pub fn validate(&self, loss_map: &LossMap) -> Result<(), FitError> {
        if let Regions::Two { base_speed_radps, .. } = self.regions {
            if !(base_speed_radps.is_finite() && base_speed_radps > 0.0) {
                return Err(FitError::BadSetting {
                    name: "base_speed",
                    value: base_speed_radps,
                    rule: "must be a finite speed above 0",
                });
            }
        }
        if let Weighting::Cycle(w) = &self.weighting {
            if w.len() != loss_map.points.len() {
                return Err(FitError::BadSetting {
                    name: "cycle weights",
                    value: w.len() as f64,
                    rule: "need one weight per loss-map point",
                });
            }
            if let Some(&bad) = w.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(FitError::BadSetting {
                    name: "cycle weight",
                    value: bad,
                    rule: "must be finite and ≥ 0",
                });
            }
        }
        Ok(())
    }
}

/// The fit of one region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionFit {
    /// Which region.
    pub region: RegionKind,
    /// Points in the region.
    pub points: usize,
    /// Fitted coefficients, in basis order (SI: W, W/(N·m)², ...).
    pub coefficients: Vec<f64>,
    /// Half-width of the 95 % confidence interval; `None` for coefficients held at a bound.
    pub ci95: Vec<Option<f64>>,
    /// Whether each coefficient is held at its bound (0).
    pub at_bound: Vec<bool>,
    /// Unconstrained least-squares solution (faer QR), the cross-check.
    pub unconstrained: Vec<f64>,
    /// Rank of the scaled design.
    pub rank: usize,
    /// Condition number of the scaled design (σ_max/σ_min).
    pub condition_number: f64,
    /// Root-mean-square loss residual [W].
    pub rmse_w: f64,
    /// Coefficient of determination of the loss.
    pub r_squared: f64,
    /// Largest |residual| [W].
    pub max_abs_residual_w: f64,
    /// RMS of fitted − map efficiency [percentage points].
    pub efficiency_rmse_pct_points: f64,
    /// Largest |fitted − map efficiency| [percentage points].
    pub efficiency_max_abs_error_pct_points: f64,
}

/// The fit at one loss-map point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FittedPoint {
    /// Region of the point.
    pub region: RegionKind,
    /// Fitted loss [W].
    pub fitted_loss_w: f64,
    /// SEM loss − fitted loss [W].
    pub residual_w: f64,
    /// Efficiency of the fitted loss at the point's power [fraction].
    pub fitted_efficiency_frac: f64,
}

/// Solver-level diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostics {
    /// Which path found the solution: `clarabel` or `kkt_certified` (a least-squares
    /// candidate that meets the KKT conditions, so clarabel had nothing to add).
    pub solver: &'static str,
    /// Clarabel iterations (0 when clarabel was not needed).
    pub solver_iterations: u32,
    /// Weighted sum of squared residuals at the solution, summed over the points [W²].
    pub objective: f64,
    /// How the design was reduced: `gram` (one pass, well-conditioned designs) or `qr`
    /// (Householder, when the scaled design's condition number exceeds 1e3).
    pub reduction: &'static str,
    /// Whether the clarabel solution was polished on its active set.
    pub polished: bool,
    /// Continuity equalities imposed.
    pub continuity_constraints: usize,
    /// Largest continuity violation at ω_base over the map's torques [W].
    pub continuity_max_gap_w: Option<f64>,
}

/// A calibrated loss model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// The model family.
    pub basis: LossBasis,
    /// Settings used (cycle weights summarised by name).
    pub regions_setting: Regions,
    /// Weighting used.
    pub weighting: &'static str,
    /// The fit per region.
    pub regions: Vec<RegionFit>,
    /// Solver diagnostics.
    pub diagnostics: Diagnostics,
}

impl Calibration {
    /// Base speed when fitted with two regions [rad/s].
    pub fn base_speed_radps(&self) -> Option<f64> {
        match self.regions_setting {
            Regions::One => None,
            Regions::Two { base_speed_radps, .. } => Some(base_speed_radps),
        }
    }

    /// The region fit that applies at `shaft_speed_radps`.
    pub fn region_at(&self, shaft_speed_radps: f64) -> &RegionFit {
        let index = match self.regions_setting {
            Regions::Two { base_speed_radps, .. } if shaft_speed_radps > base_speed_radps => 1,
            _ => 0,
        };
        &self.regions[index.min(self.regions.len() - 1)]
    }

    /// Fitted loss at (T, ω) [W].
    pub fn loss_w(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        self.basis.loss_w(&self.region_at(shaft_speed_radps).coefficients, torque_nm, shaft_speed_radps)
    }

    /// The fit at one point of the loss map (computed on demand: a million-point map keeps
    /// no second per-point table).
    pub fn fitted_point(&self, point: &LossPoint) -> FittedPoint {
        let region = self.region_at(point.shaft_speed_radps);
        let fitted_loss_w = self.basis.loss_w(&region.coefficients, point.torque_nm, point.shaft_speed_radps);
        FittedPoint {
            region: region.region,
            fitted_loss_w,
            residual_w: point.loss_w - fitted_loss_w,
            fitted_efficiency_frac: efficiency_from_loss(point.mechanical_power_w, fitted_loss_w),
        }
    }
}

/// Running sums for one region's fit statistics.
#[derive(Debug, Clone, Copy, Default)]
struct RegionAccumulator {
    count: usize,
    /// The region's first loss: a shift that keeps Σ(y − shift)² free of cancellation.
    shift: f64,
    loss_sum: f64,
    loss_sq: f64,
    residual_sq: f64,
    weighted_residual_sq: f64,
    residual_max: f64,
    efficiency_sq: f64,
    efficiency_max: f64,
}

impl RegionAccumulator {
    /// Add the points of a block where `mask` is 1, with their fitted losses, summed in
    /// four lanes (vectorised).
    #[inline(always)]
    fn add_block(&mut self, block: &Block, fitted: &Column, mask: &Column) {
        const LANES: usize = 4;
        let mut lanes = [[0.0_f64; LANES]; 8];
        for c in 0..BLOCK / LANES {
            for l in 0..LANES {
                let i = c * LANES + l;
                let m = mask[i];
                let (p, f) = (block.mechanical_power_w[i], fitted[i]);
                let r = block.loss_w[i] - f;
                // efficiency_from_loss without the branch: P/(P + L) motoring, (P + L)/P generating.
                let (numerator, denominator) = if p > 0.0 { (p, p + f) } else { (p + f, p) };
                let efficiency = numerator / denominator;
                let e = (efficiency - block.efficiency_frac[i]) * 100.0;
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
    fn merge(&mut self, other: &Self) {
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
    fn r_squared(&self) -> f64 {
        let n = self.count as f64;
        let sst = self.loss_sq - self.loss_sum * self.loss_sum / n;
        if sst > 0.0 { 1.0 - self.residual_sq / sst } else { f64::NAN }
    }
}

/// Least squares squares every value: beyond ~1e150 that overflows double precision.
fn squarable(value: f64) -> bool {
    value.is_finite() && value.abs() < 1e150
}

fn region_of(regions: Regions, shaft_speed_radps: f64) -> usize {
    match regions {
        Regions::Two { base_speed_radps, .. } if shaft_speed_radps > base_speed_radps => 1,
        _ => 0,
    }
}

fn distinct(mut values: Vec<f64>) -> usize {
    values.sort_by(f64::total_cmp);
    values.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12));
    values.len()
}

/// A scaled design whose condition number is at most this is reduced through its Gram
/// matrix (error ≈ κ²·ε ≤ 1e-10 relative); above it, by Householder QR (≈ κ·ε).
const GRAM_MAX_CONDITION: f64 = 1e3;

/// The weight of loss point `k`.
#[inline]
fn weight_of(weighting: &Weighting, k: usize, loss_w: f64) -> f64 {
    match weighting {
        Weighting::Uniform => 1.0,
        Weighting::Relative => 1.0 / (loss_w * loss_w).max(f64::MIN_POSITIVE),
        Weighting::Cycle(w) => w[k],
    }
}

/// The weighted, reduced, scaled problem of a calibration and what is needed to read its
/// solution back.
struct Assembled {
    problem: ReducedProblem,
    /// c = scale ⊙ x.
    scale: Vec<f64>,
    kinds: &'static [RegionKind],
    /// Points per region.
    region_points: Vec<usize>,
    /// The loss of each region's first point (a shift for cancellation-free sums).
    region_first_loss: Vec<f64>,
    /// Largest |T| of the map [N·m].
    max_abs_torque_nm: f64,
    /// (rank, condition number) per region.
    region_rank: Vec<(usize, f64)>,
    base_speed: Option<f64>,
    /// `gram` or `qr`.
    reduction: &'static str,
}

/// Stream every point's weighted design row into `sink(region, row, rhs)`, checking that
/// each value can be squared. Returns (points, points with positive weight) per region.
fn stream_rows(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
    n_regions: usize,
    mut sink: impl FnMut(usize, &[f64], f64),
) -> Result<Vec<(usize, usize)>, FitError> {
    let mut counts = vec![(0_usize, 0_usize); n_regions];
    let mut row = vec![0.0; basis.len()];
    for (k, pt) in loss_map.points.iter().enumerate() {
        let r = region_of(settings.regions, pt.shaft_speed_radps);
        let w = weight_of(&settings.weighting, k, pt.loss_w);
        counts[r].0 += 1;
        if w > 0.0 {
            counts[r].1 += 1;
        }
        let sw = w.sqrt();
        let non_finite = |quantity: String, value: f64| FitError::NonFinite {
            map_index: pt.map_index,
            speed_radps: pt.shaft_speed_radps,
            torque_nm: pt.torque_nm,
            quantity,
            value,
        };
        if !squarable(pt.loss_w * sw) {
            return Err(non_finite(
                format!("the weighted SEM loss (efficiency {:e})", pt.efficiency_frac),
                pt.loss_w * sw,
            ));
        }
        for (v, term) in row.iter_mut().zip(&basis.terms) {
            *v = sw * term.value(pt.torque_nm, pt.shaft_speed_radps);
            if !squarable(*v) {
                return Err(non_finite(format!("the model term of {}", term.name), *v));
            }
        }
        sink(r, &row, sw * pt.loss_w);
    }
    Ok(counts)
}

/// Maps with more points than this are reduced and evaluated in parallel, in chunks of
/// [`PARALLEL_CHUNK`] points merged in order: the result does not depend on the thread count.
const PARALLEL_MIN_POINTS: usize = 100_000;
const PARALLEL_CHUNK: usize = 65_536;

/// `part(start, end)` over consecutive ranges of `n` points, in parallel for large `n`;
/// results in range order.
fn chunked<T: Send>(n: usize, part: impl Fn(usize, usize) -> T + Sync) -> Vec<T> {
    if n <= PARALLEL_MIN_POINTS {
        return vec![part(0, n)];
    }
    (0..n.div_ceil(PARALLEL_CHUNK))
        .into_par_iter()
        .map(|c| part(c * PARALLEL_CHUNK, ((c + 1) * PARALLEL_CHUNK).min(n)))
        .collect()
}

/// The Gram pass over a range of points, compiled for the CPU's widest SIMD: pulp's runtime
/// dispatch inlines `with_simd` (and the `inline(always)` functions it calls) into a
/// function with the target features enabled.
struct GramSimd<'a> {
    loss_map: &'a LossMap,
    range: (usize, usize),
    basis: &'a LossBasis,
    settings: &'a FitSettings,
    n_regions: usize,
}

/// What the Gram pass finds in a range of points, per region.
struct GramPart {
    grams: Vec<GramReduction>,
    /// (points, points with positive weight).
    counts: Vec<(usize, usize)>,
    /// No value too large to square.
    squarable: bool,
    /// The loss of the first point.
    first_loss: Vec<Option<f64>>,
    /// Largest |T| of all points [N·m].
    max_abs_torque_nm: f64,
}

impl pulp::WithSimd for GramSimd<'_> {
    type Output = GramPart;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        gram_part(self.loss_map, self.range, self.basis, self.settings, self.n_regions)
    }
}

/// The residual pass over a range of points, dispatched like [`GramSimd`].
struct ResidualSimd<'a> {
    loss_map: &'a LossMap,
    range: (usize, usize),
    basis: &'a LossBasis,
    settings: &'a FitSettings,
    coefficients: &'a [f64],
    shifts: &'a [f64],
}

impl pulp::WithSimd for ResidualSimd<'_> {
    type Output = Vec<RegionAccumulator>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        residual_part(self.loss_map, self.range, self.basis, self.settings, self.coefficients, self.shifts)
    }
}

/// The Gram reductions, point counts and squarability of the points in `start..end`,
/// [`BLOCK`] consecutive points at a time (each region's rows selected by a mask).
#[inline(always)]
fn gram_part(
    loss_map: &LossMap,
    (start, end): (usize, usize),
    basis: &LossBasis,
    settings: &FitSettings,
    n_regions: usize,
) -> GramPart {
    let p = basis.len();
    let mut grams: Vec<GramReduction> = (0..n_regions).map(|_| GramReduction::new(p)).collect();
    let mut first_loss = vec![None; n_regions];
    let mut counts = vec![(0_usize, 0_usize); n_regions];
    let mut squarable_so_far = true;
    let mut max_abs_torque_nm = 0.0_f64;
    let uniform = matches!(settings.weighting, Weighting::Uniform);
    let mut block = Block::default();
    let mut columns = vec![[0.0; BLOCK]; p];
    let mut rhs = [0.0; BLOCK];
    for (c, points) in loss_map.points[start..end].chunks(BLOCK).enumerate() {
        let first = start + c * BLOCK;
        block.load(points, |i, pt| weight_of(&settings.weighting, first + i, pt.loss_w));
        if uniform {
            block.unweighted();
        } else {
            block.weighted();
        }
        for ((y, f), l) in rhs.iter_mut().zip(&block.factor).zip(&block.loss_w) {
            *y = f * l;
        }
        block.columns(basis, &mut columns);
        let mut largest = max_abs(&rhs);
        for column in &columns {
            largest = largest.max(max_abs(column));
        }
        squarable_so_far &= squarable(largest);
        max_abs_torque_nm = max_abs_torque_nm.max(max_abs(&block.torque_nm));
        let region_of_speed = |w: f64| region_of(settings.regions, w);
        let positive = |i: &usize| block.weight[*i] > 0.0;
        if let Some(r) = block.single_region(region_of_speed) {
            first_loss[r] = first_loss[r].or(Some(block.loss_w[0]));
            grams[r].add_block(&columns, &rhs, None);
            counts[r].0 += block.len;
            counts[r].1 += (0..block.len).filter(positive).count();
        } else {
            for (r, gram) in grams.iter_mut().enumerate() {
                let mask = block.mask(r, region_of_speed);
                if let Some(i) = (0..block.len).find(|&i| mask[i] > 0.0) {
                    first_loss[r] = first_loss[r].or(Some(block.loss_w[i]));
                }
                gram.add_block(&columns, &rhs, Some(&mask));
                let members = (0..block.len).filter(|&i| mask[i] > 0.0);
                counts[r].0 += members.clone().count();
                counts[r].1 += members.filter(positive).count();
            }
        }
    }
    GramPart { grams, counts, squarable: squarable_so_far, first_loss, max_abs_torque_nm }
}

/// Reduce every region's weighted design through its Gram matrix, in one pass over the
/// points. Returns the reductions, (points, points with positive weight) and the first
/// point's loss, per region.
fn gram_pass(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
    n_regions: usize,
) -> Result<GramSums, FitError> {
    let p = basis.len();
    // Compiled for the widest SIMD the CPU has (runtime dispatch); plain multiplies and
    // adds in a fixed lane order give the same bits on every CPU.
    let parts = chunked(loss_map.points.len(), |start, end| {
        pulp::Arch::new().dispatch(GramSimd { loss_map, range: (start, end), basis, settings, n_regions })
    });
    let mut grams: Vec<GramReduction> = (0..n_regions).map(|_| GramReduction::new(p)).collect();
    let mut counts = vec![(0_usize, 0_usize); n_regions];
    let mut squarable = true;
    let mut first_loss = vec![None; n_regions];
    let mut max_abs_torque_nm = 0.0_f64;
    for part in &parts {
        max_abs_torque_nm = max_abs_torque_nm.max(part.max_abs_torque_nm);
        for r in 0..n_regions {
            grams[r].merge(&part.grams[r]);
            counts[r].0 += part.counts[r].0;
            counts[r].1 += part.counts[r].1;
            first_loss[r] = first_loss[r].or(part.first_loss[r]);
        }
        squarable &= part.squarable;
    }
    if !(squarable && grams.iter().all(GramReduction::is_finite)) {
        // Find and name the first offending point, as the row-by-row pass does.
        stream_rows(loss_map, basis, settings, n_regions, |_, _, _| {})?;
        return Err(FitError::NonFiniteSolution(
            "the weighted design overflows double precision (losses or terms near 1e150 or more)".to_owned(),
        ));
    }
    let first_loss = first_loss.into_iter().map(|v| v.unwrap_or(0.0)).collect();
    Ok(GramSums { grams, counts, first_loss, max_abs_torque_nm })
}

/// The merged Gram pass.
struct GramSums {
    grams: Vec<GramReduction>,
    counts: Vec<(usize, usize)>,
    first_loss: Vec<f64>,
    max_abs_torque_nm: f64,
}

/// Residual statistics per region of the points in `start..end`, [`BLOCK`] consecutive
/// points at a time.
#[inline(always)]
fn residual_part(
    loss_map: &LossMap,
    (start, end): (usize, usize),
    basis: &LossBasis,
    settings: &FitSettings,
    coefficients: &[f64],
    shifts: &[f64],
) -> Vec<RegionAccumulator> {
    let p = basis.len();
    let mut acc: Vec<RegionAccumulator> =
        shifts.iter().map(|&shift| RegionAccumulator { shift, ..RegionAccumulator::default() }).collect();
    let mut block = Block::default();
    let mut columns = vec![[0.0; BLOCK]; p];
    for (c, points) in loss_map.points[start..end].chunks(BLOCK).enumerate() {
        let first = start + c * BLOCK;
        block.load(points, |i, pt| weight_of(&settings.weighting, first + i, pt.loss_w));
        block.unweighted();
        block.columns(basis, &mut columns);
        let fitted_by = |r: usize| {
            let mut fitted = [0.0; BLOCK];
            for (column, c) in columns.iter().zip(&coefficients[r * p..(r + 1) * p]) {
                for (f, v) in fitted.iter_mut().zip(column) {
                    *f += c * v;
                }
            }
            fitted
        };
        if let Some(r) = block.single_region(|w| region_of(settings.regions, w)) {
            acc[r].add_block(&block, &fitted_by(r), &block.factor);
        } else {
            for (r, a) in acc.iter_mut().enumerate() {
                a.add_block(&block, &fitted_by(r), &block.mask(r, |w| region_of(settings.regions, w)));
            }
        }
    }
    acc
}

/// Why region `ri` cannot identify the basis: distinct speeds and torques against the terms.
fn unidentifiable(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
    ri: usize,
    kind: RegionKind,
    rk: usize,
    cond: f64,
) -> FitError {
    let p = basis.len();
    let member = |pt: &&LossPoint| region_of(settings.regions, pt.shaft_speed_radps) == ri;
    // Counting distinct values sorts the region: done only to explain a failure.
    let n = loss_map.points.iter().filter(member).count();
    let speeds = distinct(loss_map.points.iter().filter(member).map(|pt| pt.shaft_speed_radps).collect());
    let torques = distinct(loss_map.points.iter().filter(member).map(|pt| pt.torque_nm.abs()).collect());
    let (speed_terms, torque_terms) = basis.speed_and_torque_terms();
    let speed_only = basis.terms.iter().filter(|t| t.speed_only()).count();
    let torque_only = basis.terms.iter().filter(|t| t.torque_only()).count();
    let mut reason = format!(
        "{n} points at {speeds} distinct speeds and {torques} distinct torques; the scaled design has rank {rk} < {p} terms (condition number {cond:.3e})"
    );
    if speeds < speed_only {
        let _ = write!(
            reason,
            "; {speed_only} terms vary with speed alone ({speed_terms} with speed in all) and need at least {speed_only} distinct speeds"
        );
    }
    if torques < torque_only {
        let _ = write!(
            reason,
            "; {torque_only} terms vary with torque alone ({torque_terms} with torque in all) and need at least {torque_only} distinct torques"
        );
    }
    FitError::Unidentifiable { region: kind.as_str(), reason }
}

/// Rank and condition number of a scaled triangular factor.
fn rank_and_condition(r: &Mat<f64>) -> Result<(usize, f64), FitError> {
    let sv = singular_values(r)?;
    let cond = match (sv.first(), sv.last()) {
        (Some(&hi), Some(&lo)) if lo > 0.0 => hi / lo,
        _ => f64::INFINITY,
    };
    Ok((rank(&sv, 1e-10), cond))
}

fn assemble(loss_map: &LossMap, basis: &LossBasis, settings: &FitSettings) -> Result<Assembled, FitError> {
    let p = basis.len();
    let kinds: &'static [RegionKind] = match settings.regions {
        Regions::One => &[RegionKind::All],
        Regions::Two { .. } => &[RegionKind::ConstantTorque, RegionKind::ConstantPower],
    };
    let n_regions = kinds.len();

    // One pass through the Gram matrix; a second, by QR, only when that is not accurate.
    let GramSums { grams, counts, first_loss, max_abs_torque_nm } =
        gram_pass(loss_map, basis, settings, n_regions)?;
    for (ri, &(_, positive)) in counts.iter().enumerate() {
        if positive < p {
            return Err(FitError::TooFewPoints { region: kinds[ri].as_str(), points: positive, unknowns: p });
        }
    }
    let mut reduction = "gram";
    let mut reduced = Vec::with_capacity(n_regions);
    let mut region_rank = Vec::with_capacity(n_regions);
    for gram in grams {
        let Some(red) = gram.finish() else { break };
        let (rk, cond) = rank_and_condition(&red.r)?;
        if rk < p || cond > GRAM_MAX_CONDITION {
            break;
        }
        reduced.push(red);
        region_rank.push((rk, cond));
    }
    if reduced.len() < n_regions {
        reduction = "qr";
        let mut qrs: Vec<QrReduction> = (0..n_regions).map(|_| QrReduction::new(p)).collect();
        stream_rows(loss_map, basis, settings, n_regions, |r, row, b| qrs[r].push_row(row, b))?;
        reduced = qrs.into_iter().map(QrReduction::finish_scaled).collect::<Vec<ScaledReduction>>();
        region_rank.clear();
        for red in &reduced {
            region_rank.push(rank_and_condition(&red.r)?);
        }
    }

    let m = p * n_regions;
    let mut r_full = Mat::<f64>::zeros(m, m);
    let mut z_full = vec![0.0; m];
    let mut rho2 = 0.0;
    let mut scale = vec![1.0; m];
    for (ri, red) in reduced.iter().enumerate() {
        let name = kinds[ri].as_str();
        if !(red.rho2.is_finite()
            && red.z.iter().all(|v| v.is_finite())
            && red.norms.iter().all(|v| v.is_finite())
            && (0..p).all(|j| (0..p).all(|i| red.r[(i, j)].is_finite())))
        {
            return Err(FitError::NonFiniteSolution(format!(
                "region '{name}': the weighted design overflows double precision (losses or terms near 1e150 or more)"
            )));
        }
        let (rk, cond) = region_rank[ri];
        if rk < p || red.norms.iter().any(|&v| v <= 0.0) {
            return Err(unidentifiable(loss_map, basis, settings, ri, kinds[ri], rk, cond));
        }
        for i in 0..p {
            for j in 0..p {
                r_full[(ri * p + i, ri * p + j)] = red.r[(i, j)];
            }
            z_full[ri * p + i] = red.z[i];
            scale[ri * p + i] = 1.0 / red.norms[i];
        }
        rho2 += red.rho2;
    }

    // Continuity: for every torque dependence, Σ_j c_j·ω_b^{b_j} agrees across the regions.
    let mut equality_rows: Vec<Vec<f64>> = Vec::new();
    let mut base_speed = None;
    if let Regions::Two { base_speed_radps, continuity: true } = settings.regions {
        base_speed = Some(base_speed_radps);
        let mut keys: Vec<(u64, bool, u64)> =
            basis.terms.iter().map(super::basis::Term::torque_key).collect();
        keys.sort_unstable();
        keys.dedup();
        for key in keys {
            let mut e = vec![0.0; m];
            for (j, t) in basis.terms.iter().enumerate() {
                if t.torque_key() == key {
                    let v = t.value(1.0, base_speed_radps);
                    e[j] = v * scale[j];
                    e[p + j] = -v * scale[p + j];
                }
            }
            let norm = e.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 0.0 {
                equality_rows.push(e.iter().map(|v| v / norm).collect());
            }
        }
    }
    let k = equality_rows.len();
    // Loss ≥ 0 at every map point and every extra positivity point, for free-sign bases.
    let mut positivity_rows: Vec<Vec<f64>> = Vec::new();
    if basis.positive_loss {
        let extra = settings.positivity_points.iter().copied();
        for (torque_nm, speed_radps) in
            loss_map.points.iter().map(|pt| (pt.torque_nm, pt.shaft_speed_radps)).chain(extra)
        {
            let r = region_of(settings.regions, speed_radps);
            let mut g = vec![0.0; m];
            for (j, t) in basis.terms.iter().enumerate() {
                g[r * p + j] = t.value(torque_nm, speed_radps) * scale[r * p + j];
            }
            let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm.is_finite() && norm > 0.0 {
                positivity_rows.push(g.iter().map(|v| v / norm).collect());
            }
        }
    }
    let g_rows = positivity_rows.len();
    let problem = ReducedProblem {
        r: r_full,
        z: z_full,
        rho2,
        equalities: Mat::from_fn(k, m, |i, j| equality_rows[i][j]),
        bounded: (0..n_regions).flat_map(|_| basis.terms.iter().map(|t| t.non_negative)).collect(),
        inequalities: Mat::from_fn(g_rows, m, |i, j| positivity_rows[i][j]),
    };
    Ok(Assembled {
        problem,
        scale,
        kinds,
        region_points: counts.iter().map(|c| c.0).collect(),
        region_first_loss: first_loss,
        max_abs_torque_nm,
        region_rank,
        base_speed,
        reduction,
    })
}

/// Calibrate `basis` against `loss_map`.
///
/// Minimises Σ w_k·(φ_kᵀc − P_loss,k)² with φ the basis terms at each point, subject to
/// c_j ≥ 0 where the basis says so and, with two regions and continuity, equal losses of
/// both regions along ω = ω_base. The design is reduced by QR per region, its columns scaled
/// to unit norm, the QP solved by clarabel and polished on its active set.
pub fn calibrate(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
) -> Result<Calibration, FitError> {
    settings.validate(loss_map)?;
    let p = basis.len();
    let Assembled {
        problem,
        scale,
        kinds,
        region_points,
        region_first_loss: shifts,
        max_abs_torque_nm,
        region_rank,
        base_speed,
        reduction,
    } = assemble(loss_map, basis, settings)?;
    let n_regions = kinds.len();
    let m = p * n_regions;
    let k = problem.equalities.nrows();
    let certified = match settings.solver {
        Solver::Auto => certified_from(&problem, vec![false; m])?,
        Solver::Clarabel => None,
    };
    let (solution, polished, solver) = if let Some(solution) = certified {
        (solution, false, "kkt_certified")
    } else {
        let (solution, polished) = solve_with_constraint_generation(&problem)?;
        (solution, polished, "clarabel")
    };

    // Unconstrained cross-check per region (no bounds, no continuity): R_block·x = z_block.
    let mut unconstrained = vec![0.0; m];
    for ri in 0..n_regions {
        let block = Mat::from_fn(p, p, |i, j| problem.r[(ri * p + i, ri * p + j)]);
        let x = back_substitute(&block, &problem.z[ri * p..(ri + 1) * p]);
        for j in 0..p {
            unconstrained[ri * p + j] = x[j] * scale[ri * p + j];
        }
    }
    let coefficients: Vec<f64> = solution.x.iter().zip(&scale).map(|(x, d)| x * d).collect();
    if let Some(bad) = coefficients.iter().find(|c| !c.is_finite()) {
        return Err(FitError::NonFiniteSolution(format!("{bad}")));
    }

    // Residuals, efficiencies and the region statistics, in one pass over the points.
    let parts = chunked(loss_map.points.len(), |start, end| {
        pulp::Arch::new().dispatch(ResidualSimd {
            loss_map,
            range: (start, end),
            basis,
            settings,
            coefficients: &coefficients,
            shifts: &shifts,
        })
    });
    let mut acc = parts[0].clone();
    for part in &parts[1..] {
        for (a, b) in acc.iter_mut().zip(part) {
            a.merge(b);
        }
    }
    // The objective summed from the points themselves (the reduced problem's constant ρ² is
    // only accurate to rounding of ‖√W·y‖²).
    let objective: f64 = acc.iter().map(|a| a.weighted_residual_sq).sum();

    // Covariance of the free coefficients, σ²·N(NᵀRᵀRN)⁻¹Nᵀ in scaled space.
    let free: Vec<usize> = (0..m).filter(|&j| !solution.at_bound[j]).collect();
    let e_free = Mat::from_fn(k, free.len(), |i, j| problem.equalities[(i, free[j])]);
    let null = null_space(&e_free)?;
    let r_free = Mat::from_fn(m, free.len(), |i, j| problem.r[(i, free[j])]);
    let inverse = constrained_inverse_gram(&r_free, &null)?;
    let n_total: usize = region_points.iter().sum();
    let dof = n_total.saturating_sub(null.ncols());
    let sigma2 = if dof > 0 { objective / dof as f64 } else { f64::NAN };
    let t = student_t_975(dof);
    let mut ci = vec![None; m];
    if let Some(inv) = inverse {
        for (a, &j) in free.iter().enumerate() {
            let var = sigma2 * inv[(a, a)] * scale[j] * scale[j];
            ci[j] = Some(t * var.max(0.0).sqrt());
        }
    }

    let mut regions = Vec::with_capacity(n_regions);
    for (ri, kind) in kinds.iter().enumerate() {
        let a = &acc[ri];
        let n = a.count as f64;
        let (rk, cond) = region_rank[ri];
        regions.push(RegionFit {
            region: *kind,
            points: a.count,
            coefficients: coefficients[ri * p..(ri + 1) * p].to_vec(),
            ci95: ci[ri * p..(ri + 1) * p].to_vec(),
            at_bound: solution.at_bound[ri * p..(ri + 1) * p].to_vec(),
            unconstrained: unconstrained[ri * p..(ri + 1) * p].to_vec(),
            rank: rk,
            condition_number: cond,
            rmse_w: (a.residual_sq / n).sqrt(),
            r_squared: a.r_squared(),
            max_abs_residual_w: a.residual_max,
            efficiency_rmse_pct_points: (a.efficiency_sq / n).sqrt(),
            efficiency_max_abs_error_pct_points: a.efficiency_max,
        });
    }
    // Continuity gap along ω = ω_base over the map's torque range (101 torques).
    let continuity_max_gap_w = base_speed.map(|wb| {
        let t_max = max_abs_torque_nm;
        (0..=100)
            .map(|i| {
                let t = t_max * f64::from(i) / 100.0;
                (basis.loss_w(&coefficients[..p], t, wb) - basis.loss_w(&coefficients[p..], t, wb)).abs()
            })
            .fold(0.0, f64::max)
    });
    Ok(Calibration {
        basis: basis.clone(),
        regions_setting: settings.regions,
        weighting: settings.weighting.name(),
        regions,
        diagnostics: Diagnostics {
            solver,
            solver_iterations: solution.iterations,
            objective,
            reduction,
            polished,
            continuity_constraints: k,
            continuity_max_gap_w,
        },
    })
}

/// The QP's optimum, certified by the KKT conditions, from an active-set iteration that
/// starts by holding the coefficients `held` at their bounds; `None` when the iteration
/// does not certify a solution (then clarabel, or its result, stands).
///
/// Each step solves the least squares under the equalities with the held coefficients at 0.
/// A free bounded coefficient that comes out negative is held; when none does, the
/// multipliers μ_j = (∇f + Eᵀλ)_j of the held ones are computed, and the most negative is
/// released. A point that is primal feasible with every μ_j ≥ 0 (to rounding) is optimal:
/// the QP is convex, so the KKT conditions are sufficient. Problems with general
/// inequalities (G·x ≥ 0), non-unique multipliers, or more than 2m + 2 steps are left to
/// clarabel.
fn certified_from(problem: &ReducedProblem, mut held: Vec<bool>) -> Result<Option<Solution>, FitError> {
    if problem.inequalities.nrows() > 0 {
        return Ok(None);
    }
    let m = problem.unknowns();
    let k = problem.equalities.nrows();
    let tolerance = 1e-9 * problem.z.iter().map(|v| v.abs()).fold(problem.rho2.sqrt(), f64::max).max(1e-300);
    for _ in 0..2 * m + 2 {
        let free: Vec<usize> = (0..m).filter(|&j| !held[j]).collect();
        let (x, lambda) = equality_constrained_lstsq(&problem.r, &problem.z, &problem.equalities, &free)?;
        let negative: Vec<usize> =
            free.iter().copied().filter(|&j| problem.bounded[j] && x[j] < 0.0).collect();
        if !negative.is_empty() {
            for j in negative {
                held[j] = true;
            }
            continue;
        }
        // g = Rᵀ(R·x − z), the gradient of ½‖R·x − z‖²; stationarity g + Eᵀλ must vanish on
        // the free coefficients (else λ is not unique) and is μ on the held ones.
        let residual: Vec<f64> =
            (0..m).map(|i| (0..m).map(|j| problem.r[(i, j)] * x[j]).sum::<f64>() - problem.z[i]).collect();
        let stationarity: Vec<f64> = (0..m)
            .map(|j| {
                (0..m).map(|i| problem.r[(i, j)] * residual[i]).sum::<f64>()
                    + (0..k).map(|i| problem.equalities[(i, j)] * lambda[i]).sum::<f64>()
            })
            .collect();
        if !free.iter().all(|&j| stationarity[j].abs() <= tolerance) {
            return Ok(None);
        }
        let worst = (0..m).filter(|&j| held[j]).min_by(|&a, &b| stationarity[a].total_cmp(&stationarity[b]));
        match worst {
            Some(j) if stationarity[j] < -tolerance => held[j] = false,
            _ => {
                let objective = problem.objective(&x);
                return Ok(Some(Solution { x, objective, iterations: 0, at_bound: held }));
            }
        }
    }
    Ok(None)
}

/// Solve with clarabel and polish; for problems with inequalities (loss ≥ 0 at many points),
/// by constraint generation: solve with the constraints violated so far, add the ones the
/// solution violates, repeat. When no constraint is violated, the solution of the relaxed
/// problem is feasible for the full one and therefore optimal for it; most calibrations need
/// no inequality at all, and then the QP stays small.
fn solve_with_constraint_generation(problem: &ReducedProblem) -> Result<(Solution, bool), FitError> {
    let g = problem.inequalities.nrows();
    if g == 0 {
        let clarabel = qp::solve(problem)?;
        return polish(problem, clarabel);
    }
    let m = problem.unknowns();
    let mut active: Vec<usize> = Vec::new();
    for _ in 0..20 {
        let sub = ReducedProblem {
            inequalities: Mat::from_fn(active.len(), m, |i, j| problem.inequalities[(active[i], j)]),
            ..problem.clone()
        };
        let clarabel = qp::solve(&sub)?;
        let (solution, polished) = polish(&sub, clarabel)?;
        let xmax = solution.x.iter().map(|v| v.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        let violated: Vec<usize> = (0..g)
            .filter(|i| !active.contains(i))
            .filter(|&i| {
                (0..m).map(|j| problem.inequalities[(i, j)] * solution.x[j]).sum::<f64>() < -1e-9 * xmax
            })
            .collect();
        if violated.is_empty() {
            return Ok((solution, polished));
        }
        active.extend(violated);
    }
    let clarabel = qp::solve(problem)?;
    polish(problem, clarabel)
}

/// Re-solve exactly on clarabel's active set: the interior-point solution is accurate to its
/// tolerances (and approaches a degenerate bound only slowly); the equality-constrained least
/// squares on the same active set is accurate to rounding. The active set is read at a ladder
/// of thresholds; a candidate is kept only if it is feasible and no worse than clarabel's.
fn polish(problem: &ReducedProblem, clarabel: Solution) -> Result<(Solution, bool), FitError> {
    let m = problem.unknowns();
    let xmax = clarabel.x.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
    let mut best: Option<Solution> = None;
    for threshold in [1e-3, 1e-5, 1e-7, 1e-9] {
        let at_bound: Vec<bool> =
            (0..m).map(|j| problem.bounded[j] && clarabel.x[j] <= threshold * xmax).collect();
        // Clarabel meets its gap tolerance relative to ‖z‖², which on near-exact data can
        // leave a degenerate bound unidentified: an active-set iteration from its guess,
        // certified by the KKT conditions, settles it exactly.
        if let Some(certified) = certified_from(problem, at_bound.clone())? {
            return Ok((Solution { iterations: clarabel.iterations, ..certified }, true));
        }
        let free: Vec<usize> = (0..m).filter(|&j| !at_bound[j]).collect();
        let (x, _) = equality_constrained_lstsq(&problem.r, &problem.z, &problem.equalities, &free)?;
        let feasible = (0..m).all(|j| !problem.bounded[j] || x[j] >= 0.0)
            && (0..problem.inequalities.nrows())
                .all(|i| (0..m).map(|j| problem.inequalities[(i, j)] * x[j]).sum::<f64>() >= -1e-12 * xmax);
        let objective = problem.objective(&x);
        let bound = best.as_ref().map_or(clarabel.objective * (1.0 + 1e-9) + 1e-300, |b| b.objective);
        if feasible && objective <= bound {
            best = Some(Solution { x, objective, iterations: clarabel.iterations, at_bound });
        }
    }
    Ok(best.map_or((clarabel, false), |b| (b, true)))
}

/// Σ w_k·(φ_kᵀc − P_loss,k)² over the loss map for coefficients `c` (all regions, basis order).
fn objective_on_map(loss_map: &LossMap, basis: &LossBasis, settings: &FitSettings, c: &[f64]) -> f64 {
    let p = basis.len();
    loss_map
        .points
        .iter()
        .enumerate()
        .map(|(k, pt)| {
            let r = region_of(settings.regions, pt.shaft_speed_radps);
            let residual =
                pt.loss_w - basis.loss_w(&c[r * p..(r + 1) * p], pt.torque_nm, pt.shaft_speed_radps);
            weight_of(&settings.weighting, k, pt.loss_w) * residual * residual
        })
        .sum()
}

/// Solve the same calibration problem three ways and return each objective, summed over the
/// map's points: (the settings' solver, clarabel polished on its active set, the independent
/// active-set solver). For tests and diagnostics.
pub fn cross_check_objectives(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
) -> Result<(f64, f64, f64), FitError> {
    let calibration = calibrate(loss_map, basis, settings)?;
    let forced = FitSettings { solver: Solver::Clarabel, ..settings.clone() };
    let clarabel = calibrate(loss_map, basis, &forced)?;
    let assembled = assemble(loss_map, basis, settings)?;
    let active = active_set::solve(&assembled.problem)?;
    let c: Vec<f64> = active.x.iter().zip(&assembled.scale).map(|(x, d)| x * d).collect();
    Ok((
        calibration.diagnostics.objective,
        clarabel.diagnostics.objective,
        objective_on_map(loss_map, basis, settings, &c),
    ))
}
