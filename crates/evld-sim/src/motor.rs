//! The electric machine as the simulation sees it: its torque envelope and its losses.

use crate::envelope::MotorEnvelope;
use crate::losses::{LossBreakdown, LossModel};
use serde::{Serialize, Serializer};
use std::fmt::Debug;
use std::sync::Arc;

/// The electric machine: its torque envelope and its losses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Motor {
    /// Maximum-torque envelope.
    pub envelope: MotorEnvelope,
    /// Where the losses (efficiency, battery power) come from.
    pub losses: MotorLosses,
}

/// A loss function of torque and shaft speed other than the thesis's four-term model: a
/// fitted model of another family or with two regions, the motor map interpolated.
pub trait LossFunction: Debug + Send + Sync {
    /// The loss at (torque [N·m], shaft speed [rad/s]), split into the thesis's terms where
    /// the function has them (the rest in [`LossBreakdown::other_w`]) [W].
    fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown;
    /// What the losses are, for outputs (e.g. `fit.json: thesis, 2 regions`).
    fn describe(&self) -> String;
    /// Whether [`LossFunction::breakdown`] splits the loss into the thesis's terms; a
    /// function that gives its total only (all in `other_w`, e.g. a map's) says `false`.
    fn splits_terms(&self) -> bool {
        false
    }
    /// Whether (torque [N·m], shaft speed [rad/s]) lies among the points the function was
    /// made from (a map's measured points); outside, its value comes from a stated rule. A
    /// model evaluated by its formula covers everywhere (the default).
    fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        let _ = (torque_nm, shaft_speed_radps);
        true
    }
}

/// The losses of a motor.
#[derive(Debug, Clone)]
pub enum MotorLosses {
    /// The thesis's P_base + K_T·T² + K_I·ω^i + K_W·ω³.
    Model(LossModel),
    /// Any other loss function.
    Function(Arc<dyn LossFunction>),
}

impl MotorLosses {
    /// The thesis's graphical fit.
    pub const THESIS: Self = Self::Model(LossModel::THESIS);

    /// Whether the losses come split into base, copper, iron and windage terms (the thesis's
    /// model, a fitted model); a map's give their total only (the records' `other_w`).
    pub fn is_split(&self) -> bool {
        match self {
            Self::Model(_) => true,
            Self::Function(f) => f.splits_terms(),
        }
    }

    /// Each loss term at (torque [N·m], shaft speed [rad/s]).
    #[inline]
    pub fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown {
        match self {
            Self::Model(model) => model.breakdown(torque_nm, shaft_speed_radps),
            Self::Function(function) => function.breakdown(torque_nm, shaft_speed_radps),
        }
    }

    /// Total loss [W].
    #[inline]
    pub fn total_w(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        self.breakdown(torque_nm, shaft_speed_radps).total_w
    }

    /// The thesis-family model, when the losses are one.
    pub fn model(&self) -> Option<&LossModel> {
        match self {
            Self::Model(model) => Some(model),
            Self::Function(_) => None,
        }
    }

    /// Whether (T, ω) lies among the points the losses were made from (a formula: always).
    pub fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        match self {
            Self::Model(_) => true,
            Self::Function(f) => f.covers(torque_nm, shaft_speed_radps),
        }
    }

    /// What the losses are, for outputs.
    pub fn describe(&self) -> String {
        match self {
            Self::Model(m) => format!(
                "P_base = {} W, K_T = {}, K_I = {}, K_W = {}{}",
                m.p_base_w,
                m.k_t,
                m.k_i,
                m.k_w,
                if crate::exact::same_bits(m.iron_exponent, 1.0) {
                    String::new()
                } else {
                    format!(", iron exponent {}", m.iron_exponent)
                }
            ),
            Self::Function(f) => f.describe(),
        }
    }
}

impl From<LossModel> for MotorLosses {
    fn from(model: LossModel) -> Self {
        Self::Model(model)
    }
}

/// A motor's losses multiplied by a factor (a calibrated loss scale): every term, and the
/// points it covers unchanged.
#[derive(Debug, Clone)]
pub struct ScaledLosses {
    /// The losses scaled.
    pub losses: MotorLosses,
    /// The factor [-].
    pub factor: f64,
}

impl LossFunction for ScaledLosses {
    fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown {
        let b = self.losses.breakdown(torque_nm, shaft_speed_radps);
        let k = self.factor;
        LossBreakdown {
            base_w: b.base_w * k,
            copper_w: b.copper_w * k,
            iron_w: b.iron_w * k,
            windage_w: b.windage_w * k,
            other_w: b.other_w * k,
            total_w: b.total_w * k,
        }
    }

    fn describe(&self) -> String {
        format!("{} × {}", self.losses.describe(), self.factor)
    }

    fn splits_terms(&self) -> bool {
        self.losses.is_split()
    }

    fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        self.losses.covers(torque_nm, shaft_speed_radps)
    }
}

/// Two loss functions are the same when they are the same object.
impl PartialEq for MotorLosses {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Model(a), Self::Model(b)) => a == b,
            (Self::Function(a), Self::Function(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

impl Serialize for MotorLosses {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Model(model) => model.serialize(serializer),
            Self::Function(f) => serializer.serialize_str(&f.describe()),
        }
    }
}
