//! The console's tables under snapshot tests: what a user reads on stdout after each command
//! on the bundled data (paths filtered out). `INSTA_UPDATE=always cargo test --test console`
//! re-records them when a change is meant to change them (review the diff of `tests/snapshots/`).

mod common;

use std::path::Path;

/// Run evld from the repository root with `OUT` replaced by a temporary folder; return stdout.
fn console(args: &[&str]) -> String {
    let temp = tempfile::tempdir().unwrap();
    let out = temp.path().join("out").display().to_string();
    let args: Vec<String> = args.iter().map(|a| a.replace("OUT", &out)).collect();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_evld"))
        .args(&args)
        .current_dir(common::root())
        .output()
        .unwrap();
    assert!(o.status.success(), "evld {}: {}", args.join(" "), common::stderr(&o));
    common::stdout(&o).replace(&out, "[OUT]").replace(&common::root().display().to_string(), "[ROOT]")
}

fn check(name: &str, args: &[&str]) {
    let text = console(args);
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots"));
    settings.set_prepend_module_to_snapshot(false);
    // Separators are Windows' or Unix's.
    settings.add_filter(r"\\", "/");
    settings.bind(|| insta::assert_snapshot!(name, text));
}

#[test]
fn simulate_prints_table_5() {
    check("simulate_model1", &["simulate", "--out", "OUT", "--no-report"]);
    check("simulate_model2_thesis", &["simulate", "--model", "2", "--thesis", "--out", "OUT", "--no-report"]);
}

#[test]
fn simulate_all_prints_one_row_per_cycle() {
    check("simulate_all", &["simulate", "--cycle", "all", "--out", "OUT", "--no-report"]);
}

#[test]
fn calibrate_prints_coefficients_and_statistics() {
    check("calibrate_standin", &["calibrate", "--out", "OUT", "--no-report"]);
    check("calibrate_standin_two_regions", &["calibrate", "--regions", "2", "--out", "OUT", "--no-report"]);
    check(
        "calibrate_pm25_auto",
        &[
            "calibrate",
            "data/motors/public/advisor_mc_pm25_grid.csv",
            "--envelope",
            "data/motors/public/advisor_mc_pm25_envelope.csv",
            "--model",
            "auto",
            "--out",
            "OUT",
            "--no-report",
        ],
    );
}

#[test]
fn tune_prints_both_sets_of_gains() {
    check("tune_model1", &["tune", "--out", "OUT/driver.toml"]);
}
