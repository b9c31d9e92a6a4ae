//! Byte identity of every bundled run's outputs.
//!
//! Runs the built `evld` over every bundled case — `simulate` on each bundled cycle with both
//! models, both modes and both feed-forwards (trace.csv, summary.json), the default run with
//! its report, `--cycle all`, `--efficiency-from map`; `calibrate` on the stand-in and two
//! public maps with one and two regions, `--model auto` and `--weights cycle` (fit.json,
//! loss_map.csv, the datasheets, the report); `tune` for both models — and compares the SHA-256
//! of every output file with `tests/byte_identity.sha256`.
//!
//! A change that is meant to change no output (a restructuring) must pass it unchanged. A
//! change that is meant to change outputs re-records the manifest in the same commit, so that
//! the diff of the manifest shows which outputs changed:
//!
//! ```text
//! EVLD_RECORD_OUTPUTS=1 cargo test --test byte_identity
//! ```
//!
//! `EVLD_KEEP_OUTPUTS=DIR` keeps the outputs in DIR for comparing them file by file (the
//! manifest is in `sha256sum` format: `cd DIR && sha256sum -c …/tests/byte_identity.sha256`).
//!
//! A manifest holds on the instruction-set levels it was recorded on (its first line, `# recorded
//! on x86-64-v4, x86-64-v3`): faer's factorisations and singular values can take other SIMD
//! paths, with other last bits, on another level. `tests/byte_identity.sha256` is the manifest
//! of the levels it names; `tests/byte_identity.<level>.sha256` would hold a level whose bytes
//! differ. On a level with no manifest the test runs every case, checks that each succeeds,
//! and says that the bytes were not compared.
//!
//! `EVLD_RECORD_OUTPUTS=1` (outputs changed on purpose) writes `tests/byte_identity.sha256` for
//! this level alone and deletes any other level's manifest, which no longer holds.
//! `EVLD_RECORD_OUTPUTS=level` adds this level, for outputs shown to be those of a commit whose
//! manifest passes (`EVLD_KEEP_OUTPUTS` of both commits on this level, compared with
//! `diff -r`): to the main manifest's first line when the bytes are the same, else as its own
//! file.

mod common;

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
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

fn cases() -> Vec<Case> {
    let mut all = Vec::new();
    for cycle in ["wltc_class3b", "wltc_class3a", "udds", "hwfet", "us06", "nedc"] {
        for model in ["1", "2"] {
            for thesis in [false, true] {
                for feed_forward in ["road-load", "road-load-inertia"] {
                    let mode = if thesis { "thesis" } else { "physics" };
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
                    if thesis {
                        args.push("--thesis");
                    }
                    all.push(case(&format!("simulate-{cycle}-m{model}-{mode}-{feed_forward}"), &args));
                }
            }
        }
    }
    all.push(case("simulate-default-report", &["simulate", "--out", "OUT"]));
    all.push(case("simulate-all", &["simulate", "--cycle", "all", "--out", "OUT", "--no-report"]));
    all.push(case(
        "simulate-efficiency-from-map",
        &["simulate", "--efficiency-from", "map", "--model", "2", "--out", "OUT", "--no-report"],
    ));
    let maps: [(&str, &[&str]); 4] = [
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
    let variants: [(&str, &[&str]); 4] = [
        ("default", &[]),
        ("regions2", &["--regions", "2"]),
        ("auto", &["--model", "auto"]),
        ("weights-cycle", &["--weights", "cycle"]),
    ];
    for (map, map_args) in maps {
        for (variant, variant_args) in variants {
            let mut args = vec!["calibrate"];
            args.extend_from_slice(map_args);
            args.extend_from_slice(variant_args);
            args.extend_from_slice(&["--out", "OUT"]);
            all.push(case(&format!("calibrate-{map}-{variant}"), &args));
        }
    }
    all.push(case("tune-m1", &["tune", "--model", "1", "--out", "OUT/driver.toml"]));
    all.push(case("tune-m2", &["tune", "--model", "2", "--out", "OUT/driver.toml"]));
    all
}

/// Every file under `dir`, as paths relative to `base` with `/` separators.
fn files_under(dir: &Path, base: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files_under(&path, base, out);
        } else if let Ok(relative) = path.strip_prefix(base) {
            out.push(relative.to_path_buf());
        }
    }
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().fold(String::with_capacity(64), |mut s, b| {
        use std::fmt::Write as _;
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// Run every case into `outputs` and return (relative path → SHA-256).
fn run_all(outputs: &Path) -> BTreeMap<String, String> {
    let cases = cases();
    // Two at a time: the machine has two cores, and each run is one process.
    std::thread::scope(|scope| {
        for half in cases.chunks(cases.len().div_ceil(2)) {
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
    let mut files = Vec::new();
    files_under(outputs, outputs, &mut files);
    files
        .into_iter()
        .map(|relative| {
            let bytes = std::fs::read(outputs.join(&relative)).expect("output readable");
            let name =
                relative.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/");
            (name, sha256_hex(&bytes))
        })
        .collect()
}

/// The x86-64 microarchitecture level of this CPU, as faer's and pulp's dispatch sees it.
fn instruction_set_level() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! has {
            ($feature:tt) => {
                std::is_x86_feature_detected!($feature)
            };
        }
        let v3 =
            has!("avx2") && has!("fma") && has!("bmi1") && has!("bmi2") && has!("lzcnt") && has!("movbe");
        let v4 = v3
            && has!("avx512f")
            && has!("avx512bw")
            && has!("avx512cd")
            && has!("avx512dq")
            && has!("avx512vl");
        if v4 {
            "x86-64-v4"
        } else if v3 {
            "x86-64-v3"
        } else {
            "x86-64"
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        std::env::consts::ARCH
    }
}

/// The main manifest (of the levels its first line names).
fn manifest_path() -> PathBuf {
    common::root().join("tests/byte_identity.sha256")
}

/// The manifest of `level` when its bytes differ from the main one's.
fn level_manifest_path(level: &str) -> PathBuf {
    common::root().join(format!("tests/byte_identity.{level}.sha256"))
}

/// The levels a manifest's first line names.
fn recorded_on(manifest: &str) -> Vec<&str> {
    manifest
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("# recorded on "))
        .map(|levels| levels.split(", ").collect())
        .unwrap_or_default()
}

/// The manifest recorded on `level`, if any: the main one, or the level's own.
fn manifest_for(level: &str) -> Option<String> {
    [manifest_path(), level_manifest_path(level)]
        .into_iter()
        .filter_map(|path| std::fs::read_to_string(path).ok())
        .find(|text| recorded_on(text).contains(&level))
}

fn render(levels: &[&str], hashes: &BTreeMap<String, String>) -> String {
    use std::fmt::Write as _;
    let header = format!("# recorded on {}\n", levels.join(", "));
    hashes.iter().fold(header, |mut s, (name, hash)| {
        let _ = writeln!(s, "{hash}  {name}");
        s
    })
}

fn parse(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_once("  "))
        .map(|(hash, name)| (name.to_owned(), hash.to_owned()))
        .collect()
}

/// `EVLD_RECORD_OUTPUTS=level`: this level's outputs join the main manifest when they are its
/// bytes, or get their own file.
fn add_level(level: &str, hashes: &BTreeMap<String, String>) {
    let main = std::fs::read_to_string(manifest_path()).unwrap_or_default();
    let mut levels = recorded_on(&main);
    if parse(&main) == *hashes {
        if !levels.contains(&level) {
            levels.push(level);
        }
        std::fs::write(manifest_path(), render(&levels, hashes)).unwrap();
    } else {
        std::fs::write(level_manifest_path(level), render(&[level], hashes)).unwrap();
    }
}

/// `EVLD_RECORD_OUTPUTS=1`: the outputs changed; the main manifest holds this level's alone.
fn record(level: &str, hashes: &BTreeMap<String, String>) {
    for entry in std::fs::read_dir(common::root().join("tests")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("byte_identity.") && name.ends_with(".sha256") && name != "byte_identity.sha256" {
            std::fs::remove_file(common::root().join("tests").join(name)).unwrap();
        }
    }
    std::fs::write(manifest_path(), render(&[level], hashes)).unwrap();
}

/// The README's figures: (a case's output, its copy under docs/). `just docs-figure`
/// (`EVLD_RECORD_DOCS=1 cargo test --test byte_identity`) copies them; the test holds the
/// copies to the outputs, byte for byte.
const DOCS_FIGURES: [(&str, &str); 4] = [
    ("calibrate-standin-xlsx-regions2/loss_maps.png", "docs/calibrate_loss_maps.png"),
    ("calibrate-standin-xlsx-regions2/efficiency_map.png", "docs/standin_efficiency_map.png"),
    ("calibrate-pm25-grid-regions2/measured_efficiency_map.png", "docs/pm25_measured_efficiency_map.png"),
    ("calibrate-pm25-grid-regions2/efficiency_map.png", "docs/pm25_efficiency_map.png"),
];

#[test]
fn every_bundled_run_gives_the_recorded_bytes() {
    let temp = tempfile::tempdir().unwrap();
    let keep = std::env::var_os("EVLD_KEEP_OUTPUTS").map(PathBuf::from);
    let outputs = keep.clone().unwrap_or_else(|| temp.path().to_path_buf());
    if keep.is_some() {
        let _ = std::fs::remove_dir_all(&outputs);
        std::fs::create_dir_all(&outputs).unwrap();
    }
    let hashes = run_all(&outputs);
    assert!(hashes.len() > 150, "only {} outputs", hashes.len());
    if std::env::var_os("EVLD_RECORD_DOCS").is_some() {
        for (output, doc) in DOCS_FIGURES {
            std::fs::copy(outputs.join(output), common::root().join(doc)).unwrap();
        }
        return;
    }
    let level = instruction_set_level();
    match std::env::var("EVLD_RECORD_OUTPUTS").as_deref() {
        Ok("level") => return add_level(level, &hashes),
        Ok(_) => return record(level, &hashes),
        Err(_) => {}
    }
    let Some(manifest) = manifest_for(level) else {
        eprintln!(
            "note: no manifest in tests/ was recorded on {level}, this CPU's level: every case ran and \
             succeeded, the bytes were not compared"
        );
        return;
    };
    let recorded = parse(&manifest);
    let mut differences = Vec::new();
    for (output, doc) in DOCS_FIGURES {
        let made = std::fs::read(outputs.join(output)).unwrap();
        if std::fs::read(common::root().join(doc)).ok().as_ref() != Some(&made) {
            differences.push(format!(
                "{doc} is not {output}: regenerate the README's figures with `just docs-figure`"
            ));
        }
    }
    for (name, hash) in &hashes {
        match recorded.get(name) {
            Some(r) if r == hash => {}
            Some(_) => differences.push(format!("changed: {name}")),
            None => differences.push(format!("new:     {name}")),
        }
    }
    for name in recorded.keys().filter(|n| !hashes.contains_key(*n)) {
        differences.push(format!("missing: {name}"));
    }
    assert!(
        differences.is_empty(),
        "{} of {} outputs differ from the {level} manifest in tests/ (re-record with \
         EVLD_RECORD_OUTPUTS=1 only when the change is meant to change them):\n{}",
        differences.len(),
        hashes.len(),
        differences.join("\n")
    );
}
