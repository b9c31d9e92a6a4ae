//! The multi-map summary: a table on stdout, summary.csv, and summary.html with its figure.

use super::{Headline, MapSummary};
use crate::text_table::{TextTable, format_coefficient};
use anyhow::{Context, Result, bail};
use evld_io::OutputSet;
use std::fmt::Write as _;
use std::path::Path;

/// The multi-map summary: a table on stdout, summary.csv and summary.html under `base`.
pub(crate) fn write_summary(base: &Path, summaries: &[MapSummary]) -> Result<()> {
    let mut table =
        TextTable::new(&["map", "model", "region", "coefficients", "RMSE [W]", "R²", "η RMSE [pp]"]);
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
    let mut csv = format!(
        "map,model,region,{}rmse_w,r_squared,efficiency_rmse_pct_points,error\n",
        names.iter().flat_map(|n| [*n, ","]).collect::<String>()
    );
    let empty_coefficients = ",".repeat(names.len());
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
        let file_name = s
            .map
            .file_name()
            .map_or_else(|| s.map.display().to_string(), |n| n.to_string_lossy().into_owned());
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
                    let mut columns = String::new();
                    for n in &names {
                        if let Some((_, v)) = coefficients.iter().find(|(m, _)| m == n) {
                            let _ = write!(columns, "{v:.16e}");
                        }
                        columns.push(',');
                    }
                    let row = vec![
                        name.clone(),
                        model.clone(),
                        region.clone(),
                        text.join(" "),
                        format!("{rmse:.3}"),
                        format!("{r2:.6}"),
                        format!("{eff:.4}"),
                    ];
                    let _ = writeln!(csv, "{name},{model},{region},{columns}{rmse},{r2},{eff},");
                    let mut html_row = vec![number.clone()];
                    html_row.extend(row.iter().cloned());
                    html_row.push(caveats.map_or_else(|| "—".to_owned(), |c| c.to_string()));
                    html_row.push(format!("{}/index.html", s.folder));
                    table.row(row);
                    html.row(html_row);
                }
            }
            Err(e) => {
                failed += 1;
                let first = e.lines().next().unwrap_or("").to_owned();
                table.row(vec![
                    name.clone(),
                    "—".into(),
                    "—".into(),
                    format!("failed: {first}"),
                    String::new(),
                    String::new(),
                    String::new(),
                ]);
                let _ = writeln!(
                    csv,
                    "{name},,,{empty_coefficients},,,\"{}\"",
                    e.replace('"', "'").replace('\n', " ")
                );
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
    crate::say!("{}", table.render().trim_end());
    let mut out = OutputSet::new();
    out.add(base.join("summary.csv"), csv.into_bytes());
    for (name, bytes) in
        evld_report::summary_report("Calibration summary", &html, &bars).context("drawing the summary")?
    {
        out.add(base.join(name), bytes);
    }
    for p in crate::commit::commit(out)? {
        crate::say!("wrote {}", p.display());
    }
    if failed > 0 {
        bail!("{failed} of {} maps could not be calibrated (see the table)", summaries.len());
    }
    Ok(())
}
