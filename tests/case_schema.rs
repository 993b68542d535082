//! `schemas/case.schema.json` describes the case file: every case in `cases/` and every resolved
//! case (as the log stores it) validates against it, and a case with an unknown key does not.

use wavetank::case::Case;

fn validator() -> jsonschema::Validator {
    let text = include_str!("../schemas/case.schema.json");
    jsonschema::validator_for(&serde_json::from_str(text).unwrap()).unwrap()
}

fn case_files() -> Vec<std::path::PathBuf> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["cases", "cases/validation", "tests/golden"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.extension().is_some_and(|x| x == "json") && name != "ci_bounds.json" {
                files.push(p);
            }
        }
    }
    files
}

#[test]
fn every_case_file_and_its_resolved_form_validate() {
    let v = validator();
    let files = case_files();
    assert!(files.len() >= 10);
    for p in files {
        let text = std::fs::read_to_string(&p).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        let errors: Vec<String> = v.iter_errors(&json).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:?}", p.display());
        let resolved: serde_json::Value =
            serde_json::from_str(&Case::from_json_str(&text).unwrap().to_json_pretty()).unwrap();
        let errors: Vec<String> = v.iter_errors(&resolved).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{} resolved: {errors:?}", p.display());
    }
}

#[test]
fn unknown_keys_and_wrong_types_are_refused() {
    let v = validator();
    let text = include_str!("../cases/quickstart.json");
    let mut json: serde_json::Value = serde_json::from_str(text).unwrap();
    json["tank"]["lenght"] = serde_json::json!(4.0);
    assert!(!v.is_valid(&json));
    let mut json: serde_json::Value = serde_json::from_str(text).unwrap();
    json["wavemaker"]["period"] = serde_json::json!("1.0");
    assert!(!v.is_valid(&json));
}
