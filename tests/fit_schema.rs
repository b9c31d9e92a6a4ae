//! Every fit.json evld writes — every family, one and two regions, `--model auto` — is valid
//! against `docs/fit.schema.json` (JSON Schema draft 2020-12, validated with boon), and a
//! file without its model is not.

mod common;

use common::{data, evld};
use serde_json::Value;

const SCHEMA_ID: &str = "https://github.com/evld/evld/docs/fit.schema.json";

fn validator() -> (boon::Schemas, boon::SchemaIndex) {
    let schema: Value =
        serde_json::from_str(&std::fs::read_to_string(data("docs/fit.schema.json")).unwrap()).unwrap();
    let mut schemas = boon::Schemas::new();
    let mut compiler = boon::Compiler::new();
    compiler.add_resource(SCHEMA_ID, schema).unwrap();
    let index = compiler.compile(SCHEMA_ID, &mut schemas).unwrap();
    (schemas, index)
}

#[test]
fn every_fit_json_is_valid_against_its_schema() {
    let (schemas, index) = validator();
    let dir = tempfile::tempdir().unwrap();
    let standin = data("data/motors/s3m3_standin.xlsx").display().to_string();
    let pm25 = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    let pm25_envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv").display().to_string();
    let mut runs: Vec<Vec<String>> = Vec::new();
    for model in ["thesis", "auckland", "polito", "thesis+fw", "poly3"] {
        for regions in ["1", "2"] {
            runs.push(vec![
                standin.clone(),
                "--model".into(),
                model.into(),
                "--regions".into(),
                regions.into(),
            ]);
        }
    }
    runs.push(vec![standin.clone(), "--model".into(), "auto".into()]);
    runs.push(vec![
        pm25,
        "--envelope".into(),
        pm25_envelope,
        "--regions".into(),
        "2".into(),
        "--map-winding-temp-c".into(),
        "25".into(),
    ]);
    for (i, run) in runs.iter().enumerate() {
        let out = dir.path().join(format!("r{i}")).display().to_string();
        let mut args: Vec<&str> = vec!["calibrate"];
        args.extend(run.iter().map(String::as_str));
        args.extend(["--no-report", "--out", &out]);
        let o = evld(dir.path(), &args);
        assert!(o.status.success(), "{run:?}: {}", common::stderr(&o));
        let fit: Value = serde_json::from_slice(&std::fs::read(format!("{out}/fit.json")).unwrap()).unwrap();
        if let Err(e) = schemas.validate(&fit, index) {
            panic!("{run:?}: fit.json is not valid against docs/fit.schema.json: {e}");
        }
        assert_eq!(fit["schema_version"], 1);
        let model =
            evld::fit_file::read_fit_file(std::path::Path::new(&format!("{out}/fit.json"))).unwrap().model;
        assert_eq!(model.regions.len(), if run.contains(&"2".to_owned()) { 2 } else { model.regions.len() });
        if i == 0 {
            // A file without its model, or with a term lacking its unit, is not valid.
            let mut broken = fit.clone();
            broken.as_object_mut().unwrap().remove("model");
            assert!(schemas.validate(&broken, index).is_err());
            let mut broken = fit;
            broken["model"]["terms"][0].as_object_mut().unwrap().remove("coefficient_unit");
            assert!(schemas.validate(&broken, index).is_err());
        }
    }
    // `evld scale` writes a fit.json of the same schema, with its `scaled_from`.
    let last = dir.path().join(format!("r{}", runs.len() - 1));
    let scaled = dir.path().join("scaled");
    let (fit, out) = (last.join("fit.json").display().to_string(), scaled.display().to_string());
    let o = evld(dir.path(), &["scale", &fit, "--peak-power-kw", "40", "--out", &out]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let fit: Value = serde_json::from_slice(&std::fs::read(scaled.join("fit.json")).unwrap()).unwrap();
    if let Err(e) = schemas.validate(&fit, index) {
        panic!("the scaled fit.json is not valid against docs/fit.schema.json: {e}");
    }
    assert_eq!(fit["model"]["map_winding_temp_c"].as_f64(), Some(25.0));
    assert!(fit["scaled_from"]["torque_factor"].as_f64().unwrap() > 1.0);
}
