//! `evld tune`, `evld export` and `evld standin`: the library's result, printed.

use crate::args::{ExportArgs, StandinArgs, TuneArgs};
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
    set.add(&out, tuned.fragment().into_bytes());
    write(set)
}

pub(crate) fn export(args: &ExportArgs) -> Result<()> {
    write(evld::export::export(&crate::settings::export(args))?)
}

pub(crate) fn standin(args: &StandinArgs) -> Result<()> {
    write(evld::standin::standin_outputs(&args.out)?)
}
