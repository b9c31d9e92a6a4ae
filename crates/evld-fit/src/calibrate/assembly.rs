//! The weighted least-squares problem of each region: the design reduced through its Gram
//! matrix in blocks of points (or by Householder QR when ill-conditioned), and the constraint rows.

// The lane loops index several arrays by the same lane: plain indices read best.
#![allow(clippy::needless_range_loop)]

use super::result::Reduction;
use super::settings::{FitSettings, RegionKind, Weighting};
use super::statistics::{RegionAccumulator, distinct, squarable};
use crate::basis::LossBasis;
use crate::design::{BLOCK, Block, max_abs};
use crate::error::FitError;
use crate::linalg::{GramReduction, QrReduction, ScaledReduction, rank, singular_values};
use crate::regions::{Regions, region_of};
use crate::sem::{LossMap, LossPoint};
use crate::solve::ReducedProblem;
use faer::Mat;
use rayon::prelude::*;
use std::fmt::Write as _;

/// A scaled design whose condition number is at most this is reduced through its Gram
/// matrix (error ≈ κ²·ε ≤ 1e-10 relative); above it, by Householder QR (≈ κ·ε).
pub(crate) const GRAM_MAX_CONDITION: f64 = 1e3;

/// The weight of loss point `k`: the weighting's, times the map point's own weight when the
/// settings carry them ([`FitSettings::point_weights`]).
#[inline]
pub(crate) fn weight_of(settings: &FitSettings, k: usize, point: &LossPoint) -> f64 {
    let loss_w = point.loss_w;
    let scheme = match &settings.weighting {
        Weighting::Uniform => 1.0,
        Weighting::Relative => 1.0 / (loss_w * loss_w).max(f64::MIN_POSITIVE),
        Weighting::Efficiency => {
            let sensitivity = efficiency_sensitivity(point.mechanical_power_w, loss_w);
            sensitivity * sensitivity
        }
        Weighting::Cycle(w) => w[k],
    };
    match &settings.point_weights {
        Some(weights) => scheme * weights[point.map_index],
        None => scheme,
    }
}

/// |∂η/∂P_loss| at mechanical power `power_w` and loss `loss_w` [1/W]: P/(P + L)² motoring
/// (η = P/(P + L)), 1/|P| generating (η = (|P| − L)/|P|).
#[inline]
pub(crate) fn efficiency_sensitivity(power_w: f64, loss_w: f64) -> f64 {
    if power_w >= 0.0 {
        let input = (power_w + loss_w).max(f64::MIN_POSITIVE);
        power_w / (input * input)
    } else {
        1.0 / power_w.abs()
    }
}

/// The weighted, reduced, scaled problem of a calibration and what is needed to read its
/// solution back.
pub(crate) struct Assembled {
    pub(crate) problem: ReducedProblem,
    /// c = scale ⊙ x.
    pub(crate) scale: Vec<f64>,
    pub(crate) kinds: &'static [RegionKind],
    /// Points per region.
    pub(crate) region_points: Vec<usize>,
    /// The loss of each region's first point (a shift for cancellation-free sums).
    pub(crate) region_first_loss: Vec<f64>,
    /// Largest |T| of the map [N·m].
    pub(crate) max_abs_torque_nm: f64,
    /// (rank, condition number) per region.
    pub(crate) region_rank: Vec<(usize, f64)>,
    pub(crate) base_speed: Option<f64>,
    /// `gram` or `qr`.
    pub(crate) reduction: Reduction,
}

/// Stream every point's weighted design row into `sink(region, row, rhs)`, checking that
/// each value can be squared. Returns (points, points with positive weight) per region.
pub(crate) fn stream_rows(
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
        let w = weight_of(settings, k, pt);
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
pub(crate) const PARALLEL_MIN_POINTS: usize = 100_000;
pub(crate) const PARALLEL_CHUNK: usize = 65_536;

/// `part(start, end)` over consecutive ranges of `n` points, in parallel for large `n`;
/// results in range order.
pub(crate) fn chunked<T: Send>(n: usize, part: impl Fn(usize, usize) -> T + Sync) -> Vec<T> {
    if n <= PARALLEL_MIN_POINTS {
        return vec![part(0, n)];
    }
    (0..n.div_ceil(PARALLEL_CHUNK))
        .into_par_iter()
        .map(|c| part(c * PARALLEL_CHUNK, ((c + 1) * PARALLEL_CHUNK).min(n)))
        .collect()
}

/// What the Gram pass finds in a range of points, per region.
pub(crate) struct GramPart {
    pub(crate) grams: Vec<GramReduction>,
    /// (points, points with positive weight).
    pub(crate) counts: Vec<(usize, usize)>,
    /// No value too large to square.
    pub(crate) squarable: bool,
    /// The loss of the first point.
    pub(crate) first_loss: Vec<Option<f64>>,
    /// Largest |T| of all points [N·m].
    pub(crate) max_abs_torque_nm: f64,
}

/// The Gram reductions, point counts and squarability of the points in `start..end`,
/// [`BLOCK`] consecutive points at a time (each region's rows selected by a mask).
pub(crate) fn gram_part(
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
    let uniform = matches!(settings.weighting, Weighting::Uniform) && settings.point_weights.is_none();
    let mut block = Block::default();
    let mut columns = vec![[0.0; BLOCK]; p];
    let mut rhs = [0.0; BLOCK];
    for (c, points) in loss_map.points[start..end].chunks(BLOCK).enumerate() {
        let first = start + c * BLOCK;
        block.load(points, |i, pt| weight_of(settings, first + i, pt));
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
pub(crate) fn gram_pass(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
    n_regions: usize,
) -> Result<GramSums, FitError> {
    let p = basis.len();
    // Plain multiplies and adds in a fixed lane order, no run-time instruction-set dispatch:
    // the same bits on every CPU.
    let parts = chunked(loss_map.points.len(), |start, end| {
        gram_part(loss_map, (start, end), basis, settings, n_regions)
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
pub(crate) struct GramSums {
    pub(crate) grams: Vec<GramReduction>,
    pub(crate) counts: Vec<(usize, usize)>,
    pub(crate) first_loss: Vec<f64>,
    pub(crate) max_abs_torque_nm: f64,
}

/// Residual statistics per region of the points in `start..end`, [`BLOCK`] consecutive
/// points at a time.
pub(crate) fn residual_part(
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
        block.load(points, |i, pt| weight_of(settings, first + i, pt));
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
pub(crate) fn unidentifiable(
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
pub(crate) fn rank_and_condition(r: &Mat<f64>) -> Result<(usize, f64), FitError> {
    let sv = singular_values(r)?;
    let cond = match (sv.first(), sv.last()) {
        (Some(&hi), Some(&lo)) if lo > 0.0 => hi / lo,
        _ => f64::INFINITY,
    };
    Ok((rank(&sv, 1e-10), cond))
}

pub(crate) fn assemble(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
) -> Result<Assembled, FitError> {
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
    let mut reduction = Reduction::Gram;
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
        reduction = Reduction::Qr;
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
            basis.terms.iter().map(crate::basis::Term::torque_key).collect();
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
    let problem = ReducedProblem {
        r: r_full,
        z: z_full,
        rho2,
        equalities: Mat::from_fn(k, m, |i, j| equality_rows[i][j]),
        bounded: (0..n_regions).flat_map(|_| basis.terms.iter().map(|t| t.non_negative)).collect(),
        inequalities: Mat::zeros(0, m),
        inequality_rhs: Vec::new(),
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
