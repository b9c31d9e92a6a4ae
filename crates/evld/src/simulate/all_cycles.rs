//! `--cycle all`: every bundled cycle with one vehicle and motor, a consumption row each.

use super::inputs::SimInputs;
use super::settings::SimulateSettings;
use super::{map_energy_j, map_losses};
use crate::bundled::{BUNDLED_CYCLES, bundled};
use crate::error::{Context, Result};
use evld_io::read_cycle;
use evld_io::units::{frac_to_pct, j_to_wh};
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
    /// Distance driven [km].
    pub distance_km: f64,
    /// Battery energy [Wh].
    pub battery_energy_wh: f64,
    /// With the loss model [Wh/km].
    pub consumption_wh_per_km: f64,
    /// With the map's own losses [Wh/km], where the map allows it.
    pub map_consumption_wh_per_km: Option<f64>,
    /// Regenerated [Wh].
    pub regenerated_energy_wh: f64,
    /// Time at the motor's limit [s].
    pub time_at_limit_s: f64,
    /// Final state of charge [%].
    pub final_soc_pct: f64,
    /// Range on this cycle [km], when the battery's capacity is known.
    pub range_km: Option<f64>,
    /// The trace's misses (`distance`, `time_off`).
    pub trace_misses: Vec<&'static str>,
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
        let trace_misses = check.misses().into_iter().map(evld_sim::TraceMiss::short_name).collect();
        let distance_km = s.distance_m / 1000.0;
        let time_at_limit_s = trace
            .limits()
            .zip(trace.step_durations_s())
            .filter(|(limit, _)| limit.flag() != 0)
            .map(|(_, dt)| dt)
            // From +0 (an empty f64 sum is −0, printed "-0").
            .fold(0.0, |total, dt| total + dt);
        rows.push((
            inputs.cycle.name().to_owned(),
            Ok(Consumption {
                cycle: inputs.cycle.name().to_owned(),
                distance_km,
                battery_energy_wh: j_to_wh(s.battery_energy_j),
                consumption_wh_per_km: j_to_wh(s.consumption_j_per_m) * 1000.0,
                map_consumption_wh_per_km: map_energy_j(losses.as_ref(), &trace)
                    .map(|j| j_to_wh(j) / distance_km),
                regenerated_energy_wh: j_to_wh(s.regenerated_energy_j),
                time_at_limit_s,
                final_soc_pct: frac_to_pct(s.final_soc_frac),
                range_km: s.range_m.map(|r| r / 1000.0),
                trace_misses,
            }),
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
        csv.write_record([
            r.cycle.clone(),
            format!("{:.6}", r.distance_km),
            format!("{:.4}", r.battery_energy_wh),
            format!("{:.4}", r.consumption_wh_per_km),
            opt(r.map_consumption_wh_per_km),
            format!("{:.4}", r.regenerated_energy_wh),
            r.time_at_limit_s.to_string(),
            format!("{:.4}", r.final_soc_pct),
            opt(r.range_km),
            r.trace_misses.join(";"),
            String::new(),
        ])
        .map_err(crate::error::csv_error)?;
    }
    csv.into_inner().map_err(|e| crate::Error::Invalid(e.to_string()))
}
