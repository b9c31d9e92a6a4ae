//! The numbers of three bundled runs equal committed expected values to 1e-12 relative,
//! whatever the CPU: every number of fit.json and loss_map.csv of the stand-in and of ADVISOR's
//! pm25 map, and of summary.json and every tenth row of trace.csv of the default simulation,
//! parsed (not compared as bytes).
//!
//! The expected values are `tests/expected/CASE.json` (a number for each place, keyed by where
//! it is: `fit.json.regions[0].coefficients.k_t`, `loss_map.csv:r12:fitted_loss_w`). A missing
//! file, a missing or extra place, or a number off by more than 1e-12 of the size of the
//! numbers beside it (the largest of its JSON object or CSV row, itself included) fails: a
//! coefficient that is zero to rounding, like the stand-in's windage k_w ≈ 1e-10 beside
//! P_base = 300 W, is held to 1e-12 of 300, not of itself.
//! `EVLD_RECORD_EXPECTED=1 cargo test --test expected_values` re-records them when a change
//! is meant to change the numbers (review the diff).

mod common;

use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// The relative tolerance: rounding in the last bits passes, a changed result does not.
const RELATIVE: f64 = 1e-12;

/// A file whose numbers are held, and which rows of a CSV are kept (every `step`-th).
type HeldFile = (&'static str, usize);

/// Each case: its name, its arguments (`OUT` the output folder) and the files it holds.
const CASES: [(&str, &[&str], &[HeldFile]); 3] = [
    (
        "calibrate-standin",
        &["calibrate", "--no-report", "--out", "OUT"],
        &[("fit.json", 1), ("loss_map.csv", 1)],
    ),
    (
        "calibrate-pm25-grid",
        &[
            "calibrate",
            "data/motors/public/advisor_mc_pm25_grid.csv",
            "--envelope",
            "data/motors/public/advisor_mc_pm25_envelope.csv",
            "--no-report",
            "--out",
            "OUT",
        ],
        &[("fit.json", 1), ("loss_map.csv", 1)],
    ),
    (
        "simulate-default",
        &["simulate", "--no-report", "--out", "OUT"],
        &[("summary.json", 1), ("trace.csv", 10)],
    ),
];

/// Every number of a JSON value, keyed by its path.
fn json_numbers(prefix: &str, value: &Value, out: &mut BTreeMap<String, f64>) {
    match value {
        Value::Number(n) => {
            out.insert(prefix.to_owned(), n.as_f64().expect("a JSON number is an f64"));
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                json_numbers(&format!("{prefix}[{i}]"), item, out);
            }
        }
        Value::Object(fields) => {
            for (key, item) in fields {
                json_numbers(&format!("{prefix}.{key}"), item, out);
            }
        }
        Value::Null | Value::Bool(_) | Value::String(_) => {}
    }
}

/// Every numeric cell of every `step`-th data row of a CSV, keyed by row and column name.
fn csv_numbers(prefix: &str, text: &str, step: usize, out: &mut BTreeMap<String, f64>) {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = reader.headers().expect("a header").iter().map(str::to_owned).collect();
    for (r, record) in reader.records().enumerate().filter(|(r, _)| r % step == 0) {
        for (name, cell) in header.iter().zip(record.expect("a CSV row").iter()) {
            if let Ok(v) = cell.parse::<f64>() {
                out.insert(format!("{prefix}:r{}:{name}", r + 1), v);
            }
        }
    }
}

fn numbers_of(out: &Path, files: &[(&str, usize)]) -> BTreeMap<String, f64> {
    let mut all = BTreeMap::new();
    for &(file, step) in files {
        let text = std::fs::read_to_string(out.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        if Path::new(file).extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
            let value: Value = serde_json::from_str(&text).expect("valid JSON");
            json_numbers(file, &value, &mut all);
        } else {
            csv_numbers(file, &text, step, &mut all);
        }
    }
    all
}

/// The group a place belongs to: its JSON object (the path before the last `.`) or its CSV
/// row (`file:rN`).
fn group_of(place: &str) -> &str {
    match place.split_once(':') {
        Some((file, rest)) => &place[..file.len() + 1 + rest.split(':').next().unwrap_or("").len()],
        None => place.rsplit_once('.').map_or(place, |(group, _)| group),
    }
}

/// The places where `got` differs from `expected`, each with both numbers.
fn differences(expected: &BTreeMap<String, f64>, got: &BTreeMap<String, f64>) -> Vec<String> {
    let mut size: BTreeMap<&str, f64> = BTreeMap::new();
    for (place, &want) in expected {
        let s = size.entry(group_of(place)).or_insert(0.0);
        *s = s.max(want.abs());
    }
    let mut wrong = Vec::new();
    for (place, &want) in expected {
        let scale = size.get(group_of(place)).copied().unwrap_or(0.0).max(want.abs());
        match got.get(place) {
            None => wrong.push(format!("{place}: expected {want:e}, not written")),
            Some(&have) if (have - want).abs() > RELATIVE * scale.max(have.abs()) => {
                wrong.push(format!("{place}: expected {want:e}, got {have:e}"));
            }
            Some(_) => {}
        }
    }
    wrong.extend(got.keys().filter(|k| !expected.contains_key(*k)).map(|k| format!("{k}: not expected")));
    wrong
}

#[test]
fn bundled_runs_give_the_committed_numbers_to_1e_12() {
    let record = std::env::var_os("EVLD_RECORD_EXPECTED").is_some();
    let mut failures = Vec::new();
    for (name, args, files) in CASES {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = dir.path().join("out");
        let out_text = out.display().to_string();
        let args: Vec<&str> = args.iter().map(|&a| if a == "OUT" { out_text.as_str() } else { a }).collect();
        let o = common::evld(&common::root(), &args);
        assert!(o.status.success(), "{name}: {}", common::stderr(&o));
        let got = numbers_of(&out, files);
        let path = common::root().join("tests/expected").join(format!("{name}.json"));
        if record {
            let map: Map<String, Value> = got.iter().map(|(k, &v)| (k.clone(), Value::from(v))).collect();
            std::fs::create_dir_all(path.parent().expect("a folder")).expect("tests/expected");
            std::fs::write(&path, serde_json::to_string_pretty(&Value::Object(map)).expect("JSON") + "\n")
                .expect("expected values written");
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&path) else {
            failures.push(format!("{name}: no {} (EVLD_RECORD_EXPECTED=1 records it)", path.display()));
            continue;
        };
        let expected: BTreeMap<String, f64> = serde_json::from_str(&text).expect("expected values parse");
        let wrong = differences(&expected, &got);
        if !wrong.is_empty() {
            let shown: Vec<&String> = wrong.iter().take(20).collect();
            failures.push(format!(
                "{name}: {} of {} numbers differ:\n  {}",
                wrong.len(),
                expected.len(),
                shown.iter().map(|s| s.as_str()).collect::<Vec<_>>().join("\n  ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_comparison_catches_a_changed_a_missing_and_an_extra_number() {
    let expected: BTreeMap<String, f64> = [("a".to_owned(), 1.0), ("b".to_owned(), 2.0)].into();
    let mut got = expected.clone();
    assert!(differences(&expected, &got).is_empty());
    got.insert("a".to_owned(), 1.0 + 1e-15);
    assert!(differences(&expected, &got).is_empty(), "rounding in the last bits passes");
    got.insert("a".to_owned(), 1.0 + 1e-9);
    got.remove("b");
    got.insert("c".to_owned(), 3.0);
    assert_eq!(differences(&expected, &got).len(), 3);
    // A near-zero number is held to the size of the numbers beside it.
    let beside: BTreeMap<String, f64> =
        [("fit.json.c.p_base_w".to_owned(), 300.0), ("fit.json.c.k_w".to_owned(), 1e-10)].into();
    let mut moved = beside.clone();
    moved.insert("fit.json.c.k_w".to_owned(), 1e-10 + 1e-13);
    assert!(differences(&beside, &moved).is_empty());
    moved.insert("fit.json.c.k_w".to_owned(), 1e-10 + 1e-8);
    assert_eq!(differences(&beside, &moved).len(), 1);
    assert_eq!(group_of("loss_map.csv:r12:fitted_loss_w"), "loss_map.csv:r12");
    assert_eq!(group_of("fit.json.regions[0].coefficients.k_t"), "fit.json.regions[0].coefficients");
}
