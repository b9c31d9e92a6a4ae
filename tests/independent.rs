//! evld's shape-constrained fit against an independent one (issue 23): on every public map
//! with its envelope, `tools/independent_cubic.py` builds the efficiency-weighted, monotone,
//! one-region cubic from evld's loss_map.csv and fit.json by itself and solves it with
//! clarabel's Python package, all of the check grid's requirements in one QP.
//!
//! - A second method for the same optimum: evld's cutting-plane solution and the one-QP
//!   solution reach the same objective (to 1e-6), so evld's constrained fit is optimal.
//! - `--model auto` is within 1.15× of that cubic's efficiency RMSE.
//!
//! It needs a Python with numpy, scipy and clarabel: `EVLD_PYTHON` names it (`.ci/run` makes
//! one in a venv). Without `EVLD_PYTHON` the test is ignored, and `cargo test` lists it so
//! with the reason (build.rs); with it, a Python without those packages fails the test.

mod common;

use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// `EVLD_PYTHON`, which must have numpy, scipy and clarabel.
fn python() -> String {
    let python = std::env::var("EVLD_PYTHON").expect("EVLD_PYTHON names the Python (build.rs)");
    let ok = Command::new(&python)
        .args(["-c", "import numpy, scipy, clarabel"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(ok, "EVLD_PYTHON={python} cannot import numpy, scipy and clarabel");
    python
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The efficiency RMSE over all regions of a fit.json [pp].
fn efficiency_rmse(fit: &Value) -> f64 {
    let regions = fit["regions"].as_array().unwrap();
    let n: f64 = regions.iter().map(|r| r["points"].as_f64().unwrap()).sum();
    let sum: f64 = regions
        .iter()
        .map(|r| r["efficiency_rmse_pct_points"].as_f64().unwrap().powi(2) * r["points"].as_f64().unwrap())
        .sum();
    (sum / n).sqrt()
}

#[test]
#[cfg_attr(not(evld_python), ignore = "needs a Python with numpy, scipy and clarabel: set EVLD_PYTHON")]
fn the_constrained_cubic_is_the_independent_optimum_and_auto_is_within_15_pct_of_it() {
    let python = python();
    let temp = tempfile::tempdir().unwrap();
    let public = common::data("data/motors/public");
    let mut compared = 0;
    for motor in ["ac25", "ac59", "pm100_uqm", "pm25", "pm32", "prius_jpn"] {
        let map = public.join(format!("advisor_mc_{motor}_grid.csv")).display().to_string();
        let env = public.join(format!("advisor_mc_{motor}_envelope.csv")).display().to_string();
        let cubic = temp.path().join(format!("{motor}-poly3"));
        let auto = temp.path().join(format!("{motor}-auto"));
        for (out, extra) in [
            (&cubic, ["--model", "poly3", "--regions", "1", "--weights", "efficiency"].as_slice()),
            (&auto, ["--model", "auto"].as_slice()),
        ] {
            let mut args = vec!["calibrate", &map, "--envelope", &env, "--no-report", "--out"];
            let out_s = out.display().to_string();
            args.push(&out_s);
            args.extend_from_slice(extra);
            let o = common::evld(&common::root(), &args);
            assert!(o.status.success(), "{motor}: {}", common::stderr(&o));
        }
        let o = Command::new(&python)
            .arg(common::data("tools/independent_cubic.py"))
            .arg(&cubic)
            .output()
            .unwrap();
        assert!(o.status.success(), "{motor}: {}", common::stderr(&o));
        let independent: Value = serde_json::from_slice(&o.stdout).unwrap();
        let fit = json(&cubic.join("fit.json"));
        // evld's coefficients in the independent problem (built from the CSV's rounded
        // numbers): feasible, and as good as its one-QP optimum.
        let ours = independent["objective_of_evld"].as_f64().unwrap();
        let theirs = independent["objective"].as_f64().unwrap();
        assert!(
            (ours - theirs).abs() <= 1e-6 * theirs,
            "{motor}: evld's objective {ours} vs the one-QP optimum {theirs}"
        );
        let slack = independent["min_slack_of_evld_w"].as_f64().unwrap();
        assert!(slack >= -1e-6, "{motor}: evld's solution breaks a requirement by {slack} W");
        assert!(
            fit["model"]["certified"]["holds"] == true
                && fit["diagnostics"]["shape"]["min_loss_w"].as_f64().unwrap() > 0.0
        );
        let reference = independent["efficiency_rmse_pct_points"].as_f64().unwrap();
        let chosen = efficiency_rmse(&json(&auto.join("fit.json")));
        assert!(
            chosen <= 1.15 * reference,
            "{motor}: auto {chosen} pp against the independent cubic's {reference} pp"
        );
        eprintln!(
            "{motor}: auto {chosen:.3} pp, independent cubic {reference:.3} pp, objectives {ours:.9e} / {theirs:.9e}"
        );
        compared += 1;
    }
    assert_eq!(compared, 6);
}
