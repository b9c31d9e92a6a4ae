//! Nothing lost, nothing trusted: no command replaces one of its own inputs (by any name) or
//! a device; special files are refused before they are opened; a map a fit.json names is
//! read only when it is the file the fit was made from.

mod common;

use std::fmt::Write as _;

use common::{assert_fails_with, data, evld};
use std::path::Path;

/// An edit of a fit.json's JSON.
type Edit = fn(&mut serde_json::Value);

fn sha(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

/// `evld ARGS` in `dir` exits 2 naming `needles`, within 10 s, and leaves `kept` as it was.
fn refused_and_kept(dir: &Path, args: &[&str], kept: &Path, needles: &[&str]) {
    let before = sha(kept);
    let start = std::time::Instant::now();
    let o = evld(dir, args);
    assert!(start.elapsed().as_secs() < 10, "{args:?} took {:?}", start.elapsed());
    assert_fails_with(&o, needles);
    assert!(sha(kept) == before, "{args:?} changed {}", kept.display());
}

#[test]
fn no_command_replaces_its_own_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    let o = evld(d, &["calibrate", &map, "--no-report", "--out", "D"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let replaces = "is also an input of this run";
    refused_and_kept(
        d,
        &["calibrate", "D/loss_map.csv", "--no-report", "--out", "D"],
        &d.join("D/loss_map.csv"),
        &["D/loss_map.csv", replaces, "nothing was written"],
    );
    refused_and_kept(
        d,
        &["export", "D/fit.json", "--to", "json", "--out", "D/fit.json"],
        &d.join("D/fit.json"),
        &[replaces],
    );
    refused_and_kept(
        d,
        &["scale", "D/fit.json", "--torque-factor", "1.2", "--out", "D"],
        &d.join("D/fit.json"),
        &[replaces],
    );
    let cycle = data("data/cycles/udds.csv").display().to_string();
    let o = evld(d, &["simulate", "--cycle", &cycle, "--no-report", "--out", "S"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    refused_and_kept(
        d,
        &["simulate", "--cycle", "S/trace.csv", "--no-report", "--out", "S"],
        &d.join("S/trace.csv"),
        &[replaces],
    );
    std::fs::copy(data("data/vehicles/thesis_city_car.toml"), d.join("car.toml")).unwrap();
    refused_and_kept(
        d,
        &["tune", "--vehicle", "car.toml", "--out", "car.toml"],
        &d.join("car.toml"),
        &[replaces],
    );
    // The same file by another name: a symbolic link, a hard link, a path through `..`.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(d.join("D/fit.json"), d.join("link.json")).unwrap();
        refused_and_kept(
            d,
            &["export", "link.json", "--to", "json", "--out", "D/fit.json"],
            &d.join("D/fit.json"),
            &["the same file as link.json"],
        );
        std::fs::hard_link(d.join("car.toml"), d.join("hard.toml")).unwrap();
        refused_and_kept(
            d,
            &["tune", "--vehicle", "car.toml", "--out", "hard.toml"],
            &d.join("car.toml"),
            &["the same file as car.toml"],
        );
    }
    refused_and_kept(
        d,
        &["export", "D/fit.json", "--to", "json", "--out", "S/../D/fit.json"],
        &d.join("D/fit.json"),
        &["the same file as D/fit.json"],
    );
    // A device is not an output.
    #[cfg(unix)]
    refused_and_kept(
        d,
        &["export", "D/fit.json", "--to", "json", "--out", "/dev/null"],
        &d.join("D/fit.json"),
        &["/dev/null: is a character device"],
    );
    // No temporary is left beside the outputs.
    for folder in ["D", "S", "."] {
        for entry in std::fs::read_dir(d.join(folder)).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.starts_with(".evld-"), "{folder}/{name} left behind");
        }
    }
}

#[cfg(unix)]
#[test]
fn special_files_are_refused_before_they_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fifo = d.join("map.csv");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let start = std::time::Instant::now();
    assert_fails_with(
        &evld(d, &["calibrate", "map.csv"]),
        &["map.csv: is a FIFO (named pipe), not a file evld can read"],
    );
    assert_fails_with(&evld(d, &["simulate", "--cycle", "map.csv"]), &["is a FIFO"]);
    assert_fails_with(&evld(d, &["simulate", "--vehicle", "map.csv"]), &["is a FIFO"]);
    assert_fails_with(
        &evld(d, &["--max-input-mb", "1", "calibrate", "/dev/zero"]),
        &["/dev/zero: is a character device"],
    );
    assert_fails_with(
        &evld(d, &["simulate", "--cycle", "/dev/urandom"]),
        &["/dev/urandom: is a character device"],
    );
    assert_fails_with(
        &evld(d, &["scale", "/dev/zero", "--torque-factor", "2"]),
        &["/dev/zero: is a character device"],
    );
    assert!(start.elapsed().as_secs() < 10, "{:?}", start.elapsed());
}

/// A fit.json names its map; `--efficiency-from map` reads it only when its bytes are the
/// ones the fit.json hashed: never /etc/passwd, never a device, and no line of either echoed.
#[test]
fn a_map_a_fit_json_names_is_read_only_when_it_is_the_fitted_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    let o = evld(d, &["calibrate", &map, "--no-report", "--out", "D"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let mut fit: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("D/fit.json")).unwrap()).unwrap();
    let other = d.join("other.csv");
    std::fs::write(&other, "speed_rpm,torque_nm,efficiency_pct\nroot:x:0:0:root:/root:/bin/bash,1,2\n")
        .unwrap();
    for (path, needle) in [
        (other.display().to_string(), "not the map the fit.json was fitted to"),
        ("/dev/zero".to_owned(), "/dev/zero: is a character device"),
    ] {
        fit["input"]["path"] = serde_json::Value::String(path);
        std::fs::write(d.join("edited.json"), serde_json::to_vec(&fit).unwrap()).unwrap();
        let args = [
            "simulate",
            "--losses",
            "edited.json",
            "--efficiency-from",
            "map",
            "--gear-ratio",
            "auto",
            "--no-report",
            "--out",
            "S",
        ];
        let text = assert_fails_with(&evld(d, &args), &[needle]);
        assert!(!text.contains("root:x"), "{text}");
    }
}

/// A run killed while it writes (SIGTERM, as a scheduler sends) leaves no temporary and its
/// previous outputs as they were.
#[cfg(unix)]
#[test]
fn a_killed_run_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = evld(d, &["simulate", "--no-report", "--out", "S"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let before = sha(&d.join("S/trace.csv"));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_evld"))
        .current_dir(common::root())
        .args(["simulate", "--no-report", "--out"])
        .arg(d.join("S"))
        .env("EVLD_PAUSE_AFTER_FILES", "1")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let temporaries = || {
        std::fs::read_dir(d.join("S"))
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(".evld-"))
            .count()
    };
    let start = std::time::Instant::now();
    while temporaries() == 0 {
        assert!(start.elapsed().as_secs() < 20, "no temporary was staged");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(
        std::process::Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert_eq!(temporaries(), 0, "a temporary was left");
    assert!(sha(&d.join("S/trace.csv")) == before, "the previous trace.csv changed");
}

/// A hand-edited fit.json is validated like a map, by every command that reads one (here
/// `export` and `simulate --losses`): each case exits 2 naming the key.
#[test]
fn a_hand_edited_fit_json_is_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = evld(&common::root(), &["calibrate", "--no-report", "--out", &d.join("D").display().to_string()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let fit: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("D/fit.json")).unwrap()).unwrap();
    let cases: [(&str, Edit, &str); 12] = [
        (
            "negative k_t",
            |f| f["model"]["regions"][0]["coefficients"]["k_t"] = (-5.0).into(),
            "`model.regions[0].coefficients.k_t` = -5",
        ),
        (
            "negative p_base",
            |f| f["model"]["regions"][0]["coefficients"]["p_base_w"] = (-1e6).into(),
            "is held ≥ 0",
        ),
        (
            "huge coefficient",
            |f| f["model"]["regions"][0]["coefficients"]["k_i"] = 1e308.into(),
            "not a motor's loss",
        ),
        (
            "huge exponent",
            |f| f["model"]["terms"][1]["torque_exponent"] = 1e308.into(),
            "exponents lie in 0 to 8",
        ),
        (
            "negative exponent",
            |f| f["model"]["terms"][2]["speed_exponent"] = (-1.0).into(),
            "`model.terms[2].speed_exponent` = -1",
        ),
        ("no terms", |f| f["model"]["terms"] = serde_json::json!([]), "a lossless motor"),
        ("schema 2", |f| f["schema_version"] = 2.into(), "`schema_version` 2"),
        ("schema as text", |f| f["schema_version"] = "1".into(), "`schema_version` \"1\""),
        ("no schema", |f| drop(f.as_object_mut().unwrap().remove("schema_version")), "no `schema_version`"),
        ("unknown family", |f| f["model"]["family"] = "magic".into(), "`model.family` `magic`"),
        (
            "family and terms disagree",
            |f| f["model"]["family"] = "polito".into(),
            "`model.family` `polito` has the terms",
        ),
        (
            "copies disagree",
            |f| f["regions"][0]["coefficients"]["k_t"] = 3.5.into(),
            "the two copies of the fit disagree",
        ),
    ];
    for (_what, edit, needle) in cases {
        let mut edited = fit.clone();
        edit(&mut edited);
        std::fs::write(d.join("edited.json"), serde_json::to_vec_pretty(&edited).unwrap()).unwrap();
        for args in [
            &["export", "edited.json", "--to", "json", "--out", "model.json"][..],
            &["simulate", "--losses", "edited.json", "--no-report", "--out", "S"][..],
        ] {
            let o = evld(d, args);
            assert_fails_with(&o, &["edited.json", needle]);
        }
    }
    assert!(!d.join("model.json").exists() && !d.join("S").exists(), "nothing was written");
    // The fit as calibrate wrote it reads.
    let o = evld(d, &["export", "D/fit.json", "--to", "json", "--out", "model.json"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

/// Work that a flag makes unbounded is refused before anything is allocated, with the cap
/// and the request in the message (each once took gigabytes and aborted).
#[test]
fn absurd_grids_and_sweeps_are_refused_before_they_are_built() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let root = common::root();
    let out = d.join("C").display().to_string();
    let start = std::time::Instant::now();
    assert_fails_with(
        &evld(&root, &["calibrate", "--grid-step-nm", "1e-9", "--no-report", "--out", &out]),
        &["--grid-step-nm", "more than 1e6 cells"],
    );
    let o = evld(&root, &["calibrate", "--no-report", "--out", &out]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let fit = d.join("C/fit.json").display().to_string();
    let lut = d.join("lut").display().to_string();
    assert_fails_with(
        &evld(&root, &["export", &fit, "--to", "lut-csv", "--grid-step-nm", "1e-9", "--out", &lut]),
        &["over 10⁶ cells"],
    );
    assert_fails_with(
        &evld(&root, &["sweep", "--gear-ratio", "1:100:0.001", "--mass-kg", "500:100000:1", "--out", &lut]),
        &["99001 gear_ratio × 99501 mass_kg points", "more than 100000"],
    );
    assert!(start.elapsed().as_secs() < 10, "{:?}", start.elapsed());
    assert!(!d.join("lut").exists());
}

/// Physical nonsense is not printed as a clean result: a car that does not move has no
/// consumption (and is never a sweep's best), a battery that cannot give the power asked
/// says so, a car without wheels or of 1e300 kg is refused naming the key.
#[test]
fn physical_nonsense_is_said_or_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let car = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    // A 900-tonne car on an 81 N·m motor: it does not move.
    std::fs::write(d.join("stuck.toml"), car.replace("vehicle_kg = 700.0", "vehicle_kg = 900000.0")).unwrap();
    let o = evld(d, &["simulate", "--vehicle", "stuck.toml", "--no-report", "--out", "S"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = format!("{}{}", common::stdout(&o), common::stderr(&o));
    assert!(text.contains("it did not move, and has no consumption"), "{text}");
    assert!(text.contains("— (the car did not move)"), "{text}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("S/summary.json")).unwrap()).unwrap();
    assert!(summary["consumption_wh_per_km"].is_null() && summary["range_km"].is_null(), "{summary}");
    let o =
        evld(d, &["sweep", "--vehicle", "stuck.toml", "--gear-ratio", "8:9:1", "--no-report", "--out", "W"]);
    let text = format!("{}{}", common::stdout(&o), common::stderr(&o));
    assert!(!text.contains("best"), "a car that did not move is no best: {text}");
    // A 5 Ω pack of 350 V gives at most 6.1 kW.
    std::fs::write(
        d.join("weak.toml"),
        car.replace("internal_resistance_ohm = 0.1", "internal_resistance_ohm = 5"),
    )
    .unwrap();
    let o = evld(d, &["simulate", "--vehicle", "weak.toml", "--no-report", "--out", "S"]);
    assert!(
        common::stderr(&o).contains("the battery cannot deliver the power asked for")
            && common::stderr(&o).contains("6.1 kW"),
        "{}",
        common::stderr(&o)
    );
    // --strict refuses the run (exit 2, nothing written), and each --cycle all row that had it.
    let o = evld(d, &["simulate", "--vehicle", "weak.toml", "--strict", "--no-report", "--out", "strict"]);
    assert_eq!(o.status.code(), Some(2), "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("the battery cannot deliver")
            && common::stderr(&o).contains("(--strict; nothing written)"),
        "{}",
        common::stderr(&o)
    );
    assert!(!d.join("strict").exists());
    let o = evld(
        d,
        &["simulate", "--vehicle", "weak.toml", "--cycle", "all", "--strict", "--no-report", "--out", "all"],
    );
    // Every bundled cycle asks more than 6.1 kW somewhere: none has figures, each says why.
    assert_eq!(o.status.code(), Some(2));
    let text = common::stderr(&o);
    assert!(
        text.contains("wltc_class3b: the battery cannot deliver the power asked for")
            && text.contains("6.1 kW (350 V, 5 Ω); there the figures assume a battery that could (--strict)"),
        "{text}"
    );
    for (edit, key) in [
        (("count = 4", "count = 0"), "wheels.count"),
        (("vehicle_kg = 700.0", "vehicle_kg = 1e300"), "mass_kg"),
    ] {
        std::fs::write(d.join("bad.toml"), car.replacen(edit.0, edit.1, 1)).unwrap();
        assert_fails_with(
            &evld(d, &["simulate", "--vehicle", "bad.toml", "--no-report", "--out", "S"]),
            &["bad.toml", key],
        );
    }
}

/// A file name with a line break or an escape sequence is written escaped in a message: one
/// line, nothing the terminal would act on.
#[cfg(unix)]
#[test]
fn control_characters_in_messages_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let name = "evil\u{1b}[31mred\nname.csv";
    std::fs::write(dir.path().join(name), "speed_rpm,torque_nm,efficiency_pct\n1000,10,abc\n").unwrap();
    let err = assert_fails_with(
        &evld(dir.path(), &["calibrate", name]),
        &["evil\\u{1b}[31mred\\u{a}name.csv, row 2, column 3"],
    );
    assert!(!err.contains('\u{1b}'), "{err:?}");
}

/// A flag that names a quantity twice is refused, not read first-wins.
#[test]
fn contradictory_flags_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    assert_fails_with(
        &evld(dir.path(), &["calibrate", &map, "--units", "speed=rpm,speed=rad/s"]),
        &["--units names the speed twice"],
    );
    assert_fails_with(
        &evld(dir.path(), &["calibrate", &map, "--columns", "torque=a,torque=b"]),
        &["--columns names the torque twice"],
    );
}

/// A coast-down coefficient in lbf is checked as written, and named so (a NaN `a_lbf` was
/// reported as `c0_n`, the key it becomes).
#[test]
fn a_bad_lbf_coefficient_is_named_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let car = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    let start = car.find("[road_load]").unwrap();
    let end = car[start..].find("\n\n").map_or(car.len(), |e| start + e);
    let edited = format!(
        "{}[road_load]\na_lbf = nan\nb_lbf_per_mph = 0.2\nc_lbf_per_mph2 = 0.02{}",
        &car[..start],
        &car[end..]
    );
    std::fs::write(dir.path().join("car.toml"), edited).unwrap();
    let err = assert_fails_with(
        &evld(dir.path(), &["simulate", "--vehicle", "car.toml"]),
        &["a_lbf = NaN: must be a finite number"],
    );
    assert!(!err.contains("c0_n"), "{err}");
}

/// A gap in a cycle is located: the driver's instability names the samples around it.
#[test]
fn a_gap_in_a_cycle_names_its_samples() {
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<String> = (0..200)
        .map(|t| {
            format!("{},{}", if t < 100 { t } else { t + 3600 }, if (20..180).contains(&t) { 30 } else { 0 })
        })
        .collect();
    let text = format!("time_s,speed_kmh\n{}\n", rows.join("\n"));
    std::fs::write(dir.path().join("gap.csv"), text).unwrap();
    assert_fails_with(
        &evld(dir.path(), &["simulate", "--cycle", "gap.csv", "--no-report", "--out", "S"]),
        &[
            "Δt = 3601 s (first between the cycle's samples 100 and 101, counting from 1: t = 99 s → 3700 s: a gap in the cycle?",
        ],
    );
}

/// A huge number in a message is written in exponent form, not its 301 digits.
#[test]
fn huge_numbers_in_messages_are_short() {
    let dir = tempfile::tempdir().unwrap();
    let car = std::fs::read_to_string(data("data/vehicles/thesis_city_car.toml")).unwrap();
    std::fs::write(dir.path().join("car.toml"), car.replace("vehicle_kg = 700.0", "vehicle_kg = 1e300"))
        .unwrap();
    let err = assert_fails_with(
        &evld(dir.path(), &["simulate", "--vehicle", "car.toml"]),
        &["`mass_kg` = 1e300 kg"],
    );
    assert!(!err.contains("0000000000000000000"), "{err}");
    // A 400-digit cell reads as infinity: said as its first digits and what they are, not as
    // `inf` (a word the cell does not hold) nor as all 400 digits.
    let huge = format!("1{}", "1".repeat(399));
    let map = format!("speed_rpm,torque_nm,efficiency_pct\n{huge},10,90\n2000,20,90\n3000,30,91\n");
    std::fs::write(dir.path().join("huge.csv"), map).unwrap();
    let err = assert_fails_with(
        &evld(dir.path(), &["calibrate", "huge.csv", "--no-report"]),
        &[
            "huge.csv, row 2, column 1",
            "11111111111111111… (383 more characters) is beyond the largest number",
        ],
    );
    assert!(!err.contains(&huge) && !err.contains(" inf "), "{err}");
}

/// Files that are not what their names say, and numbers no motor has, are refused saying so.
#[test]
fn inputs_that_are_not_what_they_say_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // An OpenDocument workbook saved under an .xlsx name (a zip with mimetype and content.xml).
    let mut writer = zip_writer(std::fs::File::create(d.join("map.xlsx")).unwrap());
    writer("mimetype", b"application/vnd.oasis.opendocument.spreadsheet");
    writer("content.xml", b"<x/>");
    drop(writer);
    assert_fails_with(
        &evld(d, &["calibrate", "map.xlsx"]),
        &["map.xlsx: the file is an ODS workbook named .xlsx: rename it .ods"],
    );
    // UTF-32 text (its byte-order mark begins as UTF-16's).
    let mut utf32 = vec![0xFF, 0xFE, 0, 0];
    for c in "speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n".chars() {
        utf32.extend_from_slice(&(c as u32).to_le_bytes());
    }
    std::fs::write(d.join("u32.csv"), utf32).unwrap();
    assert_fails_with(&evld(d, &["calibrate", "u32.csv"]), &["it is UTF-32 text", "save it as UTF-8"]);
    // A CSV saved under a workbook's name.
    std::fs::write(d.join("text.xlsx"), "speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n").unwrap();
    assert_fails_with(
        &evld(d, &["calibrate", "text.xlsx"]),
        &["text.xlsx: the file is text, not a workbook", "name it .csv"],
    );
    // Fractions mixed into a percent column (0.9 beside 90), located at the first.
    let mut mixed = String::from("speed_rpm,torque_nm,efficiency_pct\n");
    for (k, (n, t)) in (1..=5).flat_map(|i| (1..=5).map(move |j| (1000 * i, 10 * j))).enumerate() {
        let _ = writeln!(mixed, "{n},{t},{}", if k % 2 == 1 { "0.9" } else { "90" });
    }
    std::fs::write(d.join("mixed.csv"), mixed).unwrap();
    assert_fails_with(
        &evld(d, &["calibrate", "mixed.csv", "--no-report"]),
        &["mixed.csv, row 3, column 3", "efficiency 0.9 %", "fractions mixed with percent"],
    );
    // A JSON file that is no fit.json: the same words from every command that reads one.
    std::fs::write(d.join("other.json"), "{\"schema_version\": 1}").unwrap();
    let commands: [&[&str]; 2] =
        [&["simulate", "--losses", "other.json", "--no-report"], &["export", "other.json", "--to", "matlab"]];
    for args in commands {
        assert_fails_with(&evld(d, args), &["other.json: no `model` (nor the `basis_terms`"]);
    }
    // An envelope to 1e14 rpm.
    std::fs::write(d.join("env.csv"), "speed_rpm,max_torque_nm\n0,100\n1e14,50\n").unwrap();
    let map = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    assert_fails_with(
        &evld(d, &["calibrate", &map, "--envelope", "env.csv"]),
        &["env.csv", "must be at most 104720 rad/s"],
    );
    // A motor scaled to nothing.
    let o = evld(d, &["calibrate", &map, "--no-report", "--out", "C"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert_fails_with(
        &evld(d, &["scale", "C/fit.json", "--peak-power-kw", "1e-300", "--no-report"]),
        &["factors lie within 1/1000 and 1000"],
    );
}

/// A minimal zip writer over the `zip` crate the readers use: `(name, bytes)` entries, stored.
fn zip_writer(file: std::fs::File) -> impl FnMut(&str, &[u8]) {
    use std::io::Write as _;
    let mut zip = zip::ZipWriter::new(file);
    move |name, body| {
        zip.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        zip.write_all(body).unwrap();
    }
}

/// A cycle's samples are capped (5·10⁵), and a long cycle's report draws a stated subset.
#[test]
fn long_cycles_are_capped_and_their_reports_decimated() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cycle = |n: usize| {
        let rows: Vec<String> =
            (0..n).map(|i| format!("{i},{}", if i % 600 > 30 { 40 } else { 0 })).collect();
        format!("time_s,speed_kmh\n{}\n", rows.join("\n"))
    };
    std::fs::write(d.join("huge.csv"), cycle(500_001)).unwrap();
    assert_fails_with(
        &evld(d, &["simulate", "--cycle", "huge.csv", "--no-report"]),
        &["more than 500000 cycle samples"],
    );
    std::fs::write(d.join("long.csv"), cycle(45_000)).unwrap();
    let o = evld(d, &["simulate", "--cycle", "long.csv", "--out", "S"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let html = std::fs::read_to_string(d.join("S/index.html")).unwrap();
    assert!(
        html.contains("drawn from") && html.contains("of the 45000 samples (one in every 3,"),
        "the report says what it drew"
    );
    let trace = std::fs::read_to_string(d.join("S/trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 45_001, "trace.csv keeps every sample");
}

/// A quoted line break near the header (a wrapped Excel header, a note column) is RFC 4180 and
/// reads; a quote that never closes is still named at its line.
#[test]
fn quoted_line_breaks_near_the_header_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rows = "1000,10,90\n1000,20,91\n2000,10,92\n2000,20,93\n3000,10,92\n3000,20,93\n";
    std::fs::write(
        d.join("wrapped.csv"),
        format!("\"speed\n[rpm]\",torque [Nm],\"efficiency\n[%]\"\n{rows}"),
    )
    .unwrap();
    let notes = "speed_rpm,torque_nm,efficiency_pct,note\n1000,10,90,\"first\nsecond\"\n1000,20,91,x\n2000,10,92,x\n2000,20,93,x\n3000,10,92,x\n3000,20,93,x\n";
    std::fs::write(d.join("note.csv"), notes).unwrap();
    for name in ["wrapped.csv", "note.csv"] {
        let o = evld(d, &["calibrate", name, "--no-report", "--out", "C"]);
        assert!(o.status.success(), "{name}: {}", common::stderr(&o));
        assert!(
            common::stdout(&o).contains(&format!("map: {name} (6 points; 6 used")),
            "{}",
            common::stdout(&o)
        );
    }
    std::fs::write(d.join("open.csv"), format!("speed_rpm,torque_nm,efficiency_pct\n\"{rows}")).unwrap();
    assert_fails_with(&evld(d, &["calibrate", "open.csv"]), &["line 2 opens a quote (\") it does not close"]);
}

/// Every input column evld does not use is named: a map's beside its speed, torque and
/// efficiency, as a cycle's are (issue 40).
#[test]
fn a_maps_unused_columns_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut map = String::from("speed [rpm],torque [Nm],efficiency [%],T_oil [°C],U_DC [V]\n");
    for n in (1..=6).map(|i| 1000 * i) {
        for t in (1..=6).map(|j| 20 * j) {
            let w = f64::from(n) * std::f64::consts::PI / 30.0;
            let p = f64::from(t) * w;
            let _ = writeln!(
                map,
                "{n},{t},{},80,350",
                100.0 * p / (p + 300.0 + 0.35 * f64::from(t * t) + 1.5 * w)
            );
        }
    }
    std::fs::write(dir.path().join("dyno.csv"), map).unwrap();
    let o = evld(dir.path(), &["calibrate", "dyno.csv", "--no-report", "--out", "o"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("note: dyno.csv: columns 'T_oil [°C]', 'U_DC [V]' not used"),
        "{}",
        common::stderr(&o)
    );
}
