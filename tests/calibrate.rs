//! End-to-end: `evld calibrate` — the CI check that the stand-in map gives back the thesis's
//! coefficients, the outputs, and rejected inputs.

mod common;

use common::{assert_fails_with, data, evld, write};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn calibrate(dir: &Path, extra: &[&str]) -> Value {
    let out = dir.join("out");
    let out_s = out.display().to_string();
    let map = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let mut args = vec!["calibrate", &map, "--out", &out_s, "--no-report"];
    args.extend_from_slice(extra);
    let o = evld(dir, &args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap()
}

fn coefficient(region: &Value, key: &str) -> f64 {
    region["coefficients"][key].as_f64().unwrap()
}

fn within(value: f64, truth: f64, relative: f64) -> bool {
    (value - truth).abs() <= relative * truth.abs()
}

/// The user's acceptance check: the fitted coefficients reproduce the thesis's 300 / 0.35 / 1.5.
#[test]
fn standin_reproduces_thesis_coefficients_one_region() {
    let dir = tempfile::tempdir().unwrap();
    let fit = calibrate(dir.path(), &[]);
    let regions = fit["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 1);
    let r = &regions[0];
    assert_eq!(r["region"], "all");
    for (key, truth) in [("p_base_w", 300.0), ("k_t", 0.35), ("k_i", 1.5)] {
        let v = coefficient(r, key);
        assert!(within(v, truth, 0.001), "{key} = {v}, not within 0.1 % of {truth}");
    }
    let omega_max = 12_000.0 * std::f64::consts::PI / 30.0;
    let windage_at_top = coefficient(r, "k_w") * omega_max.powi(3);
    assert!(windage_at_top < 1.0, "K_W·ω_max³ = {windage_at_top} W");
    assert_eq!(r["points"], 245);
    assert!(r["rmse_w"].as_f64().unwrap() < 1.0);
    assert!(r["efficiency_max_abs_error_pct_points"].as_f64().unwrap() < 0.01);
    assert_eq!(fit["input"]["sha256"].as_str().unwrap().len(), 64);
    for key in ["evld_version", "settings", "base_speed_rpm", "diagnostics"] {
        assert!(fit.get(key).is_some(), "fit.json lacks {key}");
    }
}

#[test]
fn standin_reproduces_thesis_coefficients_two_regions_with_continuity() {
    let dir = tempfile::tempdir().unwrap();
    let fit = calibrate(dir.path(), &["--regions", "2"]);
    let regions = fit["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 2);
    assert_eq!(regions[0]["region"], "constant_torque");
    assert_eq!(regions[1]["region"], "constant_power");
    for r in regions {
        for (key, truth) in [("p_base_w", 300.0), ("k_t", 0.35), ("k_i", 1.5)] {
            let v = coefficient(r, key);
            assert!(within(v, truth, 0.005), "{}: {key} = {v}, not within 0.5 % of {truth}", r["region"]);
        }
    }
    assert_eq!(fit["settings"]["continuity"], true);
    let base = fit["base_speed_rpm"].as_f64().unwrap();
    assert!((base - 3220.3).abs() < 1.0, "{base}");
    assert!(fit["diagnostics"]["continuity_max_gap_w"].as_f64().unwrap() < 1e-6);
    // Clarabel, forced, reaches the same optimum as the default KKT-certified path.
    assert_eq!(fit["settings"]["solver"], "auto");
    assert_eq!(fit["diagnostics"]["solver"], "kkt_certified");
    let forced = calibrate(dir.path(), &["--regions", "2", "--solver", "clarabel"]);
    assert_eq!(forced["diagnostics"]["solver"], "clarabel");
    for (a, b) in regions.iter().zip(forced["regions"].as_array().unwrap()) {
        for key in ["p_base_w", "k_t", "k_i", "k_w"] {
            let (x, y) = (coefficient(a, key), coefficient(b, key));
            assert!((x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-15, "{key}: {x} vs {y}");
        }
    }
}

#[test]
fn outputs_are_written_and_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let _ = calibrate(dir.path(), &["--regions", "2", "--no-continuity", "--weights", "relative"]);
    let out = dir.path().join("out");
    let first: Vec<Vec<u8>> = ["fit.json", "loss_map.csv", "efficiency_map.xlsx", "loss_map.xlsx"]
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    let csv = String::from_utf8(first[1].clone()).unwrap();
    assert!(csv.starts_with("speed_rpm,torque_nm,efficiency_pct,region,sem_loss_w,fitted_loss_w,fitted_minus_sem_w,fitted_efficiency_pct\n"));
    assert_eq!(csv.lines().count(), 246);
    let _ = calibrate(dir.path(), &["--regions", "2", "--no-continuity", "--weights", "relative"]);
    for (f, before) in ["fit.json", "loss_map.csv", "efficiency_map.xlsx", "loss_map.xlsx"].iter().zip(&first)
    {
        assert!(&std::fs::read(out.join(f)).unwrap() == before, "{f} differs between two identical runs");
    }
    assert!(
        first[2].starts_with(b"PK") && first[3].starts_with(b"PK"),
        "datasheets are not xlsx (zip) files"
    );
}

#[test]
fn cycle_weighting_and_csv_inputs_run() {
    let dir = tempfile::tempdir().unwrap();
    let fit = calibrate(dir.path(), &["--weights", "cycle"]);
    assert_eq!(fit["settings"]["weights"], "cycle");
    assert!(fit["settings"]["cycle"].as_str().unwrap().ends_with("wltc_class3b.csv"));
    let r = &fit["regions"][0];
    assert!(within(coefficient(r, "k_t"), 0.35, 0.01));
    let out = dir.path().join("csv").display().to_string();
    let map = data("data/motors/s3m3_standin_map.csv").display().to_string();
    let env = data("data/motors/s3m3_standin_envelope.csv").display().to_string();
    let o = evld(dir.path(), &["calibrate", &map, "--envelope", &env, "--out", &out, "--no-report"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

#[test]
fn bad_maps_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("out");
    let out_s = out.display().to_string();
    let one_speed: String = (1..=10).fold(String::new(), |acc, l| acc + &format!("3000,{},90\n", l * 5));
    let cases: Vec<(String, Vec<&str>)> = vec![
        (d.join("missing.xlsx").display().to_string(), vec!["missing.xlsx: cannot read the file"]),
        (
            write(d, "few.csv", "speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n2000,10,91\n"),
            vec!["2 usable points for 4 unknown"],
        ),
        (
            write(d, "one_speed.csv", &format!("speed_rpm,torque_nm,efficiency_pct\n{one_speed}")),
            vec!["unidentifiable", "1 distinct speeds"],
        ),
        (
            write(d, "hundred.csv", "speed_rpm,torque_nm,efficiency_pct\n1000,10,100\n"),
            vec!["hundred.csv, row 2, column 3 (efficiency_pct)", "strictly between 0 % and 100 %"],
        ),
        (
            write(d, "zero.csv", "speed_rpm,torque_nm,efficiency_pct\n1000,10,0\n"),
            vec!["zero.csv, row 2, column 3"],
        ),
        (
            write(d, "frac.csv", "speed_rpm,torque_nm,efficiency [-]\n1000,10,91\n"),
            vec!["above 1 but the header declares a fraction"],
        ),
        (
            write(d, "dup.csv", "speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n2000,10,91\n1000,10,92\n"),
            vec!["dup.csv, row 4", "duplicated point", "row 2"],
        ),
        (write(d, "nounit.csv", "speed,torque,efficiency\n1000,10,90\n"), vec!["no unit"]),
        (write(d, "empty.csv", ""), vec!["empty"]),
        (
            write(d, "fake.xlsx", "this is not a zip"),
            vec!["fake.xlsx", "the file is text, not a workbook", "name it .csv"],
        ),
    ];
    for (map, needles) in cases {
        let o = evld(d, &["calibrate", &map, "--out", &out_s, "--no-report"]);
        let err = assert_fails_with(&o, &needles);
        assert!(!out.exists(), "output written despite: {err}");
    }
    // A region with no points: base speed above the map's top speed.
    let map = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let o = evld(d, &["calibrate", &map, "--regions", "2", "--base-speed-rpm", "20000", "--out", &out_s]);
    assert_fails_with(&o, &["region 'constant_power': 0 usable points"]);
    let o = evld(d, &["calibrate", &map, "--regions", "2", "--base-speed-rpm=-5", "--out", &out_s]);
    assert_fails_with(&o, &["--base-speed-rpm -5"]);
    // A workbook beyond --max-input-mb is refused before it is read.
    let o = evld(d, &["calibrate", &map, "--max-input-mb", "0", "--no-report", "--out", &out_s]);
    assert_fails_with(
        &o,
        &["s3m3_standin.xlsx", "the workbook inflates to", "--max-input-mb raises the limit"],
    );
    // So is a text file beyond it (text is read whole).
    let csv = data("data/motors/s3m3_standin_map.csv").display().to_string();
    let o = evld(d, &["calibrate", &csv, "--max-input-mb", "0", "--no-report", "--out", &out_s]);
    assert_fails_with(
        &o,
        &[
            "s3m3_standin_map.csv",
            "the file is",
            "beyond the 0 MB limit on an input",
            "--max-input-mb raises",
        ],
    );
    // --envelope-sheet names a sheet of the --envelope workbook, which it needs.
    let o = evld(d, &["calibrate", &map, "--envelope-sheet", "mechanical behaviour", "--out", &out_s]);
    assert_fails_with(&o, &["--envelope-sheet", "--envelope"]);
    let o = evld(d, &["calibrate", &map, "--envelope", &map, "--envelope-sheet", "torque", "--out", &out_s]);
    assert_fails_with(&o, &["s3m3_standin.xlsx", "'torque'", "mechanical behaviour"]);
    let o = evld(
        d,
        &[
            "calibrate",
            &map,
            "--envelope",
            &map,
            "--envelope-sheet",
            "Mechanical Behaviour",
            "--no-report",
            "--out",
            &out_s,
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    std::fs::remove_dir_all(&out).unwrap();
    assert!(!out.exists());
}

#[test]
fn failed_run_leaves_the_previous_report_intact() {
    let dir = tempfile::tempdir().unwrap();
    let _ = calibrate(dir.path(), &[]);
    let out = dir.path().join("out");
    let before: Vec<Vec<u8>> =
        ["fit.json", "loss_map.csv"].iter().map(|f| std::fs::read(out.join(f)).unwrap()).collect();
    // Inject a failure after the first staged file of a run with different settings.
    let map = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let out_s = out.display().to_string();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_evld"))
        .args(["calibrate", &map, "--regions", "2", "--out", &out_s, "--no-report"])
        .env("EVLD_FAIL_AFTER_FILES", "1")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_fails_with(&o, &["injected failure"]);
    for (f, b) in ["fit.json", "loss_map.csv"].iter().zip(&before) {
        assert!(&std::fs::read(out.join(f)).unwrap() == b, "{f} changed by a failed run");
    }
    let stray: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(stray.is_empty());
}

/// The report: every file written, byte-identical across two runs, no absolute paths inside.
#[test]
fn report_is_complete_reproducible_and_relative() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let out_s = out.display().to_string();
    let map = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let names = [
        "index.html",
        "loss_maps.png",
        "residual_map.png",
        "parity.png",
        "efficiency_map.png",
        "efficiency_error_map.png",
        "residual_histogram.png",
        "loss_maps.svg",
        "efficiency_map.svg",
        "residual_histogram.svg",
    ];
    let mut runs = Vec::new();
    for _ in 0..2 {
        let o = evld(dir.path(), &["calibrate", &map, "--regions", "2", "--out", &out_s]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        assert!(common::stdout(&o).contains("report: "), "no report path printed");
        runs.push(names.iter().map(|n| std::fs::read(out.join(n)).unwrap()).collect::<Vec<_>>());
    }
    for (name, (a, b)) in names.iter().zip(runs[0].iter().zip(&runs[1])) {
        assert!(a == b, "{name} differs between two identical runs");
    }
    let html = String::from_utf8(runs[0][0].clone()).unwrap();
    let root = common::root().display().to_string();
    assert!(
        !html.contains(&root) && !html.contains(&dir.path().display().to_string()),
        "absolute path in index.html"
    );
    assert!(
        html.contains("Cycle check") && html.contains("s3m3_standin.xlsx") && html.contains("constant_power")
    );
    common::assert_report_page(&out);
}

#[test]
fn model_families_selection_and_searches_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let fit = calibrate(dir.path(), &["--model", "auto"]);
    let table = fit["model_selection"].as_array().unwrap();
    assert_eq!(table.len(), 10, "5 families × 2 region counts");
    let chosen: Vec<&Value> = table.iter().filter(|c| c["chosen"] == true).collect();
    assert_eq!(chosen.len(), 1);
    // The stand-in was made with the thesis's model: the simplest family that fits it wins.
    assert_eq!(chosen[0]["model"], "thesis");
    assert_eq!(fit["settings"]["model"], "auto");
    for c in table {
        for key in ["cv_rmse_w", "aic", "bic", "parameters"] {
            assert!(c.get(key).is_some(), "{key} missing");
        }
    }
    let fit = calibrate(dir.path(), &["--model", "custom", "--terms", "1, T^2, w, T^2*w^2"]);
    let r = &fit["regions"][0];
    assert!(within(r["coefficients"]["c_t2_w0"].as_f64().unwrap(), 0.35, 0.001));
    let fit = calibrate(dir.path(), &["--model", "thesis+fw", "--regions", "2"]);
    assert!(fit["regions"][1]["coefficients"].get("k_fw").is_some());
    let fit = calibrate(dir.path(), &["--fit-iron-exponent"]);
    let i = fit["diagnostics"]["fitted_iron_exponent"].as_f64().unwrap();
    assert!((i - 1.0).abs() < 0.01, "{i}");
    let o = evld(
        dir.path(),
        &[
            "calibrate",
            &data("data/motors/s3m3_standin.xlsx").display().to_string(),
            "--model",
            "custom",
            "--out",
            &dir.path().join("x").display().to_string(),
        ],
    );
    assert_fails_with(&o, &["--model custom needs --terms"]);
    let o = evld(
        dir.path(),
        &[
            "calibrate",
            "--model",
            "custom",
            "--terms",
            "1, T^2, q",
            "--out",
            &dir.path().join("x").display().to_string(),
        ],
    );
    assert_fails_with(&o, &["model term '", "unknown symbol \"q\""]);
}

#[test]
fn a_folder_of_maps_is_calibrated_in_parallel_with_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let maps = dir.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    std::fs::copy(data("data/motors/s3m3_standin.xlsx"), maps.join("a.xlsx")).unwrap();
    std::fs::copy(data("data/motors/s3m3_standin_map.csv"), maps.join("b.csv")).unwrap();
    std::fs::write(maps.join("c.csv"), "speed_rpm,torque_nm,efficiency_pct\n1000,10,100\n").unwrap();
    let out = dir.path().join("out");
    let o = evld(
        dir.path(),
        &["calibrate", &maps.display().to_string(), "--out", &out.display().to_string(), "--no-report"],
    );
    // One bad map: the others are still calibrated, the run exits 2 and says how many failed.
    assert_fails_with(&o, &["1 of 3 maps could not be calibrated"]);
    assert!(out.join("a").join("fit.json").exists() && out.join("b").join("fit.json").exists());
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 4, "{summary}");
    assert!(summary.contains("c.csv") && summary.contains("strictly between 0 % and 100 %"), "{summary}");
    // One column per coefficient, at 17 significant digits; every row has the header's fields.
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..7], ["map", "model", "region", "p_base_w", "k_t", "k_i", "k_w"], "{summary}");
    let p_base = header.iter().position(|h| *h == "p_base_w").unwrap();
    let fitted: Vec<f64> = summary
        .lines()
        .skip(1)
        .filter(|l| !l.contains("c.csv"))
        .map(|l| l.split(',').nth(p_base).unwrap().parse().unwrap())
        .collect();
    assert_eq!(fitted.len(), 2);
    assert!(fitted.iter().all(|p| (p - 300.0).abs() < 0.1), "{summary}");
    assert!(
        summary.lines().skip(1).filter(|l| !l.contains("c.csv")).all(|l| l
            .split(',')
            .nth(p_base)
            .unwrap()
            .contains('e'))
    );
    assert!(
        summary.lines().filter(|l| !l.contains("c.csv")).all(|l| l.split(',').count() == header.len()),
        "{summary}"
    );
    assert!(std::fs::read_to_string(out.join("summary.html")).unwrap().contains("a.xlsx"));
}

/// Two runs at the same time, writing to different folders, do not interfere.
#[test]
fn parallel_runs_into_different_folders_do_not_interfere() {
    let dir = tempfile::tempdir().unwrap();
    let map = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let outs: Vec<String> =
        (0..2).map(|i| dir.path().join(format!("run{i}")).display().to_string()).collect();
    let children: Vec<std::process::Child> = outs
        .iter()
        .map(|out| {
            std::process::Command::new(env!("CARGO_BIN_EXE_evld"))
                .args(["calibrate", &map, "--regions", "2", "--out", out])
                .current_dir(dir.path())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for child in children {
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for name in ["fit.json", "loss_map.csv", "efficiency_map.xlsx", "index.html", "loss_maps.png"] {
        let a = std::fs::read(Path::new(&outs[0]).join(name)).unwrap();
        let b = std::fs::read(Path::new(&outs[1]).join(name)).unwrap();
        assert!(a == b, "{name} differs between the two parallel runs");
    }
}

#[test]
fn custom_terms_from_a_toml_file() {
    let dir = tempfile::tempdir().unwrap();
    let terms = write(dir.path(), "model.toml", "terms = [\"1\", \"T^2\", \"w\", \"w^3\"]\n");
    let fit = calibrate(dir.path(), &["--model", "custom", "--terms", &terms]);
    assert!(within(fit["regions"][0]["coefficients"]["c_t0_w1"].as_f64().unwrap(), 1.5, 0.001));
    let bad = write(dir.path(), "bad.toml", "termz = [\"1\"]\n");
    let o = evld(
        dir.path(),
        &[
            "calibrate",
            "--model",
            "custom",
            "--terms",
            &bad,
            "--out",
            &dir.path().join("x").display().to_string(),
        ],
    );
    assert_fails_with(&o, &["bad.toml", "termz"]);
}

/// Every public real map in `data/motors/public/` (ADVISOR grids in rad/s with filler, long
/// CSVs in engineer spellings, an xlsx on `Sheet1`) calibrates with its defaults and a full
/// report, and every grid with its own envelope too, each also with `--regions 2`,
/// `--model auto` and `--weights cycle`: exit 0, finite coefficients.
#[test]
fn every_public_real_map_calibrates_with_its_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let folder = data("data/motors/public");
    let mut maps: Vec<_> = std::fs::read_dir(&folder)
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let extension = p.extension().map(|e| e.to_string_lossy().to_lowercase());
            matches!(extension.as_deref(), Some("csv" | "xlsx")) && !name.contains("envelope")
        })
        .collect();
    maps.sort();
    assert!(maps.len() >= 9, "{maps:?}");
    // Each map alone, each grid with its envelope file; each with the defaults, two regions,
    // model selection and cycle weights.
    let runs = maps.iter().flat_map(|map| {
        let name = map.file_name().unwrap().to_string_lossy().into_owned();
        let envelope = name.strip_suffix("_grid.csv").map(|base| folder.join(format!("{base}_envelope.csv")));
        std::iter::once((map.clone(), None)).chain(envelope.map(|e| (map.clone(), Some(e))))
    });
    let variants: [&[&str]; 4] = [&[], &["--regions", "2"], &["--model", "auto"], &["--weights", "cycle"]];
    let runs =
        runs.flat_map(|(map, envelope)| variants.iter().map(move |v| (map.clone(), envelope.clone(), *v)));
    // The report only with the defaults (the other variants check fit.json and the console);
    // the runs on every core, the checks after, in order.
    let runs: Vec<(PathBuf, Option<PathBuf>, &[&str])> = runs.collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let outputs = std::sync::Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism().map_or(2, usize::from);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((map, envelope, variant)) = runs.get(k) else { break };
                    let out = dir.path().join(format!("{k}"));
                    let mut args = vec!["calibrate".to_owned(), map.display().to_string()];
                    args.extend(["--out".to_owned(), out.display().to_string()]);
                    args.extend(variant.iter().map(|a| (*a).to_owned()));
                    if !variant.is_empty() {
                        args.push("--no-report".to_owned());
                    }
                    if let Some(e) = envelope {
                        args.extend(["--envelope".to_owned(), e.display().to_string()]);
                    }
                    let args: Vec<&str> = args.iter().map(String::as_str).collect();
                    let o = evld(dir.path(), &args);
                    outputs.lock().unwrap().push((k, o));
                }
            });
        }
    });
    let mut outputs = outputs.into_inner().unwrap();
    outputs.sort_by_key(|(k, _)| *k);
    let mut poor_fits = 0;
    for ((map, _, variant), (k, o)) in runs.iter().zip(outputs) {
        let variant = *variant;
        let out = dir.path().join(format!("{k}"));
        let map_s = map.display().to_string();
        assert!(o.status.success(), "{map_s} {variant:?}: {}", common::stderr(&o));
        assert_eq!(out.join("index.html").exists(), variant.is_empty(), "{map_s} {variant:?}: the report");
        let fit: Value = serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
        for (key, value) in fit["regions"][0]["coefficients"].as_object().unwrap() {
            assert!(value.as_f64().is_some_and(f64::is_finite), "{map_s}: {key} = {value}");
        }
        // Without an envelope the filler above it is fitted; the loss R² of an
        // efficiency-weighted fit can then fall below 0 (a diagnostic, said).
        let r2 = fit["regions"][0]["r_squared"].as_f64().unwrap();
        assert!(r2.is_finite() && r2 <= 1.0, "{map_s}: R² = {r2}");
        // The standing's rule (issue 37): the efficiency error over every point, the regions
        // pooled — poor above 3 pp RMSE or 15 pp at worst — and each region's loss R² below
        // 0.9 said as a diagnostic.
        let regions = fit["regions"].as_array().unwrap();
        let number = |r: &Value, key: &str| r[key].as_f64().unwrap();
        let points: f64 = regions.iter().map(|r| number(r, "points")).sum();
        let rmse_pp = (regions
            .iter()
            .map(|r| number(r, "efficiency_rmse_pct_points").powi(2) * number(r, "points"))
            .sum::<f64>()
            / points)
            .sqrt();
        let max_pp =
            regions.iter().map(|r| number(r, "efficiency_max_abs_error_pct_points")).fold(0.0, f64::max);
        let caveats = fit["caveats"].as_array().unwrap();
        let count = |kind: &str| caveats.iter().filter(|c| c["kind"] == kind).count();
        let poor = rmse_pp > 3.0 || max_pp > 15.0;
        assert_eq!(
            count("poor_fit"),
            usize::from(poor),
            "{map_s} {variant:?}: {rmse_pp} pp, {max_pp} pp at worst"
        );
        let low = regions.iter().filter(|r| number(r, "r_squared") < 0.9).count();
        assert_eq!(count("low_loss_r_squared"), low, "{map_s} {variant:?}: R² below 0.9 in {low} regions");
        if poor {
            // The console's warning says what to try next (the advice fits the run).
            let err = common::stderr(&o);
            let line = err.lines().find(|l| l.contains("a poor fit")).unwrap_or_default();
            let advice = if variant == ["--model", "auto"] { "`--regions 2`" } else { "try `--model auto`" };
            let advice = if variant == ["--regions", "2"] {
                "try `--model auto` (every family, cross-validated)"
            } else {
                advice
            };
            assert!(line.starts_with("warning: ") && line.contains(advice), "{map_s} {variant:?}: {line:?}");
            assert_eq!(fit["standing"], "poor", "{map_s} {variant:?}");
            poor_fits += 1;
        }
    }
    assert!(poor_fits > 0, "no public map gave a poor fit: the advice was not checked");
}

/// evld reads back its own datasheets: the fitted model on a grid gives the same model.
#[test]
fn the_datasheets_read_back_as_maps_with_the_same_model() {
    let dir = tempfile::tempdir().unwrap();
    let first = calibrate(dir.path(), &[]);
    for sheet in ["efficiency_map.xlsx", "loss_map.xlsx"] {
        let path = dir.path().join("out").join(sheet);
        let again = dir.path().join(format!("again_{sheet}"));
        let (sheet_s, again_s) = (path.display().to_string(), again.display().to_string());
        let o = evld(dir.path(), &["calibrate", &sheet_s, "--out", &again_s, "--no-report"]);
        assert!(o.status.success(), "{sheet}: {}", common::stderr(&o));
        let second: Value = serde_json::from_slice(&std::fs::read(again.join("fit.json")).unwrap()).unwrap();
        for key in ["p_base_w", "k_t", "k_i"] {
            let (a, b) = (coefficient(&first["regions"][0], key), coefficient(&second["regions"][0], key));
            assert!(within(b, a, 0.01), "{sheet}, {key}: {a} fitted, {b} from the datasheet read back");
        }
    }
}

/// A semicolon, decimal-comma map with a wide header, read through --columns from the CLI.
#[test]
fn chosen_columns_and_units_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = std::fs::read_to_string(data("data/motors/s3m3_standin_map.csv")).unwrap();
    let mut text = String::from("Zeit [s];SO_N_HM [1/min];M_HMmess [Nm];Eff_Motor_PA [%];n [1/min]\n");
    for (i, line) in csv.lines().skip(1).enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        text.push_str(&format!("{i};{};{};{};{}\n", f[0], f[1], f[2], f[0]).replace('.', ","));
    }
    let map = write(d, "dyno.csv", &text);
    let out = d.join("out").display().to_string();
    let o = evld(d, &["calibrate", &map, "--out", &out, "--no-report"]);
    assert_fails_with(&o, &["no torque column", "M_HMmess [Nm]"]);
    let o = evld(
        d,
        &[
            "calibrate",
            &map,
            "--columns",
            "speed=SO_N_HM [1/min],torque=M_HMmess [Nm],efficiency=Eff_Motor_PA [%]",
            "--out",
            &out,
            "--no-report",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(common::stderr(&o).contains("decimal comma"), "{}", common::stderr(&o));
    let fit: Value = serde_json::from_slice(&std::fs::read(d.join("out").join("fit.json")).unwrap()).unwrap();
    assert!(within(coefficient(&fit["regions"][0], "p_base_w"), 300.0, 0.001));
}

/// Filler above the envelope is left out: a grid with placeholder cells above the envelope
/// gives the coefficients of the same grid with those cells blank (to 1e-9), and
/// `--keep-off-envelope` fits them (different coefficients).
#[test]
fn filler_above_the_envelope_is_left_out_of_the_fit() {
    use std::fmt::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let envelope = write(d, "envelope.csv", "speed_rpm,max_torque_nm\n0,100\n3000,100\n6000,50\n");
    let limit = |n: f64| if n <= 3000.0 { 100.0 } else { 100.0 - 50.0 * (n - 3000.0) / 3000.0 };
    let grid = |filler: bool| {
        let torques: Vec<f64> = (1..=12).map(|k| 10.0 * f64::from(k)).collect();
        let mut text = String::from("efficiency [%]");
        for t in &torques {
            let _ = write!(text, ",{t}");
        }
        text.push('\n');
        for n in (1..=12).map(|k| 500.0 * f64::from(k)) {
            let w = n * std::f64::consts::PI / 30.0;
            let _ = write!(text, "{n}");
            for &t in &torques {
                let p = t * w;
                let eta = 100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w);
                if t <= limit(n) {
                    let _ = write!(text, ",{eta:.6}");
                } else if filler {
                    text.push_str(",84");
                } else {
                    text.push(',');
                }
            }
            text.push('\n');
        }
        text
    };
    let fit_of = |name: &str, text: &str, extra: &[&str]| {
        let map = write(d, name, text);
        let out = d.join(format!("out_{name}"));
        let out_s = out.display().to_string();
        let mut args = vec!["calibrate", &map, "--envelope", &envelope, "--out", &out_s, "--no-report"];
        args.extend_from_slice(extra);
        let o = evld(d, &args);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let fit: Value = serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
        (fit, common::stderr(&o))
    };
    let (filled, stderr) = fit_of("filled.csv", &grid(true), &[]);
    let (clean, _) = fit_of("clean.csv", &grid(false), &[]);
    assert!(stderr.contains("left out 44 map points more than 2 % above the envelope"), "{stderr}");
    assert_eq!(filled["diagnostics"]["left_out"]["above_envelope"], 44);
    for key in ["p_base_w", "k_t", "k_i", "k_w"] {
        let (a, b) = (coefficient(&filled["regions"][0], key), coefficient(&clean["regions"][0], key));
        assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-9), "{key}: {a} with filler, {b} without");
    }
    let (kept, _) = fit_of("kept.csv", &grid(true), &["--keep-off-envelope"]);
    assert!(
        (coefficient(&kept["regions"][0], "p_base_w") - coefficient(&clean["regions"][0], "p_base_w")).abs()
            > 1.0
    );
}

/// `calibrate DIR` pairs `NAME_envelope.csv` with `NAME.csv` (and `NAME_grid.csv`), and two
/// `map.csv` in different folders get distinct output folders, labels and links.
#[test]
fn batches_pair_envelopes_and_keep_same_stem_maps_apart() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let maps = d.join("maps");
    for sub in ["a", "b"] {
        std::fs::create_dir_all(maps.join(sub)).unwrap();
        std::fs::copy(data("data/motors/s3m3_standin_map.csv"), maps.join(sub).join("map.csv")).unwrap();
    }
    std::fs::copy(data("data/motors/s3m3_standin_envelope.csv"), maps.join("a").join("map_envelope.csv"))
        .unwrap();
    let public = data("data/motors/public");
    std::fs::copy(public.join("advisor_mc_pm25_grid.csv"), maps.join("b").join("pm25_grid.csv")).unwrap();
    std::fs::copy(public.join("advisor_mc_pm25_envelope.csv"), maps.join("b").join("pm25_envelope.csv"))
        .unwrap();
    let out = d.join("out");
    let (a, b, out_s) = (
        maps.join("a").display().to_string(),
        maps.join("b").display().to_string(),
        out.display().to_string(),
    );
    let o = evld(d, &["calibrate", &a, &b, "--out", &out_s, "--no-report"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let fit = |folder: &str| -> Value {
        serde_json::from_slice(&std::fs::read(out.join(folder).join("fit.json")).unwrap()).unwrap()
    };
    assert!(fit("a_map")["settings"]["envelope"].as_str().unwrap().ends_with("map_envelope.csv"));
    assert!(fit("b_map")["settings"]["envelope"].as_str().unwrap().starts_with("upper hull"));
    assert!(fit("pm25_grid")["settings"]["envelope"].as_str().unwrap().ends_with("pm25_envelope.csv"));
    assert!(fit("pm25_grid")["diagnostics"]["left_out"]["above_envelope"].as_u64().unwrap() > 0);
    let html = std::fs::read_to_string(out.join("summary.html")).unwrap();
    assert!(html.contains("a_map/index.html") && html.contains("b_map/index.html"), "{html}");
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(csv.contains("(a_map)") && csv.contains("(b_map)"), "{csv}");
}

/// The report's cycle check fits the motor: a low top speed gets the thesis car a gear ratio
/// that reaches the cycle's top speed (said so); a run that cannot follow the cycle is skipped
/// with a warning, every output written, exit 0.
#[test]
fn the_cycle_check_adapts_the_gear_ratio_or_is_skipped_never_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let public = data("data/motors/public");
    let run = |map: &str, envelope: &str, out: &str| {
        let (m, e) = (public.join(map).display().to_string(), public.join(envelope).display().to_string());
        let out = dir.path().join(out);
        let o = evld(dir.path(), &["calibrate", &m, "--envelope", &e, "--out", &out.display().to_string()]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        (common::stderr(&o), std::fs::read_to_string(out.join("index.html")).unwrap())
    };
    let (stderr, html) = run("advisor_mc_pm25_grid.csv", "advisor_mc_pm25_envelope.csv", "pm25");
    assert!(
        stderr.contains("note: cycle check: gear ratio 8.67 → 4.60 so that 6000 rpm covers 131.3 km/h"),
        "{stderr}"
    );
    assert!(html.contains("gear ratio 8.67 → 4.60") && html.contains("battery energy [Wh]"), "{html}");
    // A 550 N·m motor in the 1 t car: the thesis's pedal gains would make the driver oscillate
    // (g·Kp 3.2 times the thesis's); the default driver keeps the thesis's loop, so the run
    // follows the cycle and is compared.
    let (stderr, html) = run("advisor_mc_pm100_uqm_grid.csv", "advisor_mc_pm100_uqm_envelope.csv", "pm100");
    assert!(!stderr.contains("skipped"), "{stderr}");
    assert!(html.contains("battery energy [Wh]") && !html.contains("(skipped)"), "{html}");
}

/// fit.json states the model completely: evaluating its `basis_terms` (exponents, signed
/// torque, poly3's T_max and ω_max scales) with each region's coefficients outside evld
/// reproduces the fitted losses of loss_map.csv, for poly3 with one and two regions.
#[test]
fn a_normalised_model_in_fit_json_evaluates_outside_evld() {
    let dir = tempfile::tempdir().unwrap();
    let points: Vec<(f64, f64)> = std::fs::read_to_string(data("data/motors/s3m3_standin_map.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[0] * std::f64::consts::PI / 30.0, f[1])
        })
        .collect();
    for regions in ["1", "2"] {
        let out = dir.path().join(format!("poly3_{regions}"));
        let map = data("data/motors/s3m3_standin_map.csv").display().to_string();
        let envelope = data("data/motors/s3m3_standin_envelope.csv").display().to_string();
        let o = evld(
            dir.path(),
            &[
                "calibrate",
                &map,
                "--envelope",
                &envelope,
                "--model",
                "poly3",
                "--regions",
                regions,
                "--out",
                &out.display().to_string(),
                "--no-report",
            ],
        );
        assert!(o.status.success(), "{}", common::stderr(&o));
        let fit: Value = serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
        let terms = fit["basis_terms"].as_array().unwrap();
        assert!(terms.iter().any(|t| t["torque_scale_nm"].as_f64().unwrap() > 1.0), "{terms:?}");
        let csv = std::fs::read_to_string(out.join("loss_map.csv")).unwrap();
        let rows: Vec<Vec<String>> =
            csv.lines().skip(1).map(|l| l.split(',').map(str::to_owned).collect()).collect();
        assert_eq!(rows.len(), points.len());
        for ((w, t), row) in points.iter().zip(&rows) {
            let region = fit["regions"].as_array().unwrap().iter().find(|r| r["region"] == row[3]).unwrap();
            let loss: f64 = terms
                .iter()
                .map(|term| {
                    let name = term["name"].as_str().unwrap();
                    let c = region["coefficients"][name].as_f64().unwrap();
                    let signed = term["signed_torque"].as_bool().unwrap();
                    let torque =
                        if signed { *t } else { t.abs() } / term["torque_scale_nm"].as_f64().unwrap();
                    let speed = w / term["speed_scale_radps"].as_f64().unwrap();
                    c * torque.powf(term["torque_exponent"].as_f64().unwrap())
                        * speed.powf(term["speed_exponent"].as_f64().unwrap())
                })
                .sum();
            let fitted: f64 = row[5].parse().unwrap();
            assert!(
                (loss - fitted).abs() <= 1e-4 + 1e-9 * fitted.abs(),
                "{regions} regions at ({w}, {t}): {loss} vs {fitted}"
            );
        }
    }
}

/// `--model auto` honours `--regions`, refuses `--folds 1`, warns where a setting is ignored,
/// and stores the folds and each candidate's sign class.
#[test]
fn auto_honours_regions_and_says_what_it_ignores() {
    let dir = tempfile::tempdir().unwrap();
    let fit = calibrate(dir.path(), &["--model", "auto", "--regions", "2", "--folds", "3"]);
    let table = fit["model_selection"].as_array().unwrap();
    assert!(table.iter().all(|c| c["regions"] == 2), "{table:?}");
    assert!(
        table.iter().any(|c| c["physically_signed"] == false)
            && table.iter().any(|c| c["physically_signed"] == true)
    );
    assert_eq!(fit["selection_folds"], 3);
    let out = dir.path().join("x").display().to_string();
    let map = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let o = evld(
        dir.path(),
        &["calibrate", &map, "--model", "auto", "--folds", "1", "--out", &out, "--no-report"],
    );
    assert_fails_with(&o, &["--folds 1: a cross-validation needs at least 2 folds"]);
    let o = evld(
        dir.path(),
        &["calibrate", &map, "--folds", "4", "--no-continuity", "--out", &out, "--no-report"],
    );
    assert!(o.status.success());
    let err = common::stderr(&o);
    assert!(
        err.contains("--folds has effect only with --model auto")
            && err.contains("have effect only with two regions"),
        "{err}"
    );
}

/// The datasheets span the map's full speed and torque range (a 500–12 997 rpm map from
/// 500 rpm to 12 997 rpm), with --grid-step-rpm and --grid-step-nm.
#[test]
fn the_datasheets_cover_the_map() {
    use std::fmt::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = String::from("speed_rpm,torque_nm,efficiency_pct\n");
    let speeds: Vec<f64> =
        (1..=25).map(|k| 500.0 * f64::from(k)).filter(|&n| n < 12_900.0).chain([12_997.0]).collect();
    for &n in &speeds {
        let w = n * std::f64::consts::PI / 30.0;
        for k in 1..=8 {
            let t = 60.0_f64.min(20_000.0 / w) * f64::from(k) / 8.0;
            let p = t * w;
            let _ = writeln!(text, "{n},{t},{}", 100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w));
        }
    }
    let map = write(d, "wide.csv", &text);
    let check = |extra: &[&str], rows: Option<usize>| {
        let out = d.join("out");
        let out_s = out.display().to_string();
        let mut args = vec!["calibrate", &map, "--out", &out_s, "--no-report"];
        args.extend_from_slice(extra);
        let o = evld(d, &args);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let sheet = evld_io::read_motor_map(&out.join("efficiency_map.xlsx")).unwrap();
        let rpm: Vec<f64> =
            sheet.map.points().iter().map(|p| p.shaft_speed_radps * 30.0 / std::f64::consts::PI).collect();
        let (lo, hi) = rpm.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), &n| (a.min(n), b.max(n)));
        assert!((lo - 500.0).abs() < 1e-6 && (hi - 12_997.0).abs() < 1e-6, "{lo}..{hi}");
        if let Some(rows) = rows {
            let mut distinct = rpm.clone();
            distinct.sort_by(f64::total_cmp);
            distinct.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
            assert_eq!(distinct.len(), rows, "{distinct:?}");
        }
    };
    check(&[], None);
    // 500, 2500, …, 12 500 and the top speed 12 997.
    check(&["--grid-step-rpm", "2500", "--grid-step-nm", "10"], Some(7));
    let out = d.join("bad").display().to_string();
    let o = evld(d, &["calibrate", &map, "--grid-step-rpm", "0", "--out", &out, "--no-report"]);
    assert_fails_with(&o, &["--grid-step-rpm 0: must be a finite step above 0"]);
}

/// A free-signed model (auto picks poly3 on the pm25 map) is reported with its caveats: the
/// best physically signed candidate and the coefficients whose 95 % interval contains 0; a
/// physically signed model gets none.
#[test]
fn free_signed_models_carry_their_caveats() {
    let dir = tempfile::tempdir().unwrap();
    let map = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    let envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv").display().to_string();
    let warnings = |extra: &[&str]| -> Vec<String> {
        let out = dir.path().join(extra.join("_"));
        let out_s = out.display().to_string();
        let mut args = vec!["calibrate", &map, "--envelope", &envelope, "--out", &out_s, "--no-report"];
        args.extend_from_slice(extra);
        let o = evld(dir.path(), &args);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let fit: Value = serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
        let warnings = fit["diagnostics"]["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap());
        let caveats = fit["caveats"].as_array().unwrap().iter().map(|c| c["text"].as_str().unwrap());
        warnings.chain(caveats).map(str::to_owned).collect()
    };
    let auto = warnings(&["--model", "auto"]);
    assert!(
        auto.iter()
            .any(|w| w.starts_with("auto chose poly3")
                && w.contains("the best physically signed candidate is")),
        "{auto:?}"
    );
    assert!(auto.iter().any(|w| w.contains("its 95 % interval contains 0")), "{auto:?}");
    let thesis = warnings(&["--model", "thesis"]);
    // Every fit states its uncertain coefficients; only a free-signed one the signs.
    assert!(!thesis.iter().any(|w| w.contains("free signs")), "{thesis:?}");
}

/// An envelope whose speeds (or torques) are off the map's by a unit's factor gets a warning
/// naming the likely mix-up, before its filler count.
#[test]
fn a_unit_mix_between_map_and_envelope_is_named() {
    use std::fmt::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let envelope = std::fs::read_to_string(data("data/motors/s3m3_standin_envelope.csv")).unwrap();
    let mut lines = envelope.lines();
    let header = lines.next().unwrap().to_owned();
    let rows: Vec<(f64, f64)> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut cells = l.split(',').map(|c| c.trim().parse::<f64>().unwrap());
            (cells.next().unwrap(), cells.next().unwrap())
        })
        .collect();
    let scaled = |speed: f64, torque: f64| {
        let mut text = format!("{header}\n");
        for (n, t) in &rows {
            writeln!(text, "{},{}", n * speed, t * torque).unwrap();
        }
        text
    };
    let map = data("data/motors/s3m3_standin_map.csv").display().to_string();
    let radps = write(d, "env_radps.csv", &scaled(std::f64::consts::PI / 30.0, 1.0));
    let o = evld(d, &["calibrate", &map, "--envelope", &radps, "--no-report", "--out", "o1"]);
    let err = common::stderr(&o);
    assert!(
        err.contains("env_radps.csv's top speed")
            && err.contains("1/9.55")
            && err.contains("rad/s under an rpm header"),
        "{err}"
    );
    let lbf_ft = write(d, "env_lbfft.csv", &scaled(1.0, 1.0 / 1.355_817_948_331_400_4));
    let o = evld(d, &["calibrate", &map, "--envelope", &lbf_ft, "--no-report", "--out", "o2"]);
    let err = common::stderr(&o);
    assert!(
        err.contains("stand about 1.356 × above its envelope")
            && err.contains("env_lbfft.csv")
            && err.contains("lbf·ft under an N·m header"),
        "{err}"
    );
    // The bundled pair and every public map with its envelope (ADVISOR's grids fill the cells
    // above the envelope, by a factor that grows with speed) have no such mix-up.
    let mut pairs = vec![(map.clone(), data("data/motors/s3m3_standin_envelope.csv").display().to_string())];
    for name in ["ac25", "ac59", "pm100_uqm", "pm25", "pm32", "prius_jpn"] {
        pairs.push((
            data(&format!("data/motors/public/advisor_mc_{name}_grid.csv")).display().to_string(),
            data(&format!("data/motors/public/advisor_mc_{name}_envelope.csv")).display().to_string(),
        ));
    }
    for (k, (map, envelope)) in pairs.iter().enumerate() {
        let out = format!("o3_{k}");
        let o = evld(d, &["calibrate", map, "--envelope", envelope, "--no-report", "--out", &out]);
        assert!(!common::stderr(&o).contains("under an"), "{map}: {}", common::stderr(&o));
    }
}

/// A missing map is said once: the operating system's reason is in the located message, and
/// the chain does not repeat it as a cause of its own.
#[test]
fn a_missing_map_is_said_once() {
    let dir = tempfile::tempdir().unwrap();
    let o = evld(dir.path(), &["calibrate", "missing.csv", "--no-report"]);
    assert!(!o.status.success());
    let text = common::stderr(&o);
    assert!(text.contains("missing.csv: cannot read the file: No such file"), "{text}");
    assert_eq!(text.matches("No such file").count(), 1, "{text}");
}
