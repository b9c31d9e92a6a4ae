//! The loss separation a physical model gives: each term's share of the fitted loss over
//! the motoring plane under the envelope, named for what it stands for (base, copper, iron,
//! windage), for the report's loss-separation figure.

use evld_fit::{Calibration, Term};
use evld_io::units::{radps_to_rpm, rpm_to_radps};
use evld_sim::MotorEnvelope;

/// The most terms a separation shows (the physical families have four or five).
const MAX_TERMS: usize = 6;

/// What a physical term stands for, and its form: `copper (k_t·T²)`.
fn label(term: &Term) -> String {
    let (a, b) = (term.torque_exponent, term.speed_exponent);
    // Exponents are written in the basis as small round numbers: compared to 1e-12.
    let is = |e: f64, v: f64| (e - v).abs() <= 1e-12;
    let power = |symbol: &str, e: f64| match () {
        () if is(e, 0.0) => String::new(),
        () if is(e, 1.0) => symbol.to_owned(),
        () if is(e, 2.0) => format!("{symbol}²"),
        () if is(e, 3.0) => format!("{symbol}³"),
        () => format!("{symbol}^{e}"),
    };
    let kind = match () {
        () if is(a, 0.0) && is(b, 0.0) => "base",
        () if is(a, 2.0) && is(b, 0.0) => "copper",
        () if is(a, 0.0) && is(b, 3.0) => "windage",
        () if term.name == "k_e" => "eddy current",
        () if is(a, 0.0) && b > 0.0 && b < 3.0 => "iron",
        () if a > 0.0 && b > 0.0 => "field weakening",
        () => "term",
    };
    let form = [power("T", a), power("ω", b)].concat();
    if form.is_empty() {
        format!("{kind} ({})", term.name)
    } else {
        format!("{kind} ({}·{form})", term.name)
    }
}

/// Each term's share of the loss [%] on a 120 × 90 grid of the motoring plane (NaN above the
/// envelope and where the model gives no loss), with its share summed over the envelope's
/// area and its share of the loss energy on the cycle check (`cycle_energy_j`, one per term,
/// empty when the check did not run); empty unless every term is physical (non-negative)
/// and there are at most [`MAX_TERMS`].
pub(crate) fn loss_term_maps(
    fit: &Calibration,
    envelope: &MotorEnvelope,
    cycle_energy_j: &[f64],
) -> Vec<evld_report::LossTermMap> {
    let terms = &fit.basis.terms;
    if terms.is_empty() || terms.len() > MAX_TERMS || !terms.iter().all(|t| t.non_negative) {
        return Vec::new();
    }
    let (top_rpm, peak_nm) = (radps_to_rpm(envelope.max_speed_radps()), envelope.peak_torque_nm());
    let speeds_rpm: Vec<f64> = (0..=120).map(|i| top_rpm * f64::from(i) / 120.0).collect();
    let torques_nm: Vec<f64> = (0..=90).map(|j| peak_nm * f64::from(j) / 90.0).collect();
    let mut shares = vec![Vec::with_capacity(speeds_rpm.len() * torques_nm.len()); terms.len()];
    let (mut sums, mut total_sum) = (vec![0.0; terms.len()], 0.0);
    for &t in &torques_nm {
        for &n in &speeds_rpm {
            let w = rpm_to_radps(n);
            let inside = t > 0.0 && envelope.contains(t, w);
            let parts = fit.term_losses_w(t, w);
            let total: f64 = parts.iter().sum();
            for (k, part) in parts.iter().enumerate() {
                shares[k].push(if inside && total > 0.0 { 100.0 * part / total } else { f64::NAN });
                if inside {
                    sums[k] += part;
                }
            }
            if inside {
                total_sum += total;
            }
        }
    }
    let cycle_total_j: f64 = cycle_energy_j.iter().sum();
    let cycle_share = |k: usize| {
        (cycle_energy_j.len() == terms.len() && cycle_total_j > 0.0)
            .then(|| (100.0 * cycle_energy_j[k] / cycle_total_j, evld_io::units::j_to_wh(cycle_energy_j[k])))
    };
    terms
        .iter()
        .zip(shares)
        .zip(sums)
        .enumerate()
        .map(|(k, ((term, values), sum))| evld_report::LossTermMap {
            label: label(term),
            share_of_loss_pct: if total_sum > 0.0 { 100.0 * sum / total_sum } else { f64::NAN },
            cycle_share: cycle_share(k),
            share_pct: evld_report::Field {
                speeds_rpm: speeds_rpm.clone(),
                torques_nm: torques_nm.clone(),
                values,
                outlines: Vec::new(),
            },
        })
        .collect()
}
