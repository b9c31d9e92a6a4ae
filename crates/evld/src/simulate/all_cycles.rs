//! `--cycle all`: every bundled cycle with one vehicle and motor, a consumption row each.

use super::figures::RunFigures;
use super::inputs::SimInputs;
use super::settings::SimulateSettings;
use super::{map_energy_j, map_losses};
use crate::bundled::{BUNDLED_CYCLES, bundled};
use crate::error::{Context, Result};
use evld_io::read_cycle;
use evld_io::units::j_to_wh;
use evld_sim::{Summary, TraceCheck, TraceTolerances};

/// consumption.csv's columns.
pub const CONSUMPTION_COLUMNS: [&str; 11] = [
    "cycle",
    "distance_km",
    "battery_energy_wh",
    "consumption_wh_per_km",
    "map_consumption_wh_per_km",
    "regenerated_energy_wh",
    "time_at_limit_s",
    "final_soc_pct",
    "range_km",
    "trace_misses",
    "not_run",
];

/// One cycle's consumption.
#[derive(Debug, Clone, PartialEq)]
pub struct Consumption {
    /// The cycle's name.
    pub cycle: String,
    /// The run's figures.
    pub figures: RunFigures,
    /// With the map's own losses [Wh/km], where the map allows it.
    pub map_consumption_wh_per_km: Option<f64>,
}

/// One bundled cycle's outcome: its consumption, or why it could not be run.
pub type CycleOutcome = (String, std::result::Result<Consumption, String>);

/// Every bundled cycle with the vehicle and motor of `settings` (its cycle is ignored;
/// `--gear-ratio auto` gears the car for WLTC class 3b, the fastest), and the pack's
/// capacity [kWh]. A cycle the motor cannot drive is listed with the reason; an error only
/// when none could be run.
pub fn all_cycles(settings: &SimulateSettings) -> Result<(SimInputs, Vec<CycleOutcome>, f64)> {
    // Vehicle, motor and map losses are read once; only the cycle changes.
    let mut first = settings.clone();
    first.cycle = Some(bundled(BUNDLED_CYCLES[0]));
    first.given_cycle = None;
    let mut inputs = SimInputs::load(&first)?;
    let losses = map_losses(&inputs)?;
    let capacity_kwh = evld_sim::units::j_to_kwh(inputs.vehicle.battery().capacity_j());
    let mut rows = Vec::new();
    for relative in BUNDLED_CYCLES {
        inputs.cycle_path = bundled(relative);
        inputs.cycle = read_cycle(&inputs.cycle_path).context("reading the driving cycle")?;
        let trace = match evld_sim::simulate(&inputs.vehicle, &inputs.motor, &inputs.cycle, &inputs.settings)
        {
            Ok(trace) => trace,
            Err(e) => {
                let why = crate::Error::from(e).context_of(super::simulating(&inputs)).chain_text();
                rows.push((inputs.cycle.name().to_owned(), Err(why)));
                continue;
            }
        };
        let s = Summary::of(&trace);
        let check = TraceCheck::of(&trace, TraceTolerances::default());
        if let Some(why) = check.not_moved_text() {
            rows.push((inputs.cycle.name().to_owned(), Err(why)));
            continue;
        }
        // With --strict a run that found something impossible gives no figures.
        let impossible = super::impossible_texts(&trace, &check, inputs.cycle.duration_s()).first().cloned();
        if let Some(why) = impossible.filter(|_| settings.strict) {
            rows.push((inputs.cycle.name().to_owned(), Err(format!("{why} (--strict)"))));
            continue;
        }
        let figures = RunFigures::of(&trace, &s, &check);
        let map_consumption_wh_per_km =
            map_energy_j(losses.as_ref(), &trace).map(|j| j_to_wh(j) / figures.distance_km);
        rows.push((
            inputs.cycle.name().to_owned(),
            Ok(Consumption { cycle: inputs.cycle.name().to_owned(), figures, map_consumption_wh_per_km }),
        ));
    }
    if rows.iter().all(|(_, r)| r.is_err()) {
        let reasons: Vec<String> =
            rows.iter().filter_map(|(c, r)| r.as_ref().err().map(|e| format!("{c}: {e}"))).collect();
        crate::error::refuse!("no bundled cycle could be run:\n  {}", reasons.join("\n  "));
    }
    Ok((inputs, rows, capacity_kwh))
}

/// consumption.csv's bytes (the csv crate: names quoted where they need it).
pub fn consumption_csv(rows: &[CycleOutcome]) -> Result<Vec<u8>> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(CONSUMPTION_COLUMNS).map_err(crate::error::csv_error)?;
    let opt = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:.4}"));
    for (cycle, outcome) in rows {
        let r = match outcome {
            Ok(r) => r,
            Err(why) => {
                let mut record = vec![cycle.clone()];
                record.extend(std::iter::repeat_n(String::new(), CONSUMPTION_COLUMNS.len() - 2));
                record.push(why.replace('\n', " "));
                csv.write_record(&record).map_err(crate::error::csv_error)?;
                continue;
            }
        };
        let f = &r.figures;
        csv.write_record([
            r.cycle.clone(),
            format!("{:.6}", f.distance_km),
            format!("{:.4}", f.battery_energy_wh),
            format!("{:.4}", f.consumption_wh_per_km),
            opt(r.map_consumption_wh_per_km),
            format!("{:.4}", f.regenerated_energy_wh),
            f.time_at_limit_s.to_string(),
            format!("{:.4}", f.final_soc_pct),
            opt(f.range_km),
            f.trace_misses.join(";"),
            String::new(),
        ])
        .map_err(crate::error::csv_error)?;
    }
    csv.into_inner().map_err(|e| crate::Error::Invalid(e.to_string()))
}
