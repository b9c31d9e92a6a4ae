//! `simulate --losses FIT.json` simulates the model a calibration fitted: read back from
//! fit.json, every family with one and two regions gives, at the map's points, the losses
//! the calibration reported in loss_map.csv; and the simulation runs with it.

mod common;

use common::{data, evld};

/// loss_map.csv rows: (shaft speed [rad/s], torque [N·m], fitted loss [W]).
fn fitted_rows(path: &std::path::Path) -> Vec<(f64, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (rpm, torque, fitted) = (col("speed_rpm"), col("torque_nm"), col("fitted_loss_w"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let x = |i: usize| f[i].parse::<f64>().unwrap();
            (x(rpm) * std::f64::consts::PI / 30.0, x(torque), x(fitted))
        })
        .collect()
}

#[test]
fn every_fitted_family_and_region_count_is_simulated_as_fitted() {
    let dir = tempfile::tempdir().unwrap();
    let map = data("data/motors/s3m3_standin.xlsx").display().to_string();
    for model in ["thesis", "thesis+fw", "polito", "poly3"] {
        for regions in ["1", "2"] {
            let out = dir.path().join(format!("{model}-{regions}"));
            let o = evld(
                dir.path(),
                &[
                    "calibrate",
                    &map,
                    "--model",
                    model,
                    "--regions",
                    regions,
                    "--no-report",
                    "--out",
                    &out.display().to_string(),
                ],
            );
            assert!(o.status.success(), "{model} {regions}: {}", common::stderr(&o));
            let fit_json = out.join("fit.json");
            let fitted = evld::fit_file::read_fit_json(&fit_json).unwrap();
            assert_eq!(fitted.base_speed_radps().is_some(), regions == "2", "{model} {regions}");
            let rows = fitted_rows(&out.join("loss_map.csv"));
            assert!(rows.len() > 100);
            for (w, t, reported) in rows {
                // loss_map.csv prints 4 decimals (of the speed in rpm, too): within that.
                let from_json = fitted.loss_w(t, w);
                let slope = (fitted.loss_w(t, w + 1e-4) - fitted.loss_w(t, w - 1e-4)).abs() / 2e-4;
                let tolerance = 5e-5 + 1e-9 * reported.abs() + slope * 1e-5;
                assert!(
                    (from_json - reported).abs() <= tolerance,
                    "{model} {regions} at {w} rad/s, {t} N·m: {from_json} against {reported} W"
                );
            }
            let sim = dir.path().join(format!("sim-{model}-{regions}"));
            let o = evld(
                dir.path(),
                &[
                    "simulate",
                    "--losses",
                    &fit_json.display().to_string(),
                    "--no-report",
                    "--out",
                    &sim.display().to_string(),
                ],
            );
            assert!(o.status.success(), "{model} {regions}: {}", common::stderr(&o));
            let plural = if regions == "1" { "" } else { "s" };
            let line = format!("losses: fit.json: {model}, {regions} region{plural} (source: fit.json)");
            assert!(common::stdout(&o).contains(&line), "{}", common::stdout(&o));
        }
    }
}

/// `--motor` without `--losses` takes the motor map's own losses and says so; a fit.json
/// that is not one is refused with its file and key.
#[test]
fn the_default_loss_source_of_a_motor_is_its_map_and_bad_fit_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map");
    let csv = data("data/motors/s3m3_standin_map.csv").display().to_string();
    let envelope = data("data/motors/s3m3_standin_envelope.csv").display().to_string();
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--motor",
            &csv,
            "--envelope",
            &envelope,
            "--no-report",
            "--out",
            &out.display().to_string(),
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        common::stdout(&o).contains("losses: s3m3_standin_map.csv (map losses, interpolated) (source: map)"),
        "{}",
        common::stdout(&o)
    );
    // The stand-in's map is the thesis's model: the interpolated losses give its energy within 1 %.
    let read = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(p.join("summary.json")).unwrap()).unwrap()
    };
    let thesis = dir.path().join("thesis");
    let o = evld(dir.path(), &["simulate", "--no-report", "--out", &thesis.display().to_string()]);
    assert!(o.status.success());
    let (a, b) = (
        read(&out)["battery_energy_wh"].as_f64().unwrap(),
        read(&thesis)["battery_energy_wh"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 0.01 * b, "{a} against {b} Wh");
    let bad = common::write(dir.path(), "bad.json", "{\"regions\": []}");
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--losses",
            &bad,
            "--no-report",
            "--out",
            &dir.path().join("bad").display().to_string(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("bad.json: no `model` (nor the `basis_terms`"),
        "{}",
        common::stderr(&o)
    );
    let o = evld(
        dir.path(),
        &[
            "simulate",
            "--losses",
            "1,2,3",
            "--no-report",
            "--out",
            &dir.path().join("bad").display().to_string(),
        ],
    );
    assert!(common::stderr(&o).contains("--losses 1,2,3: four numbers"), "{}", common::stderr(&o));
}

/// The time and loss energy a run with a fit.json spends outside the fitted points, recounted
/// from trace.csv against fit.json's `model.coverage` (motoring speed lines; a mirrored
/// generating quadrant is outside), equal summary.json's to trace.csv's printed precision.
#[test]
fn time_outside_the_fitted_points_is_a_recount_of_trace_csv() {
    let dir = tempfile::tempdir().unwrap();
    let map = data("data/motors/public/advisor_mc_pm100_uqm_grid.csv").display().to_string();
    let envelope = data("data/motors/public/advisor_mc_pm100_uqm_envelope.csv").display().to_string();
    let o = evld(dir.path(), &["calibrate", &map, "--envelope", &envelope, "--no-report", "--out", "fit"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let cycle = data("data/cycles/hwfet.csv").display().to_string();
    let args =
        ["simulate", "--losses", "fit/fit.json", "--cycle", &cycle, "--gear-ratio", "auto", "--no-report"];
    let o = evld(dir.path(), &[&args[..], &["--out", "sim"]].concat());
    assert!(o.status.success(), "{}", common::stderr(&o));
    let stderr = common::stderr(&o);
    assert!(stderr.contains("of the run's motor loss energy is spent outside the fitted points"), "{stderr}");
    let fit: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("fit/fit.json")).unwrap()).unwrap();
    let lines: Vec<[f64; 3]> = fit["model"]["coverage"]["motoring"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| [0, 1, 2].map(|i| l[i].as_f64().unwrap()))
        .collect();
    let text = std::fs::read_to_string(dir.path().join("sim/trace.csv")).unwrap();
    let mut rows = text.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (time, torque, speed, loss) =
        (col("time_s"), col("torque_nm"), col("shaft_speed_radps"), col("total_loss_w"));
    let records: Vec<[f64; 4]> = rows
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            [time, torque, speed, loss].map(|i| f[i].parse::<f64>().unwrap())
        })
        .collect();
    let (mut outside_s, mut with_torque_s, mut outside_j, mut loss_j) = (0.0, 0.0, 0.0, 0.0);
    for (k, r) in records.iter().enumerate() {
        let dt = records.get(k + 1).map_or(0.0, |next| next[0] - r[0]);
        let [_, t, w, l] = *r;
        if t == 0.0 {
            continue;
        }
        let within = |line: &[f64; 3]| t >= line[1] && t <= line[2];
        let inside = t > 0.0
            && (lines.iter().any(|line| (line[0] - w).abs() < 1e-3 && within(line))
                || lines.windows(2).any(|p| p[0][0] < w && w < p[1][0] && within(&p[0]) && within(&p[1])));
        with_torque_s += dt;
        loss_j += l * dt;
        if !inside {
            outside_s += dt;
            outside_j += l * dt;
        }
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("sim/summary.json")).unwrap()).unwrap();
    let c = &summary["losses_outside_points"];
    let got = |k: &str| c[k].as_f64().unwrap();
    // trace.csv prints torque and speed to 4 decimals: a sample on a boundary may flip.
    assert!((got("time_s") - outside_s).abs() <= 1.0, "{} s against {outside_s} s", got("time_s"));
    assert!((got("with_torque_s") - with_torque_s).abs() < 1e-9);
    let share = 100.0 * outside_j / loss_j;
    assert!(
        (got("loss_energy_share_pct") - share).abs() < 0.2,
        "{} % against {share} %",
        got("loss_energy_share_pct")
    );
    assert!(got("loss_energy_share_pct") > 25.0);
}
