//! Design work with a fitted motor, end to end: scale it, heat it, gear it for the car,
//! and run the cycles it can.

mod common;

use common::{assert_fails_with, data, evld, stderr, stdout};
use serde_json::Value;
use std::path::Path;

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn arg(p: &Path) -> String {
    p.display().to_string()
}

/// Calibrate the stand-in into `dir/fit` (no report) and return its fit.json.
fn standin_fit(dir: &Path, extra: &[&str]) -> std::path::PathBuf {
    let out = dir.join("fit");
    let mut args = vec!["calibrate", "--no-report", "--out"];
    let out_text = arg(&out);
    args.push(&out_text);
    args.extend_from_slice(extra);
    let o = evld(dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    out.join("fit.json")
}

/// `evld scale` transforms the thesis family by the closed form c·s_T^(1−a)·s_ω^(1−b), scales
/// the envelope alike, and the scaled motor exports and simulates.
#[test]
fn a_scaled_motor_follows_the_closed_form_and_simulates() {
    let dir = tempfile::tempdir().unwrap();
    let fit = standin_fit(dir.path(), &[]);
    let out = dir.path().join("scaled");
    let o = evld(
        dir.path(),
        &["scale", &arg(&fit), "--torque-factor", "1.3", "--speed-factor", "0.8", "--out", &arg(&out)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("torque × 1.300000, speed × 0.800000"), "{}", stdout(&o));
    let (source, scaled) = (json(&fit), json(&out.join("fit.json")));
    let (s_t, s_w): (f64, f64) = (1.3, 0.8);
    let c = |v: &Value, name: &str| v["model"]["regions"][0]["coefficients"][name].as_f64().unwrap();
    for (name, a, b) in [("p_base_w", 0.0, 0.0), ("k_t", 2.0, 0.0), ("k_i", 0.0, 1.0), ("k_w", 0.0, 3.0)] {
        let expected = c(&source, name) * s_t.powf(1.0 - a) * s_w.powf(1.0 - b);
        assert!((c(&scaled, name) - expected).abs() <= 1e-14 * expected.abs(), "{name}");
    }
    let peak = |v: &Value| v["model"]["envelope"]["max_torque_nm"][0].as_f64().unwrap();
    let top = |v: &Value| {
        v["model"]["envelope"]["speed_radps"].as_array().unwrap().last().unwrap().as_f64().unwrap()
    };
    assert!((peak(&scaled) - 1.3 * peak(&source)).abs() < 1e-9);
    assert!((top(&scaled) - 0.8 * top(&source)).abs() < 1e-9);
    assert_eq!(scaled["scaled_from"]["torque_factor"].as_f64(), Some(1.3));
    assert!(scaled["scaled_from"]["fit"].as_str().unwrap().ends_with("fit.json"));
    // Its report: the verdict first, both motors' maps.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("class=\"verdict\"") && html.contains("peak torque 80.9 → 105.1 N·m"), "{html}");
    assert!(out.join("source_efficiency_map.png").exists() && out.join("scaled_efficiency_map.svg").exists());
    // Targets set the factors: the peak torque and the top speed asked for.
    let o = evld(
        dir.path(),
        &[
            "scale",
            &arg(&fit),
            "--peak-torque-nm",
            "100",
            "--top-speed-rpm",
            "9000",
            "--out",
            &arg(&dir.path().join("t")),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let t = json(&dir.path().join("t/fit.json"));
    assert!((peak(&t) - 100.0).abs() < 1e-9 && (top(&t) * 30.0 / std::f64::consts::PI - 9000.0).abs() < 1e-6);
    // Exported and simulated.
    let o = evld(dir.path(), &["export", &arg(&out.join("fit.json")), "--to", "matlab"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--losses",
            &arg(&out.join("fit.json")),
            "--gear-ratio",
            "auto",
            "--no-report",
            "--out",
            &arg(&dir.path().join("sim")),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("envelope: recorded in"), "{}", stdout(&o));
    assert!(stderr(&o).contains("--gear-ratio auto: gear ratio 8.67 →"), "{}", stderr(&o));
    // Refused: nothing to scale by, a factor given twice, a factor at or below 0.
    for (args, needle) in [
        (vec![], "nothing to scale by"),
        (vec!["--torque-factor", "1.2", "--peak-torque-nm", "90"], "give one"),
        (vec!["--speed-factor", "0"], "--speed-factor 0: must be a finite number above 0"),
    ] {
        let mut all = vec!["scale", fit.to_str().unwrap()];
        all.extend(args);
        assert_fails_with(&evld(dir.path(), &all), &[needle]);
    }
}

/// The copper terms scale by (1 + α(θ − 20))/(1 + α(θ_map − 20)); without a recorded map
/// temperature the flag is refused, saying what to give.
#[test]
fn the_winding_temperature_scales_the_copper_loss_by_the_resistance_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let hot = dir.path().join("hot");
    let fit = standin_fit(dir.path(), &["--map-winding-temp-c", "25"]);
    assert_eq!(json(&fit)["model"]["map_winding_temp_c"].as_f64(), Some(25.0));
    let o = evld(
        dir.path(),
        &["simulate", "--losses", &arg(&fit), "--winding-temp-c", "120", "--no-report", "--out", &arg(&hot)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let ratio = (1.0 + 0.00393 * 100.0) / (1.0 + 0.00393 * 5.0);
    assert!(stdout(&o).contains(&format!("copper terms × {ratio:.4}")), "{}", stdout(&o));
    let summary = json(&hot.join("summary.json"));
    assert_eq!(summary["settings"]["winding_temp_c"].as_f64(), Some(120.0));
    assert_eq!(summary["settings"]["map_winding_temp_c"].as_f64(), Some(25.0));
    // At the map's own temperature nothing changes; hotter, the copper loss grows by the ratio.
    let cold = dir.path().join("cold");
    let o = evld(
        dir.path(),
        &["simulate", "--losses", &arg(&fit), "--winding-temp-c", "25", "--no-report", "--out", &arg(&cold)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let copper = |d: &Path| json(&d.join("summary.json"))["max_copper_loss_w"].as_f64().unwrap();
    assert!(copper(&hot) > 1.2 * copper(&cold), "{} {}", copper(&hot), copper(&cold));
    let plain_dir = dir.path().join("plain");
    std::fs::create_dir_all(&plain_dir).unwrap();
    let plain = standin_fit(&plain_dir, &[]);
    assert_fails_with(
        &evld(
            dir.path(),
            &[
                "simulate",
                "--losses",
                &arg(&plain),
                "--winding-temp-c",
                "90",
                "--out",
                &arg(&dir.path().join("x")),
            ],
        ),
        &["--map-winding-temp-c"],
    );
    assert_fails_with(
        &evld(dir.path(), &["simulate", "--winding-temp-c", "90", "--out", &arg(&dir.path().join("y"))]),
        &["--winding-temp-c needs a fitted model"],
    );
}

/// Every public map drives the bundled car with `--gear-ratio auto`; without it the refusal
/// names the ratio and the flag; `--cycle all` runs the cycles a small motor can.
#[test]
fn the_car_is_geared_for_each_public_motor_and_cycle_all_runs_what_it_can() {
    let dir = tempfile::tempdir().unwrap();
    let public = data("data/motors/public");
    for name in ["ac25", "ac59", "pm100_uqm", "pm25", "pm32", "prius_jpn"] {
        let map = public.join(format!("advisor_mc_{name}_grid.csv"));
        let envelope = public.join(format!("advisor_mc_{name}_envelope.csv"));
        let o = evld(
            dir.path(),
            &[
                "simulate",
                "--motor",
                &arg(&map),
                "--envelope",
                &arg(&envelope),
                "--gear-ratio",
                "auto",
                "--no-report",
                "--out",
                &arg(&dir.path().join(name)),
            ],
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let summary = json(&dir.path().join(name).join("summary.json"));
        assert!(summary["settings"]["gear_ratio"].as_f64().unwrap() < 8.67, "{name}");
    }
    let (map, envelope) =
        (public.join("advisor_mc_ac59_grid.csv"), public.join("advisor_mc_ac59_envelope.csv"));
    // The bundled car is geared for the motor (the reference drive's policy), with a note.
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--motor",
            &arg(&map),
            "--envelope",
            &arg(&envelope),
            "--no-report",
            "--out",
            &arg(&dir.path().join("r")),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("note: the bundled car: gear ratio 8.67 → 6.14"), "{}", stderr(&o));
    let geared = json(&dir.path().join("r").join("summary.json"))["settings"]["gear_ratio"].as_f64().unwrap();
    assert!((geared - 6.14).abs() < 0.005, "{geared}");
    // A car given is driven as given: the same car from its file cannot reach the top speed.
    let car = data("data/vehicles/thesis_city_car.toml");
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--motor",
            &arg(&map),
            "--envelope",
            &arg(&envelope),
            "--vehicle",
            &arg(&car),
            "--out",
            &arg(&dir.path().join("r2")),
        ],
    );
    assert_fails_with(&o, &["--gear-ratio auto gears the car to 6.14"]);
    let cycles_run = |out: &Path, vehicle: Option<&Path>| {
        let mut args =
            vec!["simulate".to_owned(), "--cycle".into(), "all".into(), "--motor".into(), arg(&map)];
        args.extend(["--envelope".into(), arg(&envelope), "--out".into(), arg(out)]);
        if let Some(v) = vehicle {
            args.extend(["--vehicle".into(), arg(v)]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = evld(dir.path(), &args);
        assert!(o.status.success(), "{}", stderr(&o));
        let csv = std::fs::read_to_string(out.join("consumption.csv")).unwrap();
        let mut reader = csv::Reader::from_reader(csv.as_bytes());
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        let ran: Vec<String> = rows.iter().filter(|r| r[10].is_empty()).map(|r| r[0].to_owned()).collect();
        (ran, rows.len(), stderr(&o))
    };
    // Geared for WLTC class 3b, the fastest, the bundled car runs every cycle.
    let (ran, rows, _) = cycles_run(&dir.path().join("all"), None);
    assert_eq!((ran.len(), rows), (6, 6), "{ran:?}");
    // The car as given runs what it can, and says why the others were not run.
    let (ran, rows, err) = cycles_run(&dir.path().join("all2"), Some(&car));
    assert_eq!((ran, rows), (vec!["udds".to_owned(), "hwfet".to_owned()], 6));
    assert!(err.contains("wltc_class3b not run:"), "{err}");
}

/// Tuned gains say so in summary.json.
#[test]
fn tuned_gains_are_called_tuned() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = evld(dir.path(), &["simulate", "--gains", "tune", "--no-report", "--out", &arg(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&out.join("summary.json"))["driver"]["source"].as_str(), Some("tuned"));
    assert!(stdout(&o).contains("driver: gains tuned on this cycle"), "{}", stdout(&o));
}

/// The sweep's points are the single runs `simulate` makes with the same inputs, to 1e-12:
/// a gear ratio (`--gear-ratio R`), a mass (the vehicle file with that mass) and a torque
/// factor (`evld scale`, then `simulate --losses` the scaled fit).
#[test]
fn a_sweeps_points_equal_single_runs() {
    let dir = tempfile::tempdir().unwrap();
    let fit = standin_fit(dir.path(), &[]);
    let out = dir.path().join("sweep");
    let o = evld(
        dir.path(),
        &[
            "sweep",
            "--losses",
            &arg(&fit),
            "--gear-ratio",
            "7:8:1",
            "--mass-kg",
            "600:800:200",
            "--torque-factor",
            "1:1.2:0.2",
            "--out",
            &arg(&out),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("8 points on wltc_class3b (8 run)"), "{}", stdout(&o));
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<Vec<f64>> =
        reader.records().map(|r| r.unwrap().iter().take(4).map(|c| c.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 8);
    assert!(out.join("index.html").exists() && out.join("sweep.png").exists());
    let car = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    for (k, row) in [0, 3, 6].into_iter().map(|k| (k, &rows[k])) {
        let (ratio, mass, factor, swept) = (row[0], row[1], row[2], row[3]);
        let vehicle = dir.path().join(format!("car{k}.toml"));
        std::fs::write(&vehicle, car.replace("vehicle_kg = 700.0", &format!("vehicle_kg = {mass:?}")))
            .unwrap();
        let scaled = dir.path().join(format!("scaled{k}"));
        let o = evld(
            dir.path(),
            &["scale", &arg(&fit), "--torque-factor", &factor.to_string(), "--out", &arg(&scaled)],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let single = dir.path().join(format!("single{k}"));
        let o = evld(
            dir.path(),
            &[
                "simulate",
                "--losses",
                &arg(&scaled.join("fit.json")),
                "--vehicle",
                &arg(&vehicle),
                "--gear-ratio",
                &ratio.to_string(),
                "--no-report",
                "--out",
                &arg(&single),
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let one = json(&single.join("summary.json"))["consumption_wh_per_km"].as_f64().unwrap();
        assert!((one - swept).abs() <= 1e-12 * one, "point {k}: {swept} against {one}");
    }
    assert_fails_with(
        &evld(dir.path(), &["sweep", "--out", &arg(&dir.path().join("n"))]),
        &["nothing to sweep"],
    );
    assert_fails_with(
        &evld(dir.path(), &["sweep", "--torque-factor", "1:2:0.5", "--out", &arg(&dir.path().join("m"))]),
        &["give --losses FIT.json"],
    );
    assert_fails_with(
        &evld(dir.path(), &["sweep", "--gear-ratio", "9:6:1", "--out", &arg(&dir.path().join("o"))]),
        &["STOP at or above START"],
    );
}

/// Many motors and cars in one call: every public map in the bundled car geared for it, and
/// one motor's fit.json matched to it by the map it was fitted to, in two cars.
#[test]
fn many_motors_and_cars_run_in_one_call_with_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("all");
    let public = data("data/motors/public");
    let o = evld(
        dir.path(),
        &["simulate", "--motor", &arg(&public), "--gear-ratio", "auto", "--no-report", "--out", &arg(&out)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    for name in ["ac25", "ac59", "pm100_uqm", "pm25", "pm32", "prius_jpn"] {
        let row = rows.iter().find(|r| r[0] == *format!("advisor_mc_{name}_grid.csv")).expect(name);
        assert!(row[8].is_empty(), "{name}: {}", &row[8]);
        let wh_km: f64 = row[3].parse().unwrap();
        assert!((100.0..200.0).contains(&wh_km), "{name}: {wh_km}");
        assert!(out.join(format!("advisor_mc_{name}_grid")).join("summary.json").exists(), "{name}");
    }
    assert!(out.join("summary.html").exists() && out.join("runs.png").exists());
    // A fit per motor, by name; two cars.
    let (map, envelope) =
        (public.join("advisor_mc_ac59_grid.csv"), public.join("advisor_mc_ac59_envelope.csv"));
    let fit = dir.path().join("ac59");
    let o = evld(
        dir.path(),
        &["calibrate", &arg(&map), "--envelope", &arg(&envelope), "--no-report", "--out", &arg(&fit)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let car = data("data/vehicles/thesis_city_car.toml");
    let heavy = dir.path().join("heavy.toml");
    std::fs::write(
        &heavy,
        std::fs::read_to_string(&car).unwrap().replace("vehicle_kg = 700.0", "vehicle_kg = 1100.0"),
    )
    .unwrap();
    let pm25 = public.join("advisor_mc_pm25_grid.csv");
    let two = dir.path().join("two");
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--motor",
            &arg(&map),
            &arg(&pm25),
            "--envelope",
            &arg(&envelope),
            "--vehicle",
            &arg(&car),
            &arg(&heavy),
            "--losses",
            &arg(&fit.join("fit.json")),
            "--gear-ratio",
            "auto",
            "--no-report",
            "--out",
            &arg(&two),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = |folder: &str| json(&two.join(folder).join("summary.json"));
    let ac59 = summary("advisor_mc_ac59_grid_thesis_city_car");
    assert_eq!(ac59["settings"]["losses"]["source"].as_str(), Some("fit.json"), "{ac59}");
    assert_eq!(summary("advisor_mc_pm25_grid_heavy")["settings"]["losses"]["source"].as_str(), Some("map"));
    let light = ac59["consumption_wh_per_km"].as_f64().unwrap();
    let heavier = summary("advisor_mc_ac59_grid_heavy")["consumption_wh_per_km"].as_f64().unwrap();
    assert!(heavier > light, "{heavier} against {light}");
}
