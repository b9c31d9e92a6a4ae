//! `evld calibrate`: the library's calibration of each map, printed; many maps in parallel
//! with a summary.

mod console;

use crate::args::CalibrateArgs;
use crate::text_table::TextTable;
use anyhow::{Result, bail};
use console::{print_fit, print_searches};
use evld::calibrate::{
    CalibrateSettings, Headline, MapFile, MapInput, MapSummary, SUMMARY_COLUMNS, calibrate_with,
    distinct_folders, expand_maps, map_stem, summary_outputs,
};
use std::path::{Path, PathBuf};

pub(crate) fn run(args: &CalibrateArgs) -> Result<()> {
    use rayon::prelude::*;
    let settings = crate::settings::calibrate(args);
    let (maps, any_dir) = expand_maps(&args.maps)?;
    if maps.len() == 1 && !any_dir {
        let map = &maps[0];
        let out = args.out.clone().unwrap_or_else(|| Path::new("reports").join(map_stem(&map.path)));
        return calibrate_one(&settings, map, &out, false).map(|_| ());
    }
    let base = args.out.clone().unwrap_or_else(|| PathBuf::from("reports"));
    let folders = distinct_folders(&maps);
    // Progress on stderr; indicatif draws nothing when stderr is not a terminal.
    let progress = indicatif::ProgressBar::new(maps.len() as u64).with_message("calibrating");
    let summaries: Vec<MapSummary> = maps
        .par_iter()
        .zip(folders.par_iter())
        .map(|(map, folder)| {
            let outcome =
                calibrate_one(&settings, map, &base.join(folder), true).map_err(|e| format!("{e:#}"));
            progress.inc(1);
            MapSummary { map: map.path.clone(), folder: folder.clone(), outcome }
        })
        .collect();
    progress.finish_and_clear();
    let (rows, outputs, failed) = summary_outputs(&base, &summaries)?;
    let mut table = TextTable::new(&SUMMARY_COLUMNS);
    for row in rows {
        table.row(row);
    }
    crate::say!("{}", table.render().trim_end());
    for p in crate::commit::commit(outputs)? {
        crate::say!("wrote {}", p.display());
    }
    if failed > 0 {
        bail!("{failed} of {} maps could not be calibrated (see the table)", summaries.len());
    }
    Ok(())
}

/// Calibrate one map into `out`; `quiet` leaves the console to the multi-map summary.
fn calibrate_one(settings: &CalibrateSettings, map: &MapFile, out: &Path, quiet: bool) -> Result<Headline> {
    let input = MapInput::File { path: map.path.clone(), paired_envelope: map.envelope.clone() };
    let done = calibrate_with(&input, settings, |run| crate::print_warnings(&run.warnings))?;
    crate::print_warnings(&done.warnings);
    if !quiet {
        print_searches(&done.searches);
        print_fit(&done.run, &done.fit);
    }
    let written = crate::commit::commit(done.outputs(out)?)?;
    if !quiet {
        for path in &written {
            crate::say!("wrote {}", path.display());
        }
        if let Some(index) = written.iter().find(|p| p.ends_with("index.html")) {
            crate::say!("report: {}", index.display());
        }
    }
    Ok(done.headline())
}
