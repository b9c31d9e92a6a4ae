//! `evld simulate`: EV Model 1 or 2 over a driving cycle.

mod inputs;
mod report;
mod summary;
mod verdict;

pub(crate) use inputs::load_envelope;

use crate::cli::{EfficiencySourceArg, SimulateArgs, TraceMissArg};
use crate::text_table::TextTable;
use anyhow::{Context, Result};
use evld_io::units::{frac_to_pct, j_to_wh};
use evld_io::{OutputSet, read_cycle, trace_csv};
use evld_sim::{SimTrace, battery_energy_with};
use evld_sim::{Summary, TraceCheck, TraceMiss, TraceTolerances, simulate};
use inputs::SimInputs;
use report::report;
use std::fmt::Write as _;
use summary::{SummaryJson, print_table};

/// The bundled cycles, for `--cycle all`.
pub(crate) const BUNDLED_CYCLES: [&str; 6] = [
    "data/cycles/wltc_class3b.csv",
    "data/cycles/wltc_class3a.csv",
    "data/cycles/nedc.csv",
    "data/cycles/udds.csv",
    "data/cycles/hwfet.csv",
    "data/cycles/us06.csv",
];

/// Battery energy with the motor map's own losses (interpolated), when the map allows it [J].
/// The motor map's own losses, interpolated; `None` when the map has too few points.
pub(crate) fn map_losses(inputs: &SimInputs) -> Result<Option<evld_fit::LossInterpolator>> {
    let map = evld_io::read_motor_map(&inputs.motor_path)
        .context("reading the motor map for --efficiency-from map")?;
    let loss_map = evld_fit::LossMap::from_map(&map.map, evld_fit::Quadrants::Both);
    Ok(evld_fit::LossInterpolator::new(&loss_map))
}

/// Battery energy of `trace` with the map's own losses [J].
pub(crate) fn map_energy_j(losses: Option<&evld_fit::LossInterpolator>, trace: &SimTrace) -> Option<f64> {
    losses.map(|i| battery_energy_with(trace, |t, w| i.loss_w(t, w)))
}

/// `--cycle all`: every bundled cycle, one consumption row each.
pub(crate) fn run_all(args: &SimulateArgs) -> Result<()> {
    let mut table = TextTable::new(&[
        "cycle",
        "distance [km]",
        "battery [Wh]",
        "Wh/km (model)",
        "Wh/km (map)",
        "regenerated [Wh]",
        "at limit [s]",
        "final SOC [%]",
        "range [km]",
        "trace",
    ]);
    let mut csv = String::from(
        "cycle,distance_km,battery_energy_wh,consumption_wh_per_km,map_consumption_wh_per_km,regenerated_energy_wh,time_at_limit_s,final_soc_pct,range_km,trace_misses\n",
    );
    // Vehicle, motor and map losses are read once; only the cycle changes.
    let mut first = args.clone();
    first.cycle = Some(crate::data::bundled(BUNDLED_CYCLES[0]));
    let mut inputs = SimInputs::load(&first)?;
    let losses = map_losses(&inputs)?;
    let capacity_kwh = inputs.vehicle.battery().capacity_j() / 3.6e6;
    for relative in BUNDLED_CYCLES {
        inputs.cycle_path = crate::data::bundled(relative);
        inputs.cycle = read_cycle(&inputs.cycle_path).context("reading the driving cycle")?;
        let trace = simulate(&inputs.vehicle, &inputs.motor, &inputs.cycle, &inputs.settings)
            .with_context(|| format!("simulating {}", inputs.cycle_path.display()))?;
        let s = Summary::of(&trace);
        let misses: Vec<&str> = TraceCheck::of(&trace, TraceTolerances::default())
            .misses()
            .into_iter()
            .map(|m| match m {
                TraceMiss::Distance => "distance",
                TraceMiss::TimeOffTrace => "time_off",
            })
            .collect();
        let km = s.distance_m / 1000.0;
        let map_wh_km = map_energy_j(losses.as_ref(), &trace).map(|j| j_to_wh(j) / km);
        let at_limit_s: f64 = trace
            .limits()
            .zip(trace.step_durations_s())
            .filter(|(limit, _)| limit.flag() != 0)
            .map(|(_, dt)| dt)
            // From +0 (an empty f64 sum is −0, printed "-0").
            .fold(0.0, |total, dt| total + dt);
        let consumption = j_to_wh(s.consumption_j_per_m) * 1000.0;
        let range = s.range_m.map(|r| r / 1000.0);
        table.row(vec![
            inputs.cycle.name().to_owned(),
            format!("{km:.3}"),
            format!("{:.1}", j_to_wh(s.battery_energy_j)),
            format!("{consumption:.2}"),
            map_wh_km.map_or_else(|| "—".into(), |v| format!("{v:.2}")),
            format!("{:.1}", j_to_wh(s.regenerated_energy_j)),
            format!("{at_limit_s:.0}"),
            format!("{:.2}", frac_to_pct(s.final_soc_frac)),
            range.map_or_else(|| "—".into(), |r| format!("{r:.1}")),
            if misses.is_empty() {
                "followed".into()
            } else {
                format!("missed: {}", misses.join(", ").replace('_', " "))
            },
        ]);
        let _ = writeln!(
            csv,
            "{},{km:.6},{:.4},{consumption:.4},{},{:.4},{at_limit_s},{:.4},{},{}",
            inputs.cycle.name(),
            j_to_wh(s.battery_energy_j),
            map_wh_km.map_or_else(String::new, |v| format!("{v:.4}")),
            j_to_wh(s.regenerated_energy_j),
            frac_to_pct(s.final_soc_frac),
            range.map_or_else(String::new, |r| format!("{r:.4}")),
            misses.join(";")
        );
    }
    crate::say!(
        "EV Model {} on every bundled cycle (range for the {capacity_kwh:.1} kWh pack of the vehicle file)",
        evld_sim::DriverModel::from(args.model).number()
    );
    crate::say!("{}", table.render().trim_end());
    let mut out = OutputSet::new();
    out.add(args.out.join("consumption.csv"), csv.into_bytes());
    for p in crate::commit::commit(out)? {
        crate::say!("wrote {}", p.display());
    }
    Ok(())
}

/// Warn about (or, with `--on-trace-miss error`, refuse) a run that misses its trace; a
/// battery that runs empty is always a warning.
fn trace_verdict(check: &TraceCheck, policy: TraceMissArg) -> Result<()> {
    if let Some(t) = check.battery_empty_at_s {
        eprintln!(
            "warning: battery empty at t = {t:.0} s: the state of charge falls below 0 % (the figures after it assume a battery that cannot be)"
        );
    }
    let misses: Vec<String> = check.misses().into_iter().map(|m| check.describe(m)).collect();
    if misses.is_empty() || policy == TraceMissArg::Ignore {
        return Ok(());
    }
    let text = format!("the run misses the cycle's trace: {}", misses.join("; "));
    if policy == TraceMissArg::Error {
        anyhow::bail!("{text} (--on-trace-miss error; nothing written)");
    }
    eprintln!("warning: {text}");
    Ok(())
}

pub(crate) fn run(args: &SimulateArgs) -> Result<()> {
    if args.cycle.as_deref().is_some_and(|c| c.as_os_str() == "all") {
        return run_all(args);
    }
    let inputs = SimInputs::load(args)?;
    let trace = simulate(&inputs.vehicle, &inputs.motor, &inputs.cycle, &inputs.settings)
        .with_context(|| format!("simulating {}", inputs.cycle_path.display()))?;
    let summary = Summary::of(&trace);
    crate::say!(
        "EV Model {} ({}) on {}: {} samples, {:.0} s",
        inputs.settings.driver.number(),
        if args.thesis { "printed thesis program" } else { "physics" },
        inputs.cycle.name(),
        inputs.cycle.len(),
        inputs.cycle.duration_s()
    );
    crate::say!("{}", inputs.gains_line());
    crate::say!("losses: {} (source: {})", inputs.motor.losses.describe(), inputs.losses_source);
    let coverage = trace.loss_coverage(&inputs.motor.losses);
    if coverage.outside_s > 0.0 {
        crate::say!("{}", coverage_line(&coverage));
    }
    print_table(&summary, inputs.settings.driver, inputs.thesis_setup, inputs.motor.losses.is_split());
    let check = TraceCheck::of(&trace, TraceTolerances::default());
    trace_verdict(&check, args.on_trace_miss)?;
    let map_energy = if args.efficiency_from == EfficiencySourceArg::Map {
        let e = map_energy_j(map_losses(&inputs)?.as_ref(), &trace);
        match e {
            Some(j) => crate::say!(
                "with the motor map's own losses: battery energy {:.1} Wh, {:.2} Wh/km",
                j_to_wh(j),
                j_to_wh(j) / (summary.distance_m / 1000.0)
            ),
            None => eprintln!("warning: the motor map is not laid out on speed lines: no map-based energy"),
        }
        e
    } else {
        None
    };
    let mut out = OutputSet::new();
    out.add(args.out.join("trace.csv"), trace_csv(&trace));
    out.add(
        args.out.join("summary.json"),
        SummaryJson::new(&inputs, &summary, &check, map_energy, &coverage).to_vec_pretty()?,
    );
    if !args.no_report {
        let report = report(&inputs, &trace, &summary, &check, &coverage);
        for (name, bytes) in evld_report::simulate_report(&report).context("drawing the report")? {
            out.add(args.out.join(name), bytes);
        }
    }
    let written = crate::commit::commit(out)?;
    for path in &written {
        crate::say!("wrote {}", path.display());
    }
    if let Some(index) = written.iter().find(|p| p.ends_with("index.html")) {
        crate::say!("report: {}", index.display());
    }
    Ok(())
}

/// The console's and the report's line on time spent outside the loss map's points.
pub(crate) fn coverage_line(coverage: &evld_sim::LossCoverage) -> String {
    format!(
        "time outside the map's points: {:.0} s, {:.1} % of the time with torque (there the loss is held at the nearest measured torque or speed line, never 0 W)",
        coverage.outside_s,
        100.0 * coverage.outside_frac()
    )
}
