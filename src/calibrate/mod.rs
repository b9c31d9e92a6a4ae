//! `evld calibrate`: fit a loss model to a motor efficiency map.

mod console;
mod fit_json;
mod model;
mod outputs;
mod report;
mod run;
mod summary;
mod verdict;

use crate::cli::CalibrateArgs;
use crate::data::STANDIN_MAP;
use anyhow::{Context, Result, bail};
use console::{print_fit, print_searches, selection_table};
use evld_io::{OutputSet, grid_xlsx, sha256_hex};
use fit_json::FitJson;
use model::fit_model;
use outputs::{datasheets, loss_map_csv};
use run::CalibrationRun;
use std::path::{Path, PathBuf};
use summary::write_summary;
/// One region's headline figures: (region, coefficients by name, RMSE [W], R², efficiency
/// RMSE [pp]).
pub(crate) type RegionLine = (String, Vec<(String, f64)>, f64, f64, f64);
/// A calibration's headline: its model, a line per region, the map's highest measured
/// efficiency [%] and the verdict's caveat count (when a report was drawn).
pub(crate) struct Headline {
    pub model: String,
    pub regions: Vec<RegionLine>,
    pub peak_efficiency_pct: f64,
    pub caveats: Option<usize>,
}

/// One map's line in the multi-map summary.
pub(crate) struct MapSummary {
    /// The map file.
    pub map: PathBuf,
    /// Its output folder's name under the batch's base (distinct for every map).
    pub folder: String,
    /// Outcome: the calibration's headline figures, or the error.
    pub outcome: Result<Headline, String>,
}

pub(crate) fn map_stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "map".into(), |s| s.to_string_lossy().into_owned())
}

/// A map to calibrate, with the envelope file found beside it (folders only).
pub(crate) struct MapFile {
    /// The map.
    pub path: PathBuf,
    /// `NAME_envelope.csv` or `NAME.envelope.csv` beside `NAME.csv` (also beside
    /// `NAME_grid.csv`, `NAME_long.csv`, `NAME_map.csv`), when the map came from a folder.
    pub envelope: Option<PathBuf>,
}

/// The envelope file that belongs to a map in a folder, if there is one.
pub(crate) fn paired_envelope(map: &Path) -> Option<PathBuf> {
    let folder = map.parent()?;
    let stem = map_stem(map);
    let mut stems = vec![stem.clone()];
    for suffix in ["_grid", "_long", "_map", "_efficiency", "_eff"] {
        if let Some(base) = stem.strip_suffix(suffix) {
            stems.push(base.to_owned());
        }
    }
    stems
        .iter()
        .flat_map(|s| {
            ["csv", "xlsx"]
                .into_iter()
                .flat_map(move |ext| [format!("{s}_envelope.{ext}"), format!("{s}.envelope.{ext}")])
        })
        .map(|name| folder.join(name))
        .find(|p| p.is_file())
}

/// Distinct output folder names: the file stem; where stems repeat, the parent folder's name
/// before it when the parents differ (`a_map`, `b_map`), else the extension (`map_csv`), else
/// a number (`map_1`).
pub(crate) fn distinct_folders(maps: &[MapFile]) -> Vec<String> {
    let stems: Vec<String> = maps.iter().map(|m| map_stem(&m.path)).collect();
    let part = |p: Option<&std::ffi::OsStr>| p.map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut names = stems.clone();
    for (i, stem) in stems.iter().enumerate() {
        let group: Vec<usize> = (0..stems.len()).filter(|&j| stems[j] == *stem).collect();
        if group.len() < 2 {
            continue;
        }
        let distinct = |key: &dyn Fn(&MapFile) -> String| {
            let keys: std::collections::BTreeSet<String> = group.iter().map(|&j| key(&maps[j])).collect();
            keys.len() == group.len()
        };
        let parent = |m: &MapFile| part(m.path.parent().and_then(Path::file_name));
        let extension = |m: &MapFile| part(m.path.extension());
        names[i] = if distinct(&parent) {
            format!("{}_{stem}", parent(&maps[i]))
        } else if distinct(&extension) {
            format!("{stem}_{}", extension(&maps[i]))
        } else {
            format!("{stem}_{}", group.iter().position(|&j| j == i).unwrap_or(0) + 1)
        };
    }
    names
}

/// Expand folders into the map files they hold (sorted, each with its paired envelope), keep
/// files as given.
pub(crate) fn expand_maps(given: &[PathBuf]) -> Result<(Vec<MapFile>, bool)> {
    if given.is_empty() {
        return Ok((vec![MapFile { path: crate::data::bundled(STANDIN_MAP), envelope: None }], false));
    }
    let mut maps = Vec::new();
    let mut any_dir = false;
    for p in given {
        if p.is_dir() {
            any_dir = true;
            let entries =
                std::fs::read_dir(p).with_context(|| format!("{}: cannot list the folder", p.display()))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|f| {
                    f.is_file()
                        && f.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                            matches!(
                                e.to_ascii_lowercase().as_str(),
                                "csv" | "xlsx" | "xlsm" | "xls" | "xlsb" | "ods"
                            )
                        })
                        && !f.file_name().is_some_and(|n| n.to_string_lossy().contains("envelope"))
                })
                .collect();
            found.sort();
            if found.is_empty() {
                bail!(
                    "{}: the folder holds no motor maps (.csv, .xlsx, .xlsm, .xls, .xlsb, .ods)",
                    p.display()
                );
            }
            maps.extend(found.into_iter().map(|path| MapFile { envelope: paired_envelope(&path), path }));
        } else {
            maps.push(MapFile { path: p.clone(), envelope: None });
        }
    }
    Ok((maps, any_dir))
}

pub(crate) fn run(args: &CalibrateArgs) -> Result<()> {
    use rayon::prelude::*;
    let (maps, any_dir) = expand_maps(&args.maps)?;
    if maps.len() == 1 && !any_dir {
        let map = &maps[0];
        let out = args.out.clone().unwrap_or_else(|| Path::new("reports").join(map_stem(&map.path)));
        return calibrate_one(args, map, out, false).map(|_| ());
    }
    let base = args.out.clone().unwrap_or_else(|| PathBuf::from("reports"));
    let stems = distinct_folders(&maps);
    // Progress on stderr; indicatif draws nothing when stderr is not a terminal.
    let progress = indicatif::ProgressBar::new(maps.len() as u64).with_message("calibrating");
    let summaries: Vec<MapSummary> = maps
        .par_iter()
        .zip(stems.par_iter())
        .map(|(map, stem)| {
            let outcome = calibrate_one(args, map, base.join(stem), true).map_err(|e| format!("{e:#}"));
            progress.inc(1);
            MapSummary { map: map.path.clone(), folder: stem.clone(), outcome }
        })
        .collect();
    progress.finish_and_clear();
    write_summary(&base, &summaries)
}

/// Calibrate one map into `out`; `quiet` leaves the console to the multi-map summary.
pub(crate) fn calibrate_one(
    args: &CalibrateArgs,
    map: &MapFile,
    out: PathBuf,
    quiet: bool,
) -> Result<Headline> {
    let (envelope, map) = (map.envelope.as_deref(), map.path.as_path());
    // The input's SHA-256 (for fit.json and the report) is computed while the map is read
    // and fitted.
    let hashing = {
        let path = map.to_owned();
        std::thread::spawn(move || sha256_hex(&path))
    };
    let run = CalibrationRun::load(args, map, envelope, out)?;
    for n in &run.map.notes {
        eprintln!("note: {n}");
    }
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    let (fit, mut searches) = fit_model(&run, args).map_err(|e| {
        // Point errors name the map index: give the file location instead.
        let at = match &e {
            evld_fit::FitError::NonFinite { map_index, .. } => {
                run.map.sources.get(*map_index).map(|l| l.to_string())
            }
            _ => None,
        };
        let at = at.unwrap_or_else(|| run.map_path.display().to_string());
        anyhow::Error::new(e).context(format!("calibrating {at}"))
    })?;
    searches.fit_caveats = evld_fit::caveats(&fit, &run.loss_map, run.settings.shape_domain.as_ref());
    for c in searches.caveats.iter().chain(searches.fit_caveats.iter().map(|c| &c.text)) {
        eprintln!("warning: {c}");
    }
    if !quiet {
        print_searches(&searches);
        print_fit(&run, &fit);
    }
    let sha = hashing.join().map_err(|_| anyhow::anyhow!("hashing {} failed", run.map_path.display()))??;
    let mut out = OutputSet::new();
    let mut caveats = None;
    // The report first: its cycle check is recorded in fit.json.
    let report = if args.no_report {
        None
    } else {
        let (mut report, check) =
            report::build(&run, &fit, &sha, args.cycle.as_deref(), args.vehicle.as_deref())?;
        report.selection = selection_table(&searches);
        if let Some(c) = check.energy_deviation_frac.and_then(|d| evld_fit::cycle_check_caveat(1.0 + d, 1.0))
        {
            eprintln!("warning: {}", c.text);
            searches.fit_caveats.push(c);
        }
        report.verdict = verdict::verdict(&run, &fit, &searches, &check);
        caveats = Some(report.verdict.caveats.len());
        Some((report, check))
    };
    let mut json =
        FitJson::new(&run, &fit, &sha, &searches, report.as_ref().map(|(_, c)| c)).to_vec_pretty()?;
    json.push(b'\n');
    out.add(run.out.join("fit.json"), json);
    out.add_stream(run.out.join("loss_map.csv"), loss_map_csv(&run, &fit));
    let (efficiency, loss) = datasheets(&run, &fit, args);
    let e_path = run.out.join("efficiency_map.xlsx");
    out.add(&e_path, grid_xlsx(&e_path, &[efficiency])?);
    let l_path = run.out.join("loss_map.xlsx");
    out.add(&l_path, grid_xlsx(&l_path, &[loss])?);
    if let Some((report, _)) = &report {
        for (name, bytes) in evld_report::calibrate_report(report).context("drawing the report")? {
            out.add(run.out.join(name), bytes);
        }
    }
    let written = crate::commit::commit(out)?;
    if !quiet {
        for path in &written {
            crate::say!("wrote {}", path.display());
        }
        if let Some(index) = written.iter().find(|p| p.ends_with("index.html")) {
            crate::say!("report: {}", index.display());
        }
    }
    let names: Vec<&str> = fit.basis.terms.iter().map(|t| t.name.as_str()).collect();
    let regions = fit
        .regions
        .iter()
        .map(|r| {
            let c: Vec<(String, f64)> =
                names.iter().map(|n| (*n).to_owned()).zip(r.coefficients.iter().copied()).collect();
            (r.region.as_str().to_owned(), c, r.rmse_w, r.r_squared, r.efficiency_rmse_pct_points)
        })
        .collect();
    let peak_efficiency_pct =
        100.0 * run.loss_map.points.iter().map(|p| p.efficiency_frac).fold(f64::NEG_INFINITY, f64::max);
    Ok(Headline { model: fit.basis.name.clone(), regions, peak_efficiency_pct, caveats })
}
