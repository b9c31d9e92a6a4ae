//! The shared unknowns ([`Calibration`]) fitted to a list's results, leave-one-car-out
//! cross-validation, and each car's variants predicted from its first configuration.

use super::calibration::{ACCESSORY_RANGE_W, CHARGER_EFFICIENCY_RANGE, Calibration, LOSS_SCALE_RANGE};
use super::fleet::{CertifyRow, Features};
use crate::error::{Result, refuse};

/// The constraints G·x ≤ h of the bounds, in x = (1/η, s/η, P/η).
fn constraints() -> Vec<([f64; 3], f64)> {
    let (eta_lo, eta_hi) = CHARGER_EFFICIENCY_RANGE;
    let (s_lo, s_hi) = LOSS_SCALE_RANGE;
    let (p_lo, p_hi) = ACCESSORY_RANGE_W;
    vec![
        ([-1.0, 0.0, 0.0], -1.0 / eta_hi),
        ([1.0, 0.0, 0.0], 1.0 / eta_lo),
        ([s_lo, -1.0, 0.0], 0.0),
        ([-s_hi, 1.0, 0.0], 0.0),
        ([p_lo, 0.0, -1.0], 0.0),
        ([-p_hi, 0.0, 1.0], 0.0),
    ]
}

#[allow(clippy::needless_range_loop, reason = "elimination reads as its indices")]
/// Solve a small dense system by Gaussian elimination with partial pivoting; `None` when
/// singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-14 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

#[allow(clippy::needless_range_loop, reason = "the KKT matrix is filled by its indices")]
/// Fit the shared unknowns to `(features, y [Wh/km])` pairs.
///
/// # Errors
/// Fewer than three results to fit.
pub fn fit(samples: &[(Features, f64)]) -> Result<Calibration> {
    if samples.len() < 3 {
        refuse!("the calibration needs at least three unflagged results (has {})", samples.len());
    }
    // Normal equations of the relative errors: rows f/y, targets 1.
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for (f, y) in samples {
        let row = [f.shaft_wh_per_km / y, f.loss_wh_per_km / y, f.hours_per_km / y];
        for i in 0..3 {
            atb[i] += row[i];
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
        }
    }
    let objective = |x: &[f64]| -> f64 {
        samples
            .iter()
            .map(|(f, y)| {
                let r =
                    (x[0] * f.shaft_wh_per_km + x[1] * f.loss_wh_per_km + x[2] * f.hours_per_km) / y - 1.0;
                r * r
            })
            .sum()
    };
    let g = constraints();
    let mut best: Option<(f64, [f64; 3])> = None;
    let m = g.len();
    for mask in 0_u32..(1 << m) {
        let active: Vec<usize> = (0..m).filter(|i| mask & (1 << i) != 0).collect();
        if active.len() > 3 {
            continue;
        }
        let n = 3 + active.len();
        let mut a = vec![vec![0.0; n]; n];
        let mut b = vec![0.0; n];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = ata[i][j];
            }
            b[i] = atb[i];
        }
        for (k, &c) in active.iter().enumerate() {
            for j in 0..3 {
                a[3 + k][j] = g[c].0[j];
                a[j][3 + k] = g[c].0[j];
            }
            b[3 + k] = g[c].1;
        }
        let Some(sol) = solve(a, b) else { continue };
        let x = [sol[0], sol[1], sol[2]];
        let feasible = g.iter().all(|(gi, hi)| gi[0] * x[0] + gi[1] * x[1] + gi[2] * x[2] <= hi + 1e-9);
        if feasible {
            let value = objective(&x);
            if best.is_none_or(|(v, _)| value < v) {
                best = Some((value, x));
            }
        }
    }
    match best {
        Some((_, x)) => Ok(Calibration::from_x(x)),
        None => refuse!("the calibration found no values within its bounds (the results may be degenerate)"),
    }
}

/// The rows a calibration fits on: counted rows with their features and EPA's value.
pub fn samples<'a>(rows: impl Iterator<Item = &'a CertifyRow>) -> Vec<(Features, f64)> {
    rows.filter(|r| r.counts()).map(|r| (r.features, r.epa_wh_per_km_ac)).collect()
}

/// Leave one car (test vehicle ID) out: refit on the others and predict its rows; sets
/// every counted row's `cv_error_pct`.
///
/// # Errors
/// When a refit has too few results.
pub fn cross_validate(rows: &mut [CertifyRow]) -> Result<()> {
    let cars: Vec<String> = {
        let mut ids: Vec<String> = rows.iter().filter(|r| r.counts()).map(|r| r.vehicle_id.clone()).collect();
        ids.sort();
        ids.dedup();
        ids
    };
    for car in cars {
        let fitted = fit(&samples(rows.iter().filter(|r| r.vehicle_id != car)))?;
        for r in rows.iter_mut().filter(|r| r.vehicle_id == car && r.counts()) {
            let predicted = r.features.predict(&fitted);
            r.cv_error_pct = Some(100.0 * (predicted - r.epa_wh_per_km_ac) / r.epa_wh_per_km_ac);
        }
    }
    Ok(())
}

/// For each test vehicle listed in several configurations: fit that car's own motor-loss
/// scale (with the shared accessory load and charger of `shared`) on its first counted
/// configuration, both cycles, and predict its other configurations; sets `variant_of` and
/// `variant_error_pct`.
pub fn predict_variants(rows: &mut [CertifyRow], shared: &Calibration) {
    let mut cars: Vec<String> = rows.iter().filter(|r| r.counts()).map(|r| r.vehicle_id.clone()).collect();
    cars.sort();
    cars.dedup();
    for car in cars {
        let mut keys: Vec<String> = Vec::new();
        for r in rows.iter().filter(|r| r.vehicle_id == car && r.counts()) {
            if !keys.contains(&r.configuration_key()) {
                keys.push(r.configuration_key());
            }
        }
        if keys.len() < 2 {
            continue;
        }
        let first = keys[0].clone();
        // The one-unknown least squares on relative errors: y/η' ... with x₂ = s/η alone.
        let (mut num, mut den) = (0.0, 0.0);
        for r in rows.iter().filter(|r| r.configuration_key() == first && r.counts()) {
            let f = r.features;
            let y = r.epa_wh_per_km_ac;
            let eta = shared.charger_efficiency_frac;
            let rest = (f.shaft_wh_per_km + shared.accessory_power_w * f.hours_per_km) / eta;
            let b = f.loss_wh_per_km / eta;
            num += b / y * (1.0 - rest / y);
            den += (b / y) * (b / y);
        }
        if den <= 0.0 {
            continue;
        }
        let scale = (num / den).clamp(LOSS_SCALE_RANGE.0, LOSS_SCALE_RANGE.1);
        let own = Calibration { motor_loss_scale: scale, ..*shared };
        for r in
            rows.iter_mut().filter(|r| r.vehicle_id == car && r.counts() && r.configuration_key() != first)
        {
            let predicted = r.features.predict(&own);
            r.variant_of = Some(first.clone());
            r.variant_error_pct = Some(100.0 * (predicted - r.epa_wh_per_km_ac) / r.epa_wh_per_km_ac);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn features(shaft: f64, loss: f64, hours: f64) -> Features {
        Features { shaft_wh_per_km: shaft, loss_wh_per_km: loss, hours_per_km: hours }
    }

    /// Results made from known values are fitted back; values beyond a bound stop at it.
    #[test]
    fn the_fit_recovers_the_values_that_made_the_results() {
        let truth =
            Calibration { accessory_power_w: 350.0, charger_efficiency_frac: 0.87, motor_loss_scale: 1.3 };
        let made: Vec<(Features, f64)> =
            [(120.0, 15.0, 0.05), (140.0, 12.0, 0.03), (100.0, 20.0, 0.04), (160.0, 9.0, 0.011)]
                .iter()
                .map(|&(a, b, c)| {
                    let f = features(a, b, c);
                    (f, f.predict(&truth))
                })
                .collect();
        let c = fit(&made).unwrap();
        assert!((c.accessory_power_w - 350.0).abs() < 1e-6, "{c:?}");
        assert!((c.charger_efficiency_frac - 0.87).abs() < 1e-9, "{c:?}");
        assert!((c.motor_loss_scale - 1.3).abs() < 1e-8, "{c:?}");
        let wall = Calibration { charger_efficiency_frac: 0.6, ..truth };
        let made: Vec<(Features, f64)> = made.iter().map(|(f, _)| (*f, f.predict(&wall))).collect();
        let c = fit(&made).unwrap();
        assert!((c.charger_efficiency_frac - CHARGER_EFFICIENCY_RANGE.0).abs() < 1e-9, "{c:?}");
    }
}
