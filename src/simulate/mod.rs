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
    let batch = args.motor.len() > 1 || args.vehicle.len() > 1 || args.motor.iter().any(|m| m.is_dir());
    if args.cycle.as_deref().is_some_and(|c| c.as_os_str() == "all") {
        if batch {
            anyhow::bail!("--cycle all runs one motor in one car: give one --motor and one --vehicle");
        }
        return run_all(&settings, &args.out);
    }
    if batch {
        return run_batch(args, &settings);
    } else if args.losses.len() > 1 {
        anyhow::bail!("--losses: several fit.json files pair with several motors; give one with one motor");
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
    crate::say!("{}", inputs.motor_line());
    if let Some(fit) = &inputs.fit {
        crate::say!("fit: {}", fit.line());
    }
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
        crate::say!("{}", coverage_line(&run.coverage, inputs.losses_source));
    }
    print_table(
        &run.summary,
        inputs.settings.driver,
        inputs.thesis_setup,
        inputs.motor.losses.is_split(),
        run.check.moved(),
    );
    crate::print_warnings(&run.warnings);
    run.enforce(&settings)?;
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

/// Many motors and cars: each run into its own folder, the summary across them.
fn run_batch(args: &SimulateArgs, settings: &evld::simulate::SimulateSettings) -> Result<()> {
    let fits: Vec<std::path::PathBuf> = if args.losses.len() > 1
        || args.losses.first().is_some_and(|l| l.to_ascii_lowercase().ends_with(".json"))
    {
        args.losses.iter().map(std::path::PathBuf::from).collect()
    } else {
        Vec::new()
    };
    // Without --motor, each fit.json runs the motor it records; else every motor given.
    let motors = if args.motor.is_empty() && !fits.is_empty() {
        Vec::new()
    } else {
        evld::calibrate::expand_maps(&args.motor)?.0
    };
    let base = if fits.is_empty() {
        settings.clone()
    } else {
        evld::simulate::SimulateSettings { losses: evld::simulate::Losses::Default, ..settings.clone() }
    };
    let total = motors.len().max(usize::from(motors.is_empty()) * fits.len()) * args.vehicle.len().max(1);
    let progress = indicatif::ProgressBar::new(total as u64).with_message("simulating");
    let runs = evld::simulate::simulate_batch(&base, &motors, &args.vehicle, &fits, &|| progress.inc(1))?;
    progress.finish_and_clear();
    let mut failed = 0;
    for run in &runs {
        match &run.outcome {
            Ok(r) => {
                crate::print_warnings(&r.inputs.warnings);
                crate::print_warnings(&r.warnings);
                crate::commit::commit(r.outputs(&args.out.join(&run.folder), settings.report)?)?;
            }
            Err(why) => {
                failed += 1;
                eprintln!("warning: {} not run: {}", run.motor.display(), why.replace('\n', " "));
            }
        }
    }
    let (rows, set) = evld::simulate::batch_summary(&args.out, &runs)?;
    let mut table = TextTable::new(&[
        "motor",
        "vehicle",
        "cycle",
        "Wh/km",
        "range [km]",
        "motor η mot./gen. [%]",
        "trace",
    ]);
    for row in rows {
        table.row(row);
    }
    crate::say!("{}", table.render().trim_end());
    for p in crate::commit::commit(set)? {
        crate::say!("wrote {}", p.display());
    }
    if failed == runs.len() {
        anyhow::bail!("none of the {} runs could be made (see the table)", runs.len());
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
        let f = &r.figures;
        table.row(vec![
            r.cycle.clone(),
            format!("{:.3}", f.distance_km),
            format!("{:.1}", f.battery_energy_wh),
            format!("{:.2}", f.consumption_wh_per_km),
            dash(r.map_consumption_wh_per_km, 2),
            format!("{:.1}", f.regenerated_energy_wh),
            format!("{:.0}", f.time_at_limit_s),
            format!("{:.2}", f.final_soc_pct),
            dash(f.range_km, 1),
            f.trace_text().replace('_', " "),
        ]);
    }
    crate::say!(
        "EV Model {} on every bundled cycle (range for the {capacity_kwh:.1} kWh pack of the vehicle file)",
        settings.model.number()
    );
    crate::say!("{}", table.render().trim_end());
    let mut set = OutputSet::new();
    for input in &inputs.input_files {
        set.protect(input);
    }
    set.add(out.join("consumption.csv"), consumption_csv(&rows)?);
    for p in crate::commit::commit(set)? {
        crate::say!("wrote {}", p.display());
    }
    Ok(())
}

/// Print the summary table, beside the thesis's Table 5 where the run is the thesis's setup.
fn print_table(s: &Summary, driver: DriverModel, thesis_setup: bool, split: bool, moved: bool) {
    let mut t = TextTable::new(summary_columns(thesis_setup));
    for row in table_5_rows(s, driver, thesis_setup, split, moved) {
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
