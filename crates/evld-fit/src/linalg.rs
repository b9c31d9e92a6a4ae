//! Dense linear algebra on faer: incremental Gram and QR reductions of the design, equality-constrained
//! least squares, singular values.

// The fixed-width Gram kernel indexes rows and lanes by the same counters.
#![allow(clippy::needless_range_loop)]

use crate::design::{BLOCK, Column, dot};
use crate::error::FitError;
use faer::Mat;
use faer::prelude::SolveLstsq;

/// Rows per QR chunk: large enough to amortise, small enough to stay in cache.
const CHUNK_ROWS: usize = 4096;

/// The least-squares problem ‖A·x − b‖² reduced by QR to ‖R·x − z‖² + ρ² (R is m×m upper
/// triangular), accumulated chunk by chunk so that a million-row design never exists whole.
#[derive(Debug, Clone)]
pub struct QrReduction {
    columns: usize,
    /// Triangular factor of [A | b] so far, (m+1)×(m+1) (fewer rows until enough data).
    r_aug: Mat<f64>,
    pending: Vec<f64>,
    pending_rows: usize,
}

impl QrReduction {
    /// An empty reduction for `columns` unknowns.
    pub fn new(columns: usize) -> Self {
        Self { columns, r_aug: Mat::zeros(0, columns + 1), pending: Vec::new(), pending_rows: 0 }
    }

    /// Add one row a (length m) with right-hand side b.
    pub fn push_row(&mut self, a: &[f64], b: f64) {
        self.pending.extend_from_slice(a);
        self.pending.push(b);
        self.pending_rows += 1;
        if self.pending_rows == CHUNK_ROWS {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.pending_rows == 0 {
            return;
        }
        let width = self.columns + 1;
        let existing = self.r_aug.nrows();
        let stacked = Mat::from_fn(existing + self.pending_rows, width, |i, j| {
            if i < existing { self.r_aug[(i, j)] } else { self.pending[(i - existing) * width + j] }
        });
        let qr = stacked.qr();
        let r = qr.thin_R();
        self.r_aug = Mat::from_fn(r.nrows(), width, |i, j| if j >= i { r[(i, j)] } else { 0.0 });
        self.pending.clear();
        self.pending_rows = 0;
    }

    /// Finish: (R m×m, z, ρ²). Missing rows (fewer data rows than m) are zero.
    pub fn finish(mut self) -> (Mat<f64>, Vec<f64>, f64) {
        self.flush();
        let m = self.columns;
        let rows = self.r_aug.nrows();
        let r = Mat::from_fn(m, m, |i, j| if i < rows { self.r_aug[(i, j)] } else { 0.0 });
        let z = (0..m).map(|i| if i < rows { self.r_aug[(i, m)] } else { 0.0 }).collect();
        let rho = if rows > m { self.r_aug[(m, m)] } else { 0.0 };
        (r, z, rho * rho)
    }

    /// Finish and scale the columns of R to unit norm.
    pub fn finish_scaled(self) -> ScaledReduction {
        let (r, z, rho2) = self.finish();
        ScaledReduction::from_unscaled(&r, z, rho2)
    }
}

/// A design reduced to a scaled triangular least-squares problem: minimise ‖R·x − z‖² + ρ²
/// over x, with c_j = x_j / norms_j the unscaled coefficients and every column of R of unit
/// norm.
#[derive(Debug, Clone)]
pub struct ScaledReduction {
    /// Upper triangular, m×m, unit-norm columns.
    pub r: Mat<f64>,
    /// Right-hand side, length m.
    pub z: Vec<f64>,
    /// Residual no coefficients can explain [W²]. From the Gram reduction it is
    /// bᵀb − ‖z‖², accurate only to a few ε·bᵀb: use it for scaling and for comparing
    /// candidates (where it cancels), not as the objective.
    pub rho2: f64,
    /// Column norms of the weighted design.
    pub norms: Vec<f64>,
}

impl ScaledReduction {
    /// Scale a (non-scaled) triangular reduction: R·diag(1/norms); a zero column (norm 0)
    /// stays zero, for the rank check to find.
    fn from_unscaled(r: &Mat<f64>, z: Vec<f64>, rho2: f64) -> Self {
        let m = r.ncols();
        let norms: Vec<f64> =
            (0..m).map(|j| (0..r.nrows()).map(|i| r[(i, j)] * r[(i, j)]).sum::<f64>().sqrt()).collect();
        let r = Mat::from_fn(m, m, |i, j| if norms[j] > 0.0 { r[(i, j)] / norms[j] } else { 0.0 });
        Self { r, z, rho2, norms }
    }
}

/// The least-squares problem reduced through the augmented Gram matrix [A b]ᵀ[A b] in one
/// pass: (m+1)(m+2)/2 multiply-adds per row and no storage of the design.
///
/// Forming the Gram matrix squares the condition number, so the result is only used when the
/// scaled design is well conditioned (the caller checks κ and falls back to [`QrReduction`]);
/// the columns are scaled before the Cholesky factorisation, which is what keeps terms of
/// very different magnitude (1 and ω³) from spoiling it.
#[derive(Debug, Clone)]
pub struct GramReduction {
    columns: usize,
    /// Packed upper triangle of the augmented Gram matrix, all rows so far.
    total: Vec<f64>,
    /// Kahan compensation of `total`: each block's sums are added compensated, so the
    /// rounding error does not grow with the number of blocks.
    compensation: Vec<f64>,
    /// Scratch for masked columns.
    masked: Vec<Column>,
}

impl GramReduction {
    /// An empty reduction for `columns` unknowns.
    pub fn new(columns: usize) -> Self {
        let packed = (columns + 1) * (columns + 2) / 2;
        Self { columns, total: vec![0.0; packed], compensation: vec![0.0; packed], masked: Vec::new() }
    }

    /// Add another reduction's sums (of other rows), compensated.
    pub fn merge(&mut self, other: &Self) {
        let sums: Vec<f64> = other.total.iter().zip(&other.compensation).map(|(t, c)| t - c).collect();
        self.add_sums(&sums);
    }

    /// Whether every sum is finite (a NaN or infinite value in any row makes it false).
    pub fn is_finite(&self) -> bool {
        self.total.iter().all(|v| v.is_finite())
    }

    /// Add a block of rows: the design's columns and the right-hand side (entries beyond the
    /// block's rows must be 0), only the rows where `mask` is 1 when a mask is given.
    #[inline]
    pub fn add_block(&mut self, design: &[Column], rhs: &Column, mask: Option<&Column>) {
        let w = self.columns + 1;
        let mut scratch = std::mem::take(&mut self.masked);
        if let Some(m) = mask {
            scratch.resize(w, [0.0; BLOCK]);
            for (i, out) in scratch.iter_mut().enumerate() {
                let c = if i < self.columns { &design[i] } else { rhs };
                for k in 0..BLOCK {
                    out[k] = c[k] * m[k];
                }
            }
        }
        let column = |i: usize| match mask {
            Some(_) => &scratch[i],
            None if i < self.columns => &design[i],
            None => rhs,
        };
        if w <= MAX_FIXED_WIDTH {
            let refs: [&Column; MAX_FIXED_WIDTH] = std::array::from_fn(|i| column(i.min(w - 1)));
            let sums = block_gram(&refs, w);
            self.add_sums(&sums[..w * (w + 1) / 2]);
        } else {
            let mut sums = Vec::with_capacity(w * (w + 1) / 2);
            for i in 0..w {
                for j in i..w {
                    sums.push(dot(column(i), column(j)));
                }
            }
            self.add_sums(&sums);
        }
        self.masked = scratch;
    }

    /// Add a block's packed sums, compensated.
    #[inline]
    fn add_sums(&mut self, sums: &[f64]) {
        for (k, &sum) in sums.iter().enumerate() {
            let y = sum - self.compensation[k];
            let t = self.total[k] + y;
            self.compensation[k] = (t - self.total[k]) - y;
            self.total[k] = t;
        }
    }

    /// Finish: the scaled reduction, or `None` when a column is zero or the scaled Gram
    /// matrix is not numerically positive definite (then reduce by QR instead).
    pub fn finish(self) -> Option<ScaledReduction> {
        let m = self.columns;
        let w = m + 1;
        // Packed index of (i, j), i ≤ j.
        let at = |i: usize, j: usize| i * w - i * (i + 1) / 2 + j;
        let norms: Vec<f64> = (0..m).map(|j| self.total[at(j, j)].sqrt()).collect();
        if norms.iter().any(|n| !(n.is_finite() && *n > 0.0)) {
            return None;
        }
        let g = |i: usize, j: usize| {
            let (i, j) = if i <= j { (i, j) } else { (j, i) };
            self.total[at(i, j)] / (norms[i] * norms[j])
        };
        // Cholesky G = RᵀR of the scaled (unit-diagonal) Gram matrix.
        let mut r = Mat::<f64>::zeros(m, m);
        for j in 0..m {
            let d = g(j, j) - (0..j).map(|k| r[(k, j)] * r[(k, j)]).sum::<f64>();
            // A pivot this small means κ > 1e6: the caller would refuse it anyway.
            if d.is_nan() || d <= 1e-12 {
                return None;
            }
            let rjj = d.sqrt();
            r[(j, j)] = rjj;
            for i in j + 1..m {
                r[(j, i)] = (g(j, i) - (0..j).map(|k| r[(k, j)] * r[(k, i)]).sum::<f64>()) / rjj;
            }
        }
        // z = R⁻ᵀ·(D·Aᵀb) by forward substitution; ρ² = bᵀb − ‖z‖².
        let mut z = vec![0.0; m];
        for i in 0..m {
            let h = self.total[at(i, m)] / norms[i];
            z[i] = (h - (0..i).map(|k| r[(k, i)] * z[k]).sum::<f64>()) / r[(i, i)];
        }
        let rho2 = (self.total[at(m, m)] - z.iter().map(|v| v * v).sum::<f64>()).max(0.0);
        Some(ScaledReduction { r, z, rho2, norms })
    }
}

/// Widest augmented design (terms + 1) with a register-blocked Gram update.
const MAX_FIXED_WIDTH: usize = 8;

/// Packed upper triangle of CᵀC for a block's first `w` columns C (w ≤ 8).
#[inline]
fn block_gram(columns: &[&Column; MAX_FIXED_WIDTH], w: usize) -> [f64; 36] {
    match w {
        1 => fixed_gram::<1>(columns),
        2 => fixed_gram::<2>(columns),
        3 => fixed_gram::<3>(columns),
        4 => fixed_gram::<4>(columns),
        5 => fixed_gram::<5>(columns),
        6 => fixed_gram::<6>(columns),
        7 => fixed_gram::<7>(columns),
        _ => fixed_gram::<8>(columns),
    }
}

/// The Gram update for a fixed width: four rows at a time, every product of the row group
/// accumulated at once (one load per value instead of two per product), four lanes per sum.
#[inline]
fn fixed_gram<const W: usize>(columns: &[&Column; MAX_FIXED_WIDTH]) -> [f64; 36] {
    const LANES: usize = 4;
    let mut acc = [[[0.0_f64; LANES]; W]; W];
    for group in 0..BLOCK / LANES {
        let v: [[f64; LANES]; W] =
            std::array::from_fn(|i| std::array::from_fn(|l| columns[i][group * LANES + l]));
        for i in 0..W {
            for j in i..W {
                for l in 0..LANES {
                    acc[i][j][l] += v[i][l] * v[j][l];
                }
            }
        }
    }
    let mut sums = [0.0; 36];
    let mut k = 0;
    for i in 0..W {
        for j in i..W {
            let a = acc[i][j];
            sums[k] = (a[0] + a[2]) + (a[1] + a[3]);
            k += 1;
        }
    }
    sums
}

/// Solve the upper-triangular system R·x = z by back substitution.
pub fn back_substitute(r: &Mat<f64>, z: &[f64]) -> Vec<f64> {
    let m = r.ncols();
    let mut x = vec![0.0; m];
    for i in (0..m).rev() {
        x[i] = (z[i] - (i + 1..m).map(|j| r[(i, j)] * x[j]).sum::<f64>()) / r[(i, i)];
    }
    x
}

/// Singular values of a small matrix, largest first.
pub fn singular_values(a: &Mat<f64>) -> Result<Vec<f64>, FitError> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(Vec::new());
    }
    let mut s =
        a.singular_values().map_err(|e| FitError::LinearAlgebra(format!("SVD did not converge: {e:?}")))?;
    s.sort_by(|x, y| y.total_cmp(x));
    Ok(s)
}

/// Numerical rank from singular values (relative threshold `tol`).
pub fn rank(singular: &[f64], tol: f64) -> usize {
    let max = singular.first().copied().unwrap_or(0.0);
    singular.iter().filter(|&&s| s > tol * max).count()
}

/// Solve min ‖R_F·x_F − z‖² subject to E_F·x_F = 0 over the columns `free` (other x are 0).
///
/// Equalities are eliminated through the null space of E_F (from its SVD), and the reduced
/// least-squares problem is solved by QR: no normal equations, so no squared condition number.
/// Returns (x over all columns, multipliers λ of E with min norm).
pub fn equality_constrained_lstsq(
    r: &Mat<f64>,
    z: &[f64],
    e: &Mat<f64>,
    free: &[usize],
) -> Result<(Vec<f64>, Vec<f64>), FitError> {
    let m = r.ncols();
    let k = e.nrows();
    let f = free.len();
    let mut x = vec![0.0; m];
    if f == 0 {
        return Ok((x, vec![0.0; k]));
    }
    let e_f = Mat::from_fn(k, f, |i, j| e[(i, free[j])]);
    // Null space N of E_F (f × (f − rank)) and its SVD for the multipliers.
    let (null, svd) = if k == 0 {
        (Mat::from_fn(f, f, |i, j| if i == j { 1.0 } else { 0.0 }), None)
    } else {
        let (svd, r_e) = constraint_svd(&e_f)?;
        let v = svd.V();
        (Mat::from_fn(f, f - r_e, |i, j| v[(i, r_e + j)]), Some((svd, r_e)))
    };
    if null.ncols() > 0 {
        let a = Mat::from_fn(r.nrows(), null.ncols(), |i, j| {
            (0..f).map(|c| r[(i, free[c])] * null[(c, j)]).sum::<f64>()
        });
        let rhs = Mat::from_fn(z.len(), 1, |i, _| z[i]);
        let y = a.qr().solve_lstsq(&rhs);
        for (c, &col) in free.iter().enumerate() {
            x[col] = (0..null.ncols()).map(|j| null[(c, j)] * y[(j, 0)]).sum();
        }
    }
    // λ: E_Fᵀλ = −g_F with g = Rᵀ(Rx − z), min-norm via the SVD.
    let mut lambda = vec![0.0; k];
    if let Some((svd, r_e)) = svd {
        let residual: Vec<f64> =
            (0..r.nrows()).map(|i| (0..m).map(|j| r[(i, j)] * x[j]).sum::<f64>() - z[i]).collect();
        let g_f: Vec<f64> =
            free.iter().map(|&col| (0..r.nrows()).map(|i| r[(i, col)] * residual[i]).sum()).collect();
        let (u, v, s) = (svd.U(), svd.V(), svd.S().column_vector());
        for idx in 0..r_e {
            let vtg: f64 = (0..f).map(|c| v[(c, idx)] * g_f[c]).sum();
            let coef = -vtg / s[idx];
            for (row, l) in lambda.iter_mut().enumerate() {
                *l += u[(row, idx)] * coef;
            }
        }
    }
    Ok((x, lambda))
}

/// The SVD of the active constraints E_F and their numerical rank (singular values above
/// 1e-12 of the largest).
fn constraint_svd(e_f: &Mat<f64>) -> Result<(faer::linalg::solvers::Svd<f64>, usize), FitError> {
    let svd =
        e_f.svd().map_err(|e| FitError::LinearAlgebra(format!("SVD of the constraints failed: {e:?}")))?;
    let s = svd.S().column_vector();
    let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0, f64::max);
    let r_e = (0..s.nrows()).filter(|&i| s[i] > 1e-12 * smax.max(1e-300)).count();
    Ok((svd, r_e))
}

/// min ‖R_F·x_F − z‖ over the coefficients `free` (the others 0) subject to E_F·x_F = rhs:
/// x = x_p + N·y with x_p the minimum-norm solution of the constraints (by the SVD of E_F)
/// and N its null space, y the least squares of R_F·N·y = z − R_F·x_p (Householder QR).
pub fn affine_constrained_lstsq(
    r: &Mat<f64>,
    z: &[f64],
    e: &Mat<f64>,
    rhs: &[f64],
    free: &[usize],
) -> Result<Vec<f64>, FitError> {
    let m = r.ncols();
    let k = e.nrows();
    let f = free.len();
    let mut x = vec![0.0; m];
    if f == 0 {
        return Ok(x);
    }
    let mut particular = vec![0.0; f];
    let null = if k == 0 {
        Mat::from_fn(f, f, |i, j| if i == j { 1.0 } else { 0.0 })
    } else {
        let e_f = Mat::from_fn(k, f, |i, j| e[(i, free[j])]);
        let (svd, r_e) = constraint_svd(&e_f)?;
        let s = svd.S().column_vector();
        let (u, v) = (svd.U(), svd.V());
        for i in 0..r_e {
            let c = (0..k).map(|l| u[(l, i)] * rhs[l]).sum::<f64>() / s[i];
            for (row, p) in particular.iter_mut().enumerate() {
                *p += v[(row, i)] * c;
            }
        }
        Mat::from_fn(f, f - r_e, |i, j| v[(i, r_e + j)])
    };
    for (c, &col) in free.iter().enumerate() {
        x[col] = particular[c];
    }
    if null.ncols() > 0 {
        let a = Mat::from_fn(r.nrows(), null.ncols(), |i, j| {
            (0..f).map(|c| r[(i, free[c])] * null[(c, j)]).sum::<f64>()
        });
        let target = Mat::from_fn(z.len(), 1, |i, _| {
            z[i] - (0..f).map(|c| r[(i, free[c])] * particular[c]).sum::<f64>()
        });
        let y = a.qr().solve_lstsq(&target);
        for (c, &col) in free.iter().enumerate() {
            x[col] += (0..null.ncols()).map(|j| null[(c, j)] * y[(j, 0)]).sum::<f64>();
        }
    }
    Ok(x)
}

/// Orthonormal basis of the null space of `e` (k×f), as f×(f − rank) columns.
pub fn null_space(e: &Mat<f64>) -> Result<Mat<f64>, FitError> {
    let f = e.ncols();
    if e.nrows() == 0 || f == 0 {
        return Ok(Mat::from_fn(f, f, |i, j| if i == j { 1.0 } else { 0.0 }));
    }
    let svd =
        e.svd().map_err(|err| FitError::LinearAlgebra(format!("SVD of the constraints failed: {err:?}")))?;
    let s = svd.S().column_vector();
    let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0, f64::max);
    let r_e = (0..s.nrows()).filter(|&i| s[i] > 1e-12 * smax.max(1e-300)).count();
    let v = svd.V();
    Ok(Mat::from_fn(f, f - r_e, |i, j| v[(i, r_e + j)]))
}

/// (Nᵀ·AᵀA·N)⁻¹ sandwiched back: N·(NᵀAᵀAN)⁻¹·Nᵀ, through the SVD of A·N (no normal equations).
/// `None` when A·N is rank-deficient.
pub fn constrained_inverse_gram(a: &Mat<f64>, null: &Mat<f64>) -> Result<Option<Mat<f64>>, FitError> {
    let f = null.nrows();
    let q = null.ncols();
    if q == 0 {
        return Ok(Some(Mat::zeros(f, f)));
    }
    let an = a * null;
    let svd = an.thin_svd().map_err(|e| FitError::LinearAlgebra(format!("SVD failed: {e:?}")))?;
    let s = svd.S().column_vector();
    let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0, f64::max);
    if (0..s.nrows()).any(|i| s[i] <= 1e-13 * smax) || s.nrows() < q {
        return Ok(None);
    }
    let v = svd.V();
    // (AN)ᵀ(AN) = V S² Vᵀ → inverse V S⁻² Vᵀ.
    let w = Mat::from_fn(q, q, |i, j| (0..q).map(|l| v[(i, l)] * v[(j, l)] / (s[l] * s[l])).sum::<f64>());
    Ok(Some(null * &w * null.transpose()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn chunked_reduction_matches_a_direct_solve() {
        // y = 1 + 2x + 3x², exact, 10 000 rows (three chunks).
        let mut q = QrReduction::new(3);
        for i in 0..10_000 {
            let x = f64::from(i) / 1000.0;
            q.push_row(&[1.0, x, x * x], 1.0 + 2.0 * x + 3.0 * x * x);
        }
        let (r, z, rho2) = q.finish();
        let (x, _) = equality_constrained_lstsq(&r, &z, &Mat::zeros(0, 3), &[0, 1, 2]).unwrap();
        assert_relative_eq!(x[0], 1.0, max_relative = 1e-10);
        assert_relative_eq!(x[1], 2.0, max_relative = 1e-10);
        assert_relative_eq!(x[2], 3.0, max_relative = 1e-10);
        assert!(rho2 < 1e-12);
    }

    #[test]
    fn gram_and_qr_reductions_give_the_same_least_squares() {
        // 1000 rows of a 4-term design with terms of very different size (1, x², x, x³ with
        // x up to 1000) and a noisy right-hand side, fed to the Gram reduction in blocks.
        let rows: Vec<([f64; 4], f64)> = (0..1000)
            .map(|i| {
                let x = 1.0 + f64::from(i) * 0.999;
                let noise = f64::from((i * 7919) % 101) / 101.0 - 0.5;
                ([1.0, x * x, x, x * x * x], 300.0 + 0.35 * x * x + 1.5 * x + 1e-6 * x * x * x + noise)
            })
            .collect();
        let mut qr = QrReduction::new(4);
        let mut gram = GramReduction::new(4);
        for chunk in rows.chunks(BLOCK) {
            let mut design = vec![[0.0; BLOCK]; 4];
            let mut rhs = [0.0; BLOCK];
            for (k, (a, b)) in chunk.iter().enumerate() {
                qr.push_row(a, *b);
                for j in 0..4 {
                    design[j][k] = a[j];
                }
                rhs[k] = *b;
            }
            gram.add_block(&design, &rhs, None);
        }
        let (q, g) = (qr.finish_scaled(), gram.finish().unwrap());
        let (xq, xg) = (back_substitute(&q.r, &q.z), back_substitute(&g.r, &g.z));
        for j in 0..4 {
            assert_relative_eq!(q.norms[j], g.norms[j], max_relative = 1e-13);
            assert_relative_eq!(xq[j] / q.norms[j], xg[j] / g.norms[j], max_relative = 1e-9);
        }
        // ρ² = bᵀb − ‖z‖² from the Gram matrix cancels: accurate to a few ε·bᵀb only (which
        // is why the reported objective is summed from the points).
        let btb: f64 = rows.iter().map(|(_, b)| b * b).sum();
        assert!((q.rho2 - g.rho2).abs() <= 1e-13 * btb, "{} vs {} (bᵀb {btb:e})", q.rho2, g.rho2);
        // A zero column is refused (the caller then reduces by QR and reports the rank).
        let mut empty = GramReduction::new(2);
        empty.add_block(&[[1.0; BLOCK], [0.0; BLOCK]], &[1.0; BLOCK], None);
        assert!(empty.finish().is_none());
    }

    #[test]
    fn equality_constraint_is_honoured() {
        // min (x0 − 1)² + (x1 − 3)² s.t. x0 − x1 = 0  →  x0 = x1 = 2, λ = 2 (gradient sign per Rᵀ(Rx−z)).
        let r = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
        let e = Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 } else { -1.0 });
        let (x, lambda) = equality_constrained_lstsq(&r, &[1.0, 3.0], &e, &[0, 1]).unwrap();
        assert_relative_eq!(x[0], 2.0, max_relative = 1e-12);
        assert_relative_eq!(x[1], 2.0, max_relative = 1e-12);
        // g = x − z = (1, −1); Eᵀλ = −g → λ = −1.
        assert_relative_eq!(lambda[0], -1.0, max_relative = 1e-12);
    }
}
