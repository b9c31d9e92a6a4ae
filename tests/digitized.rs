//! Digitized datasheet maps: WebPlotDigitizer's "Export All Data" CSV of iso-efficiency
//! contours (data/motors/digitized/, made from the public ADVISOR grids), calibrated as they
//! are, weighted by contour length, and checked against the grid they were digitized from.

mod common;

use common::{assert_fails_with, assert_report_page, data, evld, stderr, stdout, write};
use serde_json::Value;
use std::path::Path;

const PM25_WPD: &str = "data/motors/digitized/advisor_mc_pm25_wpd.csv";
const PRIUS_WPD: &str = "data/motors/digitized/advisor_mc_prius_jpn_wpd_named.csv";
const UNITS: &str = "speed=rpm,torque=Nm";

fn arg(p: &Path) -> String {
    p.display().to_string()
}

/// The datasets of a WebPlotDigitizer export: (name, points as (X, Y)).
fn datasets(text: &str) -> Vec<(String, Vec<(f64, f64)>)> {
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    let mut sets = Vec::new();
    for c in (0..rows[0].len()).step_by(2) {
        if rows[0][c].is_empty() {
            continue;
        }
        let points = rows[2..]
            .iter()
            .filter(|r| r.len() > c + 1 && !r[c].is_empty())
            .map(|r| (r[c].parse().unwrap(), r[c + 1].parse().unwrap()))
            .collect();
        sets.push((rows[0][c].to_owned(), points));
    }
    sets
}

/// An export of `sets` in WebPlotDigitizer's layout.
fn export(sets: &[(String, Vec<(f64, f64)>)]) -> String {
    let longest = sets.iter().map(|(_, p)| p.len()).max().unwrap_or(0);
    let mut text = sets.iter().map(|(n, _)| format!("{n},")).collect::<Vec<_>>().join(",");
    text.push('\n');
    text.push_str(&vec!["X,Y"; sets.len()].join(","));
    text.push('\n');
    for i in 0..longest {
        let row: Vec<String> = sets
            .iter()
            .map(|(_, p)| p.get(i).map_or_else(|| ",".to_owned(), |(x, y)| format!("{x:?},{y:?}")))
            .collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

/// Each dataset's polyline resampled at `count(k)` points evenly spaced along its length.
fn resampled(
    sets: &[(String, Vec<(f64, f64)>)],
    count: impl Fn(usize) -> usize,
) -> Vec<(String, Vec<(f64, f64)>)> {
    sets.iter()
        .enumerate()
        .map(|(k, (name, p))| {
            let (sx, sy) = p.iter().fold((0.0_f64, 0.0_f64), |(a, b), q| (a.max(q.0), b.max(q.1)));
            let mut along = vec![0.0];
            for w in p.windows(2) {
                let step = ((w[1].0 - w[0].0) / sx).hypot((w[1].1 - w[0].1) / sy);
                along.push(along.last().unwrap() + step);
            }
            let total = *along.last().unwrap();
            let n = count(k);
            let points = (0..n)
                .map(|i| {
                    let s = total * i as f64 / (n - 1) as f64;
                    let j = along.partition_point(|&a| a <= s).clamp(1, p.len() - 1);
                    let f = if along[j] > along[j - 1] {
                        (s - along[j - 1]) / (along[j] - along[j - 1])
                    } else {
                        0.0
                    };
                    (p[j - 1].0 + f * (p[j].0 - p[j - 1].0), p[j - 1].1 + f * (p[j].1 - p[j - 1].1))
                })
                .collect();
            (name.clone(), points)
        })
        .collect()
}

/// Calibrate `map` (extra arguments after it) into `dir/out` without a report; fit.json.
fn fit(dir: &Path, map: &str, extra: &[&str], out: &str) -> Value {
    let out = dir.join(out);
    let mut args = vec!["calibrate", map];
    args.extend(extra);
    let out_arg = arg(&out);
    args.extend(["--no-report", "--out", &out_arg]);
    let o = evld(dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap()
}

/// The thesis model's motoring efficiency RMSE [pp] at the pm25 grid's own points inside its
/// envelope whose efficiency lies within the digitized levels (70–88 %).
fn pm25_grid_rmse_pp(fit: &Value) -> f64 {
    let map = evld_io::read_motor_map(&data("data/motors/public/advisor_mc_pm25_grid.csv")).unwrap();
    let envelope = evld_io::read_envelope(&data("data/motors/public/advisor_mc_pm25_envelope.csv")).unwrap();
    let c = &fit["model"]["regions"][0]["coefficients"];
    let k = |name: &str| c[name].as_f64().unwrap();
    let mut squares = Vec::new();
    for p in map.map.points() {
        let (t, w) = (p.torque_nm, p.shaft_speed_radps);
        if t <= 0.0 || t > envelope.torque_at(w, evld_sim::Interpolation::Linear) {
            continue;
        }
        if !(0.70..=0.88).contains(&p.efficiency_frac) {
            continue;
        }
        let loss = k("p_base_w") + k("k_t") * t * t + k("k_i") * w + k("k_w") * w.powi(3);
        squares.push((t * w / (t * w + loss) - p.efficiency_frac).powi(2));
    }
    assert!(squares.len() > 50, "{} grid points compared", squares.len());
    100.0 * (squares.iter().sum::<f64>() / squares.len() as f64).sqrt()
}

#[test]
fn both_digitized_exports_calibrate_with_a_full_report() {
    let dir = tempfile::tempdir().unwrap();
    for (file, envelope, contours) in
        [(PM25_WPD, "upper hull of", 8), (PRIUS_WPD, "(its envelope dataset)", 6)]
    {
        let out = dir.path().join(Path::new(file).file_stem().unwrap());
        let o = evld(dir.path(), &["calibrate", &arg(&data(file)), "--units", UNITS, "--out", &arg(&out)]);
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        assert!(stderr(&o).contains("a WebPlotDigitizer export:"), "{}", stderr(&o));
        assert!(stdout(&o).contains(envelope), "{}", stdout(&o));
        assert!(stdout(&o).contains("weights: efficiency × point weight"), "{}", stdout(&o));
        assert_report_page(&out);
        // The measured map draws each digitized contour as its line, and says so.
        let svg = std::fs::read_to_string(out.join("measured_efficiency_map.svg")).unwrap();
        assert!(svg.matches("<polyline fill=\"none\" opacity=\"1\" stroke=\"#D55E00\"").count() >= contours);
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert!(html.contains("each contour drawn as the line its points were traced along"));
        // The extrapolation caveat names the lowest contour and where the envelope came from.
        let fit: Value = serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
        let caveat = fit["caveats"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["kind"] == "extrapolated")
            .unwrap_or_else(|| panic!("{file}: no extrapolation caveat"));
        let text = caveat["text"].as_str().unwrap();
        assert!(text.contains("no point below its lowest contour, 70 %"), "{text}");
        let source =
            if envelope == "upper hull of" { "the envelope is inferred" } else { "the envelope is given" };
        assert!(text.contains(source), "{text}");
    }
}

/// The pm25 export, digitized from the grid's motoring half, fits the grid's own points
/// (inside the envelope, at 70–88 %) within 1 pp of a fit to the grid itself.
#[test]
fn the_pm25_export_fits_the_grid_within_one_point_of_the_grids_own_fit() {
    let dir = tempfile::tempdir().unwrap();
    let digitized = fit(dir.path(), &arg(&data(PM25_WPD)), &["--units", UNITS], "wpd");
    let grid_path = arg(&data("data/motors/public/advisor_mc_pm25_grid.csv"));
    let envelope = arg(&data("data/motors/public/advisor_mc_pm25_envelope.csv"));
    let grid = fit(dir.path(), &grid_path, &["--envelope", &envelope, "--quadrants", "motoring"], "grid");
    let (from_contours, from_grid) = (pm25_grid_rmse_pp(&digitized), pm25_grid_rmse_pp(&grid));
    // Measured: 3.00 pp against 2.59 pp.
    assert!(from_contours <= from_grid + 1.0, "{from_contours} pp against the grid fit's {from_grid} pp");
}

/// A contour counts by its length, not by its clicks: every point clicked twice leaves the
/// fit as it was; the contours resampled at 10 and at 40 points each fit alike.
#[test]
fn a_contour_counts_by_its_length_not_by_its_clicks() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(data(PM25_WPD)).unwrap();
    let sets = datasets(&text);
    let coefficients = |v: &Value| -> Vec<f64> {
        let c = &v["model"]["regions"][0]["coefficients"];
        ["p_base_w", "k_t", "k_i", "k_w"].iter().map(|n| c[*n].as_f64().unwrap()).collect()
    };
    let once = fit(dir.path(), &arg(&data(PM25_WPD)), &["--units", UNITS], "once");
    let doubled: Vec<_> =
        sets.iter().map(|(n, p)| (n.clone(), p.iter().flat_map(|q| [*q, *q]).collect())).collect();
    let twice_path = write(dir.path(), "twice.csv", &export(&doubled));
    let twice = fit(dir.path(), &twice_path, &["--units", UNITS], "twice");
    for (a, b) in coefficients(&once).iter().zip(coefficients(&twice)) {
        assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-300), "{a} against {b}");
    }
    // Resampled: all contours at 10 points against all at 40; measured 3.139 against
    // 3.141 pp (a scratch build without the length weights: 3.302 against 3.453 pp).
    let rmse_at = |name: &str, count: &dyn Fn(usize) -> usize| {
        let path = write(dir.path(), &format!("{name}.csv"), &export(&resampled(&sets, count)));
        pm25_grid_rmse_pp(&fit(dir.path(), &path, &["--units", UNITS], name))
    };
    let (ten, forty) = (rmse_at("ten", &|_| 10), rmse_at("forty", &|_| 40));
    assert!((ten - forty).abs() <= 0.1, "{ten} pp at 10 points, {forty} pp at 40");
    // Mixed: every other contour at 10 and the rest at 40, then the other way round. The
    // resampled curves themselves differ here (10 points cut a curve's corners), so the bound
    // is wider; measured 3.084 against 3.200 pp (a scratch build without the length weights:
    // 3.683 against 3.123 pp, 0.56 pp apart).
    let (a, b) = (
        rmse_at("mixed_a", &|k| if k % 2 == 0 { 10 } else { 40 }),
        rmse_at("mixed_b", &|k| if k % 2 == 0 { 40 } else { 10 }),
    );
    assert!((a - b).abs() <= 0.25, "{a} pp against {b} pp");
}

#[test]
fn digitized_exports_are_refused_with_the_cell_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let map = arg(&data(PM25_WPD));
    assert_fails_with(
        &evld(dir.path(), &["calibrate", &map]),
        &["has no axis units", "--units speed=rpm,torque=Nm"],
    );
    let named =
        write(dir.path(), "dataset1.csv", "Dataset 1,,90,\nX,Y,X,Y\n1000,50,2000,60\n1100,40,2100,55\n");
    assert_fails_with(
        &evld(dir.path(), &["calibrate", &named, "--units", UNITS]),
        &["dataset1.csv, row 1, column 1", "'Dataset 1' names no efficiency level", "eta = 96 %"],
    );
    let lonely = write(dir.path(), "lonely.csv", "90,,85,\nX,Y,X,Y\n1000,50,2000,60\n1100,,2100,55\n");
    assert_fails_with(
        &evld(dir.path(), &["calibrate", &lonely, "--units", UNITS]),
        &["lonely.csv, row 4, column 2 (90, Y)", "an X without its Y"],
    );
    let level = write(dir.path(), "level.csv", "120,,85,\nX,Y,X,Y\n1000,50,2000,60\n1100,40,2100,55\n");
    assert_fails_with(
        &evld(dir.path(), &["calibrate", &level, "--units", UNITS]),
        &["row 1, column 1", "the level 120 is not an efficiency in (0, 100) %"],
    );
    // --format wpd on a file of another layout says what it expected.
    let long = arg(&data("data/motors/s3m3_standin_map.csv"));
    assert_fails_with(
        &evld(dir.path(), &["calibrate", &long, "--format", "wpd", "--units", UNITS]),
        &["--format wpd: this row should hold X,Y for every dataset"],
    );
}

/// Any naming of levels, split contours, ragged columns and a trailing empty column read alike.
#[test]
fn level_names_split_contours_and_ragged_columns_read_alike() {
    let dir = tempfile::tempdir().unwrap();
    let plain = write(
        dir.path(),
        "plain.csv",
        "90,,90,,85,\nX,Y,X,Y,X,Y\n3000,60,1500,80,1200,40\n3200,50,1600,70,\n3400,45,,,\n",
    );
    let named = write(
        dir.path(),
        "named.csv",
        "eta = 90 %,,η=0.9 (2),,Efficiency 85%,,\r\nx,y,x,y,x,y,\r\n3000,60,1500,80,1200,40,\r\n3200,50,1600,70,,,\r\n3400,45,,,,,\r\n",
    );
    let read = |p: &str| {
        let options = evld_io::MapReadOptions {
            units: evld_io::MapReadOptions::parse_units(UNITS).unwrap(),
            ..Default::default()
        };
        evld_io::read_motor_map_with(Path::new(p), &options).unwrap()
    };
    let (a, b) = (read(&plain), read(&named));
    assert_eq!(a.layout, evld_io::MapLayout::DigitizedContours);
    assert_eq!(a.map.points(), b.map.points());
    assert_eq!(a.point_weights, b.point_weights);
    assert_eq!(a.map.points().len(), 6);
    assert_eq!(a.map.points().iter().filter(|p| (p.efficiency_frac - 0.9).abs() < 1e-15).count(), 5);
}
