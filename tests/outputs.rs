//! What every bundled run writes, checked so that a change says what it changed.
//!
//! - **Numbers, not bytes**: the text outputs of the bundled runs (fit.json, summary.json,
//!   summary.csv, consumption.csv, the heads of loss_map.csv and trace.csv) are insta
//!   snapshots with every decimal number rounded to 10 significant digits, so that a changed
//!   coefficient shows as a readable diff of the value, and rounding in the last bits (another
//!   CPU, another summation order) does not. A missing snapshot fails (insta writes a
//!   `.snap.new` beside it); `INSTA_UPDATE=always cargo test --test outputs` re-records them
//!   when a change is meant to change them — review the diff of `tests/snapshots/`.
//! - **Reproducible bytes**: every output of the report-writing runs, PNG, SVG, xlsx and HTML
//!   included, is written twice and must be the same bytes both times.
//! - **Every bundled case runs**: each cycle with both models, both modes and both
//!   feed-forwards, `--cycle all`, each calibration variant on the bundled and public maps.
//!
//! `EVLD_RECORD_DOCS=1 cargo test --test outputs` (`just docs-figure`) copies the README's
//! figures from the runs' outputs into docs/.

mod common;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// One run of evld: a name (its output folder) and its arguments; `OUT` stands for the
/// output path.
struct Case {
    name: String,
    args: Vec<String>,
}

fn case(name: &str, args: &[&str]) -> Case {
    Case { name: name.to_owned(), args: args.iter().map(|&a| a.to_owned()).collect() }
}

/// Every bundled simulation: each cycle, model, mode and feed-forward, without a report.
fn simulate_cases() -> Vec<Case> {
    let mut all = Vec::new();
    for cycle in ["wltc_class3b", "wltc_class3a", "udds", "hwfet", "us06", "nedc"] {
        for model in ["1", "2"] {
            for mode in ["physics", "thesis"] {
                for feed_forward in ["road-load", "road-load-inertia"] {
                    let cycle_path = format!("data/cycles/{cycle}.csv");
                    let mut args = vec![
                        "simulate",
                        "--cycle",
                        &cycle_path,
                        "--model",
                        model,
                        "--feed-forward",
                        feed_forward,
                        "--out",
                        "OUT",
                        "--no-report",
                    ];
                    if mode == "thesis" {
                        args.push("--thesis");
                    }
                    all.push(case(&format!("simulate-{cycle}-m{model}-{mode}-{feed_forward}"), &args));
                }
            }
        }
    }
    all.push(case("simulate-all", &["simulate", "--cycle", "all", "--out", "OUT", "--no-report"]));
    all.push(case(
        "simulate-efficiency-from-map",
        &["simulate", "--efficiency-from", "map", "--model", "2", "--out", "OUT", "--no-report"],
    ));
    all
}

/// The bundled and public maps each calibration variant runs on.
const MAPS: [(&str, &[&str]); 4] = [
    ("standin-xlsx", &["data/motors/s3m3_standin.xlsx"]),
    (
        "standin-csv",
        &["data/motors/s3m3_standin_map.csv", "--envelope", "data/motors/s3m3_standin_envelope.csv"],
    ),
    (
        "pm25-grid",
        &[
            "data/motors/public/advisor_mc_pm25_grid.csv",
            "--envelope",
            "data/motors/public/advisor_mc_pm25_envelope.csv",
        ],
    ),
    ("prius-long", &["data/motors/public/advisor_mc_prius_jpn_long.csv"]),
];

/// Every calibration variant on every map of [`MAPS`], without a report.
fn calibrate_cases() -> Vec<Case> {
    let variants: [(&str, &[&str]); 4] = [
        ("default", &[]),
        ("regions2", &["--regions", "2"]),
        ("auto", &["--model", "auto"]),
        ("weights-cycle", &["--weights", "cycle"]),
    ];
    let mut all = Vec::new();
    for (map, map_args) in MAPS {
        for (variant, variant_args) in variants {
            let mut args = vec!["calibrate"];
            args.extend_from_slice(map_args);
            args.extend_from_slice(variant_args);
            args.extend_from_slice(&["--out", "OUT", "--no-report"]);
            all.push(case(&format!("calibrate-{map}-{variant}"), &args));
        }
    }
    all
}

/// The runs that write reports (figures, workbooks, HTML): their bytes must reproduce.
fn report_cases() -> Vec<Case> {
    vec![
        case("report-simulate-default", &["simulate", "--out", "OUT"]),
        case("report-calibrate-standin-xlsx-regions2", &["calibrate", "--regions", "2", "--out", "OUT"]),
        case(
            "report-calibrate-pm25-grid-regions2",
            &[
                "calibrate",
                "data/motors/public/advisor_mc_pm25_grid.csv",
                "--envelope",
                "data/motors/public/advisor_mc_pm25_envelope.csv",
                "--regions",
                "2",
                "--out",
                "OUT",
            ],
        ),
        case(
            "report-calibrate-prius-long-auto",
            &[
                "calibrate",
                "data/motors/public/advisor_mc_prius_jpn_long.csv",
                "--model",
                "auto",
                "--out",
                "OUT",
            ],
        ),
        case("report-tune-m1", &["tune", "--model", "1", "--out", "OUT/driver.toml"]),
    ]
}

/// Run every case into `outputs/<case name>`, two at a time (the machine has two cores).
fn run_all(cases: &[Case], outputs: &Path) {
    std::thread::scope(|scope| {
        for half in cases.chunks(cases.len().div_ceil(2).max(1)) {
            scope.spawn(move || {
                for c in half {
                    let out = outputs.join(&c.name);
                    let out_s = out.display().to_string();
                    let args: Vec<String> = c.args.iter().map(|a| a.replace("OUT", &out_s)).collect();
                    let o = Command::new(env!("CARGO_BIN_EXE_evld"))
                        .args(&args)
                        .current_dir(common::root())
                        .output()
                        .expect("evld runs");
                    assert!(
                        o.status.success(),
                        "{}: evld {} failed: {}",
                        c.name,
                        args.join(" "),
                        common::stderr(&o)
                    );
                }
            });
        }
    });
}

/// Every file under `dir`, as `/`-separated paths relative to `dir`, in name order.
fn files_under(dir: &Path) -> Vec<String> {
    fn walk(dir: &Path, base: &Path, out: &mut Vec<String>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, base, out);
            } else if let Ok(relative) = path.strip_prefix(base) {
                out.push(
                    relative
                        .components()
                        .map(|c| c.as_os_str().to_string_lossy())
                        .collect::<Vec<_>>()
                        .join("/"),
                );
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// `text` with every decimal number (one with a `.` or an exponent) rounded to 10 significant
/// digits and printed in Rust's shortest form; integers, names and punctuation unchanged.
/// Numbers below 1e-10 in magnitude are rounding residue (a continuity gap of 3e-12 W) and
/// print as 0.
fn rounded(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        let starts_number = bytes[i].is_ascii_digit()
            || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        if !starts_number || after_word {
            let c = text[i..].chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
            continue;
        }
        let mut j = i + 1;
        while j < bytes.len() && bytes[j].is_ascii_digit() {
            j += 1;
        }
        if j + 1 < bytes.len() && bytes[j] == b'.' && bytes[j + 1].is_ascii_digit() {
            j += 1;
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
        }
        if j < bytes.len() && (bytes[j] == b'e' || bytes[j] == b'E') {
            let mut k = j + 1;
            if k < bytes.len() && (bytes[k] == b'+' || bytes[k] == b'-') {
                k += 1;
            }
            if k < bytes.len() && bytes[k].is_ascii_digit() {
                while k < bytes.len() && bytes[k].is_ascii_digit() {
                    k += 1;
                }
                j = k;
            }
        }
        let token = &text[i..j];
        match token.parse::<f64>() {
            Ok(v) if token.contains(['.', 'e', 'E']) => {
                let r: f64 = format!("{v:.9e}").parse().unwrap_or(v);
                if r.abs() < 1e-10 {
                    out.push('0');
                } else {
                    out.push_str(&r.to_string());
                }
            }
            _ => out.push_str(token),
        }
        i = j;
    }
    out
}

/// The first `lines` lines of `text`.
fn head(text: &str, lines: usize) -> String {
    text.lines().take(lines).collect::<Vec<_>>().join("\n")
}

/// The text outputs of one case as one snapshot: each file under a `== name ==` line, CSVs
/// cut to their first 12 lines (their header and first rows), numbers [`rounded`].
fn text_outputs(dir: &Path, root_out: &Path) -> String {
    let mut text = String::new();
    for name in files_under(dir) {
        let Some(ext) = Path::new(&name).extension().and_then(|e| e.to_str()) else { continue };
        if !matches!(ext, "json" | "csv" | "toml") {
            continue;
        }
        let content = std::fs::read_to_string(dir.join(&name)).expect("a text output reads as UTF-8");
        let content = content
            .replace(&root_out.display().to_string(), "[OUT]")
            .replace(&common::root().display().to_string(), "[ROOT]")
            .replace('\\', "/");
        let shown = if ext == "csv" { head(&content, 12) } else { content };
        let _ = writeln!(text, "== {name} ==\n{}", rounded(&shown));
    }
    text
}

fn snapshot(name: &str, text: &str) {
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots/outputs"));
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!(name, text));
}

fn snapshot_cases(cases: &[Case]) {
    let temp = tempfile::tempdir().unwrap();
    run_all(cases, temp.path());
    for c in cases {
        let text = text_outputs(&temp.path().join(&c.name), temp.path());
        assert!(!text.is_empty(), "{}: no text output", c.name);
        snapshot(&c.name, &text);
    }
}

#[test]
fn rounding_keeps_ten_digits_and_leaves_words_alone() {
    assert_eq!(rounded("k_t 0.35000000000000003, 300.00000000004 w2 x1.5"), "k_t 0.35, 300 w2 x1.5");
    assert_eq!(rounded("[-1.23456789012e-5,3e-13,42,7.0]"), "[-0.0000123456789,0,42,7]");
    assert_eq!(rounded("\"a\": 1.5E3 ·ω"), "\"a\": 1500 ·ω");
}

#[test]
fn every_bundled_simulation_gives_its_recorded_numbers() {
    snapshot_cases(&simulate_cases());
}

#[test]
fn every_bundled_calibration_gives_its_recorded_numbers() {
    snapshot_cases(&calibrate_cases());
}

/// The README's figures: (a report case's output, its copy under docs/).
const DOCS_FIGURES: [(&str, &str); 4] = [
    ("report-calibrate-standin-xlsx-regions2/loss_maps.png", "docs/calibrate_loss_maps.png"),
    ("report-calibrate-standin-xlsx-regions2/efficiency_map.png", "docs/standin_efficiency_map.png"),
    (
        "report-calibrate-pm25-grid-regions2/measured_efficiency_map.png",
        "docs/pm25_measured_efficiency_map.png",
    ),
    ("report-calibrate-pm25-grid-regions2/efficiency_map.png", "docs/pm25_efficiency_map.png"),
];

#[test]
fn every_report_reproduces_its_bytes_and_its_numbers() {
    let cases = report_cases();
    let (first, second) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run_all(&cases, first.path());
    run_all(&cases, second.path());
    if std::env::var_os("EVLD_RECORD_DOCS").is_some() {
        for (output, doc) in DOCS_FIGURES {
            std::fs::copy(first.path().join(output), common::root().join(doc)).unwrap();
        }
    }
    let files = files_under(first.path());
    assert_eq!(files, files_under(second.path()), "the two runs wrote different files");
    let mut by_kind = BTreeMap::<String, usize>::new();
    let mut differing = Vec::new();
    for name in &files {
        let a = std::fs::read(first.path().join(name)).unwrap();
        let b = std::fs::read(second.path().join(name)).unwrap();
        if a != b {
            differing.push(name.clone());
        }
        let ext = Path::new(name).extension().map_or(String::new(), |e| e.to_string_lossy().into_owned());
        *by_kind.entry(ext).or_default() += 1;
    }
    assert!(differing.is_empty(), "not reproducible, two runs differ in: {differing:?}");
    for kind in ["png", "svg", "xlsx", "html", "json", "csv"] {
        assert!(by_kind.get(kind).copied().unwrap_or(0) > 0, "no {kind} output compared: {by_kind:?}");
    }
    for c in &cases {
        let text = text_outputs(&first.path().join(&c.name), first.path());
        snapshot(&c.name, &text);
    }
}
