//! The program carries its data (issue 36): a copy of the binary, run from an empty folder
//! outside the clone, with the clone hidden by a mount namespace where the machine allows one,
//! calibrates the bundled stand-in to the thesis's 300 W / 0.35 / 1.5, simulates the bundled
//! car on its default cycle and on every bundled cycle, and names the bundled files
//! `bundled:…` in what it prints and writes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository, to be hidden.
fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).canonicalize().unwrap()
}

/// Whether `unshare` can give this process a private mount namespace (root, or user
/// namespaces allowed), and the arguments that do it.
fn hiding_prefix() -> Option<Vec<&'static str>> {
    for prefix in [vec!["unshare", "--mount"], vec!["unshare", "--user", "--map-root-user", "--mount"]] {
        let probe = Command::new(prefix[0])
            .args(&prefix[1..])
            .args(["sh", "-c", "mount -t tmpfs none /mnt 2>/dev/null || mount -t tmpfs none /tmp"])
            .output();
        if probe.is_ok_and(|o| o.status.success()) {
            return Some(prefix);
        }
    }
    None
}

/// Run the copied binary in `dir` with `args`, the repository hidden when `hide` gives a way.
fn run_hidden(hide: Option<&[&str]>, binary: &Path, dir: &Path, args: &[&str]) -> Output {
    let mut command = match hide {
        Some(prefix) => {
            let mut c = Command::new(prefix[0]);
            c.args(&prefix[1..]).args([
                "sh",
                "-c",
                r#"mount -t tmpfs none "$0" && test ! -e "$0/Cargo.toml" && exec "$@""#,
            ]);
            c.arg(repository()).arg(binary);
            c
        }
        None => Command::new(binary),
    };
    command.args(args).current_dir(dir).output().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn a_copied_binary_runs_on_its_bundled_data_with_the_clone_out_of_reach() {
    let place = tempfile::tempdir().unwrap();
    assert!(!place.path().starts_with(repository()), "the temporary folder is inside the clone");
    let binary = place.path().join("evld");
    std::fs::copy(env!("CARGO_BIN_EXE_evld"), &binary).unwrap();
    let work = place.path().join("work");
    std::fs::create_dir(&work).unwrap();
    let hide = hiding_prefix();
    if hide.is_none() {
        eprintln!(
            "no mount namespace on this machine: the clone stays reachable, the run is from outside it"
        );
    }
    let hide = hide.as_deref();

    let calibrate = run_hidden(hide, &binary, &work, &["calibrate", "--out", "fit"]);
    assert!(calibrate.status.success(), "{}", text(&calibrate));
    assert!(text(&calibrate).contains("map: bundled:motors/s3m3_standin.xlsx"), "{}", text(&calibrate));
    let fit: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("fit/fit.json")).unwrap()).unwrap();
    assert_eq!(fit["input"]["path"], "bundled:motors/s3m3_standin.xlsx");
    let c = &fit["model"]["regions"][0]["coefficients"];
    let value = |name: &str| c[name].as_f64().unwrap_or_else(|| panic!("{name} in {c}"));
    assert!((value("p_base_w") - 300.0).abs() < 0.5, "{c}");
    assert!((value("k_t") - 0.35).abs() < 1e-3, "{c}");
    assert!((value("k_i") - 1.5).abs() < 1e-2, "{c}");
    assert!(work.join("fit/index.html").is_file());

    let simulate = run_hidden(hide, &binary, &work, &["simulate", "--no-report", "--out", "sim"]);
    assert!(simulate.status.success(), "{}", text(&simulate));
    let summary = std::fs::read_to_string(work.join("sim/summary.json")).unwrap();
    assert!(summary.contains("bundled:cycles/wltc_class3b.csv"), "{summary}");
    assert!(summary.contains("bundled:vehicles/thesis_city_car.toml"), "{summary}");

    let all =
        run_hidden(hide, &binary, &work, &["simulate", "--cycle", "all", "--no-report", "--out", "all"]);
    assert!(all.status.success(), "{}", text(&all));
    let table = std::fs::read_to_string(work.join("all/consumption.csv")).unwrap();
    for cycle in ["wltc_class3b", "wltc_class3a", "nedc", "udds", "hwfet", "us06"] {
        assert!(table.lines().any(|l| l.starts_with(&format!("{cycle},"))), "{cycle} in {table}");
    }

    let unknown = run_hidden(hide, &binary, &work, &["simulate", "--cycle", "bundled:cycles/artemis.csv"]);
    assert!(!unknown.status.success());
    assert!(
        text(&unknown).contains("bundled:cycles/artemis.csv: no file bundled into evld"),
        "{}",
        text(&unknown)
    );

    let extract = run_hidden(hide, &binary, &work, &["bundled", "--extract", "data"]);
    assert!(extract.status.success(), "{}", text(&extract));
    let repo = repository().join("data");
    for name in ["cycles/udds.csv", "motors/s3m3_standin.xlsx", "vehicles/thesis_city_car.toml"] {
        assert_eq!(
            std::fs::read(work.join("data").join(name)).unwrap(),
            std::fs::read(repo.join(name)).unwrap()
        );
    }
}
