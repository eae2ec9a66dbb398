//! The JSON Schema in `schemas/` equals the one the code generates.

use crate::common::*;

#[test]
fn system_schema_file_matches_code() {
    let out = run(&["schema", "system"]);
    assert!(out.status.success());
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let file: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("schemas/system.v1.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        printed, file,
        "schemas/system.v1.json is stale: regenerate with `gearsweep schema system > schemas/system.v1.json`"
    );
}

#[test]
fn sweep_and_table_schema_files_match_code() {
    for (which, v) in [("sweep", 1), ("runs", 2), ("spectra", 2), ("timeseries", 2)] {
        let out = run(&["schema", which]);
        assert!(out.status.success(), "{which}");
        let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let file: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(root().join(format!("schemas/{which}.v{v}.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(
            printed, file,
            "schemas/{which}.v{v}.json is stale: regenerate with `gearsweep schema {which} > schemas/{which}.v{v}.json`"
        );
    }
}
