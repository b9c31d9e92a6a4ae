//! `calibrate`: fit a loss model to a motor efficiency map, decide everything the CLI
//! decides (the envelope, the points left out, the regions, the fall-backs), and build its
//! outputs (fit.json, loss_map.csv, the datasheets, the report) without printing.

mod batch;
mod fit_json;
mod inputs;
mod loss_terms;
mod model;
mod outputs;
mod report;
mod settings;
pub mod tables;
mod verdict;

pub use batch::{
    Headline, MapFile, MapSummary, RegionLine, SUMMARY_COLUMNS, distinct_folders, expand_maps, map_stem,
    paired_envelope, summary_outputs,
};
pub use fit_json::CycleCheckRecord;
pub use inputs::{CalibrationRun, MapInput};
pub use model::Searches;
pub use settings::{
    CalibrateSettings, ModelChoice, ReaderSettings, RegionCount, Weights, parse_efficiency_range,
};

use crate::error::{Context, Error, Result};
use crate::warning::{Warning, WarningKind};
use evld_io::{OutputSet, grid_xlsx};
use evld_report::CalibrateReport;
use fit_json::FitJson;
use model::fit_model;
use outputs::{datasheets, loss_map_csv};
use std::path::Path;

/// A finished calibration: what was read and decided, the fit, and its report's content.
#[derive(Debug)]
pub struct Calibrated {
    /// What was read and decided before fitting, with its warnings.
    pub run: CalibrationRun,
    /// The fit.
    pub fit: evld_fit::Calibration,
    /// The model selection and searches around the fit, and the fit's caveats.
    pub searches: Searches,
    /// The input's SHA-256 (of the file, or of the points' bits in memory).
    pub sha256: String,
    /// The cycle check (the reference drive with the fitted model and with the map's losses),
    /// run with or without a report.
    pub cycle_check: CycleCheckRecord,
    /// The loss map interpolated (no model), built once, beside the fit: the cycle check's
    /// map consumption, fit.json's recorded coverage and the efficiency-area table read it.
    /// `None` when the points cannot be interpolated (fewer than 3, or all on one line).
    pub map_interpolation: Option<evld_fit::LossInterpolator>,
    /// The report's content, unless the settings turned the report off.
    pub report: Option<CalibrateReport>,
    /// The warnings after loading, in order: the model's and the fit's caveats, the cycle
    /// check's notes and caveat (the run's own are in [`CalibrationRun::warnings`]).
    pub warnings: Vec<Warning>,
}

/// Calibrate `input` with `settings`.
pub fn calibrate(input: &MapInput, settings: &CalibrateSettings) -> Result<Calibrated> {
    calibrate_with(input, settings, |_| {})
}

/// Calibrate, calling `loaded` with the run once its inputs are read and decided (the CLI
/// prints the reading's warnings there, before the fit can fail).
pub fn calibrate_with(
    input: &MapInput,
    settings: &CalibrateSettings,
    loaded: impl FnOnce(&CalibrationRun),
) -> Result<Calibrated> {
    if let Some((lo, hi)) = settings.efficiency_range_pct {
        settings::parse_efficiency_range(&format!("{lo}:{hi}"))
            .context("the efficiency maps' colour scale")?;
    }
    // The input's SHA-256 (for fit.json and the report) is computed while the map is read
    // and fitted.
    let hashing = match input {
        MapInput::File { path, .. } => {
            let path = path.clone();
            Some(std::thread::spawn(move || evld_io::sha256_hex(&path)))
        }
        MapInput::Read { .. } => None,
    };
    let run = CalibrationRun::load(input, settings)?;
    loaded(&run);
    // The map's own interpolation (a million scattered points triangulate in about a second)
    // is built on the other core while the model is fitted and its caveats found.
    let (map_interpolation, fitted) = rayon::join(
        || evld_fit::LossInterpolator::new(&run.loss_map),
        || {
            let (fit, mut searches) = fit_model(&run)?;
            searches.fit_caveats = evld_fit::caveats(&fit, &run.loss_map, run.settings.shape_domain.as_ref());
            Ok::<_, evld_fit::FitError>((fit, searches))
        },
    );
    let (fit, mut searches) = fitted.map_err(|e| {
        // Point errors name the map index: give the file location instead.
        let at = match &e {
            evld_fit::FitError::NonFinite { map_index, .. } => {
                run.map.sources.get(*map_index).map(|l| l.to_string())
            }
            _ => None,
        };
        let at = at.unwrap_or_else(|| run.map_path.display().to_string());
        Error::Context { context: format!("calibrating {at}"), source: Box::new(e.into()) }
    })?;
    inputs::digitized_limits(&run, &mut searches.fit_caveats);
    // A poor fit's warning says what to try next, as the report's verdict does.
    let chosen_by_auto = run.model == ModelChoice::Auto;
    let fit_warning = |c: &evld_fit::Caveat| match c.kind {
        evld_fit::CaveatKind::PoorFit
        | evld_fit::CaveatKind::StructuredResiduals
        | evld_fit::CaveatKind::LowLossRSquared => {
            format!("{}; {}", c.text, c.action(&fit, chosen_by_auto))
        }
        _ => c.text.clone(),
    };
    let mut warnings: Vec<Warning> = searches
        .caveats
        .iter()
        .cloned()
        .chain(searches.fit_caveats.iter().map(fit_warning))
        .map(|text| Warning::new(WarningKind::Caveat, text))
        .collect();
    let sha256 = match hashing {
        Some(h) => {
            h.join().map_err(|_| Error::Invalid(format!("hashing {} failed", run.map_path.display())))??
        }
        None => points_sha256(&run),
    };
    // The cycle check, with or without a report: fit.json and the warnings are the same.
    let (check_table, check) = report::cycle_check(
        &run,
        &fit,
        map_interpolation.as_ref(),
        settings.cycle.as_deref(),
        settings.vehicle.as_deref(),
        &mut warnings,
    )?;
    if let Some(c) = check.energy_deviation_frac.and_then(|d| evld_fit::cycle_check_caveat(1.0 + d, 1.0)) {
        warnings.push(Warning::new(WarningKind::Caveat, c.text.clone()));
        searches.fit_caveats.push(c);
    }
    let report = if settings.report {
        let mut report = report::build(&run, &fit, map_interpolation.as_ref(), &sha256, check_table, &check);
        report.selection = tables::selection_table(&searches);
        report.efficiency_range_pct = settings.efficiency_range_pct;
        report.verdict = verdict::verdict(&run, &fit, &searches, &check);
        Some(report)
    } else {
        None
    };
    Ok(Calibrated { run, fit, searches, sha256, cycle_check: check, map_interpolation, report, warnings })
}

/// The SHA-256 of points given in memory: their speed, torque and efficiency bits, in order.
fn points_sha256(run: &CalibrationRun) -> String {
    let mut bytes = Vec::with_capacity(run.map.map.len() * 24);
    for p in run.map.map.points() {
        for v in [p.shaft_speed_radps, p.torque_nm, p.efficiency_frac] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    evld_io::sha256_hex_of(&bytes)
}

impl Calibrated {
    /// fit.json's bytes (pretty JSON, a final newline).
    pub fn fit_json(&self) -> Result<Vec<u8>> {
        let mut json = FitJson::new(
            &self.run,
            &self.fit,
            &self.sha256,
            &self.searches,
            Some(&self.cycle_check),
            self.map_interpolation.as_ref(),
        )
        .to_vec_pretty()?;
        json.push(b'\n');
        Ok(json)
    }

    /// Every output file under `out`: fit.json, loss_map.csv, efficiency_map.xlsx,
    /// loss_map.xlsx and, with a report, index.html and its figures. Nothing is written until
    /// the set is committed ([`OutputSet::commit_with`]).
    pub fn outputs(&self, out: &Path) -> Result<OutputSet<'_>> {
        let mut set = OutputSet::new();
        // No output replaces what the run read.
        set.protect(&self.run.map_path);
        let given = &self.run.given;
        for input in [&given.envelope, &given.cycle, &given.vehicle].into_iter().flatten() {
            set.protect(input);
        }
        set.add(out.join("fit.json"), self.fit_json()?);
        set.add_stream(out.join("loss_map.csv"), loss_map_csv(&self.run, &self.fit));
        let (efficiency, loss) = datasheets(&self.run, &self.fit)?;
        let e_path = out.join("efficiency_map.xlsx");
        set.add(&e_path, grid_xlsx(&e_path, &[efficiency])?);
        let l_path = out.join("loss_map.xlsx");
        set.add(&l_path, grid_xlsx(&l_path, &[loss])?);
        if let Some(report) = &self.report {
            for (name, bytes) in evld_report::calibrate_report(report).context("drawing the report")? {
                set.add(out.join(name), bytes);
            }
        }
        Ok(set)
    }

    /// The headline figures of the multi-map summary.
    pub fn headline(&self) -> Headline {
        let names: Vec<&str> = self.fit.basis.terms.iter().map(|t| t.name.as_str()).collect();
        let regions = self
            .fit
            .regions
            .iter()
            .map(|r| {
                let c: Vec<(String, f64)> =
                    names.iter().map(|n| (*n).to_owned()).zip(r.coefficients.iter().copied()).collect();
                (r.region.as_str().to_owned(), c, r.rmse_w, r.r_squared, r.efficiency_rmse_pct_points)
            })
            .collect();
        let peak_efficiency_pct = 100.0
            * self.run.loss_map.points.iter().map(|p| p.efficiency_frac).fold(f64::NEG_INFINITY, f64::max);
        Headline {
            model: self.fit.basis.name.clone(),
            regions,
            peak_efficiency_pct,
            caveats: self.report.as_ref().map(|r| r.verdict.caveats.len()),
        }
    }
}
