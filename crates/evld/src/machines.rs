//! The motor of a vehicle file's `[[motors]]`: each machine read from its fit.json (its model
//! and the envelope it records), its envelope and coefficients, or its efficiency-against-power
//! curve; one machine alone, or
//! two as one on the first's shaft ([`evld_sim::TwoMachines`]).

use crate::error::{Context, Result, refuse};
use crate::warning::{Warning, WarningKind};
use evld_io::{CurveEnvelope, DriveSpec, MachineSource, MachineSpec};
use evld_sim::{
    CurveInterpolation, GeneratingLookup, Motor, MotorEnvelope, MotorLosses, PowerCurve, TorqueSplit,
    TwoMachines,
};
use std::path::PathBuf;
use std::sync::Arc;

/// A vehicle's own motor: what drives it, in words, and the files read.
#[derive(Debug, Clone)]
pub struct VehicleMotor {
    /// The machine, or the two as one.
    pub motor: Motor,
    /// The machines in words: each one's axle, ratio and losses, and the split.
    pub name: String,
    /// The files read (fit.json, envelopes).
    pub files: Vec<PathBuf>,
    /// What the machines' files make of themselves (a one-quadrant fit mirrored).
    pub warnings: Vec<Warning>,
}

/// One machine of the file.
fn machine(spec: &MachineSpec, files: &mut Vec<PathBuf>, warnings: &mut Vec<Warning>) -> Result<Motor> {
    let at = || format!("reading [[motors]] {} ", spec.axle);
    match &spec.source {
        MachineSource::Fit(path) => {
            files.push(path.clone());
            let text = evld_io::read_input_text(path).with_context(|| format!("{}(its fit)", at()))?;
            let file =
                crate::fit_file::parse_fit_file(&text, path).with_context(|| format!("{}(its fit)", at()))?;
            let envelope = file
                .model
                .motor_envelope()
                .with_context(|| format!("{}: the fitted model's envelope", at()))?;
            let fitted =
                crate::fit_file::parse_fit_json(&text, path).with_context(|| format!("{}(its fit)", at()))?;
            if fitted.measured() != evld_fit::Quadrants::Both {
                warnings.push(Warning::new(
                    WarningKind::Quadrant,
                    format!(
                        "[[motors]] {}: {} was fitted on one quadrant only: the other's losses are its mirror image (loss at −T = loss at T, ADVISOR's convention)",
                        spec.axle,
                        path.display()
                    ),
                ));
            }
            Ok(Motor { envelope, losses: MotorLosses::Function(Arc::new(fitted)) })
        }
        MachineSource::PowerCurve { curve, rated_power_w, step_lower, signed, envelope } => {
            files.push(curve.clone());
            let read =
                evld_io::read_power_curve(curve).with_context(|| format!("{}(its power curve)", at()))?;
            let interpolation =
                if *step_lower { CurveInterpolation::StepLower } else { CurveInterpolation::Linear };
            let generating = if *signed { GeneratingLookup::Signed } else { GeneratingLookup::Mirrored };
            let losses = PowerCurve::new(
                crate::text::file_name(curve),
                *rated_power_w,
                read.power_fractions,
                read.efficiencies,
                interpolation,
            )
            .with_context(|| format!("{}(its power curve)", at()))?
            .with_generating(generating);
            let envelope = match envelope {
                CurveEnvelope::File(path) => {
                    files.push(path.clone());
                    evld_io::read_envelope(path).with_context(|| format!("{}(its envelope)", at()))?
                }
                CurveEnvelope::PeakTorque { peak_torque_nm, top_speed_radps } => {
                    power_envelope(*rated_power_w, *peak_torque_nm, *top_speed_radps)
                        .with_context(|| format!("{}(its envelope)", at()))?
                }
            };
            Ok(Motor { envelope, losses: MotorLosses::Function(Arc::new(losses)) })
        }
        MachineSource::Coefficients { envelope, model } => {
            files.push(envelope.clone());
            let envelope =
                evld_io::read_envelope(envelope).with_context(|| format!("{}(its envelope)", at()))?;
            Ok(Motor { envelope, losses: (*model).into() })
        }
    }
}

/// The motor a vehicle file's machines make.
///
/// # Errors
/// A machine's file that cannot be read, or two machines that make no envelope together.
pub fn vehicle_motor(spec: &DriveSpec) -> Result<VehicleMotor> {
    let mut files = Vec::new();
    let mut warnings = Vec::new();
    let driven = spec.driven_machines();
    let describe = |m: &MachineSpec, motor: &Motor| {
        format!("{} (ratio {}, {})", m.axle, m.gear_ratio, motor.losses.describe())
    };
    match driven.as_slice() {
        [one] => {
            let motor = machine(one, &mut files, &mut warnings)?;
            let alone =
                if spec.machines.len() == 2 { ", the other axle standing (a two-wheel dyno)" } else { "" };
            let name = format!("{}{alone}", describe(one, &motor));
            Ok(VehicleMotor { motor, name, files, warnings })
        }
        [first, second] => {
            let a = machine(first, &mut files, &mut warnings)?;
            let b = machine(second, &mut files, &mut warnings)?;
            let split = match spec.split {
                TorqueSplit::FixedShare { first_share_frac } => {
                    format!("{:.0} % of the wheel force on the {}", first_share_frac * 100.0, first.axle)
                }
                TorqueSplit::MinimumLoss => "the least-loss split at each step".to_owned(),
            };
            let name = format!("{} and {}; {split}", describe(first, &a), describe(second, &b));
            let pair = TwoMachines::new(a, first.gear_ratio, b, second.gear_ratio, spec.split)
                .context("the two machines' summed envelope")?;
            Ok(VehicleMotor { motor: pair.motor(), name, files, warnings })
        }
        _ => refuse!("a vehicle's [[motors]] drive one or two machines"),
    }
}

/// The envelope of a machine known by its rated power, peak torque and top speed: T_peak up
/// to the base speed P/T_peak, P/ω above it (8 points), to the top speed.
///
/// # Errors
/// A base speed at or above the top speed, or values out of range.
pub fn power_envelope(
    rated_power_w: f64,
    peak_torque_nm: f64,
    top_speed_radps: f64,
) -> Result<MotorEnvelope> {
    let base_radps = rated_power_w / peak_torque_nm;
    if base_radps.is_nan() || base_radps >= top_speed_radps {
        refuse!(
            "a rated power of {} kW at a peak torque of {peak_torque_nm} N·m has its base speed at {:.0} rpm, not below the top speed {:.0} rpm",
            rated_power_w / 1000.0,
            evld_sim::units::radps_to_rpm(base_radps),
            evld_sim::units::radps_to_rpm(top_speed_radps)
        );
    }
    let mut speeds = vec![0.0, base_radps];
    let mut torques = vec![peak_torque_nm, peak_torque_nm];
    for k in 1..=8 {
        let w = base_radps + (top_speed_radps - base_radps) * f64::from(k) / 8.0;
        speeds.push(w);
        torques.push(rated_power_w / w);
    }
    Ok(MotorEnvelope::new(speeds, torques)?)
}
