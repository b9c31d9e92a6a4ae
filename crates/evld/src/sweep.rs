//! `sweep`: one design variable or a product of several (gear ratio, vehicle mass, the
//! motor's torque and speed factors) over a cycle, each point a simulation as `simulate`
//! runs it, in parallel. Every point is the run `simulate` would make with the same inputs:
//! the vehicle file re-read with the mass changed (its road load follows the mass), the gear
//! ratio set, the fit scaled ([`crate::scale`]); the driver's gains are the vehicle file's,
//! else the default driver's for that car and motor, as in a single run.

use crate::bundled::{THESIS_CAR, or_bundled};
use crate::error::{Context, Error, Result, refuse};
use crate::simulate::{RunFigures, SimInputs, SimulateSettings};
use evld_sim::{Motor, MotorLosses, Summary, TraceCheck, TraceTolerances};
use std::sync::Arc;

/// A design variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepVariable {
    /// The overall gear ratio [-].
    GearRatio,
    /// The vehicle's mass without payload [kg] (`[mass] vehicle_kg`).
    MassKg,
    /// The motor's torque factor s_T ([`crate::scale`]).
    TorqueFactor,
    /// The motor's speed factor s_ω.
    SpeedFactor,
}

impl SweepVariable {
    /// The column name of sweep.csv (the CLI flag without `--`, underscores).
    pub fn name(self) -> &'static str {
        match self {
            Self::GearRatio => "gear_ratio",
            Self::MassKg => "mass_kg",
            Self::TorqueFactor => "torque_factor",
            Self::SpeedFactor => "speed_factor",
        }
    }
}

/// One variable and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// The variable.
    pub variable: SweepVariable,
    /// Its values, in order.
    pub values: Vec<f64>,
}

/// The most points a sweep runs (each a simulation), and the most values of one variable.
pub const MAX_POINTS: usize = 100_000;

/// The values `start:stop:step` names, `stop` included when the steps reach it (to 1e-9 of a
/// step); a single number is one value.
pub fn parse_range(flag: &str, spec: &str) -> Result<Vec<f64>> {
    let numbers: Vec<&str> = spec.split(':').map(str::trim).collect();
    let parse = |s: &str| -> Result<f64> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => refuse!("{flag} {spec}: `{s}` is not a number (give START:STOP:STEP, or one value)"),
        }
    };
    match numbers[..] {
        [one] => Ok(vec![parse(one)?]),
        [start, stop, step] => {
            let (start, stop, step) = (parse(start)?, parse(stop)?, parse(step)?);
            if !(step > 0.0 && stop >= start) {
                refuse!("{flag} {spec}: the step must be above 0 and STOP at or above START");
            }
            let count = ((stop - start) / step + 1e-9).floor() as usize + 1;
            if count > MAX_POINTS {
                refuse!("{flag} {spec}: {count} values, more than {MAX_POINTS}");
            }
            Ok((0..count).map(|i| start + step * i as f64).collect())
        }
        _ => refuse!("{flag} {spec}: give START:STOP:STEP, or one value"),
    }
}

/// One point's figures (a run's, [`RunFigures`]).
pub type SweepResult = RunFigures;

/// One point of the sweep: the variables' values (in the axes' order) and its outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The values.
    pub values: Vec<f64>,
    /// The figures, or why the point could not be run.
    pub outcome: std::result::Result<SweepResult, String>,
}

/// The sweep of `axes` (their product) around the run `base` describes.
pub fn sweep(
    base: &SimulateSettings,
    axes: &[SweepAxis],
    progress: &(dyn Fn() + Sync),
) -> Result<(SimInputs, Vec<SweepPoint>)> {
    use rayon::prelude::*;
    if axes.is_empty() {
        refuse!(
            "nothing to sweep: give --gear-ratio, --mass-kg, --torque-factor or --speed-factor as START:STOP:STEP"
        );
    }
    if base.gains == crate::simulate::Gains::Tune {
        refuse!(
            "--gains tune does not combine with a sweep (each point would be tuned): tune once with `evld tune`"
        );
    }
    let scales_motor =
        axes.iter().any(|a| matches!(a.variable, SweepVariable::TorqueFactor | SweepVariable::SpeedFactor));
    let model = if scales_motor {
        let Some(read) = crate::simulate::fit_read(&base.losses)? else {
            refuse!("--torque-factor/--speed-factor scale a fitted motor: give --losses FIT.json");
        };
        Some(read.file?.model)
    } else {
        None
    };
    // A gear-ratio axis sets each point's ratio: the car is not geared for the motor first.
    let first_ratio =
        axes.iter().find(|a| a.variable == SweepVariable::GearRatio).and_then(|a| a.values.first());
    let inputs = match first_ratio {
        Some(&ratio) if base.gear_ratio.is_none() => SimInputs::load(&SimulateSettings {
            gear_ratio: Some(crate::simulate::GearRatio::Given(ratio)),
            ..base.clone()
        })?,
        _ => SimInputs::load(base)?,
    };
    // The vehicle as its file describes it: each mass builds it again, its road load
    // following the mass as the file's description says.
    let vehicle_spec = if axes.iter().any(|a| a.variable == SweepVariable::MassKg) {
        if let Some(spec) = &base.given_vehicle {
            Some(spec.clone())
        } else {
            let path = or_bundled(base.vehicle.as_deref(), THESIS_CAR);
            Some(evld_io::VehicleSpec::read(&path).context("reading the vehicle")?)
        }
    } else {
        None
    };
    // The product of the axes, the first varying slowest.
    // The product of the axes is the number of simulations: capped before anything is built.
    let total = axes
        .iter()
        .try_fold(1_usize, |n, a| n.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_POINTS)
        .ok_or_else(|| {
            let sizes: Vec<String> =
                axes.iter().map(|a| format!("{} {}", a.values.len(), a.variable.name())).collect();
            let product = axes.iter().map(|a| a.values.len() as f64).product::<f64>();
            Error::Invalid(format!(
                "the sweep is {} points ({product:.3e} simulations), more than {MAX_POINTS}: give coarser steps",
                sizes.join(" × ")
            ))
        })?;
    let grid: Vec<Vec<f64>> = (0..total)
        .map(|mut k| {
            let mut values = vec![0.0; axes.len()];
            for (i, axis) in axes.iter().enumerate().rev() {
                values[i] = axis.values[k % axis.values.len()];
                k /= axis.values.len();
            }
            values
        })
        .collect();
    let point = |values: &[f64]| -> Result<SweepResult> {
        let mut vehicle = inputs.vehicle.clone();
        let (mut s_t, mut s_w) = (1.0, 1.0);
        let mut ratio = None;
        for (axis, &v) in axes.iter().zip(values) {
            match axis.variable {
                SweepVariable::GearRatio => ratio = Some(v),
                SweepVariable::MassKg => {
                    let spec =
                        vehicle_spec.as_ref().ok_or_else(|| Error::Invalid("no vehicle file".into()))?;
                    vehicle = spec.with_vehicle_kg(v).vehicle()?;
                }
                SweepVariable::TorqueFactor => s_t = v,
                SweepVariable::SpeedFactor => s_w = v,
            }
        }
        let ratio = ratio.unwrap_or(inputs.vehicle.params().gear_ratio);
        vehicle = crate::gearing::with_gear_ratio(&vehicle, ratio)?;
        let motor = match &model {
            Some(m) => {
                let scaled = m.scaled(s_t, s_w);
                let losses = scaled.losses("scaled").map_err(|e| Error::Invalid(e.to_string()))?;
                Motor {
                    envelope: if base.motor.is_none() && base.envelope.is_none() {
                        scaled.motor_envelope()?
                    } else {
                        scale_envelope(&inputs.motor.envelope, s_t, s_w)?
                    },
                    losses: MotorLosses::Function(Arc::new(losses)),
                }
            }
            None => inputs.motor.clone(),
        };
        let trace = evld_sim::simulate(&vehicle, &motor, &inputs.cycle, &inputs.settings)?;
        let s = Summary::of(&trace);
        let check = TraceCheck::of(&trace, TraceTolerances::default());
        if let Some(why) = check.not_moved_text() {
            return Err(Error::Invalid(why));
        }
        Ok(RunFigures::of(&trace, &s, &check))
    };
    let points = grid
        .into_par_iter()
        .map(|values| {
            let outcome = point(&values).map_err(|e| e.chain_text());
            progress();
            SweepPoint { values, outcome }
        })
        .collect();
    Ok((inputs, points))
}

/// An envelope with its speeds × s_ω and torques × s_T.
fn scale_envelope(e: &evld_sim::MotorEnvelope, s_t: f64, s_w: f64) -> Result<evld_sim::MotorEnvelope> {
    Ok(evld_sim::MotorEnvelope::new(
        e.shaft_speed_radps().iter().map(|w| w * s_w).collect(),
        e.max_torque_nm().iter().map(|t| t * s_t).collect(),
    )?)
}

/// The point with the lowest consumption among those that followed the cycle (else among
/// all that ran), and whether it followed.
pub fn best(points: &[SweepPoint]) -> Option<(&SweepPoint, bool)> {
    let lowest = |followed: bool| {
        points
            .iter()
            .filter(|p| p.outcome.as_ref().is_ok_and(|r| !followed || r.trace_misses.is_empty()))
            .min_by(|a, b| {
                let c =
                    |p: &SweepPoint| p.outcome.as_ref().map_or(f64::INFINITY, |r| r.consumption_wh_per_km);
                c(a).total_cmp(&c(b))
            })
    };
    lowest(true).map(|p| (p, true)).or_else(|| lowest(false).map(|p| (p, false)))
}

/// sweep.csv's bytes: the variables, then the figures, `not_run` last.
pub fn sweep_csv(axes: &[SweepAxis], points: &[SweepPoint]) -> Result<Vec<u8>> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<&str> = axes.iter().map(|a| a.variable.name()).collect();
    header.extend([
        "consumption_wh_per_km",
        "battery_energy_wh",
        "distance_km",
        "range_km",
        "limited_steps",
        "trace_misses",
        "not_run",
    ]);
    csv.write_record(&header).map_err(crate::error::csv_error)?;
    for p in points {
        let mut record: Vec<String> = p.values.iter().map(f64::to_string).collect();
        match &p.outcome {
            Ok(r) => record.extend([
                r.consumption_wh_per_km.to_string(),
                r.battery_energy_wh.to_string(),
                r.distance_km.to_string(),
                r.range_km.map_or_else(String::new, |v| v.to_string()),
                r.limited_steps.to_string(),
                r.trace_misses.join(";"),
                String::new(),
            ]),
            Err(why) => {
                record.extend(std::iter::repeat_n(String::new(), 6));
                record.push(why.replace('\n', " "));
            }
        }
        csv.write_record(&record).map_err(crate::error::csv_error)?;
    }
    csv.into_inner().map_err(|e| Error::Invalid(e.to_string()))
}

/// A point's variables in words: "gear_ratio=6.5, mass_kg=1200".
pub fn describe(axes: &[SweepAxis], values: &[f64]) -> String {
    axes.iter().zip(values).map(|(a, v)| format!("{}={v}", a.variable.name())).collect::<Vec<_>>().join(", ")
}

/// The rows of the report's table shown at most (sweep.csv has every point).
const TABLE_ROWS: usize = 200;

/// sweep.csv and (with `report`) the report (index.html, sweep.png/svg) under `out`.
pub fn sweep_outputs(
    inputs: &SimInputs,
    axes: &[SweepAxis],
    points: &[SweepPoint],
    out: &std::path::Path,
    report: bool,
) -> Result<evld_io::OutputSet<'static>> {
    use evld_report::{Caveat, SweepReport, Table, Verdict};
    let mut set = evld_io::OutputSet::new();
    for input in &inputs.input_files {
        set.protect(input);
    }
    set.add(out.join("sweep.csv"), sweep_csv(axes, points)?);
    if !report {
        return Ok(set);
    }
    // One line per combination of the other variables, against the first.
    let mut lines: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for p in points {
        let Ok(r) = &p.outcome else { continue };
        let label =
            if axes.len() > 1 { describe(&axes[1..], &p.values[1..]) } else { "consumption".to_owned() };
        match lines.iter_mut().find(|(l, _)| *l == label) {
            Some((_, line)) => line.push((p.values[0], r.consumption_wh_per_km)),
            None => lines.push((label, vec![(p.values[0], r.consumption_wh_per_km)])),
        }
    }
    let best = best(points);
    let ran = points.iter().filter(|p| p.outcome.is_ok()).count();
    let headline = match best {
        Some((p, followed)) => format!(
            "Lowest consumption {:.1} Wh/km at {}{}.",
            p.outcome.as_ref().map_or(f64::NAN, |r| r.consumption_wh_per_km),
            describe(axes, &p.values),
            if followed { "" } else { " (no point followed the cycle's trace: the lowest of those run)" }
        ),
        None => "No point could be run.".to_owned(),
    };
    let mut caveats = Vec::new();
    if ran < points.len() {
        caveats.push(Caveat::new(
            format!(
                "{} of {} points could not be run (sweep.csv's not_run says why)",
                points.len() - ran,
                points.len()
            ),
            "a range the motor can drive: --gear-ratio auto in `evld simulate` shows the ratio a motor needs",
        ));
    }
    let missed =
        points.iter().filter(|p| p.outcome.as_ref().is_ok_and(|r| !r.trace_misses.is_empty())).count();
    if missed > 0 {
        caveats.push(Caveat::new(
            format!("{missed} of the points run missed the cycle's trace: their consumption is of a different drive"),
            "the best point is chosen among those that followed it",
        ));
    }
    let mut facts = vec![
        ("cycle".to_owned(), inputs.cycle.name().to_owned()),
        ("vehicle".to_owned(), inputs.vehicle_path.display().to_string()),
        ("motor".to_owned(), inputs.motor_line().trim_start_matches("motor: ").to_owned()),
        ("points".to_owned(), format!("{} ({ran} run)", points.len())),
    ];
    if let Some(fit) = &inputs.fit {
        facts.insert(3, ("fit".to_owned(), fit.line()));
    }
    let mut header: Vec<&str> = axes.iter().map(|a| a.variable.name()).collect();
    header.extend(["Wh/km", "range [km]", "limited steps", "trace"]);
    let shown = points.len().min(TABLE_ROWS);
    let mut table = Table::new(
        if shown < points.len() {
            format!("The first {shown} of {} points (sweep.csv has all)", points.len())
        } else {
            format!("Every point ({})", points.len())
        },
        &header,
    );
    for p in &points[..shown] {
        let mut row: Vec<String> = p.values.iter().map(|v| format!("{v}")).collect();
        match &p.outcome {
            Ok(r) => row.extend([
                format!("{:.2}", r.consumption_wh_per_km),
                r.range_km.map_or_else(|| "—".to_owned(), |v| format!("{v:.1}")),
                r.limited_steps.to_string(),
                if r.trace_misses.is_empty() { "followed".to_owned() } else { r.trace_misses.join(", ") },
            ]),
            Err(why) => row.extend(["not run".to_owned(), String::new(), String::new(), why.clone()]),
        }
        table.row(row);
    }
    // Two variables with two values or more each: their consumption on a grid.
    let map = match axes {
        [a, b] if a.values.len() >= 2 && b.values.len() >= 2 => {
            let (nx, ny) = (a.values.len(), b.values.len());
            let values = (0..ny)
                .flat_map(|j| (0..nx).map(move |i| (i, j)))
                .map(|(i, j)| {
                    points[i * ny + j].outcome.as_ref().map_or(f64::NAN, |r| r.consumption_wh_per_km)
                })
                .collect();
            let field = evld_report::Field {
                speeds_rpm: a.values.clone(),
                torques_nm: b.values.clone(),
                values,
                outlines: Vec::new(),
            };
            Some((field, b.variable.name().replace('_', " ")))
        }
        _ => None,
    };
    let report = SweepReport {
        title: format!("Design sweep on {}", inputs.cycle.name()),
        x_label: axes[0].variable.name().replace('_', " "),
        lines,
        best: best.and_then(|(p, _)| p.outcome.as_ref().ok().map(|r| (p.values[0], r.consumption_wh_per_km))),
        best_y: best.and_then(|(p, _)| p.values.get(1).copied()),
        verdict: Verdict { headline, facts, table: None, caveats },
        table,
        map,
    };
    for (name, bytes) in evld_report::sweep_report(&report).context("drawing the sweep's report")? {
        set.add(out.join(name), bytes);
    }
    Ok(set)
}
