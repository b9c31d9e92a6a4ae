//! The per-step record of a simulation.

use crate::losses::LossBreakdown;
use crate::powertrain::{Powertrain, TractionCursor};
use crate::simulate::SimSettings;
use crate::summary::Summary;
use serde::Serialize;
use std::sync::Arc;

/// Whether, and on which side, the motor could not give the demanded force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    /// The demanded force was within the motor's reach.
    None,
    /// The demand exceeded the traction limit: the vehicle cannot follow the cycle.
    Traction,
    /// The demand exceeded the regenerative braking limit.
    Braking,
}

impl Limit {
    /// The limit stored in a sample's flag byte (bits 0–1).
    #[inline]
    pub(crate) fn from_bits(flags: u8) -> Self {
        match flags & LIMIT_BITS {
            1 => Self::Traction,
            2 => Self::Braking,
            _ => Self::None,
        }
    }

    /// Bits 0–1 of a sample's flag byte.
    #[inline]
    pub(crate) fn bits(self) -> u8 {
        match self {
            Self::None => 0,
            Self::Traction => 1,
            Self::Braking => 2,
        }
    }

    /// +1 traction, −1 braking, 0 none: the `limit_flag` column of trace.csv.
    pub fn flag(self) -> i8 {
        match self {
            Self::None => 0,
            Self::Traction => 1,
            Self::Braking => -1,
        }
    }
}

/// Everything known about one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepRecord {
    /// Time [s].
    pub time_s: f64,
    /// Reference speed [m/s].
    pub reference_speed_mps: f64,
    /// Vehicle speed [m/s].
    pub speed_mps: f64,
    /// Tracking error v_ref − v [m/s].
    pub speed_error_mps: f64,
    /// Proportional term Kp·e [command unit].
    pub proportional: f64,
    /// Integral term Ki·∫e [command unit].
    pub integral: f64,
    /// Derivative term Kd·ė [command unit].
    pub derivative: f64,
    /// Driver command: pedal [%] (Model 1) or force feedback [N] (Model 2).
    pub command: f64,
    /// Motor shaft speed [rad/s].
    pub shaft_speed_radps: f64,
    /// Road load F_res(v) [N]: both the driver's feed-forward and the resistance.
    pub road_load_n: f64,
    /// Largest tractive force the motor can give at this speed [N].
    pub traction_limit_n: f64,
    /// Largest braking force the motor can take at this speed [N] (magnitude).
    pub braking_limit_n: f64,
    /// Force the driver asked for [N].
    pub demanded_force_n: f64,
    /// Force applied at the wheels after saturation [N].
    pub applied_force_n: f64,
    /// Envelope torque at this speed [N·m].
    pub available_torque_nm: f64,
    /// Motor torque [N·m].
    pub torque_nm: f64,
    /// Saturation flag.
    pub limit: Limit,
    /// Torque limit line at this speed [N·m].
    pub torque_limit_line_nm: f64,
    /// Power limit line at this speed [W].
    pub power_limit_line_w: f64,
    /// Motor losses [W].
    pub losses: LossBreakdown,
    /// Motor efficiency [fraction]; `None` when no power flows.
    pub efficiency_frac: Option<f64>,
    /// Mechanical power T·ω [W].
    pub mechanical_power_w: f64,
    /// Battery (electrical) power P_mech + P_loss [W].
    pub battery_power_w: f64,
    /// Battery current [A].
    pub battery_current_a: f64,
    /// False when the battery could not deliver the power.
    pub battery_deliverable: bool,
    /// State of charge at this sample [fraction].
    pub soc_frac: f64,
}

/// The flag byte's limit bits ([`Limit::bits`]): 0 when no limit was flagged.
pub(crate) const LIMIT_BITS: u8 = 0b11;

/// Flag bit: the sample stood still with nothing to do (no traction, PID held).
pub(crate) const AT_REST: u8 = 0b100;

/// The result of [`crate::simulate`]: one sample per cycle sample.
///
/// The trace stores the state the simulation produced (speed, driver command, integral
/// term, applied force, state of charge, flags: six numbers a sample) and rebuilds every
/// other quantity of a [`StepRecord`] on demand with the same operations as the loop, so
/// [`SimTrace::steps`] yields exactly the values the simulation used. The
/// [`Summary`] is accumulated during the run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimTrace {
    settings: SimSettings,
    powertrain: Powertrain,
    /// The cycle's own samples, shared with it.
    time_s: Arc<[f64]>,
    reference_speed_mps: Arc<[f64]>,
    speed_mps: Vec<f64>,
    command: Vec<f64>,
    integral: Vec<f64>,
    applied_force_n: Vec<f64>,
    soc_frac: Vec<f64>,
    flags: Vec<u8>,
    /// Thesis mode: the top-speed sample, where both limit lines are zero.
    top_speed_sample: Option<usize>,
    summary: Summary,
}

/// The stored columns of a trace, filled by the simulation loop.
#[derive(Debug)]
pub(crate) struct TraceColumns {
    pub(crate) speed_mps: Vec<f64>,
    pub(crate) command: Vec<f64>,
    pub(crate) integral: Vec<f64>,
    pub(crate) applied_force_n: Vec<f64>,
    pub(crate) soc_frac: Vec<f64>,
    pub(crate) flags: Vec<u8>,
}

impl TraceColumns {
    /// Columns of `n` samples, zero-filled.
    pub(crate) fn zeroed(n: usize) -> Self {
        Self {
            speed_mps: vec![0.0; n],
            command: vec![0.0; n],
            integral: vec![0.0; n],
            applied_force_n: vec![0.0; n],
            soc_frac: vec![0.0; n],
            flags: vec![0; n],
        }
    }
}

impl SimTrace {
    /// Assemble a trace (the simulation loop's last step).
    pub(crate) fn new(
        settings: SimSettings,
        powertrain: Powertrain,
        (time_s, reference_speed_mps): (Arc<[f64]>, Arc<[f64]>),
        columns: TraceColumns,
        top_speed_sample: Option<usize>,
        summary: Summary,
    ) -> Self {
        let TraceColumns { speed_mps, command, integral, applied_force_n, soc_frac, flags } = columns;
        Self {
            settings,
            powertrain,
            time_s,
            reference_speed_mps,
            speed_mps,
            command,
            integral,
            applied_force_n,
            soc_frac,
            flags,
            top_speed_sample,
            summary,
        }
    }

    /// The settings the trace was made with.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True for a trace without samples (a cycle always has two or more).
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The run's maxima and totals (the thesis's Table 5 and consumption).
    pub fn summary(&self) -> &Summary {
        &self.summary
    }

    /// Time of each sample [s].
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Reference speed of each sample [m/s].
    pub fn reference_speed_mps(&self) -> &[f64] {
        &self.reference_speed_mps
    }

    /// Vehicle speed of each sample [m/s].
    pub fn speed_mps(&self) -> &[f64] {
        &self.speed_mps
    }

    /// Driver command of each sample: pedal [%] (Model 1) or force feedback [N] (Model 2).
    pub fn command(&self) -> &[f64] {
        &self.command
    }

    /// Force applied at the wheels after saturation, each sample [N].
    pub fn applied_force_n(&self) -> &[f64] {
        &self.applied_force_n
    }

    /// Saturation flag of each sample.
    pub fn limits(&self) -> impl ExactSizeIterator<Item = Limit> + '_ {
        self.flags.iter().map(|&f| Limit::from_bits(f))
    }

    /// Time weight of each sample for rectangle-rule energy sums: t_{k+1} − t_k, 0 for the last.
    pub fn step_durations_s(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        let t = &self.time_s;
        let n = t.len();
        (0..n).map(move |k| if k + 1 < n { t[k + 1] - t[k] } else { 0.0 })
    }

    /// Every sample's full record, rebuilt from the stored state.
    pub fn steps(&self) -> Steps<'_> {
        Steps { trace: self, k: 0, cursor: TractionCursor::new() }
    }

    /// The record of sample `k`, searching the envelope from `cursor`.
    fn record(&self, k: usize, cursor: &mut TractionCursor) -> StepRecord {
        let pt = &self.powertrain;
        let c = pt.choices();
        let n = self.len();
        let time_s = self.time_s[k];
        let reference_speed_mps = self.reference_speed_mps[k];
        let speed_mps = self.speed_mps[k];
        let inverse_dt_back = if k > 0 { 1.0 / (time_s - self.time_s[k - 1]) } else { 0.0 };
        let next_reference_mps = (k + 1 < n).then(|| self.reference_speed_mps[k + 1]);
        let dt_s = if k + 1 < n { self.time_s[k + 1] - time_s } else { 0.0 };
        let speed_error_mps = reference_speed_mps - speed_mps;
        let flags = self.flags[k];
        let command = self.command[k];
        let (proportional, integral, derivative) = if flags & AT_REST != 0 {
            (0.0, 0.0, 0.0)
        } else {
            // The PID's previous error is the previous sample's (held at rest too).
            let previous_error =
                if k > 0 { self.reference_speed_mps[k - 1] - self.speed_mps[k - 1] } else { 0.0 };
            (
                pt.gains.kp * speed_error_mps,
                self.integral[k],
                pt.gains.kd * ((speed_error_mps - previous_error) * inverse_dt_back),
            )
        };
        let shaft_speed_radps = pt.shaft_speed_radps(c, speed_mps);
        let traction_limit_n = pt.traction_limit_n(c, speed_mps, shaft_speed_radps, cursor);
        let (available_torque_nm, braking_limit_n) = pt.torque_and_braking_limit(traction_limit_n);
        let road_load_n = pt.road_load_n(speed_mps);
        let feed_forward_n = Powertrain::feed_forward_n(
            road_load_n,
            pt.inertia_force_n(c, reference_speed_mps, next_reference_mps, dt_s),
        );
        let demanded_force_n = if flags & AT_REST != 0 {
            0.0
        } else {
            Powertrain::demanded_force_n(c, command, traction_limit_n, braking_limit_n, feed_forward_n)
        };
        let applied_force_n = self.applied_force_n[k];
        let torque_nm = pt.torque_nm(c, applied_force_n);
        let motor = pt.motor_state(c, speed_mps, shaft_speed_radps, torque_nm);
        let (torque_limit_line_nm, power_limit_line_w) = match self.top_speed_sample {
            Some(top) if top == k => (0.0, 0.0),
            _ => pt.lines.at(shaft_speed_radps),
        };
        StepRecord {
            time_s,
            reference_speed_mps,
            speed_mps,
            speed_error_mps,
            proportional,
            integral,
            derivative,
            command,
            shaft_speed_radps,
            road_load_n,
            traction_limit_n,
            braking_limit_n,
            demanded_force_n,
            applied_force_n,
            available_torque_nm,
            torque_nm,
            limit: Limit::from_bits(flags),
            torque_limit_line_nm,
            power_limit_line_w,
            losses: motor.losses,
            efficiency_frac: motor.efficiency_frac,
            mechanical_power_w: motor.mechanical_power_w,
            battery_power_w: motor.battery_power_w,
            battery_current_a: motor.draw.current_a,
            battery_deliverable: motor.draw.deliverable,
            soc_frac: self.soc_frac[k],
        }
    }
}

/// The iterator of [`SimTrace::steps`].
#[derive(Debug, Clone)]
pub struct Steps<'a> {
    trace: &'a SimTrace,
    k: usize,
    cursor: TractionCursor,
}

impl Iterator for Steps<'_> {
    type Item = StepRecord;

    fn next(&mut self) -> Option<StepRecord> {
        if self.k >= self.trace.len() {
            return None;
        }
        let record = self.trace.record(self.k, &mut self.cursor);
        self.k += 1;
        Some(record)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.trace.len() - self.k;
        (left, Some(left))
    }
}

impl ExactSizeIterator for Steps<'_> {}
