//! `evld export`: every format, for the stand-in (two regions) and a real public map (poly3),
//! read back outside evld's code path and compared with fit.json's model at every map point
//! (1e-9 relative): the MATLAB and Python sources by parsing their numbers and evaluating
//! them here (and by python3 and GNU Octave themselves where they are installed), the lookup
//! table by reading it back at its breakpoints, the MAT-file by loading it in scipy and GNU
//! Octave and comparing each table with the MATLAB and lookup-table exports'.

mod common;

use calamine::Reader as _;
use common::{data, evld};
use evld_fit::FittedLosses;
use std::path::{Path, PathBuf};

/// (shaft speed [rad/s], torque [N·m]) of loss_map.csv's rows.
fn map_points(out: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(out.join("loss_map.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').take(2).map(|x| x.parse().unwrap()).collect();
            (f[0] * std::f64::consts::PI / 30.0, f[1])
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1e-6)
}

/// The numbers inside `[` … `]` after `start`, row by row (rows end at `;` or `]`/newline).
fn rows_after(text: &str, start: &str, end: &str) -> Vec<Vec<f64>> {
    let from = text.find(start).unwrap_or_else(|| panic!("no {start:?}")) + start.len();
    let body = &text[from..from + text[from..].find(end).unwrap()];
    body.lines()
        .map(|l| {
            l.split(|c: char| {
                c == ' ' || c == ',' || c == '[' || c == ']' || c == ';' || c == '(' || c == ')'
            })
            .filter_map(|x| match x.trim() {
                "True" => Some(1.0),
                "False" => Some(0.0),
                x => x.parse::<f64>().ok(),
            })
            .collect::<Vec<f64>>()
        })
        .filter(|r| !r.is_empty())
        .collect()
}

/// The loss the exported tables state, evaluated as the generated code does.
fn evaluate(terms: &[Vec<f64>], coefficients: &[Vec<f64>], base: Option<f64>, t: f64, w: f64) -> f64 {
    let region = usize::from(base.is_some_and(|b| w > b) && coefficients.len() > 1);
    terms
        .iter()
        .zip(&coefficients[region])
        .map(|(term, c)| {
            let torque = if term[4] > 0.5 { t } else { t.abs() };
            c * (torque / term[2]).powf(term[0]) * (w / term[3]).powf(term[1])
        })
        .sum()
}

fn calibrate(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut all = vec!["calibrate"];
    all.extend(args);
    let out_s = out.display().to_string();
    all.extend(["--no-report", "--out", &out_s]);
    let o = evld(dir, &all);
    assert!(o.status.success(), "{}", common::stderr(&o));
    out
}

/// The stand-in fitted with two regions and PM25 with poly3, without reports.
fn two_fits(dir: &Path) -> [PathBuf; 2] {
    let standin = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let pm25 = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    let pm25_envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv").display().to_string();
    [
        calibrate(dir, "standin", &[&standin, "--regions", "2"]),
        calibrate(dir, "pm25", &[&pm25, "--envelope", &pm25_envelope, "--model", "poly3"]),
    ]
}

#[test]
fn every_export_reproduces_the_fitted_losses() {
    let dir = tempfile::tempdir().unwrap();
    let fits = two_fits(dir.path());
    let runs = |program: &str| {
        std::process::Command::new(program).arg("--version").output().is_ok_and(|o| o.status.success())
    };
    let (python, octave) = (runs("python3"), runs("octave"));
    for out in &fits {
        let fit_json = out.join("fit.json");
        let fitted: FittedLosses = evld::fit_file::read_fit_json(&fit_json).unwrap();
        let points = map_points(out);
        assert!(points.len() > 50, "{}", points.len());
        let fit_s = fit_json.display().to_string();
        for format in ["matlab", "python", "lut-csv", "lut-xlsx", "fastsim", "json"] {
            let o = evld(dir.path(), &["export", &fit_s, "--to", format]);
            assert!(o.status.success(), "{format}: {}", common::stderr(&o));
        }
        // MATLAB and Python: the numbers they state, evaluated here.
        let m = std::fs::read_to_string(out.join("motor_loss.m")).unwrap();
        assert!(m.starts_with("function [loss_w, efficiency] = motor_loss(T_nm, w_radps)"));
        assert!(m.contains("SHA-256 ") && m.contains("Exported by evld "));
        // PM25's map is motoring only: the header says what was fitted, not only what was asked.
        if out.ends_with("pm25") {
            assert!(m.contains("Fit setting quadrants = both (fitted: motoring)"), "{m}");
        }
        let p = std::fs::read_to_string(out.join("motor_loss.py")).unwrap();
        for (text, terms_at, coefficients_at, base_at, end) in [
            (&m, "terms = [", "coefficients = [", "base_speed_radps = ", "];"),
            (&p, "TERMS = [", "COEFFICIENTS = [", "BASE_SPEED_RADPS = ", "\n]"),
        ] {
            let terms = rows_after(text, terms_at, end);
            let coefficients = rows_after(text, coefficients_at, end);
            let base_line = &text[text.find(base_at).unwrap() + base_at.len()..];
            let base = base_line
                .split([';', '\n'])
                .next()
                .unwrap()
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|b| b.is_finite());
            assert_eq!(base, fitted.base_speed_radps());
            assert_eq!(terms.len(), fitted.basis().terms.len());
            for &(w, t) in &points {
                let (a, b) = (evaluate(&terms, &coefficients, base, t, w), fitted.loss_w(t, w));
                assert!(close(a, b), "{terms_at} at {w}, {t}: {a} against {b}");
            }
        }
        if python {
            let script = format!(
                "import sys; sys.path.insert(0, {:?}); import motor_loss as m\nfor w, t in {:?}: print(repr(m.motor_loss(t, w)[0]))",
                out.display().to_string(),
                points
            );
            let o = std::process::Command::new("python3").args(["-c", &script]).output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let values: Vec<f64> =
                String::from_utf8_lossy(&o.stdout).lines().map(|l| l.parse().unwrap()).collect();
            assert_eq!(values.len(), points.len());
            for (&(w, t), v) in points.iter().zip(values) {
                assert!(close(v, fitted.loss_w(t, w)), "python at {w}, {t}: {v}");
            }
        }
        if octave {
            // GNU Octave runs the MATLAB file itself, on every map point at once.
            let (ws, ts): (Vec<String>, Vec<String>) =
                points.iter().map(|(w, t)| (format!("{w:?}"), format!("{t:?}"))).unzip();
            let script = format!(
                "cd('{}'); l = motor_loss([{}], [{}]); printf('%.17g\\n', l);",
                out.display(),
                ts.join(" "),
                ws.join(" ")
            );
            let o = std::process::Command::new("octave")
                .args(["--no-gui", "--quiet", "--eval", &script])
                .output()
                .unwrap();
            let values: Vec<f64> =
                String::from_utf8_lossy(&o.stdout).lines().filter_map(|l| l.trim().parse().ok()).collect();
            assert_eq!(values.len(), points.len(), "{}", String::from_utf8_lossy(&o.stderr));
            for (&(w, t), v) in points.iter().zip(values) {
                assert!(close(v, fitted.loss_w(t, w)), "octave at {w}, {t}: {v}");
            }
        }
        // The lookup table, read back at its breakpoints.
        let loss_csv = std::fs::read_to_string(out.join("lut/loss_w.csv")).unwrap();
        let mut lines = loss_csv.lines().filter(|l| !l.starts_with('#'));
        let speeds: Vec<f64> = lines.next().unwrap().split(',').skip(1).map(|x| x.parse().unwrap()).collect();
        let mut rows = 0;
        let envelope_model =
            evld::fit_file::read_fit_file(&fit_json).unwrap().model.motor_envelope().unwrap();
        for line in lines {
            let cells: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            for (w, v) in speeds.iter().zip(&cells[1..]) {
                // Beyond the envelope, the value at the envelope's torque at that speed.
                let limit = envelope_model.torque_at(*w, evld_sim::Interpolation::Linear);
                let t = cells[0].clamp(-limit, limit);
                assert!(close(*v, fitted.loss_w(t, *w)), "LUT at {w}, {}", cells[0]);
            }
            rows += 1;
        }
        assert!(rows > 10 && speeds.len() > 10, "{rows} × {}", speeds.len());
        let envelope = std::fs::read_to_string(out.join("lut/envelope.csv")).unwrap();
        assert!(envelope.contains("speed_radps,speed_rpm,max_torque_nm"));
        let mut book: calamine::Xlsx<_> = calamine::open_workbook(out.join("motor_loss_lut.xlsx")).unwrap();
        let sheet = book.worksheet_range("loss_w").unwrap();
        let (height, width) = sheet.get_size();
        assert_eq!((height - 1, width - 1), (rows, speeds.len()));
        for r in 1..height {
            let t = sheet.get((r, 0)).and_then(calamine::DataType::as_f64).unwrap();
            for c in 1..width {
                let w = sheet.get((0, c)).and_then(calamine::DataType::as_f64).unwrap();
                let v = sheet.get((r, c)).and_then(calamine::DataType::as_f64).unwrap();
                let limit = envelope_model.torque_at(w, evld_sim::Interpolation::Linear);
                assert!(close(v, fitted.loss_w(t.clamp(-limit, limit), w)), "xlsx at {w}, {t}");
            }
        }
        assert!(book.worksheet_range("envelope").is_ok() && book.worksheet_range("about").is_ok());
        // FASTSim: eleven efficiencies at its power fractions, each a fraction.
        let yaml = std::fs::read_to_string(out.join("fastsim_mc.yaml")).unwrap();
        let eff = rows_after(&yaml, "mc_eff_map:", "\n");
        assert_eq!(eff[0].len(), 11, "{yaml}");
        assert!(eff[0].iter().all(|e| *e > 0.0 && *e < 1.0), "{yaml}");
        assert!(
            yaml.contains("mc_pwr_out_perc: [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]")
        );
        // json: fit.json's model object.
        let model: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("model.json")).unwrap()).unwrap();
        let fit: serde_json::Value = serde_json::from_slice(&std::fs::read(&fit_json).unwrap()).unwrap();
        assert_eq!(model, fit["model"]);
    }
    // Exports of the same fit are byte-identical.
    let first = std::fs::read(fits[0].join("motor_loss_lut.xlsx")).unwrap();
    let o =
        evld(dir.path(), &["export", &fits[0].join("fit.json").display().to_string(), "--to", "lut-xlsx"]);
    assert!(o.status.success());
    assert!(first == std::fs::read(fits[0].join("motor_loss_lut.xlsx")).unwrap());
}

/// A fit.json without its model, a MATLAB file not named after its function and a bad grid
/// step are refused, naming the file or option.
#[test]
fn bad_exports_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let old = common::write(dir.path(), "old.json", "{\"basis_terms\": [], \"regions\": []}");
    let o = evld(dir.path(), &["export", &old, "--to", "matlab"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("old.json: no `model`: written before schema version 1"),
        "{}",
        common::stderr(&o)
    );
    let out = calibrate(dir.path(), "fit", &[]);
    let fit = out.join("fit.json").display().to_string();
    let o = evld(
        dir.path(),
        &["export", &fit, "--to", "matlab", "--out", &dir.path().join("loss.m").display().to_string()],
    );
    assert!(
        common::stderr(&o).contains("must be named after its function: motor_loss.m"),
        "{}",
        common::stderr(&o)
    );
    let o = evld(dir.path(), &["export", &fit, "--to", "lut-csv", "--grid-step-nm", "0"]);
    assert!(
        common::stderr(&o).contains("--grid-step-nm 0: must be a finite number above 0"),
        "{}",
        common::stderr(&o)
    );
    assert!(!out.join("lut").exists());
    // A grid wider than an xlsx sheet is refused, not wrapped onto its first columns.
    let o = evld(
        dir.path(),
        &["export", &fit, "--to", "lut-xlsx", "--grid-step-rpm", "0.5", "--grid-step-nm", "100"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("columns, more than an xlsx sheet holds (16384)"),
        "{}",
        common::stderr(&o)
    );
    assert!(!out.join("motor_loss_lut.xlsx").exists());
}

#[test]
fn a_fastsim3_vehicle_is_the_base_file_with_the_fitted_machine() {
    let dir = tempfile::tempdir().unwrap();
    let out = calibrate(dir.path(), "fit", &[]);
    let fit = out.join("fit.json").display().to_string();
    let o = evld(dir.path(), &["export", &fit, "--to", "fastsim3", "--weighting", "envelope"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let written = std::fs::read_to_string(out.join("fastsim3_vehicle.yaml")).unwrap();
    let zoe = std::fs::read_to_string(data("data/fastsim/2022_Renault_Zoe_ZE50_R135.yaml")).unwrap();
    // Every line of the base outside the machine's three keys is kept, in order.
    let body: Vec<&str> = written.lines().filter(|l| !l.starts_with('#')).collect();
    let (start, end) = (
        body.iter().position(|l| l.trim() == "em:").unwrap(),
        body.iter().position(|l| l.trim() == "transmission:").unwrap(),
    );
    let zoe_lines: Vec<&str> = zoe.lines().collect();
    let (zoe_start, zoe_end) = (
        zoe_lines.iter().position(|l| l.trim() == "em:").unwrap(),
        zoe_lines.iter().position(|l| l.trim() == "transmission:").unwrap(),
    );
    assert_eq!(body[..start], zoe_lines[..zoe_start]);
    assert_eq!(body[end..], zoe_lines[zoe_end..]);
    // The peak power is the envelope's largest T·ω (the stand-in's, data/motors/s3m3_standin_envelope.csv).
    let peak = body[start..end].iter().find_map(|l| l.strip_prefix("      pwr_out_max_watts: ")).unwrap();
    let envelope = std::fs::read_to_string(data("data/motors/s3m3_standin_envelope.csv")).unwrap();
    let peak_w = envelope
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            v[0] * std::f64::consts::PI / 30.0 * v[1]
        })
        .fold(0.0, f64::max);
    assert!((peak.parse::<f64>().unwrap() - peak_w).abs() <= 1e-9 * peak_w, "{peak} against {peak_w}");
    // A user's base vehicle; one that is not battery-electric is refused by name.
    let conv = common::write(dir.path(), "conv.yaml", &zoe.replace("  BEV:", "  Conv:"));
    let o = evld(
        dir.path(),
        &[
            "export",
            &fit,
            "--to",
            "fastsim3",
            "--weighting",
            "envelope",
            "--base-vehicle",
            &conv,
            "--out",
            "x.yaml",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("conv.yaml: its powertrain is Conv, not BEV"),
        "{}",
        common::stderr(&o)
    );
    assert!(!dir.path().join("x.yaml").exists());
    let fastsim2 = evld(dir.path(), &["export", &fit, "--to", "fastsim", "--weighting", "envelope"]);
    assert!(fastsim2.status.success());
    let first = std::fs::read_to_string(out.join("fastsim_mc.yaml")).unwrap();
    assert!(first.starts_with("# FASTSim 2 (fastsim-core RustVehicle)"), "{first}");
}

/// A MAT-file's variables as a loader printed them: `matrix NAME ROWS COLS v…` (column-major),
/// `cell NAME a,b,…`, `text NAME`.
fn loaded_variables(printed: &str) -> std::collections::BTreeMap<String, (Vec<usize>, Vec<f64>, String)> {
    printed
        .lines()
        .filter_map(|line| {
            let mut words = line.split_whitespace();
            let (kind, name) = (words.next()?, words.next()?.to_owned());
            Some(match kind {
                "matrix" => {
                    let rest: Vec<&str> = words.collect();
                    let dims = rest[..2].iter().map(|d| d.parse().unwrap()).collect();
                    let values = rest[2..].iter().map(|v| v.parse::<f64>().unwrap()).collect();
                    (name, (dims, values, String::new()))
                }
                "cell" => (name, (Vec::new(), Vec::new(), words.collect::<Vec<_>>().join(" "))),
                _ => (name, (Vec::new(), Vec::new(), "text".to_owned())),
            })
        })
        .collect()
}

/// The rows of a lookup-table CSV (comments dropped), every field a number (`torque\speed`
/// header cell as NaN).
fn csv_numbers(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
        .collect()
}

#[test]
#[cfg_attr(not(evld_python), ignore = "reads the MAT-file back with scipy: set EVLD_PYTHON")]
fn the_mat_file_holds_the_matlab_and_lookup_table_exports_tables() {
    let python = std::env::var("EVLD_PYTHON").expect("EVLD_PYTHON names the Python (build.rs)");
    let scipy = std::process::Command::new(&python)
        .args(["-c", "import scipy.io"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(scipy, "EVLD_PYTHON={python} cannot import scipy.io");
    // GNU Octave reads it too where it is installed.
    let octave =
        std::process::Command::new("octave").arg("--version").output().is_ok_and(|o| o.status.success());
    let dir = tempfile::tempdir().unwrap();
    let fits = two_fits(dir.path());
    let by_scipy = "import sys, scipy.io\nm = scipy.io.loadmat(sys.argv[1])\nfor k in sorted(k for k in m if not k.startswith('__')):\n    v = m[k]\n    if v.dtype.kind == 'U':\n        print('text', k)\n    elif v.dtype == object:\n        print('cell', k, ','.join(str(x[0]) for x in v.ravel()))\n    else:\n        print('matrix', k, v.shape[0], v.shape[1], ' '.join(repr(float(x)) for x in v.ravel(order='F')))\n";
    let by_octave = "for n = who'; v = eval(n{1}); if iscell(v) printf('cell %s %s\\n', n{1}, strjoin(v, ',')); elseif ischar(v) printf('text %s\\n', n{1}); else printf('matrix %s %d %d', n{1}, rows(v), columns(v)); printf(' %.17g', v(:)); printf('\\n'); end; end";
    for out in &fits {
        let fit_s = out.join("fit.json").display().to_string();
        for format in ["mat", "matlab", "lut-csv"] {
            let o = evld(dir.path(), &["export", &fit_s, "--to", format]);
            assert!(o.status.success(), "{format}: {}", common::stderr(&o));
        }
        let mat = out.join("motor_loss.mat").display().to_string();
        let m = std::fs::read_to_string(out.join("motor_loss.m")).unwrap();
        let terms = rows_after(&m, "terms = [", "];");
        let coefficients = rows_after(&m, "coefficients = [", "];");
        let base: f64 =
            m.split("base_speed_radps = ").nth(1).unwrap().split(';').next().unwrap().parse().unwrap();
        let loss = csv_numbers(&out.join("lut/loss_w.csv"));
        let efficiency = csv_numbers(&out.join("lut/efficiency.csv"));
        let envelope = csv_numbers(&out.join("lut/envelope.csv"));
        let inner = |table: &[Vec<f64>]| table[1..].iter().map(|r| r[1..].to_vec()).collect::<Vec<_>>();
        let column = |table: &[Vec<f64>], j: usize| table[1..].iter().map(|r| vec![r[j]]).collect::<Vec<_>>();
        let expected: Vec<(&str, Vec<Vec<f64>>)> = vec![
            ("terms", terms),
            ("coefficients", coefficients),
            ("base_speed_radps", vec![vec![base]]),
            ("lut_speed_radps", vec![loss[0][1..].to_vec()]),
            ("lut_torque_nm", column(&loss, 0)),
            ("lut_loss_w", inner(&loss)),
            ("lut_efficiency", inner(&efficiency)),
            ("envelope_speed_radps", column(&envelope, 0)),
            ("envelope_torque_nm", column(&envelope, 2)),
        ];
        let octave_script = format!("load('{mat}'); {by_octave}");
        let loaders = [
            (scipy, python.as_str(), vec!["-c", by_scipy, &mat]),
            (octave, "octave", vec!["--no-gui", "--quiet", "--eval", &octave_script]),
        ];
        for (_, program, args) in loaders.iter().filter(|l| l.0) {
            let o = std::process::Command::new(program).args(args).output().unwrap();
            assert!(o.status.success(), "{program}: {}", String::from_utf8_lossy(&o.stderr));
            let loaded = loaded_variables(&String::from_utf8_lossy(&o.stdout));
            for (name, rows) in &expected {
                let (dims, values, _) = &loaded[*name];
                assert_eq!(dims, &[rows.len(), rows[0].len()], "{program}: {name}'s size");
                let column_major = (0..rows[0].len()).flat_map(|j| rows.iter().map(move |r| r[j]));
                for (a, b) in values.iter().zip(column_major) {
                    let same = (a.is_nan() && b.is_nan())
                        || a.to_bits() == b.to_bits()
                        || (a - b).abs() <= 1e-12 * b.abs();
                    assert!(same, "{program}: {name}: {a} against {b}");
                }
            }
            let names = fits_term_names(&out.join("fit.json"));
            assert_eq!(loaded["term_names"].2, names, "{program}");
            assert_eq!(loaded["about"].2, "text", "{program}");
            assert!(!loaded["region_names"].2.is_empty(), "{program}");
        }
    }
}

/// The fit's term names, comma-separated, in fit.json's order.
fn fits_term_names(fit_json: &Path) -> String {
    let fit = evld::fit_file::read_fit_file(fit_json).unwrap();
    fit.model.terms.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(",")
}
