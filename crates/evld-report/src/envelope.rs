//! The motor's envelope as the report draws it: the simulation's own [`MotorEnvelope`], its
//! speeds given in rpm, so that a figure's "under the envelope" and its torque limit are the
//! library's — one predicate ([`MotorEnvelope::contains`], one tolerance), 0 beyond the top
//! speed, the first torque held below the first speed.

use evld_sim::units::rpm_to_radps;
use evld_sim::{Interpolation, MotorEnvelope};

/// An envelope of (speed [rpm], max torque [N·m]) points, as the report's inputs carry it.
#[derive(Debug, Clone)]
pub(crate) struct DrawnEnvelope(Option<MotorEnvelope>);

impl DrawnEnvelope {
    /// The envelope of `points` by increasing speed; one the simulation would refuse (no
    /// points, speeds not increasing) holds nothing.
    pub(crate) fn new(points: &[(f64, f64)]) -> Self {
        let (speeds_radps, torques_nm) = points.iter().map(|&(n, t)| (rpm_to_radps(n), t)).unzip();
        Self(MotorEnvelope::new(speeds_radps, torques_nm).ok())
    }

    /// The maximum torque at `speed_rpm` [N·m] (linear between the points).
    pub(crate) fn torque_at(&self, speed_rpm: f64) -> f64 {
        self.0.as_ref().map_or(0.0, |e| e.torque_at(rpm_to_radps(speed_rpm), Interpolation::Linear))
    }

    /// Whether (n [rpm], T [N·m]) lies under the envelope, in either quadrant.
    pub(crate) fn contains(&self, speed_rpm: f64, torque_nm: f64) -> bool {
        self.0.as_ref().is_some_and(|e| e.contains(torque_nm, rpm_to_radps(speed_rpm)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drawn_envelope_is_the_simulations() {
        let e = DrawnEnvelope::new(&[(0.0, 100.0), (1000.0, 100.0), (3000.0, 50.0)]);
        assert!((e.torque_at(2000.0) - 75.0).abs() < 1e-9 && (e.torque_at(3000.0) - 50.0).abs() < 1e-9);
        assert!(e.torque_at(3001.0).abs() < 1e-12, "0 beyond the top speed, as the simulation");
        assert!(e.contains(2000.0, 75.0) && e.contains(2000.0, -75.0) && !e.contains(2000.0, 75.01));
        assert!(!e.contains(3000.1, 0.0));
        let held = DrawnEnvelope::new(&[(500.0, 80.0), (1000.0, 40.0)]);
        assert!((held.torque_at(100.0) - 80.0).abs() < 1e-12, "the first torque held below the first speed");
        assert!(!DrawnEnvelope::new(&[]).contains(0.0, 0.0));
    }
}
