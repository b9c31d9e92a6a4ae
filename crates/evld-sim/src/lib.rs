//! # evld-sim — longitudinal EV simulation after the thesis's EVLD_Program
//!
//! The vehicle (Politecnico di Torino thesis, 2019, sections 2.4 and 3.1.2) obeys
//!
//! m_tot·dv/dt = F − F_res(v),  F_res(v) = C_0 + C_1·v + C_2·v²,
//!
//! with m_tot = m + (n_w·J_w + n_m·(J_m·i² + J_t))/r² and the speed ratio τ = i/r, so the
//! shaft speed is ω = τ·v and the wheel force of a shaft torque T is T·τ·η_trans.
//!
//! A PID driver follows the reference speed: u = Kp·e + Ki·∫e + Kd·ė with e = v_ref − v.
//! EV Model 1 ([`DriverModel::Pedal`]) reads u as a pedal in ±100 % of the envelope torque,
//! F = (u/100)·T_full(ω)·τ·η + FF; EV Model 2 ([`DriverModel::Force`]) reads it as a force,
//! F = u + FF. Both add the road-load feed-forward FF = F_res(v), saturate F at what the
//! motor can give and flag the step ([`Limit`]).
//!
//! The motor is evaluated with the loss model ([`LossModel`])
//!
//! P_loss = P_base + K_T·T² + K_I·ω^i + K_W·ω³ (the thesis: 300 W, 0.35, 1.5, 0, i = 1),
//!
//! efficiency η = P_mech/(P_mech + P_loss) motoring and (|P_mech| − P_loss)/|P_mech|
//! generating, battery power P_batt = P_mech + P_loss and a constant-voltage,
//! internal-resistance battery for the state of charge.
//!
//! Everything is SI: m/s, rad/s, N, N·m, W, J. Unit conversion happens in `evld-io`.
//!
//! ```
//! use evld_sim::*;
//! let vehicle = Vehicle::new(thesis_city_car()).unwrap();
//! let envelope = MotorEnvelope::new(vec![0.0, 300.0, 1300.0], vec![80.0, 80.0, 18.0]).unwrap();
//! let motor = Motor { envelope, losses: LossModel::THESIS.into() };
//! let time: Vec<f64> = (0..60).map(f64::from).collect();
//! let speed: Vec<f64> = time.iter().map(|t| (t / 4.0).min(10.0)).collect();
//! let cycle = DriveCycle::new("ramp", time, speed).unwrap();
//! let trace = simulate(&vehicle, &motor, &cycle, &SimSettings::default()).unwrap();
//! let summary = Summary::of(&trace);
//! assert!((summary.max_speed_mps - 10.0).abs() < 0.3);
//! ```
#![warn(missing_docs)]
#![deny(clippy::float_cmp)]
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

// The unit tests share the integration tests' fixtures, which name the crate.
#[cfg(test)]
extern crate self as evld_sim;

// Modules in dependency order: see the README's architecture section.
mod battery;
mod cycle;
mod driver;
mod efficiency_map;
mod energy_breakdown;
mod envelope;
mod equipment;
mod error;
pub mod exact;
mod limit;
mod losses;
mod motor;
mod pid;
mod power_curve;
mod powertrain;
mod settings;
mod simulate;
mod step;
mod summary;
mod trace;
mod trace_check;
mod triangulation;
mod tune;
mod two_machines;
pub mod units;
mod vehicle;

pub use battery::{BatteryDraw, battery_current};
pub use cycle::{DriveCycle, MAX_CYCLE_SAMPLES, MAX_GRADE_FRAC};
pub use driver::{
    DriverGains, GainSource, STANDIN_PEAK_TORQUE_NM, THESIS_FORCE_GAINS_PER_TAU, THESIS_PEDAL_GAINS,
    acceleration_per_command, check_loop_stability, driver_gains,
};
pub use efficiency_map::{
    EfficiencyMap, MAX_MAP_POINTS, MapPoint, SPEED_LINE_TOLERANCE_FRAC, same_speed_line, speed_torque_order,
};
pub use energy_breakdown::EnergyBreakdown;
pub use envelope::{Interpolation, LimitLines, MotorEnvelope};
pub use equipment::{Equipment, RegenFade, Regeneration, SocWindow};
pub use error::{SimError, number_text};
pub use limit::Limit;
pub use losses::{LossBreakdown, LossModel, has_losses, motor_efficiency_frac, thesis_efficiency_frac};
pub use motor::{LossFunction, Motor, MotorLosses, ScaledLosses};
pub use pid::{Pid, PidGains, PidTerms};
pub use power_curve::{CurveInterpolation, GeneratingLookup, PowerCurve};
pub use powertrain::STANDSTILL_SPEED_MPS;
pub use settings::{DriverModel, FeedForward, Mode, ModeChoices, SimSettings, THESIS_MAX_SPEED_MPS};
pub use simulate::{coast_down, simulate};
pub use summary::{Summary, battery_energy_with};
pub use trace::{LossCoverage, SimTrace, StepRecord, integral, integrals, running_integral};
pub use trace_check::{MIN_MOVED_FRAC, TraceCheck, TraceMiss, TraceTolerances};
pub use triangulation::Triangulation;
pub use tune::{TrackingScore, TuneResult, TuneSettings, tracking_score, tune_pid};
pub use two_machines::{MIN_LOSS_GRID_INTERVALS, TorqueSplit, TwoMachines};
pub use vehicle::{BatteryParams, RoadLoad, RoadLoadPhysics, Vehicle, VehicleParams, thesis_city_car};
