//! End-to-end: `evld simulate` and `evld standin`.

mod common;

use common::{assert_fails_with, data, evld, stdout, write};
use std::fmt::Write as _;
use std::path::Path;

#[test]
fn simulate_on_bundled_data_writes_trace_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    for model in ["1", "2"] {
        for thesis in [false, true] {
            let out = dir.path().join(format!("m{model}{thesis}"));
            let out_s = out.display().to_string();
            let mut args = vec!["simulate", "--model", model, "--out", &out_s];
            if thesis {
                args.push("--thesis");
            }
            // Run from the repository root, as a user of a fresh clone would.
            let o = evld(&common::root(), &args);
            assert!(o.status.success(), "{}", common::stderr(&o));
            let text = stdout(&o);
            assert!(text.contains("thesis Table 5") && text.contains("max tractive torque"), "{text}");
            let summary: serde_json::Value =
                serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
            for key in [
                "max_vehicle_speed_kmh",
                "max_pid_error_mps",
                "max_efficiency_pct",
                "max_tractive_force_n",
                "max_tractive_torque_nm",
                "max_battery_power_w",
                "max_motor_power_w",
                "max_copper_loss_w",
                "max_iron_loss_w",
                "max_total_loss_w",
                "battery_energy_wh",
                "distance_km",
                "consumption_wh_per_km",
                "limited_steps",
                "settings",
            ] {
                assert!(summary.get(key).is_some(), "summary.json lacks {key}");
            }
            let torque = summary["max_tractive_torque_nm"].as_f64().unwrap();
            assert!((torque - 80.874).abs() < 0.2, "{torque}");
            let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
            assert_eq!(trace.lines().count(), 1802, "header + 1801 samples");
            assert!(trace.lines().next().unwrap().starts_with("time_s,reference_speed_mps,speed_mps"));
            if thesis && model == "1" {
                let v = summary["max_vehicle_speed_kmh"].as_f64().unwrap();
                assert!((v - 117.1).abs() < 1.2, "{v}");
            }
        }
    }
}

#[test]
fn every_bundled_cycle_runs() {
    let dir = tempfile::tempdir().unwrap();
    for cycle in ["wltc_class3b", "wltc_class3a", "nedc", "udds", "hwfet", "us06"] {
        let path = data(&format!("data/cycles/{cycle}.csv")).display().to_string();
        let out = dir.path().join(cycle).display().to_string();
        let o = evld(dir.path(), &["simulate", "--cycle", &path, "--out", &out]);
        assert!(o.status.success(), "{cycle}: {}", common::stderr(&o));
    }
}

#[test]
/// The command writes the stand-in's three files (their bytes: crates/evld/tests/workflows.rs).
fn standin_writes_its_three_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().display().to_string();
    let o = evld(dir.path(), &["standin", "--out", &out]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    for name in ["s3m3_standin.xlsx", "s3m3_standin_map.csv", "s3m3_standin_envelope.csv"] {
        assert!(dir.path().join(name).is_file(), "{name}");
    }
}

#[test]
fn bad_inputs_exit_2_with_location_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("out");
    let out_s = out.display().to_string();
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec!["--cycle".into(), d.join("missing.csv").display().to_string()],
            vec!["missing.csv: cannot read the file"],
        ),
        (
            vec!["--cycle".into(), write(d, "text.csv", "time_s,speed_kmh\n0,0\n1,fast\n")],
            vec!["text.csv, row 3, column 2 (speed_kmh)", "\"fast\" is not a number"],
        ),
        (
            vec!["--cycle".into(), write(d, "back.csv", "time_s,speed_kmh\n0,0\n2,1\n1,1\n")],
            vec!["back.csv, row 4, column 1 (time_s)", "strictly greater"],
        ),
        (
            vec!["--cycle".into(), write(d, "neg.csv", "time_s,speed_kmh\n0,0\n1,-3\n")],
            vec!["neg.csv, row 3", "negative"],
        ),
        (
            vec!["--cycle".into(), write(d, "inf.csv", "time_s,speed_kmh\n0,0\n1,inf\n")],
            vec!["inf.csv, row 3", "finite"],
        ),
        (
            // A car given is driven as given (the bundled one would be geared for the motor).
            vec![
                "--cycle".into(),
                write(d, "fast.csv", "time_s,speed_kmh\n0,0\n100,200\n"),
                "--vehicle".into(),
                common::data("data/vehicles/thesis_city_car.toml").display().to_string(),
            ],
            vec!["envelope ends at", "cycle needs"],
        ),
        (
            vec![
                "--envelope".into(),
                write(d, "env.csv", "speed_rpm,max_torque_nm\n0,80\n1000,90\n1000,70\n"),
            ],
            vec!["env.csv, row 4, column 1 (speed_rpm): speed 1000 rpm", "strictly greater"],
        ),
        (
            vec![
                "--vehicle".into(),
                write(
                    d,
                    "car.toml",
                    &std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml"))
                        .unwrap()
                        .replace("vehicle_kg = 700.0", "vehicle_kg = 0.0\nvehicle_kg2 = 1.0"),
                ),
            ],
            vec!["car.toml", "vehicle_kg2"],
        ),
        (
            vec![
                "--vehicle".into(),
                write(
                    d,
                    "car2.toml",
                    &std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml"))
                        .unwrap()
                        .replace("vehicle_kg = 700.0", "vehicle_kg = -700.0"),
                ),
            ],
            vec!["car2.toml", "[mass] vehicle_kg = -700 kg", "above 0"],
        ),
        (
            vec![
                "--motor".into(),
                write(d, "map.csv", "speed_rpm,torque_nm,efficiency_pct\n1000,10,104.2\n"),
            ],
            vec!["map.csv, row 2, column 3 (efficiency_pct)", "104.2 %"],
        ),
    ];
    for (extra, needles) in cases {
        let mut args: Vec<&str> = vec!["simulate", "--out", &out_s];
        args.extend(extra.iter().map(String::as_str));
        let o = evld(&common::root(), &args);
        let err = assert_fails_with(&o, &needles);
        assert!(!out.exists(), "an output was written despite: {err}");
        assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "{err}");
    }
}

#[test]
fn simulate_report_is_written_and_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let out_s = out.display().to_string();
    let mut first = None;
    for _ in 0..2 {
        let o = evld(&common::root(), &["simulate", "--model", "2", "--out", &out_s]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let files: Vec<(String, Vec<u8>)> = {
            let mut v: Vec<_> = std::fs::read_dir(&out)
                .unwrap()
                .map(|e| e.unwrap())
                .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
                .collect();
            v.sort();
            v
        };
        assert_eq!(
            files
                .iter()
                .filter(|(n, _)| std::path::Path::new(n).extension().is_some_and(|e| e == "png"))
                .count(),
            11
        );
        if let Some(prev) = &first {
            assert!(prev == &files, "the simulate outputs differ between two identical runs");
        }
        first = Some(files);
    }
    common::assert_report_page(&out);
    // The page carries the trace-miss checks, the driver and the loss source.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for needle in [
        "Did the run drive the cycle?",
        "distance driven against the cycle&#39;s [km]",
        "evld&#39;s default driver for this car and motor, Kp",
        "(source: coefficients)",
    ] {
        assert!(html.contains(needle) || html.contains(&needle.replace("&#39;", "'")), "{needle}: {html}");
    }
    let o = evld(
        &common::root(),
        &["simulate", "--no-report", "--out", &dir.path().join("n").display().to_string()],
    );
    assert!(o.status.success());
    assert!(!dir.path().join("n").join("index.html").exists());
}

#[test]
fn tune_writes_a_fragment_that_improves_tracking() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pedal.toml");
    let out_s = out.display().to_string();
    let o = evld(&common::root(), &["tune", "--model", "1", "--out", &out_s]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let fragment = std::fs::read_to_string(&out).unwrap();
    assert!(fragment.contains("[driver.pedal]") && fragment.contains("kp = "));
    // Appended to the bundled vehicle (which leaves its gains to the default driver), it is
    // a valid vehicle file.
    let bundled = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    assert!(!bundled.lines().any(|l| l.starts_with("[driver")), "{bundled}");
    let tuned_car = format!("{bundled}\n{fragment}");
    let car = write(dir.path(), "tuned.toml", &tuned_car);
    let sim = |vehicle: &str| {
        let out = dir.path().join(format!("s{}", vehicle.len())).display().to_string();
        let o = evld(&common::root(), &["simulate", "--vehicle", vehicle, "--no-report", "--out", &out]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(Path::new(&out).join("summary.json")).unwrap()).unwrap();
        s["rms_error_unlimited_mps"].as_f64().unwrap()
    };
    let thesis = sim(&data("data/vehicles/thesis_city_car.toml").display().to_string());
    let tuned = sim(&car);
    assert!(tuned < thesis, "tuned gains track worse: {tuned} vs {thesis}");
}

#[test]
fn cycle_all_prints_a_consumption_table_for_every_bundled_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("all");
    let o = evld(dir.path(), &["simulate", "--cycle", "all", "--out", &out.display().to_string()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = stdout(&o);
    for cycle in ["wltc_class3b", "wltc_class3a", "nedc", "udds", "hwfet", "us06"] {
        assert!(text.contains(cycle), "{cycle} missing: {text}");
    }
    let csv = std::fs::read_to_string(out.join("consumption.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    // The map's own losses and the loss model that generated it agree within 0.5 %.
    for line in csv.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        // The next-to-last column names the trace-miss checks the run broke; the last, why a
        // cycle was not run (empty: every cycle ran).
        let (numbers, last) = fields.split_at(fields.len() - 2);
        assert!(["", "distance", "time_off", "distance;time_off"].contains(&last[0]), "{line}");
        assert_eq!(last[1], "", "{line}");
        let cells: Vec<f64> = numbers.iter().skip(1).map(|c| c.parse().unwrap()).collect();
        let (model, map) = (cells[2], cells[3]);
        assert!((model - map).abs() < 0.005 * model, "{line}");
        assert!(cells[0] > 5.0 && model > 50.0 && model < 300.0, "{line}");
    }
}

#[test]
fn the_inertial_feed_forward_is_a_command_line_choice_recorded_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let mut rms = Vec::new();
    for ff in ["road-load", "road-load-inertia"] {
        let out = dir.path().join(ff).display().to_string();
        let o = evld(
            &common::root(),
            &["simulate", "--model", "2", "--feed-forward", ff, "--no-report", "--out", &out],
        );
        assert!(o.status.success(), "{}", common::stderr(&o));
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join(ff).join("summary.json")).unwrap())
                .unwrap();
        let recorded = summary["settings"]["feed_forward"].as_str().unwrap().to_owned();
        assert_eq!(recorded, if ff == "road-load" { "road_load" } else { "road_load_and_inertia" });
        rms.push(summary["rms_error_unlimited_mps"].as_f64().unwrap());
    }
    assert!(rms[1] < 0.25 * rms[0], "{rms:?}");
}

/// The stand-in cannot follow US06 in the thesis car (it tops out near 118 km/h against the
/// cycle's 129 km/h): the run says so, and with `--on-trace-miss error` it exits 2 and writes
/// nothing. The thesis's Table 5 column appears only for the thesis's own setup.
#[test]
fn simulate_warns_when_the_car_cannot_follow_the_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let us06 = data("data/cycles/us06.csv").display().to_string();
    let out = dir.path().join("warn");
    let o =
        evld(dir.path(), &["simulate", "--cycle", &us06, "--no-report", "--out", &out.display().to_string()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let stderr = common::stderr(&o);
    assert!(stderr.contains("warning: the run misses the cycle's trace: drove 12.670 km of the cycle's 12.888 km (-1.69 %, tolerance ±1.0 %)"), "{stderr}");
    assert!(!stdout(&o).contains("thesis Table 5"), "{}", stdout(&o));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["trace_check"]["misses"][0], "distance", "{s}");
    assert_eq!(s["thesis_setup"], false);
    assert!(stderr.contains("lags the reference by about a sample"), "{stderr}");
    // A driver who reads the trace ahead still falls short at the motor's limits, and the
    // warning does not blame the feed-forward it does not use.
    let ahead = dir.path().join("ahead").display().to_string();
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--cycle",
            &us06,
            "--feed-forward",
            "road-load-inertia",
            "--no-report",
            "--out",
            &ahead,
        ],
    );
    let ahead_stderr = common::stderr(&o);
    assert!(
        ahead_stderr.contains("misses the cycle's trace") && !ahead_stderr.contains("lags the reference"),
        "{ahead_stderr}"
    );
    let refused = dir.path().join("refused");
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--cycle",
            &us06,
            "--no-report",
            "--on-trace-miss",
            "error",
            "--out",
            &refused.display().to_string(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(common::stderr(&o).contains("error: the run misses the cycle's trace"), "{}", common::stderr(&o));
    assert!(!refused.exists());
    let quiet = dir.path().join("quiet");
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--cycle",
            &us06,
            "--no-report",
            "--on-trace-miss",
            "ignore",
            "--out",
            &quiet.display().to_string(),
        ],
    );
    assert!(o.status.success() && !common::stderr(&o).contains("misses"), "{}", common::stderr(&o));
    // The bundled setup, even with its files named explicitly, is the thesis's.
    let wltc = data("data/cycles/wltc_class3b.csv").display().to_string();
    let car = data("data/vehicles/thesis_city_car.toml").display().to_string();
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--cycle",
            &wltc,
            "--vehicle",
            &car,
            "--no-report",
            "--out",
            &quiet.display().to_string(),
        ],
    );
    assert!(stdout(&o).contains("thesis Table 5"), "{}", stdout(&o));
}

/// `--gains tune` tunes on the cycle first and drives with the tuned gains; an unstable
/// driver from the vehicle file is refused before the run, naming its loop gains.
#[test]
fn gains_tune_and_an_unstable_driver() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tuned");
    let o = evld(
        dir.path(),
        &["simulate", "--gains", "tune", "--no-report", "--out", &out.display().to_string()],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("note: --gains tune: RMS speed error over unlimited steps 0.5577 →"),
        "{}",
        common::stderr(&o)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["rms_error_unlimited_mps"].as_f64().unwrap() < 0.4, "{s}");
    assert!(!stdout(&o).contains("thesis Table 5"));
    let bundled = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    let car = write(
        dir.path(),
        "hot.toml",
        &format!("{bundled}\n[driver.pedal]\nkp = 90.0\nki = 20.0\nkd = 2.0\n"),
    );
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--vehicle",
            &car,
            "--no-report",
            "--out",
            &dir.path().join("hot").display().to_string(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let stderr = common::stderr(&o);
    assert!(
        stderr.contains("EV Model 1's driver is unstable at Δt = 1 s") && stderr.contains("g·Kp = 2.208 1/s"),
        "{stderr}"
    );
}

/// A battery that runs empty is a warning with the time it happens, and summary.json says so.
#[test]
fn a_battery_that_runs_empty_is_a_warning_with_its_time() {
    let dir = tempfile::tempdir().unwrap();
    let bundled = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    let start = bundled.find("[battery]").unwrap();
    let small = format!(
        "{}[battery]\ncapacity_ah = 2.0\nopen_circuit_voltage_v = 350.0\ninternal_resistance_ohm = 0.1\ninitial_soc_pct = 50.0\n",
        &bundled[..start]
    );
    let car = write(dir.path(), "small.toml", &small);
    let out = dir.path().join("empty");
    let o = evld(
        dir.path(),
        &["simulate", "--vehicle", &car, "--no-report", "--out", &out.display().to_string()],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let stderr = common::stderr(&o);
    assert!(stderr.contains("warning: battery empty at t = "), "{stderr}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let t = s["trace_check"]["battery_empty_at_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1800.0 && stderr.contains(&format!("t = {t:.0} s")), "{t}: {stderr}");
    // A state of charge below 0 % is never printed as a result.
    assert!(s["final_soc_pct"].is_null(), "{s}");
    assert!(stdout(&o).contains("empty (below 0 %)"), "{}", stdout(&o));
}

/// Cycles as FASTSim and EPA write them read (`cycSecs,cycMps`, `time_seconds,
/// speed_meters_per_second`, EPA's tab-separated `Test Time, secs` / `Target Speed, mph` under
/// a title), the same drive as evld's own columns; two speed columns that disagree are
/// refused, not read first-wins.
#[test]
fn fastsim_and_epa_cycles_read_and_two_speed_columns_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mps = [0.0, 2.0, 5.0, 8.0, 8.0, 4.0, 0.0, 0.0];
    let body = |scale: f64, sep: &str| {
        mps.iter().enumerate().map(|(t, v)| format!("{t}{sep}{}", v * scale)).collect::<Vec<_>>().join("\n")
    };
    let files = [
        ("evld.csv", format!("time_s,speed_mps\n{}\n", body(1.0, ","))),
        (
            "fastsim2.csv",
            format!("cycSecs,cycMps,cycGrade\n{}\n", body(1.0, ",").replace('\n', ",0\n") + ",0"),
        ),
        ("fastsim3.csv", format!("time_seconds,speed_meters_per_second\n{}\n", body(1.0, ","))),
        (
            "epa.txt.csv",
            format!("EPA schedule\nTest Time, secs\tTarget Speed, mph\n{}\n", body(3600.0 / 1609.344, "\t")),
        ),
    ];
    let mut distances = Vec::new();
    for (name, text) in &files {
        std::fs::write(d.join(name), text).unwrap();
        let out = format!("out_{name}");
        let o = evld(d, &["simulate", "--cycle", name, "--no-report", "--out", &out]);
        assert!(o.status.success(), "{name}: {}", common::stderr(&o));
        // FASTSim's grade column is read (a level road here: no note of columns not used).
        assert!(!common::stderr(&o).contains("not used"), "{name}: {}", common::stderr(&o));
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join(&out).join("summary.json")).unwrap()).unwrap();
        distances.push(s["trace_check"]["cycle_distance_km"].as_f64().unwrap());
    }
    for (d_km, (name, _)) in distances.iter().zip(&files) {
        assert!((d_km - distances[0]).abs() < 1e-12, "{name}: {d_km} km against {} km", distances[0]);
    }
    write(d, "two.csv", "time_s,speed_kmh,speed_mps\n0,0,0\n1,5,1.4\n");
    assert_fails_with(
        &evld(d, &["simulate", "--cycle", "two.csv"]),
        &[
            "two.csv, row 3, column 3 (speed_mps): the speed columns 'speed_kmh' and 'speed_mps' disagree here",
        ],
    );
    // Two that agree (trace.csv writes m/s and km/h) are one: a trace drives again.
    write(d, "agree.csv", "time_s,speed_mps,speed_kmh\n0,0,0\n1,1.5,5.4\n2,3,10.8\n3,0,0\n");
    let o = evld(d, &["simulate", "--cycle", "agree.csv", "--no-report", "--out", "A"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

/// A vehicle file's `[[motors]]`: two stand-in machines at 50/50 run as one machine of twice
/// the torque (twice P_base and K_I, half K_T) given by flags; the least-loss split is named
/// and uses no more energy; flags naming another motor are refused.
#[test]
fn a_vehicle_with_two_machines_runs_as_their_sum() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let car = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    let envelope = std::fs::read_to_string(data("data/motors/s3m3_standin_envelope.csv")).unwrap();
    write(d, "envelope.csv", &envelope);
    let doubled: Vec<String> = envelope
        .lines()
        .enumerate()
        .map(|(k, line)| {
            if k == 0 {
                return line.to_owned();
            }
            let (rpm, nm) = line.split_once(',').unwrap();
            format!("{rpm},{}", 2.0 * nm.trim().parse::<f64>().unwrap())
        })
        .collect();
    write(d, "doubled.csv", &(doubled.join("\n") + "\n"));
    let machines = |drive: &str| {
        let mut text = car.replace("gear_ratio = 8.67\n", "");
        for axle in ["front", "rear"] {
            let _ = write!(
                text,
                "\n[[motors]]\naxle = \"{axle}\"\ngear_ratio = 8.67\ninertia_kgm2 = 0.00165\nenvelope = \"envelope.csv\"\nlosses = {{ p_base_w = 300, k_t = 0.35, k_i = 1.5, k_w = 0 }}\n"
            );
        }
        text + drive
    };
    write(d, "half.toml", &machines("\n[drive]\nsplit = \"fixed\"\nfirst_share_pct = 50\n"));
    write(d, "least.toml", &machines(""));
    let run = |args: &[&str]| {
        let o = evld(d, args);
        assert!(o.status.success(), "{args:?}: {}", common::stderr(&o));
        let out = args[args.iter().position(|a| *a == "--out").unwrap() + 1];
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join(out).join("summary.json")).unwrap()).unwrap();
        (stdout(&o), s["battery_energy_wh"].as_f64().unwrap())
    };
    let (_, pair_wh) = run(&["simulate", "--vehicle", "half.toml", "--no-report", "--out", "half"]);
    let (_, one_wh) = run(&[
        "simulate",
        "--envelope",
        "doubled.csv",
        "--losses",
        "600,0.175,3,0",
        "--no-report",
        "--out",
        "one",
    ]);
    assert!((pair_wh - one_wh).abs() <= 1e-9 * one_wh, "{pair_wh} Wh against {one_wh} Wh");
    let (text, least_wh) = run(&["simulate", "--vehicle", "least.toml", "--no-report", "--out", "least"]);
    assert!(text.contains("front (ratio 8.67") && text.contains("least-loss split"), "{text}");
    assert!(least_wh <= pair_wh * (1.0 + 1e-12), "{least_wh} Wh against {pair_wh} Wh");
    assert_fails_with(
        &evld(d, &["simulate", "--vehicle", "least.toml", "--losses", "300,0.35,1.5,0"]),
        &["least.toml: the vehicle gives its own machines ([[motors]]", "--losses would name another"],
    );
}
