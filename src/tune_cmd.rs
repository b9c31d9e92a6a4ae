//! `evld tune`: PID gains by Nelder–Mead on tracking error and command oscillation.

use crate::cli::TuneArgs;
use crate::data::{STANDIN_MAP, THESIS_CAR, WLTC_3B, or_bundled};
use crate::simulate::load_envelope;
use crate::text_table::TextTable;
use anyhow::{Context, Result, bail};
use evld_io::{OutputSet, read_cycle, read_vehicle};
use evld_sim::{DriverModel, LossModel, Motor, SimSettings, TuneSettings, tune_pid};
use std::path::Path;

pub fn run(args: &TuneArgs) -> Result<()> {
    if !(args.oscillation_weight.is_finite() && args.oscillation_weight >= 0.0) {
        bail!("--oscillation-weight {}: must be a finite number, 0 or above", args.oscillation_weight);
    }
    let cycle_path = or_bundled(args.cycle.as_deref(), WLTC_3B);
    let cycle = read_cycle(&cycle_path).context("reading the driving cycle")?;
    let vehicle =
        read_vehicle(&or_bundled(args.vehicle.as_deref(), THESIS_CAR)).context("reading the vehicle")?;
    let (envelope, _) =
        load_envelope(&or_bundled(args.motor.as_deref(), STANDIN_MAP), args.envelope.as_deref())?;
    let motor = Motor { envelope, losses: LossModel::THESIS.into() };
    let sim = SimSettings::from(args);
    let driver = sim.driver;
    let settings =
        TuneSettings { sim, oscillation_weight: args.oscillation_weight, ..TuneSettings::default() };
    let result = tune_pid(&vehicle, &motor, std::slice::from_ref(&cycle), &settings)
        .with_context(|| format!("tuning on {}", cycle_path.display()))?;
    crate::say!(
        "EV Model {} on {}: Nelder–Mead, {} iterations; cost = RMS error (unlimited steps) + {}·command variation per step / scale",
        driver.number(),
        cycle.name(),
        result.iterations,
        args.oscillation_weight
    );
    let mut t = TextTable::new(&[
        "gains",
        "Kp",
        "Ki",
        "Kd",
        "RMS error [m/s]",
        "variation/step",
        "limited steps",
        "cost",
    ]);
    for (label, g, s) in
        [("vehicle file", result.start, result.start_score), ("tuned", result.tuned, result.tuned_score)]
    {
        t.row(vec![
            label.to_owned(),
            format!("{:.4}", g.kp),
            format!("{:.4}", g.ki),
            format!("{:.4}", g.kd),
            format!("{:.4}", s.rms_error_mps),
            format!("{:.4}", s.command_variation_per_step),
            s.limited_steps.to_string(),
            format!("{:.5}", s.cost),
        ]);
    }
    crate::say!("{}", t.render().trim_end());
    let section = match driver {
        DriverModel::Pedal => "pedal",
        DriverModel::Force => "force",
    };
    let out =
        args.out.clone().unwrap_or_else(|| Path::new("reports/tune").join(format!("driver_{section}.toml")));
    let fragment = format!(
        "# Tuned by `evld tune --model {}` on {} (RMS error {:.4} -> {:.4} m/s).\n# Paste over the [driver.{section}] section of the vehicle file.\n[driver.{section}]\nkp = {}\nki = {}\nkd = {}\n",
        driver.number(),
        cycle.name(),
        result.start_score.rms_error_mps,
        result.tuned_score.rms_error_mps,
        result.tuned.kp,
        result.tuned.ki,
        result.tuned.kd
    );
    let mut set = OutputSet::new();
    set.add(&out, fragment.into_bytes());
    for p in crate::commit::commit(set)? {
        crate::say!("wrote {}", p.display());
    }
    Ok(())
}
