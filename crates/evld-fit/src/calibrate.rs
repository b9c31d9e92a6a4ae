//! Calibration: assemble the weighted least-squares problem per region, solve it under the
//! bounds and continuity constraints, and measure the fit.

use crate::basis::LossBasis;
use crate::error::FitError;
use crate::linalg::{
    QrReduction, constrained_inverse_gram, equality_constrained_lstsq, null_space, rank, singular_values,
};
use crate::problem::{ReducedProblem, Solution};
use crate::sem::{LossMap, efficiency_from_loss};
use crate::stats::student_t_975;
use crate::{active_set, qp};
use faer::Mat;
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
}

impl Default for FitSettings {
    fn default() -> Self {
        Self { regions: Regions::One, weighting: Weighting::Uniform, positivity_points: Vec::new() }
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
    /// Clarabel iterations.
    pub solver_iterations: u32,
    /// Weighted sum of squared residuals at the solution [W²].
    pub objective: f64,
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
    /// The fit per loss-map point, in loss-map order.
    pub points: Vec<FittedPoint>,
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
}

/// Running sums for one region's fit statistics.
#[derive(Debug, Clone, Default)]
struct RegionAccumulator {
    count: usize,
    /// First loss seen: a shift that keeps Σ(y − shift)² free of cancellation.
    shift: Option<f64>,
    loss_sum: f64,
    loss_sq: f64,
    residual_sq: f64,
    residual_max: f64,
    efficiency_sq: f64,
    efficiency_max: f64,
}

impl RegionAccumulator {
    fn add(&mut self, loss_w: f64, residual_w: f64, efficiency_error_pp: f64) {
        let shift = *self.shift.get_or_insert(loss_w);
        let y = loss_w - shift;
        self.count += 1;
        self.loss_sum += y;
        self.loss_sq += y * y;
        self.residual_sq += residual_w * residual_w;
        self.residual_max = self.residual_max.max(residual_w.abs());
        self.efficiency_sq += efficiency_error_pp * efficiency_error_pp;
        self.efficiency_max = self.efficiency_max.max(efficiency_error_pp.abs());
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

/// The weighted, reduced, scaled problem of a calibration and what is needed to read its
/// solution back.
struct Assembled {
    problem: ReducedProblem,
    /// c = scale ⊙ x.
    scale: Vec<f64>,
    kinds: &'static [RegionKind],
    /// Loss-map indices per region.
    members: Vec<Vec<usize>>,
    /// (rank, condition number) per region.
    region_rank: Vec<(usize, f64)>,
    base_speed: Option<f64>,
}

fn assemble(loss_map: &LossMap, basis: &LossBasis, settings: &FitSettings) -> Result<Assembled, FitError> {
    let p = basis.len();
    let kinds: &'static [RegionKind] = match settings.regions {
        Regions::One => &[RegionKind::All],
        Regions::Two { .. } => &[RegionKind::ConstantTorque, RegionKind::ConstantPower],
    };
    let n_regions = kinds.len();
    let weights: Vec<f64> = loss_map
        .points
        .iter()
        .enumerate()
        .map(|(k, pt)| match &settings.weighting {
            Weighting::Uniform => 1.0,
            Weighting::Relative => 1.0 / (pt.loss_w * pt.loss_w).max(f64::MIN_POSITIVE),
            Weighting::Cycle(w) => w[k],
        })
        .collect();

    // Reduce each region's weighted design by QR; check identifiability.
    let mut reductions: Vec<QrReduction> = (0..n_regions).map(|_| QrReduction::new(p)).collect();
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); n_regions];
    let mut row = vec![0.0; p];
    for (k, pt) in loss_map.points.iter().enumerate() {
        let r = region_of(settings.regions, pt.shaft_speed_radps);
        members[r].push(k);
        let sw = weights[k].sqrt();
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
        reductions[r].push_row(&row, sw * pt.loss_w);
    }
    let m = p * n_regions;
    let mut r_full = Mat::<f64>::zeros(m, m);
    let mut z_full = vec![0.0; m];
    let mut rho2 = 0.0;
    let mut scale = vec![1.0; m];
    let mut region_rank = Vec::with_capacity(n_regions);
    for (ri, reduction) in reductions.into_iter().enumerate() {
        let name = kinds[ri].as_str();
        let n = members[ri].len();
        let positive = members[ri].iter().filter(|&&k| weights[k] > 0.0).count();
        if positive < p {
            return Err(FitError::TooFewPoints { region: name, points: positive, unknowns: p });
        }
        let (r, z, rh) = reduction.finish();
        if !(rh.is_finite()
            && z.iter().all(|v| v.is_finite())
            && (0..p).all(|j| (0..p).all(|i| r[(i, j)].is_finite())))
        {
            return Err(FitError::NonFiniteSolution(format!(
                "region '{name}': the weighted design overflows double precision (losses or terms near 1e150 or more)"
            )));
        }
        let norms: Vec<f64> =
            (0..p).map(|j| (0..p).map(|i| r[(i, j)] * r[(i, j)]).sum::<f64>().sqrt()).collect();
        let scaled = Mat::from_fn(p, p, |i, j| if norms[j] > 0.0 { r[(i, j)] / norms[j] } else { 0.0 });
        let sv = singular_values(&scaled)?;
        let rk = rank(&sv, 1e-10);
        let cond = match (sv.first(), sv.last()) {
            (Some(&hi), Some(&lo)) if lo > 0.0 => hi / lo,
            _ => f64::INFINITY,
        };
        if rk < p || norms.iter().any(|&v| v <= 0.0) {
            // Counting distinct values sorts the region: done only to explain a failure.
            let speeds =
                distinct(members[ri].iter().map(|&k| loss_map.points[k].shaft_speed_radps).collect());
            let torques = distinct(members[ri].iter().map(|&k| loss_map.points[k].torque_nm.abs()).collect());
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
            return Err(FitError::Unidentifiable { region: name, reason });
        }
        region_rank.push((rk, cond));
        for i in 0..p {
            for j in 0..p {
                r_full[(ri * p + i, ri * p + j)] = scaled[(i, j)];
            }
            z_full[ri * p + i] = z[i];
            scale[ri * p + i] = 1.0 / norms[i];
        }
        rho2 += rh;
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
    Ok(Assembled { problem, scale, kinds, members, region_rank, base_speed })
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
    let Assembled { problem, scale, kinds, members, region_rank, base_speed } =
        assemble(loss_map, basis, settings)?;
    let n_regions = kinds.len();
    let m = p * n_regions;
    let k = problem.equalities.nrows();
    let (solution, polished) = solve_with_constraint_generation(&problem)?;

    // Unconstrained cross-check per region (no bounds, no continuity).
    let mut unconstrained = vec![0.0; m];
    for ri in 0..n_regions {
        let block = Mat::from_fn(p, p, |i, j| problem.r[(ri * p + i, ri * p + j)]);
        let zb: Vec<f64> = (0..p).map(|i| problem.z[ri * p + i]).collect();
        let (x, _) = equality_constrained_lstsq(&block, &zb, &Mat::zeros(0, p), &(0..p).collect::<Vec<_>>())?;
        for j in 0..p {
            unconstrained[ri * p + j] = x[j] * scale[ri * p + j];
        }
    }
    let coefficients: Vec<f64> = solution.x.iter().zip(&scale).map(|(x, d)| x * d).collect();
    if let Some(bad) = coefficients.iter().find(|c| !c.is_finite()) {
        return Err(FitError::NonFiniteSolution(format!("{bad}")));
    }

    // Residuals, efficiencies and the region statistics, in one pass over the points.
    let mut points = Vec::with_capacity(loss_map.points.len());
    let mut acc = vec![RegionAccumulator::default(); n_regions];
    for pt in &loss_map.points {
        let r = region_of(settings.regions, pt.shaft_speed_radps);
        let fitted_loss_w =
            basis.loss_w(&coefficients[r * p..(r + 1) * p], pt.torque_nm, pt.shaft_speed_radps);
        let fitted_efficiency_frac = efficiency_from_loss(pt.mechanical_power_w, fitted_loss_w);
        let residual_w = pt.loss_w - fitted_loss_w;
        acc[r].add(pt.loss_w, residual_w, (fitted_efficiency_frac - pt.efficiency_frac) * 100.0);
        points.push(FittedPoint { region: kinds[r], fitted_loss_w, residual_w, fitted_efficiency_frac });
    }

    // Covariance of the free coefficients, σ²·N(NᵀRᵀRN)⁻¹Nᵀ in scaled space.
    let free: Vec<usize> = (0..m).filter(|&j| !solution.at_bound[j]).collect();
    let e_free = Mat::from_fn(k, free.len(), |i, j| problem.equalities[(i, free[j])]);
    let null = null_space(&e_free)?;
    let r_free = Mat::from_fn(m, free.len(), |i, j| problem.r[(i, free[j])]);
    let inverse = constrained_inverse_gram(&r_free, &null)?;
    let n_total: usize = members.iter().map(Vec::len).sum();
    let dof = n_total.saturating_sub(null.ncols());
    let sigma2 = if dof > 0 { solution.objective / dof as f64 } else { f64::NAN };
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
        let t_max = loss_map.points.iter().map(|pt| pt.torque_nm.abs()).fold(0.0, f64::max);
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
        points,
        diagnostics: Diagnostics {
            solver_iterations: solution.iterations,
            objective: solution.objective,
            polished,
            continuity_constraints: k,
            continuity_max_gap_w,
        },
    })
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

/// Solve the same calibration problem with the independent active-set solver and return the
/// objective of both solvers: (clarabel polished, active set). For tests and diagnostics.
pub fn cross_check_objectives(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
) -> Result<(f64, f64, f64), FitError> {
    let calibration = calibrate(loss_map, basis, settings)?;
    let problem = assemble(loss_map, basis, settings)?.problem;
    let clarabel = qp::solve(&problem)?;
    let active = active_set::solve(&problem)?;
    Ok((calibration.diagnostics.objective, clarabel.objective, active.objective))
}
