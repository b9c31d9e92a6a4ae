//! The constants of one run and the relations between a sample's quantities: shaft speed,
//! traction and braking limits, road load, feed-forward, the demanded force, the motor torque
//! and the motor and battery state. [`crate::step`] composes them into one sample.
// The relations are inlined into the simulation loop, where their constants stay in registers.
#![allow(clippy::inline_always)]

use crate::battery::battery_current;
use crate::driver::driver_gains;
use crate::envelope::{Interpolation, MotorEnvelope, inside_flat_run, segment_from};
use crate::equipment::Regeneration;
use crate::losses::{LossBreakdown, has_losses, motor_efficiency_frac, thesis_efficiency_frac};
use crate::motor::Motor;
use crate::motor::MotorLosses;
use crate::pid::PidGains;
use crate::settings::{Choices, DriverModel, FeedForward, ModeChoices, SimSettings};
use crate::trace::StepRecord;
use crate::vehicle::{BatteryParams, RoadLoad, Vehicle};
use std::marker::PhantomData;

/// Below this speed a vehicle whose reference is zero counts as standing still [m/s]: far
/// above the rounding a stop leaves in the speed (~1e-14 m/s), far below anything physical.
/// Without it, a stop that the speed update ends at +1e-16 m/s instead of 0 lets the
/// road-load feed-forward hold the car "rolling" against C_0 at standstill, motor losses on.
pub const STANDSTILL_SPEED_MPS: f64 = 1e-9;

pub use crate::units::STANDARD_GRAVITY_MPS2;

/// The constants of one run and the relations between a sample's quantities.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Powertrain<C: Choices> {
    /// The mode, whose modelling choices are [`Self::choices`].
    mode: PhantomData<C>,
    /// EV Model 1 (pedal); otherwise Model 2 (force).
    pub(crate) pedal: bool,
    /// The inertial feed-forward.
    pub(crate) inertia: bool,
    pub(crate) tau_per_m: f64,
    pub(crate) max_shaft_radps: f64,
    pub(crate) mass_kg: f64,
    pub(crate) inverse_mass_per_kg: f64,
    road: RoadLoad,
    pub(crate) gains: PidGains,
    /// The linear envelope as force-against-vehicle-speed lines F = a + b·v (one
    /// multiply-add on the feedback path instead of ω = τ·v, the torque interpolation and
    /// T·τ·η).
    force_lines: ForceEnvelope,
    /// The torque envelope, read at the (clamped) shaft speed for the nearest-point lookup.
    envelope: MotorEnvelope,
    tau_eta: f64,
    pub(crate) inverse_tau_eta: f64,
    /// Available torque to braking force: τ·η (dividing by η both ways) or τ/η.
    braking_tau: f64,
    /// Braking limit per traction limit, (1/(τ·η))·braking_tau.
    pub(crate) braking_per_traction: f64,
    eta_over_tau: f64,
    losses: MotorLosses,
    pub(crate) battery: BatteryParams,
    pub(crate) inverse_charge_per_as: f64,
    /// Regeneration's limits.
    pub(crate) regeneration: Regeneration,
    /// The accessory load at the battery's terminals [W].
    accessory_power_w: f64,
    /// The car's weight m·g, the vehicle's mass without its rotating inertia [N].
    weight_n: f64,
}

impl<C: Choices> Powertrain<C> {
    /// The run's constants, in `settings.mode`, whose choices `C` must be.
    pub(crate) fn new(vehicle: &Vehicle, motor: &Motor, settings: SimSettings) -> Self {
        let choices = settings.mode.choices();
        debug_assert_eq!(choices, C::CHOICES, "Powertrain<C> built for another mode");
        let tau = vehicle.tau_per_m();
        let eta = vehicle.transmission_efficiency_frac();
        let tau_eta = tau * eta;
        let mut road = *vehicle.road_load();
        if choices.ignore_c1 {
            road.c1_n_per_mps = 0.0;
        }
        let braking_tau = if choices.transmission_divides_both_ways { tau_eta } else { tau / eta };
        let battery = *vehicle.battery();
        let envelope = &motor.envelope;
        Self {
            mode: PhantomData,
            pedal: settings.driver == DriverModel::Pedal,
            inertia: settings.feed_forward == FeedForward::RoadLoadAndInertia,
            tau_per_m: tau,
            max_shaft_radps: envelope.max_speed_radps(),
            mass_kg: vehicle.equivalent_mass_kg(),
            inverse_mass_per_kg: 1.0 / vehicle.equivalent_mass_kg(),
            road,
            gains: driver_gains(vehicle, envelope, settings.driver, settings.mode).gains,
            force_lines: ForceEnvelope::new(envelope, tau, tau_eta),
            envelope: envelope.clone(),
            tau_eta,
            inverse_tau_eta: 1.0 / tau_eta,
            braking_tau,
            braking_per_traction: (1.0 / tau_eta) * braking_tau,
            eta_over_tau: eta / tau,
            losses: motor.losses.clone(),
            battery,
            inverse_charge_per_as: 1.0 / (battery.capacity_ah * crate::units::C_PER_AH),
            regeneration: vehicle.equipment().regeneration,
            accessory_power_w: vehicle.equipment().accessory_power_w,
            weight_n: vehicle.mass_kg() * STANDARD_GRAVITY_MPS2,
        }
    }

    /// The mode's modelling choices (constants of the compiled loop).
    #[inline(always)]
    #[allow(clippy::unused_self, reason = "read as pt.choices(), like the field it replaces")]
    pub(crate) const fn choices(&self) -> ModeChoices {
        C::CHOICES
    }

    /// ω = τ·v, clamped to [0, ω_max] where the mode clamps speeds.
    #[inline(always)]
    pub(crate) fn shaft_speed_radps(&self, speed_mps: f64) -> f64 {
        let w = speed_mps * self.tau_per_m;
        if self.choices().clamp_speeds { w.clamp(0.0, self.max_shaft_radps) } else { w }
    }

    /// The largest wheel force the motor gives at `speed_mps` (shaft speed `shaft_radps`),
    /// searching the envelope from `cursor` (the previous sample's segment, updated) [N].
    #[inline(always)]
    pub(crate) fn traction_limit_n(
        &self,
        speed_mps: f64,
        shaft_radps: f64,
        cursor: &mut TractionCursor,
    ) -> f64 {
        match self.choices().envelope_interpolation {
            Interpolation::Nearest => {
                self.envelope.torque_at_from(shaft_radps, Interpolation::Nearest, &mut cursor.segment)
                    * self.tau_eta
            }
            Interpolation::Linear => self.force_lines.force_at(speed_mps, cursor),
        }
    }

    /// The envelope's torque at `shaft_radps` with the mode's interpolation (0 beyond its
    /// top speed), searching from `segment` [N·m].
    pub(crate) fn envelope_torque_nm(&self, shaft_radps: f64, segment: &mut usize) -> f64 {
        self.envelope.torque_at_from(shaft_radps.max(0.0), self.choices().envelope_interpolation, segment)
    }

    /// Newton's law over one step, before the v ≥ 0 clamp ([`newton_speed_mps`]).
    #[inline(always)]
    pub(crate) fn free_speed_mps(&self, speed_mps: f64, force_n: f64, road_load_n: f64, dt_s: f64) -> f64 {
        newton_speed_mps(speed_mps, force_n, road_load_n, self.inverse_mass_per_kg, dt_s)
    }

    /// (available torque [N·m], braking limit [N]) for a traction limit.
    #[inline(always)]
    pub(crate) fn torque_and_braking_limit(&self, traction_limit_n: f64) -> (f64, f64) {
        let available_torque_nm = traction_limit_n * self.inverse_tau_eta;
        (available_torque_nm, available_torque_nm * self.braking_tau)
    }

    /// F_res = C_0 + (C_1 + C_2·v)·v [N].
    #[inline(always)]
    pub(crate) fn road_load_n(&self, speed_mps: f64) -> f64 {
        self.road.force_n(speed_mps)
    }

    /// The grade's force on the car, m·g·sin θ with tan θ the grade (rise over run) [N]:
    /// positive uphill. The rolling resistance in C_0 is not scaled by cos θ (under 0.2 %
    /// of it below a 6 % grade).
    #[inline(always)]
    pub(crate) fn grade_force_n(&self, grade_frac: f64) -> f64 {
        self.weight_n * grade_frac / (1.0 + grade_frac * grade_frac).sqrt()
    }

    /// The inertial feed-forward m_tot·(v_ref,k+1 − v_ref,k)/Δt, when it applies: with
    /// [`FeedForward::RoadLoadAndInertia`], a next sample and Δt > 0.
    #[inline(always)]
    pub(crate) fn inertia_force_n(
        &self,
        reference_mps: f64,
        next_reference_mps: Option<f64>,
        dt_s: f64,
    ) -> Option<f64> {
        match next_reference_mps {
            Some(next) if self.inertia && dt_s > 0.0 => Some(self.mass_kg * (next - reference_mps) / dt_s),
            _ => None,
        }
    }

    /// The driver's feed-forward: the road load, plus the inertial term when it applies [N].
    #[inline(always)]
    pub(crate) fn feed_forward_n(road_load_n: f64, inertia_force_n: Option<f64>) -> f64 {
        match inertia_force_n {
            Some(f) => road_load_n + f,
            None => road_load_n,
        }
    }

    /// Standing still with nothing to do (where the mode holds the car at standstill:
    /// v ≤ [`STANDSTILL_SPEED_MPS`] and v_ref = 0): no traction, no wind-up, and the next
    /// speed is 0. A driver who reads the trace ahead (inertial feed-forward) already pushes
    /// in the sample before the launch.
    #[inline(always)]
    pub(crate) fn at_rest(
        &self,
        speed_mps: f64,
        reference_mps: f64,
        next_reference_mps: Option<f64>,
    ) -> bool {
        let launching = self.inertia && next_reference_mps.is_some_and(|r| r > 0.0);
        self.choices().hold_at_standstill
            && speed_mps <= STANDSTILL_SPEED_MPS
            && reference_mps <= 0.0
            && !launching
    }

    /// The force the driver's (saturated-pedal or force) command asks for [N].
    #[inline(always)]
    pub(crate) fn demanded_force_n(
        &self,
        command: f64,
        traction_limit_n: f64,
        braking_limit_n: f64,
        feed_forward_n: f64,
    ) -> f64 {
        if self.pedal {
            let scale_n = if command >= 0.0 { traction_limit_n } else { braking_limit_n };
            Self::pedal_force_n(command, scale_n, feed_forward_n)
        } else {
            command + feed_forward_n
        }
    }

    /// Model 1's demand: pedal [%] of the force scale (traction or braking limit), plus the
    /// feed-forward [N].
    #[inline(always)]
    pub(crate) fn pedal_force_n(pedal: f64, scale_n: f64, feed_forward_n: f64) -> f64 {
        pedal * 0.01 * scale_n + feed_forward_n
    }

    /// Motor torque of a wheel force: through the transmission, η_trans dividing when
    /// motoring and multiplying when braking (or dividing both ways) [N·m].
    #[inline(always)]
    pub(crate) fn torque_nm(&self, applied_force_n: f64) -> f64 {
        if self.choices().transmission_divides_both_ways || applied_force_n >= 0.0 {
            applied_force_n * self.inverse_tau_eta
        } else {
            applied_force_n * self.eta_over_tau
        }
    }

    /// The wheel force of a motor torque, the inverse of [`Self::torque_nm`] [N].
    #[inline(always)]
    pub(crate) fn wheel_force_n(&self, torque_nm: f64) -> f64 {
        if self.choices().transmission_divides_both_ways || torque_nm >= 0.0 {
            torque_nm * self.tau_eta
        } else {
            torque_nm / self.eta_over_tau
        }
    }

    /// A record's motor state, from its torque and shaft speed with the motor's losses
    /// `breakdown(T, ω)`: losses, mechanical power, efficiency and the battery's terminal
    /// power. Losses whenever the machine turns or carries torque (or, where the mode says so,
    /// wherever the motor's speed is above 0: the step's mean speed, or the sample's).
    #[inline(always)]
    pub(crate) fn motor_at(&self, r: &mut StepRecord) {
        let (shaft_radps, torque_nm) = (r.shaft_speed_radps, r.torque_nm);
        let turning = if self.choices().losses_only_when_moving {
            let motor_speed_mps =
                if self.choices().motor_at_step_mean { r.step_mean_speed_mps } else { r.speed_mps };
            motor_speed_mps > 0.0
        } else {
            has_losses(shaft_radps, torque_nm)
        };
        let losses =
            if turning { self.losses.breakdown(torque_nm, shaft_radps) } else { LossBreakdown::default() };
        let mechanical_power_w = torque_nm * shaft_radps;
        r.efficiency_frac = if self.choices().thesis_generator_efficiency {
            thesis_efficiency_frac(mechanical_power_w, losses.total_w)
        } else {
            motor_efficiency_frac(mechanical_power_w, losses.total_w)
        };
        r.mechanical_power_w = mechanical_power_w;
        r.battery_power_w = mechanical_power_w + losses.total_w + self.accessory_power_w;
        r.losses = losses;
    }

    /// A record's battery draw, from its terminal power ([`Self::motor_at`]).
    #[inline(always)]
    pub(crate) fn battery_at(&self, r: &mut StepRecord) {
        let draw = battery_current(&self.battery, r.battery_power_w);
        r.battery_current_a = draw.current_a;
        r.battery_deliverable = draw.deliverable;
    }
}

/// The envelope as traction force against vehicle speed: on segment i,
/// F(v) = force_n[i] + slope[i]·(v − speed_mps[i]), zero beyond the last point.
#[derive(Debug, Clone, PartialEq)]
struct ForceEnvelope {
    speed_mps: Vec<f64>,
    force_n: Vec<f64>,
    slope_n_per_mps: Vec<f64>,
}

impl ForceEnvelope {
    fn new(envelope: &MotorEnvelope, tau_per_m: f64, tau_eta: f64) -> Self {
        let all_speeds: Vec<f64> = envelope.shaft_speed_radps().iter().map(|w| w / tau_per_m).collect();
        let all_forces: Vec<f64> = envelope.max_torque_nm().iter().map(|t| t * tau_eta).collect();
        // A point inside a flat run (the same force on both sides) changes no value: on a
        // flat segment F(v) = force_n[i] exactly. Leaving it out means fewer segments to
        // cross (the constant-torque region of a typical envelope is one segment), so the
        // cursor leaves its segment less often.
        let (mut speed_mps, mut force_n) =
            (Vec::with_capacity(all_speeds.len()), Vec::with_capacity(all_speeds.len()));
        for (i, (&v, &f)) in all_speeds.iter().zip(&all_forces).enumerate() {
            if !inside_flat_run(&all_forces, i) {
                speed_mps.push(v);
                force_n.push(f);
            }
        }
        let slope_n_per_mps = crate::envelope::segment_slopes(&speed_mps, &force_n);
        Self { speed_mps, force_n, slope_n_per_mps }
    }

    /// Traction limit at `speed_mps` [N], searching from the cursor (the previous answer).
    /// Inside the cursor's segment it is one multiply-add; the search (the same as
    /// [`segment_from`] from the cursor's segment) runs only when the speed leaves it.
    #[inline(always)]
    fn force_at(&self, speed_mps: f64, cursor: &mut TractionCursor) -> f64 {
        let v = speed_mps.max(0.0);
        if cursor.holds(v) {
            return cursor.slope_n_per_mps * (v - cursor.low_mps) + cursor.force_n;
        }
        self.force_at_searching(v, cursor)
    }

    /// The search and the cursor's new segment. Inlined into the loop: as a call it made
    /// every segment change save and restore the loop's values (measured about 0.4 µs a
    /// WLTC run slower).
    #[inline(always)]
    fn force_at_searching(&self, v: f64, cursor: &mut TractionCursor) -> f64 {
        let Some(i) = segment_from(&self.speed_mps, v, &mut cursor.segment) else {
            // Beyond the last point the motor gives nothing: the cursor holds the zero line
            // from there up, so that its line is the traction limit at every speed.
            cursor.low_mps = self.speed_mps.last().copied().unwrap_or(0.0);
            cursor.high_mps = f64::INFINITY;
            cursor.slope_n_per_mps = 0.0;
            cursor.force_n = 0.0;
            return 0.0;
        };
        cursor.low_mps = self.speed_mps[i];
        cursor.high_mps = self.speed_mps[i + 1];
        cursor.slope_n_per_mps = self.slope_n_per_mps[i];
        cursor.force_n = self.force_n[i];
        cursor.slope_n_per_mps * (v - cursor.low_mps) + cursor.force_n
    }
}

/// Where the last traction-limit lookup ended: its segment, and (physics mode) that
/// segment's line, so that the next lookup at a nearby speed needs no search. After a
/// physics-mode lookup the cursor holds the speed looked up (beyond the envelope's last
/// point, on the zero line), so its line is the traction limit there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TractionCursor {
    segment: usize,
    low_mps: f64,
    high_mps: f64,
    slope_n_per_mps: f64,
    force_n: f64,
}

impl TractionCursor {
    /// Whether `speed_mps` lies on the cursor's segment (physics mode).
    #[inline(always)]
    pub(crate) fn holds(&self, speed_mps: f64) -> bool {
        speed_mps >= self.low_mps && speed_mps <= self.high_mps
    }

    /// A cursor at the first segment, with an empty cached segment (the first lookup searches).
    pub(crate) fn new() -> Self {
        Self {
            segment: 0,
            low_mps: f64::INFINITY,
            high_mps: f64::NEG_INFINITY,
            slope_n_per_mps: 0.0,
            force_n: 0.0,
        }
    }
}

/// Newton's law over one explicit step, before the v ≥ 0 clamp: v_k + (F − F_res)/m_tot·Δt
/// [m/s], with 1/m_tot given. The one speed update of the simulation and the coast-down.
#[inline(always)]
pub(crate) fn newton_speed_mps(
    speed_mps: f64,
    force_n: f64,
    road_load_n: f64,
    inverse_mass_per_kg: f64,
    dt_s: f64,
) -> f64 {
    speed_mps + (force_n - road_load_n) * inverse_mass_per_kg * dt_s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Beyond the last point the cursor holds the zero line; back inside, the segment's.
    #[test]
    fn the_cursor_line_is_the_traction_limit_inside_and_beyond_the_envelope() {
        let envelope =
            MotorEnvelope::new(vec![0.0, 100.0, 200.0, 400.0], vec![80.0, 80.0, 60.0, 30.0]).unwrap();
        let (tau, tau_eta) = (10.0, 9.0);
        let lines = ForceEnvelope::new(&envelope, tau, tau_eta);
        let mut cursor = TractionCursor::new();
        for v in [5.0, 15.0, 40.0, 40.5, 55.0, 39.0, 25.0, 0.0, 41.0, 12.0] {
            let f = lines.force_at(v, &mut cursor);
            let expected = envelope.torque_at(v * tau, Interpolation::Linear) * tau_eta;
            assert!((f - expected).abs() <= 1e-9 * expected.max(1.0), "{v}: {f} vs {expected}");
            assert!(cursor.holds(v), "{v}");
        }
    }
}
