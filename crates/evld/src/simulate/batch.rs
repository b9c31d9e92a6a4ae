//! Many motors × many cars: each pair simulated as a single `simulate` run (envelopes paired
//! in folders as calibrate's batch; one fit.json per motor by the map it was fitted to), in
//! parallel, and the summary across them (summary.csv, summary.html with its figure).

use super::{SimInputs, SimRun, SimulateSettings};
use crate::calibrate::MapFile;
use crate::error::{Context, Error, Result, refuse};
use crate::simulate::Losses;
use crate::text::file_name;
use evld_io::OutputSet;
use std::path::{Path, PathBuf};

/// One motor × vehicle run of a batch.
#[derive(Debug)]
pub struct BatchRun {
    /// The motor map.
    pub motor: PathBuf,
    /// The vehicle file (`None`: the bundled car).
    pub vehicle: Option<PathBuf>,
    /// Its output folder's name under the batch's base.
    pub folder: String,
    /// The run, or why it failed.
    pub outcome: std::result::Result<SimRun, String>,
}

/// The fit.json of `fits` fitted to `motor` (its recorded input's file name), if any.
fn fit_for(motor: &Path, fits: &[(PathBuf, String)]) -> Option<PathBuf> {
    let name = file_name(motor);
    fits.iter().find(|(_, input)| file_name(Path::new(input)) == name).map(|(p, _)| p.clone())
}

/// Every motor × vehicle of `base` (its motor and vehicle ignored): `losses` a fit.json per
/// motor (matched by the map it was fitted to; a motor without one uses its own map's
/// losses), else `base.losses` for all.
pub fn simulate_batch(
    base: &SimulateSettings,
    motors: &[MapFile],
    vehicles: &[PathBuf],
    fits: &[PathBuf],
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<BatchRun>> {
    use rayon::prelude::*;
    let vehicles: Vec<Option<PathBuf>> =
        if vehicles.is_empty() { vec![None] } else { vehicles.iter().cloned().map(Some).collect() };
    if motors.is_empty() && !fits.is_empty() {
        return Ok(own_motors(base, fits, &vehicles, progress));
    }
    // Each fit.json pairs with the motor map it records (for a scaled motor, its scaled map).
    let fits: Vec<(PathBuf, String)> = fits
        .iter()
        .map(|p| {
            let file = crate::fit_file::read_fit_file(p).context("reading --losses")?;
            let map =
                file.motor_map(p).map_or_else(|| file.input_path.clone(), |m| m.path.display().to_string());
            Ok((p.clone(), map))
        })
        .collect::<Result<_>>()?;
    for (p, input) in &fits {
        if !motors.iter().any(|m| file_name(&m.path) == file_name(Path::new(input))) {
            refuse!(
                "--losses {}: its motor's map is {input}, which is not among the motors given (without --motor each fit.json runs the motor it records)",
                p.display()
            );
        }
    }
    let motor_folders = crate::calibrate::distinct_folders(motors);
    let vehicle_folders: Vec<String> = vehicles
        .iter()
        .map(|v| v.as_deref().map_or_else(|| "thesis_city_car".to_owned(), crate::calibrate::map_stem))
        .collect();
    let mut pairs = Vec::new();
    for (m, motor) in motors.iter().enumerate() {
        for (v, vehicle) in vehicles.iter().enumerate() {
            let folder = if vehicles.len() > 1 {
                format!("{}_{}", motor_folders[m], vehicle_folders[v])
            } else {
                motor_folders[m].clone()
            };
            pairs.push((motor, vehicle.clone(), folder));
        }
    }
    Ok(pairs
        .into_par_iter()
        .map(|(motor, vehicle, folder)| {
            let settings = SimulateSettings {
                motor: Some(motor.path.clone()),
                envelope: base.envelope.clone().or_else(|| motor.envelope.clone()),
                vehicle: vehicle.clone(),
                losses: match fit_for(&motor.path, &fits) {
                    Some(fit) => Losses::FitFile(fit),
                    None if fits.is_empty() => base.losses.clone(),
                    None => Losses::Map,
                },
                ..base.clone()
            };
            let outcome = run_moving(&settings);
            progress();
            BatchRun { motor: motor.path.clone(), vehicle, folder, outcome }
        })
        .collect())
}

/// Every fit.json's own motor (the envelope and map it records: a scaled motor's are its
/// own) × every vehicle, when no motor is given.
fn own_motors(
    base: &SimulateSettings,
    fits: &[PathBuf],
    vehicles: &[Option<PathBuf>],
    progress: &(dyn Fn() + Sync),
) -> Vec<BatchRun> {
    use rayon::prelude::*;
    // A fit.json's folder names its motor (calibrate's and scale's outputs are folders).
    let stems: Vec<String> = fits
        .iter()
        .map(|f| {
            f.parent()
                .and_then(Path::file_name)
                .map_or_else(|| crate::calibrate::map_stem(f), |n| n.to_string_lossy().into_owned())
        })
        .collect();
    let mut pairs = Vec::new();
    for (f, fit) in fits.iter().enumerate() {
        let stem = if stems.iter().filter(|s| **s == stems[f]).count() > 1 {
            format!("{}_{f}", stems[f])
        } else {
            stems[f].clone()
        };
        for vehicle in vehicles {
            let folder = match vehicle {
                Some(v) if vehicles.len() > 1 => format!("{stem}_{}", crate::calibrate::map_stem(v)),
                _ => stem.clone(),
            };
            pairs.push((fit.clone(), vehicle.clone(), folder));
        }
    }
    pairs
        .into_par_iter()
        .map(|(fit, vehicle, folder)| {
            let settings = SimulateSettings {
                motor: None,
                envelope: None,
                vehicle: vehicle.clone(),
                losses: Losses::FitFile(fit.clone()),
                ..base.clone()
            };
            let outcome = run_moving(&settings);
            progress();
            let motor = outcome.as_ref().map_or_else(|_| fit.clone(), |r| r.inputs.motor_path.clone());
            BatchRun { motor, vehicle, folder, outcome }
        })
        .collect()
}

/// One batch run; a run that did not move the car is no result (it has no consumption), nor
/// one the trace policy or `--strict` refuses.
fn run_moving(settings: &SimulateSettings) -> std::result::Result<SimRun, String> {
    let run = SimInputs::load(settings)
        .and_then(|inputs| SimRun::new(inputs, settings))
        .and_then(|run| run.enforce(settings).map(|()| run))
        .map_err(|e| e.chain_text())?;
    match run.check.not_moved_text() {
        Some(why) => Err(why),
        None => Ok(run),
    }
}

/// The batch summary's columns.
pub const BATCH_COLUMNS: [&str; 9] = [
    "motor",
    "vehicle",
    "cycle",
    "consumption_wh_per_km",
    "range_km",
    "motoring_efficiency_pct",
    "generating_efficiency_pct",
    "trace",
    "error",
];

/// summary.csv and summary.html (with its figure) of a batch under `base_dir`, and the rows
/// of the console's table (see [`BATCH_COLUMNS`]).
pub fn batch_summary(base_dir: &Path, runs: &[BatchRun]) -> Result<(Vec<Vec<String>>, OutputSet<'static>)> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(BATCH_COLUMNS).map_err(crate::error::csv_error)?;
    let mut table = evld_report::Table::new(
        "Every motor and vehicle",
        &[
            "motor",
            "vehicle",
            "cycle",
            "Wh/km",
            "range [km]",
            "motor efficiency motoring / generating [%]",
            "trace",
            "report",
        ],
    );
    let mut rows = Vec::new();
    let mut bars = Vec::new();
    let pct = |x: Option<f64>| x.map_or_else(String::new, |f| format!("{:.2}", 100.0 * f));
    for r in runs {
        let motor =
            r.outcome.as_ref().map_or_else(|_| file_name(&r.motor), |run| run.inputs.motor_name.clone());
        let vehicle = r
            .vehicle
            .as_deref()
            .map_or_else(|| crate::reference_drive::BUNDLED_CAR_NAME.to_owned(), file_name);
        let name = format!("{motor} in {vehicle}");
        match &r.outcome {
            Ok(run) => {
                let (wh_km, range) = (run.figures.consumption_wh_per_km, run.figures.range_km);
                let energy = evld_sim::EnergyBreakdown::of(&run.trace);
                let trace = run.figures.trace_text();
                let (motoring, generating) =
                    (energy.motoring_efficiency_frac(), energy.generating_efficiency_frac());
                csv.write_record([
                    motor.clone(),
                    vehicle.clone(),
                    run.inputs.cycle.name().to_owned(),
                    wh_km.to_string(),
                    range.map_or_else(String::new, |v| v.to_string()),
                    pct(motoring),
                    pct(generating),
                    trace.clone(),
                    String::new(),
                ])
                .map_err(crate::error::csv_error)?;
                let row = vec![
                    motor,
                    vehicle,
                    run.inputs.cycle.name().to_owned(),
                    format!("{wh_km:.2}"),
                    range.map_or_else(|| "—".to_owned(), |v| format!("{v:.1}")),
                    format!("{} / {}", pct(motoring), pct(generating)),
                    trace,
                ];
                let mut html_row = row.clone();
                html_row.push(format!("{}/index.html", r.folder));
                table.row(html_row);
                rows.push(row);
                bars.push((name, Some(wh_km)));
            }
            Err(why) => {
                csv.write_record([
                    motor.clone(),
                    vehicle.clone(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    why.replace('\n', " "),
                ])
                .map_err(crate::error::csv_error)?;
                let first = why.lines().next().unwrap_or_default().to_owned();
                let row = vec![
                    motor,
                    vehicle,
                    "—".into(),
                    "—".into(),
                    String::new(),
                    String::new(),
                    format!("failed: {first}"),
                ];
                let mut html_row = row.clone();
                html_row.push(String::new());
                table.row(html_row);
                rows.push(row);
                bars.push((name, None));
            }
        }
    }
    let mut set = OutputSet::new();
    set.add(base_dir.join("summary.csv"), csv.into_inner().map_err(|e| Error::Invalid(e.to_string()))?);
    for (name, bytes) in evld_report::runs_summary_report("Simulation summary", &table, &bars)
        .context("drawing the summary")?
    {
        set.add(base_dir.join(name), bytes);
    }
    Ok((rows, set))
}
