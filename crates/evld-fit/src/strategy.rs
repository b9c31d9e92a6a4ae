//! The model-choice policy `evld calibrate` applies, as plain functions a library user can
//! call: the candidates of `--model auto`.

use crate::basis::Family;
use crate::calibrate::{FitSettings, Regions};
use crate::select::Candidate;
use evld_sim::MotorEnvelope;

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
    fn auto_has_every_family_with_every_region_setting() {
        let envelope = MotorEnvelope::new(vec![0.0, 100.0, 400.0], vec![80.0, 80.0, 20.0]).unwrap();
        let two = Regions::Two { base_speed_radps: 100.0, continuity: true };
        let candidates = auto_candidates(&[Regions::One, two], 1.0, &envelope, &FitSettings::default());
        assert_eq!(candidates.len(), 2 * Family::ALL.len());
        assert_eq!(candidates[1].settings.regions, two);
    }
}
