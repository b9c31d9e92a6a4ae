//! `evld certify` as a command: the files it writes and the list it refuses. The workflow's
//! figures on typed results: crates/evld/tests/certify.rs.

mod common;

const LIST: &str = "data/vehicles/epa/22-tstcar-dev-electric.csv";

/// The command writes certify.csv, certify.json and the report page (not with --no-report);
/// a list that is not EPA's is refused naming the column it lacks.
#[test]
fn the_command_writes_its_files_and_names_a_wrong_list() {
    let temp = tempfile::tempdir().unwrap();
    let out = temp.path().join("out");
    let o = common::evld(&common::root(), &["certify", LIST, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(common::stdout(&o).contains("median |e| %"), "{}", common::stdout(&o));
    assert!(out.join("certify.csv").is_file() && out.join("certify.json").is_file());
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("certify_parity.png") && page.contains("UDDS median |error| 4.50 %"), "{page}");
    assert!(out.join("certify_parity.png").is_file() && out.join("certify_errors.svg").is_file());
    let bare = temp.path().join("bare");
    let o = common::evld(&common::root(), &["certify", LIST, "--no-report", "--out", bare.to_str().unwrap()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(bare.join("certify.csv").is_file() && !bare.join("index.html").exists());
    let cycle = common::data("data/cycles/udds.csv");
    let o = common::evld(temp.path(), &["certify", cycle.to_str().unwrap()]);
    common::assert_fails_with(&o, &["udds.csv", "Represented Test Veh Make"]);
}
