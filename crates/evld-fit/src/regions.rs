//! The map's regions: one, or the constant-torque region up to and including the base speed
//! and the constant-power region above it.

use serde::{Deserialize, Serialize};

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

/// The index of the region that holds `shaft_speed_radps`: 0, or 1 above the base speed.
pub(crate) fn region_of(regions: Regions, shaft_speed_radps: f64) -> usize {
    match regions {
        Regions::Two { base_speed_radps, .. } if shaft_speed_radps > base_speed_radps => 1,
        _ => 0,
    }
}
