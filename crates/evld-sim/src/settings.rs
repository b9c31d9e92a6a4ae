//! What a simulation run is asked to do: the EV model, the mode and the feed-forward, and the
//! modelling choices that tell evld's physics from the printed thesis program.

use crate::envelope::Interpolation;
use serde::{Deserialize, Serialize};

/// The printed thesis program clamps the vehicle speed to this value [m/s].
pub const THESIS_MAX_SPEED_MPS: f64 = 38.0;

/// What the PID controller's output means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriverModel {
    /// EV Model 1: a pedal position in ±100 % of the full torque at the current speed.
    #[default]
    Pedal,
    /// EV Model 2: the tractive force feedback itself [N].
    Force,
}

impl DriverModel {
    /// The thesis's model number (1 or 2).
    pub fn number(self) -> u8 {
        match self {
            Self::Pedal => 1,
            Self::Force => 2,
        }
    }
}

/// Which set of modelling choices to use ([`ModeChoices`]; the README lists every difference).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// evld's physics: linear envelope lookup, η_trans in the direction of power flow,
    /// anti-windup in both models, no creeping at standstill.
    #[default]
    Physics,
    /// The printed thesis program, reproduced step for step.
    Thesis,
}

impl Mode {
    /// The modelling choices of this mode.
    pub fn choices(self) -> ModeChoices {
        match self {
            Self::Physics => ModeChoices::PHYSICS,
            Self::Thesis => ModeChoices::THESIS,
        }
    }
}

/// The differences between evld's physics and the printed thesis program, one field per row
/// of the README's table "Physics mode (default) and `--thesis`".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(clippy::struct_excessive_bools, reason = "one named yes/no choice per row of the table")]
pub struct ModeChoices {
    /// Envelope torque between points: linear, or the nearest point's (`interp1 'nearest'`).
    pub envelope_interpolation: Interpolation,
    /// ω clamped to [0, ω_max of the envelope] and v to [0, [`THESIS_MAX_SPEED_MPS`]].
    pub clamp_speeds: bool,
    /// η_trans divides the wheel force in both directions (the thesis), instead of
    /// multiplying it when regenerating.
    pub transmission_divides_both_ways: bool,
    /// EV Model 1's integral is back-calculated at the force limit too (not only at the
    /// ±100 % pedal clamp).
    pub pedal_anti_windup_at_force_limit: bool,
    /// Standing still (v ≤ [`crate::STANDSTILL_SPEED_MPS`], v_ref = 0): no traction, the
    /// integrator held, the speed stays 0; a speed update that ends at or below that speed
    /// is a stop.
    pub hold_at_standstill: bool,
    /// The limit lines come from the cycle's own maxima (T_max = max T, P_max = max P_mech,
    /// both zero at the top-speed sample) instead of following the envelope itself.
    pub limit_lines_from_cycle: bool,
    /// Losses counted only where v > 0, instead of wherever the machine turns or carries
    /// torque.
    pub losses_only_when_moving: bool,
    /// Generator efficiency |P|/(|P| + P_loss) (the thesis) instead of (|P| − P_loss)/|P|.
    pub thesis_generator_efficiency: bool,
    /// The road load's C_1 is ignored.
    pub ignore_c1: bool,
    /// The motor's state of a step (shaft speed, losses, power, battery) is evaluated at the
    /// step's mean speed, distance/Δt, so that the wheel work F·v̄·Δt closes the energy books
    /// with the speed update exactly; otherwise at the speed at the start of the step
    /// (explicit Euler, the thesis).
    pub motor_at_step_mean: bool,
}

impl ModeChoices {
    /// evld's physics.
    pub const PHYSICS: Self = Self {
        envelope_interpolation: Interpolation::Linear,
        clamp_speeds: false,
        transmission_divides_both_ways: false,
        pedal_anti_windup_at_force_limit: true,
        hold_at_standstill: true,
        limit_lines_from_cycle: false,
        losses_only_when_moving: false,
        thesis_generator_efficiency: false,
        ignore_c1: false,
        motor_at_step_mean: true,
    };

    /// The printed thesis program.
    pub const THESIS: Self = Self {
        envelope_interpolation: Interpolation::Nearest,
        clamp_speeds: true,
        transmission_divides_both_ways: true,
        pedal_anti_windup_at_force_limit: false,
        hold_at_standstill: false,
        limit_lines_from_cycle: true,
        losses_only_when_moving: true,
        thesis_generator_efficiency: true,
        ignore_c1: true,
        motor_at_step_mean: false,
    };
}

/// A mode's choices as a type, so that the simulation loop is compiled once per mode with
/// its choices as constants: every `if choices.…` folds away, and the run's values stay in
/// registers instead of sharing them with the other mode's branches.
pub(crate) trait Choices {
    /// The mode's choices.
    const CHOICES: ModeChoices;
}

/// [`ModeChoices::PHYSICS`] as a type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PhysicsChoices;

impl Choices for PhysicsChoices {
    const CHOICES: ModeChoices = ModeChoices::PHYSICS;
}

/// [`ModeChoices::THESIS`] as a type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ThesisChoices;

impl Choices for ThesisChoices {
    const CHOICES: ModeChoices = ModeChoices::THESIS;
}

/// What the driver adds to the PID output before the force saturation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedForward {
    /// The road load C_0 + C_1·v + C_2·v² at the current speed (the thesis).
    #[default]
    RoadLoad,
    /// The road load plus the force that gives the reference's next acceleration,
    /// m_tot·(v_ref,k+1 − v_ref,k)/Δt_k: a driver who reads the speed trace ahead, as on a
    /// chassis dynamometer's driver aid. Not in the thesis.
    RoadLoadAndInertia,
}

/// Settings of one simulation run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SimSettings {
    /// EV Model 1 or 2.
    pub driver: DriverModel,
    /// Physics or printed-thesis behaviour.
    pub mode: Mode,
    /// The driver's feed-forward.
    #[serde(default)]
    pub feed_forward: FeedForward,
}
