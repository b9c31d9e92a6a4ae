//! The shared unknowns ([`Calibration`]) fitted to a list's results, leave-one-car-out
//! cross-validation, and each car's variants predicted from its first configuration.

use super::calibration::{ACCESSORY_RANGE_W, CHARGER_EFFICIENCY_RANGE, Calibration, LOSS_SCALE_RANGE};
use super::fleet::{CertifyRow, Features};
use crate::error::{Result, refuse};

/// The bounds as G·x ≥ h, in x = (1/η, s/η, P/η).
fn constraints() -> Vec<(Vec<f64>, f64)> {
    let (eta_lo, eta_hi) = CHARGER_EFFICIENCY_RANGE;
    let (s_lo, s_hi) = LOSS_SCALE_RANGE;
    let (p_lo, p_hi) = ACCESSORY_RANGE_W;
    vec![
        (vec![1.0, 0.0, 0.0], 1.0 / eta_hi),
        (vec![-1.0, 0.0, 0.0], -1.0 / eta_lo),
        (vec![-s_lo, 1.0, 0.0], 0.0),
        (vec![s_hi, -1.0, 0.0], 0.0),
        (vec![-p_lo, 0.0, 1.0], 0.0),
        (vec![p_hi, 0.0, -1.0], 0.0),
    ]
}

/// Fit the shared unknowns to `(features, y [Wh/km])` pairs: the relative residuals
/// (x·f/y − 1) by the calibration's constrained least squares
/// ([`evld_fit::inequality_constrained_lstsq`]).
///
/// # Errors
/// Fewer than three results to fit, or results that cannot tell the unknowns apart.
pub fn fit(samples: &[(Features, f64)]) -> Result<Calibration> {
    if samples.len() < 3 {
        refuse!("the calibration needs at least three unflagged results (has {})", samples.len());
    }
    let rows: Vec<(Vec<f64>, f64)> = samples
        .iter()
        .map(|(f, y)| (vec![f.shaft_wh_per_km / y, f.loss_wh_per_km / y, f.hours_per_km / y], 1.0))
        .collect();
    let x = evld_fit::inequality_constrained_lstsq(&rows, &constraints())
        .map_err(|e| crate::Error::from(e).context_of("fitting the shared calibration"))?;
    Ok(Calibration::from_x([x[0], x[1], x[2]]))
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

/// For each test vehicle listed in several configurations: fit that car's own drive factor
/// k on its first counted configuration, both cycles, and predict its other configurations as
/// k times the shared prediction; sets `variant_of` and `variant_error_pct`.
///
/// The factor is the one unknown a car's own tests can give: everything between its wheels
/// and the wall that the shared calibration does not know (its machine, inverter, gearbox,
/// accessory load and charger), as the ratio of its measured to its predicted AC energy, by
/// least squares on the relative residuals, Σ(p/y)/Σ(p/y)² over the first configuration's
/// results (p predicted, y EPA's).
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
        let (mut num, mut den) = (0.0, 0.0);
        for r in rows.iter().filter(|r| r.configuration_key() == first && r.counts()) {
            let ratio = r.features.predict(shared) / r.epa_wh_per_km_ac;
            num += ratio;
            den += ratio * ratio;
        }
        if den <= 0.0 {
            continue;
        }
        let factor = num / den;
        for r in
            rows.iter_mut().filter(|r| r.vehicle_id == car && r.counts() && r.configuration_key() != first)
        {
            let predicted = factor * r.features.predict(shared);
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
