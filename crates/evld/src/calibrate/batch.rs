//! Many maps at once: the files a folder holds and their envelopes, distinct output
//! folders, and the summary across maps (summary.csv, summary.html and its figure).

use crate::bundled::STANDIN_MAP;
use crate::error::{Context, Error, Result, refuse};
use crate::text::format_coefficient;
use evld_io::OutputSet;
use std::path::{Path, PathBuf};

/// One region's headline figures: (region, coefficients by name, RMSE [W], R², efficiency
/// RMSE [pp]).
pub type RegionLine = (String, Vec<(String, f64)>, f64, f64, f64);
/// A calibration's headline: its model, a line per region, the map's highest measured
/// efficiency [%] and the verdict's caveat count (when a report was drawn).
#[derive(Debug, Clone)]
pub struct Headline {
    /// The model's name.
    pub model: String,
    /// A line per region.
    pub regions: Vec<RegionLine>,
    /// The map's highest measured efficiency [%].
    pub peak_efficiency_pct: f64,
    /// The verdict's caveat count, when a report was built.
    pub caveats: Option<usize>,
}

/// One map's line in the multi-map summary.
#[derive(Debug, Clone)]
pub struct MapSummary {
    /// The map file.
    pub map: PathBuf,
    /// Its output folder's name under the batch's base (distinct for every map).
    pub folder: String,
    /// Outcome: the calibration's headline figures, or the error.
    pub outcome: Result<Headline, String>,
}

/// A map file's stem ("map" when it has none).
pub fn map_stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "map".into(), |s| s.to_string_lossy().into_owned())
}

/// A map to calibrate, with the envelope file found beside it (folders only).
#[derive(Debug, Clone)]
pub struct MapFile {
    /// The map.
    pub path: PathBuf,
    /// `NAME_envelope.csv` or `NAME.envelope.csv` beside `NAME.csv` (also beside
    /// `NAME_grid.csv`, `NAME_long.csv`, `NAME_map.csv`), when the map came from a folder.
    pub envelope: Option<PathBuf>,
}

/// The envelope file that belongs to a map in a folder, if there is one.
pub fn paired_envelope(map: &Path) -> Option<PathBuf> {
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
pub fn distinct_folders(maps: &[MapFile]) -> Vec<String> {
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
/// Whether any of `given` was a folder is the second value (a folder makes a batch even of
/// one map).
pub fn expand_maps(given: &[PathBuf]) -> Result<(Vec<MapFile>, bool)> {
    if given.is_empty() {
        return Ok((vec![MapFile { path: crate::bundled::bundled(STANDIN_MAP), envelope: None }], false));
    }
    let mut maps = Vec::new();
    let mut any_dir = false;
    for p in given {
        if p.is_dir() {
            any_dir = true;
            let entries = std::fs::read_dir(p)
                .map_err(|e| Error::Invalid(format!("{}: cannot list the folder: {e}", p.display())))?;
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
                refuse!(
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

/// The console's columns of the multi-map summary.
pub const SUMMARY_COLUMNS: [&str; 7] =
    ["map", "model", "region", "coefficients", "RMSE [W]", "R²", "η RMSE [pp]"];

/// The multi-map summary: the console's rows (see [`SUMMARY_COLUMNS`]), summary.csv and
/// summary.html (with its figure) under `base`, and how many maps failed.
pub fn summary_outputs(
    base: &Path,
    summaries: &[MapSummary],
) -> Result<(Vec<Vec<String>>, OutputSet<'static>, usize)> {
    let mut console = Vec::new();
    // One column per coefficient name of any map (first seen first), at 17 significant digits.
    let mut names: Vec<&str> = Vec::new();
    for Headline { regions, .. } in summaries.iter().filter_map(|s| s.outcome.as_ref().ok()) {
        for (_, coefficients, ..) in regions {
            for (n, _) in coefficients {
                if !names.contains(&n.as_str()) {
                    names.push(n);
                }
            }
        }
    }
    let mut csv = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["map", "model", "region"];
    header.extend(names.iter().copied());
    header.extend(["rmse_w", "r_squared", "efficiency_rmse_pct_points", "error"]);
    csv.write_record(&header).map_err(crate::error::csv_error)?;
    let mut html = evld_report::Table::new(
        "Calibration of every map",
        &[
            "#",
            "map",
            "model",
            "region",
            "coefficients",
            "RMSE [W]",
            "R²",
            "efficiency RMSE [pp]",
            "caveats",
            "report",
        ],
    );
    let mut bars = Vec::new();
    let mut failed = 0;
    for (number, s) in summaries.iter().enumerate() {
        // The map's own name where it is unique, else its output folder's (a_map.csv, b_map.csv).
        let file_name = crate::text::file_name(&s.map);
        let unique = summaries.iter().filter(|o| o.map.file_name() == s.map.file_name()).count() == 1;
        let name = if unique { file_name } else { format!("{} ({})", s.map.display(), s.folder) };
        let number = (number + 1).to_string();
        bars.push(evld_report::SummaryBar {
            name: name.clone(),
            efficiency_rmse_pct_points: s
                .outcome
                .as_ref()
                .ok()
                .map(|h| h.regions.iter().map(|r| r.4).fold(f64::NEG_INFINITY, f64::max)),
            peak_efficiency_pct: s.outcome.as_ref().ok().map(|h| h.peak_efficiency_pct),
            caveats: s.outcome.as_ref().ok().and_then(|h| h.caveats),
        });
        match &s.outcome {
            Ok(Headline { model, regions, caveats, .. }) => {
                for (region, coefficients, rmse, r2, eff) in regions {
                    let text: Vec<String> =
                        coefficients.iter().map(|(n, v)| format!("{n}={}", format_coefficient(*v))).collect();
                    let mut record = vec![name.clone(), model.clone(), region.clone()];
                    for n in &names {
                        record.push(
                            coefficients
                                .iter()
                                .find(|(m, _)| m == n)
                                .map_or_else(String::new, |(_, v)| format!("{v:.16e}")),
                        );
                    }
                    record.extend([rmse.to_string(), r2.to_string(), eff.to_string(), String::new()]);
                    csv.write_record(&record).map_err(crate::error::csv_error)?;
                    let row = vec![
                        name.clone(),
                        model.clone(),
                        region.clone(),
                        text.join(" "),
                        format!("{rmse:.3}"),
                        format!("{r2:.6}"),
                        format!("{eff:.4}"),
                    ];
                    let mut html_row = vec![number.clone()];
                    html_row.extend(row.iter().cloned());
                    html_row.push(caveats.map_or_else(|| "—".to_owned(), |c| c.to_string()));
                    html_row.push(format!("{}/index.html", s.folder));
                    console.push(row);
                    html.row(html_row);
                }
            }
            Err(e) => {
                failed += 1;
                let first = e.lines().next().unwrap_or("").to_owned();
                console.push(vec![
                    name.clone(),
                    "—".into(),
                    "—".into(),
                    format!("failed: {first}"),
                    String::new(),
                    String::new(),
                    String::new(),
                ]);
                let mut record = vec![name.clone()];
                record.extend(std::iter::repeat_n(String::new(), header.len() - 2));
                record.push(e.replace('\n', " "));
                csv.write_record(&record).map_err(crate::error::csv_error)?;
                html.row(vec![
                    number.clone(),
                    name.clone(),
                    "—".into(),
                    "—".into(),
                    format!("failed: {e}"),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                ]);
            }
        }
    }
    let mut out = OutputSet::new();
    out.add(base.join("summary.csv"), csv.into_inner().map_err(|e| Error::Invalid(e.to_string()))?);
    for (name, bytes) in
        evld_report::summary_report("Calibration summary", &html, &bars).context("drawing the summary")?
    {
        out.add(base.join(name), bytes);
    }
    Ok((console, out, failed))
}
