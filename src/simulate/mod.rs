//! `evld simulate`: the library's run, printed beside the thesis's Table 5.

use crate::args::SimulateArgs;
use crate::text_table::TextTable;
use anyhow::Result;
use evld::io::OutputSet;
use evld::sim::{DriverModel, Summary};
use evld::simulate::summary::{summary_columns, table_5_rows};
use evld::simulate::{SimInputs, SimRun, all_cycles, consumption_csv, coverage_line};

pub(crate) fn run(args: &SimulateArgs) -> Result<()> {
    let settings = crate::settings::simulate(args)?;
    if args.cycle.as_deref().is_some_and(|c| c.as_os_str() == "all") {
        return run_all(&settings, &args.out);
    }
    let inputs = SimInputs::load(&settings)?;
    crate::print_warnings(&inputs.warnings);
    let run = SimRun::new(inputs, &settings)?;
    let inputs = &run.inputs;
    crate::say!(
        "EV Model {} ({}) on {}: {} samples, {:.0} s",
        inputs.settings.driver.number(),
        if args.thesis { "printed thesis program" } else { "physics" },
        inputs.cycle.name(),
        inputs.cycle.len(),
        inputs.cycle.duration_s()
    );
    crate::say!("{}", inputs.gains_line());
    crate::say!("motor: {}; envelope: {}", inputs.motor_path.display(), inputs.envelope_source);
    crate::say!("losses: {} (source: {})", inputs.motor.losses.describe(), inputs.losses_source);
    if let Some(w) = inputs.winding {
        crate::say!(
            "winding temperature {} °C, the map's {} °C: copper terms × {:.4} (α = {} 1/K)",
            w.temp_c,
            w.map_temp_c,
            w.resistance_ratio,
            w.alpha_per_k
        );
    }
    if run.coverage.outside_s > 0.0 {
        crate::say!("{}", coverage_line(&run.coverage));
    }
    print_table(&run.summary, inputs.settings.driver, inputs.thesis_setup, inputs.motor.losses.is_split());
    crate::print_warnings(&run.warnings);
    run.enforce(settings.on_trace_miss)?;
    if let Some((wh, wh_per_km)) = run.map_energy_wh() {
        crate::say!("with the motor map's own losses: battery energy {wh:.1} Wh, {wh_per_km:.2} Wh/km");
    }
    let written = crate::commit::commit(run.outputs(&args.out, settings.report)?)?;
    for path in &written {
        crate::say!("wrote {}", path.display());
    }
    if let Some(index) = written.iter().find(|p| p.ends_with("index.html")) {
        crate::say!("report: {}", index.display());
    }
    Ok(())
}

/// `--cycle all`: every bundled cycle, one consumption row each.
fn run_all(settings: &evld::simulate::SimulateSettings, out: &std::path::Path) -> Result<()> {
    let (inputs, rows, capacity_kwh) = all_cycles(settings)?;
    crate::print_warnings(&inputs.warnings);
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
    let dash = |v: Option<f64>, decimals: usize| v.map_or_else(|| "—".into(), |v| format!("{v:.decimals$}"));
    for (cycle, outcome) in &rows {
        let r = match outcome {
            Ok(r) => r,
            Err(why) => {
                let mut row = vec![cycle.clone()];
                row.extend(std::iter::repeat_n(String::new(), 8));
                row.push("not run".into());
                table.row(row);
                eprintln!("warning: {cycle} not run: {}", why.replace('\n', " "));
                continue;
            }
        };
        table.row(vec![
            r.cycle.clone(),
            format!("{:.3}", r.distance_km),
            format!("{:.1}", r.battery_energy_wh),
            format!("{:.2}", r.consumption_wh_per_km),
            dash(r.map_consumption_wh_per_km, 2),
            format!("{:.1}", r.regenerated_energy_wh),
            format!("{:.0}", r.time_at_limit_s),
            format!("{:.2}", r.final_soc_pct),
            dash(r.range_km, 1),
            if r.trace_misses.is_empty() {
                "followed".into()
            } else {
                format!("missed: {}", r.trace_misses.join(", ").replace('_', " "))
            },
        ]);
    }
    crate::say!(
        "EV Model {} on every bundled cycle (range for the {capacity_kwh:.1} kWh pack of the vehicle file)",
        settings.model.number()
    );
    crate::say!("{}", table.render().trim_end());
    let mut set = OutputSet::new();
    set.add(out.join("consumption.csv"), consumption_csv(&rows)?);
    for p in crate::commit::commit(set)? {
        crate::say!("wrote {}", p.display());
    }
    Ok(())
}

/// Print the summary table, beside the thesis's Table 5 where the run is the thesis's setup.
fn print_table(s: &Summary, driver: DriverModel, thesis_setup: bool, split: bool) {
    let mut t = TextTable::new(summary_columns(thesis_setup));
    for row in table_5_rows(s, driver, thesis_setup, split) {
        t.row(row);
    }
    if let Some(t0) = s.first_traction_limit_s {
        let mut row = vec!["first traction limit [s]".into(), format!("{t0}")];
        if thesis_setup {
            row.extend([String::new(), String::new()]);
        }
        t.row(row);
    }
    crate::say!("{}", t.render().trim_end());
}
