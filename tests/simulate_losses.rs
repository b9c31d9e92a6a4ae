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
            let fitted = evld_io::read_fit_json(&fit_json).unwrap();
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
    assert!(common::stderr(&o).contains("bad.json: no `basis_terms`"), "{}", common::stderr(&o));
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
