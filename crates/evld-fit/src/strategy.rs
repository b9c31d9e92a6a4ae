//! The model-choice policy `evld calibrate` applies, as plain functions a library user can
//! call: the candidates of `--model auto` and the grid where free-signed models must give a
//! loss ≥ 0.

use crate::basis::Family;
use crate::calibrate::{FitSettings, Regions};
use crate::select::Candidate;
use evld_sim::{Interpolation, MotorEnvelope};

/// Speeds of the positivity grid (from ω_max/40 to ω_max).
const POSITIVITY_SPEEDS: u32 = 40;
/// Torques of the positivity grid per quadrant and speed (from 0 to the envelope's torque).
const POSITIVITY_TORQUES: u32 = 20;

/// A 40 × 21 (per quadrant) grid inside `envelope` where a free-signed model must give a
/// loss ≥ 0 ([`FitSettings::positivity_points`]): (torque [N·m], speed [rad/s]); the
/// generating quadrant's torques too when `generating`.
pub fn positivity_grid(envelope: &MotorEnvelope, generating: bool) -> Vec<(f64, f64)> {
    let top = envelope.max_speed_radps();
    let mut points = Vec::new();
    for i in 1..=POSITIVITY_SPEEDS {
        let w = top * f64::from(i) / f64::from(POSITIVITY_SPEEDS);
        let t_max = envelope.torque_at(w, Interpolation::Linear);
        for j in 0..=POSITIVITY_TORQUES {
            let t = t_max * f64::from(j) / f64::from(POSITIVITY_TORQUES);
            points.push((t, w));
            if generating && j > 0 {
                points.push((-t, w));
            }
        }
    }
    points
}

/// The candidates of `--model auto`: every shipped [`Family`] with each of `regions`, the
/// bases normalised by the envelope's peak torque and top speed (poly3), on `settings`.
pub fn auto_candidates(
    regions: &[Regions],
    iron_exponent: f64,
    envelope: &MotorEnvelope,
    settings: &FitSettings,
) -> Vec<Candidate> {
    let mut candidates = Vec::with_capacity(Family::ALL.len() * regions.len());
    for family in Family::ALL {
        for &regions in regions {
            let basis = family.basis(iron_exponent, envelope.peak_torque_nm(), envelope.max_speed_radps());
            candidates.push(Candidate { basis, settings: FitSettings { regions, ..settings.clone() } });
        }
    }
    candidates
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_positivity_grid_lies_inside_the_envelope() {
        let envelope = MotorEnvelope::new(vec![0.0, 100.0, 400.0], vec![80.0, 80.0, 20.0]).unwrap();
        let motoring = positivity_grid(&envelope, false);
        assert_eq!(motoring.len(), 40 * 21);
        let both = positivity_grid(&envelope, true);
        assert_eq!(both.len(), 40 * 41);
        for &(t, w) in &both {
            assert!(w > 0.0 && w <= 400.0, "{w}");
            assert!(t.abs() <= envelope.torque_at(w, Interpolation::Linear) * (1.0 + 1e-12), "{t} at {w}");
        }
    }

    #[test]
    fn auto_has_every_family_with_every_region_setting() {
        let envelope = MotorEnvelope::new(vec![0.0, 100.0, 400.0], vec![80.0, 80.0, 20.0]).unwrap();
        let two = Regions::Two { base_speed_radps: 100.0, continuity: true };
        let candidates = auto_candidates(&[Regions::One, two], 1.0, &envelope, &FitSettings::default());
        assert_eq!(candidates.len(), 2 * Family::ALL.len());
        assert_eq!(candidates[1].settings.regions, two);
    }
}
