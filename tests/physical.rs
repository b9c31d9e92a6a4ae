//! Every number physical (issue 23): on every public map, with and without its envelope, every
//! family with one and two regions and `--model auto` gives a model whose loss is ≥ 0 on a
//! 200 × 100 grid under its envelope in both quadrants, and simulating with it (the motor's
//! map and envelope, the thesis car geared for it, WLTC 3b) never reports a motor efficiency
//! of 100 % or more; every exported table holds loss ≥ 0 and 0 < η ≤ 1; the map's own losses are never
//! 0 W off its points and the time there is reported; a fit of one quadrant is mirrored into
//! the other only with a note, or refused.

mod common;

use evld_sim::Interpolation;
use std::path::{Path, PathBuf};
use std::process::Output;

/// Every public map: (map file, its envelope if the folder has one).
fn public_maps() -> Vec<(PathBuf, Option<PathBuf>)> {
    let dir = common::data("data/motors/public");
    let mut maps = Vec::new();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| {
            let ext = Path::new(n).extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
            matches!(ext.as_deref(), Some("csv" | "xlsx")) && !n.contains("envelope")
        })
        .collect();
    names.sort();
    for name in names {
        let stem = name.rsplit_once('.').unwrap().0;
        let motor = stem.trim_end_matches("_grid").trim_end_matches("_long");
        let envelope = dir.join(format!("{motor}_envelope.csv"));
        maps.push((dir.join(&name), envelope.exists().then_some(envelope)));
    }
    assert!(maps.len() >= 9, "{maps:?}");
    maps
}

fn run(args: &[String]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_evld"))
        .args(args)
        .current_dir(common::root())
        .output()
        .unwrap()
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| (*s).to_owned()).collect()
}

/// Lowest loss of `fit_json`'s model on a `speeds` × `torques` grid under its envelope,
/// both quadrants: (loss [W], torque [N·m], speed [rad/s]).
fn lowest_loss(fit_json: &Path, speeds: usize, torques: usize) -> (f64, f64, f64) {
    let file = evld::fit_file::read_fit_file(fit_json).unwrap();
    let losses = file.model.losses("test").unwrap();
    let envelope = file.model.motor_envelope().unwrap();
    let (top, peak) = (envelope.max_speed_radps(), envelope.peak_torque_nm());
    let mut lowest = (f64::INFINITY, 0.0, 0.0);
    for i in 0..speeds {
        let w = top * i as f64 / (speeds - 1) as f64;
        let limit = envelope.torque_at(w, Interpolation::Linear);
        for j in 0..torques {
            let t = (peak * j as f64 / (torques - 1) as f64).min(limit);
            for torque in [t, -t] {
                let l = losses.loss_w(torque, w);
                if l < lowest.0 {
                    lowest = (l, torque, w);
                }
            }
        }
    }
    lowest
}

/// The cases of one map: every family with 1 and 2 regions, and auto.
fn model_cases() -> Vec<Vec<&'static str>> {
    let mut cases = Vec::new();
    for model in ["thesis", "auckland", "thesis+fw", "polito", "poly3"] {
        for regions in ["1", "2"] {
            cases.push(vec!["--model", model, "--regions", regions]);
        }
    }
    cases.push(vec!["--model", "auto"]);
    cases
}

#[test]
fn every_public_fit_is_physical_under_its_envelope_in_both_quadrants() {
    let temp = tempfile::tempdir().unwrap();
    let mut jobs = Vec::new();
    for (k, (map, envelope)) in public_maps().into_iter().enumerate() {
        let envelopes: Vec<Option<PathBuf>> = match envelope {
            Some(e) => vec![Some(e), None],
            None => vec![None],
        };
        for (e, envelope) in envelopes.into_iter().enumerate() {
            for (c, case) in model_cases().into_iter().enumerate() {
                let out = temp.path().join(format!("{k}-{e}-{c}"));
                let mut a = vec!["calibrate".to_owned(), map.display().to_string()];
                if let Some(env) = &envelope {
                    a.extend(["--envelope".to_owned(), env.display().to_string()]);
                }
                a.extend(case.iter().map(|s| (*s).to_owned()));
                a.extend(args(&["--no-report", "--out", &out.display().to_string()]));
                jobs.push((a, out, map.clone(), envelope.clone()));
            }
        }
    }
    let failures = std::sync::Mutex::new(Vec::new());
    let fitted = std::sync::atomic::AtomicUsize::new(0);
    let (failures_ref, fitted_ref) = (&failures, &fitted);
    // Both cores take the next job as they finish one (the auto fits take longest).
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (next_ref, jobs_ref) = (&next, &jobs);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(move || {
                while let Some((a, out, map, envelope)) =
                    jobs_ref.get(next_ref.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
                {
                    let o = run(a);
                    let err = common::stderr(&o);
                    assert!(!err.contains("panicked"), "{}: {err}", a.join(" "));
                    if !o.status.success() {
                        // A family the points cannot identify is refused, clearly.
                        assert!(
                            err.contains("unidentifiable") || err.contains("usable points"),
                            "{}: {err}",
                            a.join(" ")
                        );
                        continue;
                    }
                    fitted_ref.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let (loss, t, w) = lowest_loss(&out.join("fit.json"), 200, 100);
                    if loss < 0.0 {
                        failures_ref
                            .lock()
                            .unwrap()
                            .push(format!("{}: {loss} W at {t} N·m, {w} rad/s", a.join(" ")));
                    }
                    // Simulated with the motor, the model never reaches 100 %.
                    let fit = out.join("fit.json");
                    let car = geared_car(&fit, out);
                    let sim = out.join("sim");
                    let mut s = args(&["simulate", "--motor", &map.display().to_string()]);
                    if let Some(env) = envelope {
                        s.extend(["--envelope".to_owned(), env.display().to_string()]);
                    }
                    s.extend(args(&[
                        "--losses",
                        &fit.display().to_string(),
                        "--vehicle",
                        &car.display().to_string(),
                        "--no-report",
                        "--out",
                        &sim.display().to_string(),
                    ]));
                    let o = run(&s);
                    if !o.status.success() {
                        failures_ref.lock().unwrap().push(format!("{}: {}", s.join(" "), common::stderr(&o)));
                        continue;
                    }
                    let summary: serde_json::Value =
                        serde_json::from_str(&std::fs::read_to_string(sim.join("summary.json")).unwrap())
                            .unwrap();
                    let eta = summary_figure(&summary, "max_efficiency_pct");
                    if !(eta > 0.0 && eta < 100.0) {
                        failures_ref
                            .lock()
                            .unwrap()
                            .push(format!("{}: max motor efficiency {eta} %", a.join(" ")));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "negative losses or efficiencies of 100 % or more:\n{}",
        failures.join("\n")
    );
    assert!(fitted.into_inner() > jobs.len() * 3 / 4, "too few fits succeeded");
}

/// A copy of the thesis car with a gear ratio that lets the motor of `fit_json` cover WLTC
/// 3b's top speed (131.3 km/h) with a 5 % margin.
fn geared_car(fit_json: &Path, dir: &Path) -> PathBuf {
    let file = evld::fit_file::read_fit_file(fit_json).unwrap();
    let top = file.model.motor_envelope().unwrap().max_speed_radps();
    let ratio = (top * 0.2806 / (1.05 * 36.47)).min(8.67);
    let car = std::fs::read_to_string(common::data("data/vehicles/thesis_city_car.toml")).unwrap();
    let path = dir.join("car.toml");
    std::fs::write(&path, car.replace("gear_ratio = 8.67", &format!("gear_ratio = {ratio:.4}"))).unwrap();
    path
}

fn summary_figure(summary: &serde_json::Value, key: &str) -> f64 {
    summary[key].as_f64().unwrap_or_else(|| panic!("no figure {key}: {summary}"))
}

#[test]
fn simulating_with_every_public_auto_fit_stays_below_100_pct_and_its_exports_are_physical() {
    let temp = tempfile::tempdir().unwrap();
    for (k, (map, envelope)) in public_maps().into_iter().enumerate() {
        let Some(envelope) = envelope else { continue };
        let dir = temp.path().join(k.to_string());
        let (map_s, env_s, dir_s) =
            (map.display().to_string(), envelope.display().to_string(), dir.display().to_string());
        let o = run(&args(&[
            "calibrate",
            &map_s,
            "--envelope",
            &env_s,
            "--model",
            "auto",
            "--no-report",
            "--out",
            &dir_s,
        ]));
        assert!(o.status.success(), "{map_s}: {}", common::stderr(&o));
        let fit = dir.join("fit.json");
        // Auto's choice is no worse in efficiency than the best physically signed candidate.
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&fit).unwrap()).unwrap();
        let rows = json["model_selection"].as_array().unwrap();
        let eta = |r: &serde_json::Value| r["efficiency_rmse_pct_points"].as_f64();
        let chosen = rows.iter().find(|r| r["chosen"] == true).unwrap();
        let best_signed = rows
            .iter()
            .filter(|r| r["physically_signed"] == true && r["valid"] == true)
            .filter_map(eta)
            .fold(f64::INFINITY, f64::min);
        assert!(
            eta(chosen).unwrap() <= best_signed * (1.0 + 1e-9),
            "{map_s}: auto chose {} at {:?} pp, a signed family reaches {best_signed} pp",
            chosen["model"],
            eta(chosen)
        );
        let car = geared_car(&fit, &dir);
        let sim = dir.join("sim");
        let o = run(&args(&[
            "simulate",
            "--motor",
            &map_s,
            "--envelope",
            &env_s,
            "--losses",
            &fit.display().to_string(),
            "--vehicle",
            &car.display().to_string(),
            "--no-report",
            "--out",
            &sim.display().to_string(),
        ]));
        assert!(o.status.success(), "{map_s}: {}", common::stderr(&o));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(sim.join("summary.json")).unwrap()).unwrap();
        let eta = summary_figure(&summary, "max_efficiency_pct");
        assert!(eta > 50.0 && eta < 100.0, "{map_s}: max motor efficiency {eta} %");

        // Every exported cell: loss ≥ 0, 0 < η ≤ 1 where the motor delivers power.
        let lut = dir.join("lut");
        let o = run(&args(&[
            "export",
            &fit.display().to_string(),
            "--to",
            "lut-csv",
            "--out",
            &lut.display().to_string(),
        ]));
        assert!(o.status.success(), "{map_s}: {}", common::stderr(&o));
        let cells = |name: &str| -> Vec<(f64, f64, f64)> {
            let text = std::fs::read_to_string(lut.join(name)).unwrap();
            let mut rows = text.lines().filter(|l| !l.starts_with('#'));
            let speeds: Vec<f64> =
                rows.next().unwrap().split(',').skip(1).map(|v| v.parse().unwrap()).collect();
            rows.flat_map(|row| {
                let mut values = row.split(',').map(|v| v.parse::<f64>().unwrap());
                let t = values.next().unwrap();
                values.zip(speeds.clone()).map(move |(v, w)| (t, w, v)).collect::<Vec<_>>()
            })
            .collect()
        };
        for (t, w, loss) in cells("loss_w.csv") {
            assert!(loss >= 0.0, "{map_s}: loss_w.csv holds {loss} W at {t} N·m, {w} rad/s");
        }
        let envelope = evld::fit_file::read_fit_file(&fit).unwrap().model.motor_envelope().unwrap();
        for (t, w, eta) in cells("efficiency.csv") {
            // Power flows where the torque, held at the envelope beyond it, is above 0.
            if t > 0.0 && w > 0.0 && envelope.torque_at(w, Interpolation::Linear) > 0.0 {
                assert!(eta > 0.0 && eta <= 1.0, "{map_s}: efficiency.csv holds {eta} at {t} N·m, {w} rad/s");
            }
        }
        let yaml = dir.join("fastsim.yaml");
        let o = run(&args(&[
            "export",
            &fit.display().to_string(),
            "--to",
            "fastsim",
            "--out",
            &yaml.display().to_string(),
        ]));
        assert!(o.status.success(), "{map_s}: {}", common::stderr(&o));
        let text = std::fs::read_to_string(&yaml).unwrap();
        let line = text.lines().find(|l| l.starts_with("mc_eff_map:")).unwrap();
        let values: Vec<f64> = line
            .trim_start_matches("mc_eff_map:")
            .trim()
            .trim_matches(['[', ']'])
            .split(',')
            .map(|v| v.trim().parse().unwrap())
            .collect();
        assert_eq!(values.len(), 11, "{line}");
        assert!(values.iter().all(|&e| e > 0.0 && e <= 1.0), "{map_s}: {line}");
    }
}

#[test]
fn the_maps_own_losses_are_never_zero_off_its_points_and_the_time_there_is_reported() {
    let temp = tempfile::tempdir().unwrap();
    let map = common::data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    let env = common::data("data/motors/public/advisor_mc_pm25_envelope.csv").display().to_string();
    let car = temp.path().join("car.toml");
    let text = std::fs::read_to_string(common::data("data/vehicles/thesis_city_car.toml")).unwrap();
    std::fs::write(&car, text.replace("gear_ratio = 8.67", "gear_ratio = 4.6")).unwrap();
    let out = temp.path().join("sim");
    let o = run(&args(&[
        "simulate",
        "--motor",
        &map,
        "--envelope",
        &env,
        "--vehicle",
        &car.display().to_string(),
        "--no-report",
        "--out",
        &out.display().to_string(),
    ]));
    assert!(o.status.success(), "{}", common::stderr(&o));
    let stdout = common::stdout(&o);
    assert!(stdout.contains("time outside the map's points: "), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let outside = summary["losses_outside_points"]["time_s"].as_f64().unwrap();
    assert!(outside > 10.0, "{summary}");
    assert!(summary_figure(&summary, "max_efficiency_pct") < 100.0);
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (torque, loss) = (col("torque_nm"), col("total_loss_w"));
    let mut with_torque = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let t: f64 = cells[torque].parse().unwrap();
        let l: f64 = cells[loss].parse().unwrap();
        if t.abs() > 0.0 {
            with_torque += 1;
            assert!(l > 0.0, "a step at {t} N·m has a loss of {l} W: {line}");
        }
    }
    assert!(with_torque > 500);
}

#[test]
fn a_fit_of_motoring_points_is_mirrored_with_a_note_or_refused() {
    let temp = tempfile::tempdir().unwrap();
    let fit_dir = temp.path().join("fit");
    let o = run(&args(&[
        "calibrate",
        "--quadrants",
        "motoring",
        "--no-report",
        "--out",
        &fit_dir.display().to_string(),
    ]));
    assert!(o.status.success(), "{}", common::stderr(&o));
    let fit = fit_dir.join("fit.json");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&fit).unwrap()).unwrap();
    assert_eq!(json["model"]["quadrants"], "motoring");
    assert_eq!(json["model"]["certified"]["quadrants"], "motoring");
    let sim = temp.path().join("sim");
    let o = run(&args(&[
        "simulate",
        "--losses",
        &fit.display().to_string(),
        "--no-report",
        "--out",
        &sim.display().to_string(),
    ]));
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(common::stderr(&o).contains("fitted on motoring points only"), "{}", common::stderr(&o));
    let summary = std::fs::read_to_string(sim.join("summary.json")).unwrap();
    assert!(summary.contains("mirrored"), "{summary}");
    let o = run(&args(&[
        "simulate",
        "--losses",
        &fit.display().to_string(),
        "--on-missing-quadrant",
        "error",
        "--no-report",
        "--out",
        &sim.display().to_string(),
    ]));
    common::assert_fails_with(&o, &["fitted on motoring points only", "--on-missing-quadrant mirror"]);
}

#[test]
fn the_standin_fit_has_one_caveat_its_zero_windage_term() {
    let temp = tempfile::tempdir().unwrap();
    let out = temp.path().join("fit");
    let o = run(&args(&["calibrate", "--no-report", "--out", &out.display().to_string()]));
    assert!(o.status.success(), "{}", common::stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    let caveats = json["caveats"].as_array().unwrap();
    assert_eq!(caveats.len(), 1, "{caveats:#?}");
    assert_eq!(caveats[0]["kind"], "coefficient_uncertain");
    assert!(caveats[0]["text"].as_str().unwrap().starts_with("k_w = "), "{caveats:#?}");
    assert!(common::stderr(&o).contains("warning: k_w = "), "{}", common::stderr(&o));
}
