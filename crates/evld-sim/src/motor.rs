//! The electric machine as the simulation sees it: its torque envelope and its loss model.

use crate::envelope::MotorEnvelope;
use crate::losses::LossModel;
use serde::Serialize;

/// The electric machine: its torque envelope and its loss model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Motor {
    /// Maximum-torque envelope.
    pub envelope: MotorEnvelope,
    /// Loss model used for efficiency and battery power.
    pub losses: LossModel,
}
