//! `evld tune`, `evld export` and `evld standin`: the library's result, printed.

use crate::args::{BundledArgs, ExportArgs, ScaleArgs, StandinArgs, SweepArgs, TuneArgs};
use crate::text_table::TextTable;
use anyhow::Result;
use evld::io::OutputSet;
use std::path::Path;

/// Write `set` and list the files written.
fn write(set: OutputSet<'_>) -> Result<()> {
    for path in crate::commit::commit(set)? {
        crate::say!("wrote {}", path.display());
    }
    Ok(())
}

pub(crate) fn tune(args: &TuneArgs) -> Result<()> {
    let tuned = evld::tune::tune(&crate::settings::tune(args))?;
    crate::print_warnings(&tuned.warnings);
    let result = &tuned.result;
    crate::say!(
        "EV Model {} on {}: Nelder–Mead, {} iterations; cost = RMS error (unlimited steps) + {}·command variation per step / scale",
        tuned.driver.number(),
        tuned.cycle.name(),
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
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("reports/tune").join(format!("driver_{}.toml", tuned.section())));
    let mut set = OutputSet::new();
    for input in [&args.vehicle, &args.cycle, &args.motor, &args.envelope].into_iter().flatten() {
        set.protect(input);
    }
    set.add(&out, tuned.fragment().into_bytes());
    write(set)
}

pub(crate) fn export(args: &ExportArgs) -> Result<()> {
    write(evld::export::export(&crate::settings::export(args))?)
}

pub(crate) fn standin(args: &StandinArgs) -> Result<()> {
    write(evld::standin::standin_outputs(&args.out)?)
}

pub(crate) fn bundled(args: &BundledArgs) -> Result<()> {
    if let Some(dir) = &args.extract {
        return write(evld::bundled::extract_outputs(dir));
    }
    let mut t = TextTable::new(&["name", "bytes", "what"]);
    for file in evld::io::source::BUNDLED_FILES {
        t.row(vec![file.name.to_owned(), file.bytes.len().to_string(), file.what.to_owned()]);
    }
    crate::say!("{}", t.render().trim_end());
    crate::say!("a bundled file is read wherever a file is, by its name: --cycle bundled:cycles/udds.csv");
    Ok(())
}

pub(crate) fn scale(args: &ScaleArgs) -> Result<()> {
    let targets = crate::settings::scale(args);
    let scaled = evld::scale::scale(&args.fit, &targets)?;
    crate::print_warnings(&scaled.notes);
    let (s_t, s_w) = (scaled.torque_factor, scaled.speed_factor);
    let source = evld::fit_file::read_fit_file(&args.fit)?.model;
    let (before, after) = (source.motor_envelope()?, scaled.model.motor_envelope()?);
    match scaled.law.corner {
        None => crate::say!(
            "{}: torque × {s_t:.6}, speed × {s_w:.6} (efficiency kept at corresponding points)",
            args.fit.display()
        ),
        Some(c) => crate::say!(
            "{}: torque × {s_t:.6}, top speed × {s_w:.6}, base speed {:.1} → {:.1} rpm (efficiency kept at corresponding points of a speed axis warped piecewise linearly; the model refitted)",
            args.fit.display(),
            evld::io::units::radps_to_rpm(c.from_radps),
            evld::io::units::radps_to_rpm(c.to_radps)
        ),
    }
    let mut t = TextTable::new(&["", "source", "scaled"]);
    for (label, f) in [
        (
            "peak torque [N·m]",
            evld::sim::MotorEnvelope::peak_torque_nm as fn(&evld::sim::MotorEnvelope) -> f64,
        ),
        ("top speed [rpm]", |e| evld::io::units::radps_to_rpm(e.max_speed_radps())),
        ("peak power [kW]", |e| e.max_power_w() / 1000.0),
        ("base speed [rpm]", |e| evld::io::units::radps_to_rpm(e.base_speed_radps())),
    ] {
        t.row(vec![label.to_owned(), format!("{:.2}", f(&before)), format!("{:.2}", f(&after))]);
    }
    for (a, b) in source.regions.iter().zip(&scaled.model.regions) {
        for (name, c) in &a.coefficients {
            let scaled_c = b.coefficients.get(name).copied().unwrap_or(f64::NAN);
            t.row(vec![
                format!("{} {name}", a.name),
                evld::text::format_coefficient(*c),
                evld::text::format_coefficient(scaled_c),
            ]);
        }
    }
    crate::say!("{}", t.render().trim_end());
    let out = args.out.clone().unwrap_or_else(|| evld::scale::default_out(&args.fit, s_t, s_w));
    write(scaled.outputs(&out, !args.no_report)?)
}

pub(crate) fn sweep(args: &SweepArgs) -> Result<()> {
    let (base, axes) = crate::settings::sweep(args)?;
    let total: usize = axes.iter().map(|a| a.values.len()).product();
    let progress = indicatif::ProgressBar::new(total as u64).with_message("simulating");
    let (inputs, points) = evld::sweep::sweep(&base, &axes, &|| progress.inc(1))?;
    progress.finish_and_clear();
    crate::print_warnings(&inputs.warnings);
    let ran = points.iter().filter(|p| p.outcome.is_ok()).count();
    crate::say!("{} points on {} ({ran} run)", points.len(), inputs.cycle.name());
    let mut ranked: Vec<&evld::sweep::SweepPoint> = points.iter().filter(|p| p.outcome.is_ok()).collect();
    let wh =
        |p: &evld::sweep::SweepPoint| p.outcome.as_ref().map_or(f64::INFINITY, |r| r.consumption_wh_per_km);
    ranked.sort_by(|a, b| wh(a).total_cmp(&wh(b)));
    let mut header: Vec<&str> = axes.iter().map(|a| a.variable.name()).collect();
    header.extend(["Wh/km", "trace"]);
    let mut t = TextTable::new(&header);
    for p in ranked.iter().take(5) {
        let mut row: Vec<String> = p.values.iter().map(|v| format!("{v}")).collect();
        let misses = p.outcome.as_ref().map(|r| r.trace_misses.join(", ")).unwrap_or_default();
        row.extend([format!("{:.2}", wh(p)), if misses.is_empty() { "followed".into() } else { misses }]);
        t.row(row);
    }
    crate::say!("the lowest consumptions:\n{}", t.render().trim_end());
    if let Some((best, followed)) = evld::sweep::best(&points) {
        crate::say!(
            "best{}: {} at {:.2} Wh/km",
            if followed { " (followed the cycle)" } else { " (no point followed the cycle)" },
            evld::sweep::describe(&axes, &best.values),
            wh(best)
        );
    }
    write(evld::sweep::sweep_outputs(&inputs, &axes, &points, &args.out, !args.no_report)?)
}
