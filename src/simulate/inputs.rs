//! What `simulate` reads: the vehicle, the motor's envelope and loss model, the cycle.

use crate::cli::SimulateArgs;
use crate::data::{STANDIN_MAP, THESIS_CAR, WLTC_3B, or_bundled};
use anyhow::{Context, Result};
use evld_io::{read_cycle, read_envelope, read_motor_map, read_vehicle};
use evld_sim::{DriveCycle, LossModel, Motor, MotorEnvelope, SimSettings, Vehicle};
use std::path::{Path, PathBuf};

/// Everything a simulation needs, loaded and validated.
pub(crate) struct SimInputs {
    pub vehicle: Vehicle,
    pub motor: Motor,
    pub cycle: DriveCycle,
    pub settings: SimSettings,
    pub cycle_path: PathBuf,
    pub vehicle_path: PathBuf,
    pub motor_path: PathBuf,
    pub envelope_source: String,
}

impl SimInputs {
    /// Validate the parsed arguments into the simulation's inputs.
    pub fn load(args: &SimulateArgs) -> Result<Self> {
        let cycle_path = or_bundled(args.cycle.as_deref(), WLTC_3B);
        let vehicle_path = or_bundled(args.vehicle.as_deref(), THESIS_CAR);
        let motor_path = or_bundled(args.motor.as_deref(), STANDIN_MAP);
        let cycle = read_cycle(&cycle_path).context("reading the driving cycle")?;
        let vehicle = read_vehicle(&vehicle_path).context("reading the vehicle")?;
        let (envelope, envelope_source) = load_envelope(&motor_path, args.envelope.as_deref())?;
        let losses = loss_model(&args.losses)?;
        let settings = SimSettings::from(args);
        Ok(Self {
            vehicle,
            motor: Motor { envelope, losses },
            cycle,
            settings,
            cycle_path,
            vehicle_path,
            motor_path,
            envelope_source,
        })
    }
}

/// The envelope: `--envelope`, else the motor file's own, else the upper hull of its map.
pub(crate) fn load_envelope(motor_path: &Path, envelope: Option<&Path>) -> Result<(MotorEnvelope, String)> {
    if let Some(path) = envelope {
        let e = read_envelope(path).context("reading the torque envelope")?;
        return Ok((e, path.display().to_string()));
    }
    let map = read_motor_map(motor_path).context("reading the motor map")?;
    for w in &map.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(e) = map.envelope {
        return Ok((e, format!("{} (sheet '{}')", motor_path.display(), evld_io::ENVELOPE_SHEET)));
    }
    eprintln!(
        "note: {} has no envelope; using the upper hull of its map points (give --envelope to set one)",
        motor_path.display()
    );
    let e = MotorEnvelope::upper_hull(&map.map)
        .with_context(|| format!("{}: the map's points give no usable envelope", motor_path.display()))?;
    Ok((e, format!("upper hull of {}", motor_path.display())))
}

pub(crate) fn loss_model(values: &[f64]) -> Result<LossModel> {
    let [p_base_w, k_t, k_i, k_w] = values else {
        anyhow::bail!("--losses takes four numbers: P_BASE,K_T,K_I,K_W");
    };
    for (name, v) in [("P_BASE", p_base_w), ("K_T", k_t), ("K_I", k_i), ("K_W", k_w)] {
        if !(v.is_finite() && *v >= 0.0) {
            anyhow::bail!("--losses {name} = {v}: must be a finite number, 0 or above");
        }
    }
    Ok(LossModel { p_base_w: *p_base_w, k_t: *k_t, k_i: *k_i, k_w: *k_w, iron_exponent: 1.0 })
}
