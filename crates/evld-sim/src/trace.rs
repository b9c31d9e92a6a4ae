//! The per-sample records of a simulation run.

use crate::equipment::Equipment;
use crate::limit::Limit;
use crate::losses::LossBreakdown;
use crate::settings::SimSettings;
use crate::vehicle::BatteryParams;
use serde::Serialize;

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
    /// Mean speed over the step to the next sample, distance/Δt [m/s]: (v_k + v_{k+1})/2, or
    /// in a step that ends in a stop, the stopping distance over Δt. The last sample's (no
    /// step follows) is its own speed.
    pub step_mean_speed_mps: f64,
    /// Proportional term Kp·e [command unit].
    pub proportional: f64,
    /// Integral term Ki·∫e [command unit].
    pub integral: f64,
    /// Derivative term Kd·ė [command unit].
    pub derivative: f64,
    /// Driver command: pedal [%] (Model 1) or force feedback [N] (Model 2). P + I + D exactly,
    /// but for Model 1's clamp of the pedal to ±100 %.
    pub command: f64,
    /// The driver's feed-forward [N]: the road load C_0 + C_1·v + C_2·v², plus m_tot·Δv_ref/Δt
    /// with the inertial feed-forward. The demanded force is command + feed-forward (Model 2,
    /// exactly) or command/100 · the limit in the pedal's direction + feed-forward (Model 1).
    pub feed_forward_n: f64,
    /// Motor shaft speed [rad/s] that the motor's state (losses, power, efficiency, battery)
    /// is evaluated at: τ·v̄ at the step's mean speed in physics mode, τ·v_k at the sample's
    /// speed with `--thesis`.
    pub shaft_speed_radps: f64,
    /// Road load F_res [N], the resistance: the coast-down's C_0 + C_1·v + C_2·v² plus the
    /// grade's force.
    pub road_load_n: f64,
    /// The grade's part of the road load, m·g·sin θ (negative downhill, 0 on a level road)
    /// [N].
    pub grade_force_n: f64,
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
    /// Battery power at the terminals: the motor's P_mech + P_loss plus the accessory load [W].
    pub battery_power_w: f64,
    /// Braking force the friction brakes take at the wheels, beyond what the motor
    /// regenerates under its limits ([`crate::Regeneration`]) [N] (a magnitude, ≥ 0).
    pub friction_brake_force_n: f64,
    /// Battery current [A].
    pub battery_current_a: f64,
    /// False when the battery could not deliver the power.
    pub battery_deliverable: bool,
    /// State of charge at this sample [fraction].
    pub soc_frac: f64,
}

/// The result of [`crate::simulate`]: one [`StepRecord`] per cycle sample, as the run
/// computed it (trace.csv's rows). The run's maxima and totals are [`crate::Summary::of`] it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimTrace {
    settings: SimSettings,
    battery: BatteryParams,
    equipment: Equipment,
    records: Vec<StepRecord>,
}

impl SimTrace {
    /// Assemble a trace (the simulation's last step).
    pub(crate) fn new(
        settings: SimSettings,
        battery: BatteryParams,
        equipment: Equipment,
        records: Vec<StepRecord>,
    ) -> Self {
        Self { settings, battery, equipment, records }
    }

    /// The car's accessories, regeneration limits, charger and usable window.
    pub fn equipment(&self) -> &Equipment {
        &self.equipment
    }

    /// The settings the trace was made with.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// The battery the run drew from.
    pub fn battery(&self) -> &BatteryParams {
        &self.battery
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// True for a trace without samples (a cycle always has two or more).
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// Every sample's record.
    pub fn records(&self) -> &[StepRecord] {
        &self.records
    }

    /// Every sample's record, by value.
    pub fn steps(&self) -> impl ExactSizeIterator<Item = StepRecord> + '_ {
        self.records.iter().copied()
    }

    /// Saturation flag of each sample.
    pub fn limits(&self) -> impl ExactSizeIterator<Item = Limit> + '_ {
        self.records.iter().map(|r| r.limit)
    }

    /// How long the motor ran with torque and the loss energy it spent there, and how much
    /// of each outside the points its `losses` were made from
    /// ([`crate::LossFunction::covers`]), by the samples' time weights and their booked
    /// losses.
    pub fn loss_coverage(&self, losses: &crate::MotorLosses) -> LossCoverage {
        self.loss_coverage_with(|t, w| losses.covers(t, w), |r| r.losses.total_w)
    }

    /// [`SimTrace::loss_coverage`] with `covers` saying where the points are and `loss_w`
    /// the loss of a record [W] (a model other than the one the run booked, as the
    /// calibration's cycle check evaluates).
    pub fn loss_coverage_with(
        &self,
        covers: impl Fn(f64, f64) -> bool,
        loss_w: impl Fn(&StepRecord) -> f64,
    ) -> LossCoverage {
        let mut coverage = LossCoverage::default();
        for (r, dt) in self.records.iter().zip(self.step_durations_s()) {
            if r.torque_nm.abs() > 0.0 {
                let loss_j = loss_w(r) * dt;
                coverage.with_torque_s += dt;
                coverage.loss_j += loss_j;
                if !covers(r.torque_nm, r.shaft_speed_radps) {
                    coverage.outside_s += dt;
                    coverage.outside_loss_j += loss_j;
                }
            }
        }
        coverage
    }

    /// Time weight of each sample for rectangle-rule energy sums: t_{k+1} − t_k, 0 for the last.
    pub fn step_durations_s(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        step_durations_s(&self.records)
    }

    /// [`integral`] over this run's records.
    pub fn integral(&self, f: impl FnMut(&StepRecord) -> f64) -> f64 {
        integral(&self.records, f)
    }

    /// [`integrals`] over this run's records.
    pub fn integrals<const N: usize>(&self, f: impl FnMut(&StepRecord) -> [f64; N]) -> [f64; N] {
        integrals(&self.records, f)
    }

    /// [`running_integral`] over this run's records.
    pub fn running_integral<'a>(
        &'a self,
        f: impl FnMut(&StepRecord) -> f64 + 'a,
    ) -> impl Iterator<Item = f64> + 'a {
        running_integral(&self.records, f)
    }

    /// The distance of the reference trace over the run [m]: the trapezoid of the reference
    /// speeds between samples (the cycle's own distance, which the car's is compared with).
    pub fn reference_distance_m(&self) -> f64 {
        let r = &self.records;
        step_durations_s(r).enumerate().fold(0.0, |sum, (k, dt_s)| {
            let next_mps = r.get(k + 1).map_or(r[k].reference_speed_mps, |n| n.reference_speed_mps);
            sum + 0.5 * (r[k].reference_speed_mps + next_mps) * dt_s
        })
    }
}

/// Each record's step to the next, t_{k+1} − t_k, 0 for the last [s].
fn step_durations_s(r: &[StepRecord]) -> impl ExactSizeIterator<Item = f64> + '_ {
    let n = r.len();
    (0..n).map(move |k| if k + 1 < n { r[k + 1].time_s - r[k].time_s } else { 0.0 })
}

/// The one integrator of a run's quantities over time: Σ f(record_k)·Δt_k, with Δt_k the
/// step to the next sample and 0 for the last (each sample's value held over its step, as the
/// simulation steps), summed in sample order from +0. Every energy, distance and time of a
/// run is this sum: the energy breakdown, the summary, the trace check, the physics check's
/// books, a trace re-evaluated with other losses, trace.csv's running energy.
pub fn integral(records: &[StepRecord], mut f: impl FnMut(&StepRecord) -> f64) -> f64 {
    integrals(records, |r| [f(r)])[0]
}

/// [`integral`] of N quantities in one pass over the records (each summed as alone).
pub fn integrals<const N: usize>(
    records: &[StepRecord],
    mut f: impl FnMut(&StepRecord) -> [f64; N],
) -> [f64; N] {
    let mut sums = [0.0; N];
    for (r, dt_s) in records.iter().zip(step_durations_s(records)) {
        for (sum, value) in sums.iter_mut().zip(f(r)) {
            *sum += value * dt_s;
        }
    }
    sums
}

/// [`integral`] up to each sample: 0 at the first, then the sum over the samples before it.
pub fn running_integral<'a>(
    records: &'a [StepRecord],
    mut f: impl FnMut(&StepRecord) -> f64 + 'a,
) -> impl Iterator<Item = f64> + 'a {
    records.iter().zip(step_durations_s(records)).scan(0.0, move |sum, (r, dt_s)| {
        let before = *sum;
        *sum += f(r) * dt_s;
        Some(before)
    })
}

/// Where a run's losses came from: how long the motor ran with torque and the loss energy
/// of that time, and how much of each outside the points its losses were made from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LossCoverage {
    /// Time with torque [s].
    pub with_torque_s: f64,
    /// Of it, time outside the loss function's points [s].
    pub outside_s: f64,
    /// Motor loss energy over the time with torque [J].
    pub loss_j: f64,
    /// Of it, the loss energy outside the points [J].
    pub outside_loss_j: f64,
}

impl LossCoverage {
    /// Above this share of a run's loss energy outside the points its losses were made from,
    /// a run warns: its consumption rests more on the loss source's rule (an interpolator's
    /// hold, a formula's extrapolation) than on measurements.
    pub const WARNING_LOSS_FRAC: f64 = 0.25;

    /// Whether the share of loss energy outside the points is above
    /// [`LossCoverage::WARNING_LOSS_FRAC`].
    pub fn warns(&self) -> bool {
        self.outside_loss_frac() > Self::WARNING_LOSS_FRAC
    }

    /// The share of the time with torque spent outside the points [fraction] (0 without
    /// torque).
    pub fn outside_frac(&self) -> f64 {
        if self.with_torque_s > 0.0 { self.outside_s / self.with_torque_s } else { 0.0 }
    }

    /// The share of the loss energy spent outside the points [fraction] (0 without loss).
    pub fn outside_loss_frac(&self) -> f64 {
        if self.loss_j > 0.0 { self.outside_loss_j / self.loss_j } else { 0.0 }
    }
}
