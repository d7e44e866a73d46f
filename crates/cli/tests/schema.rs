//! `sdmg schema`: the scenario format's JSON Schema, the bytes of docs/scenario.schema.json.

mod common;

use common::sdmg;

fn committed() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/scenario.schema.json"
    );
    std::fs::read_to_string(path).expect("docs/scenario.schema.json is committed")
}

#[test]
fn prints_the_committed_schema() {
    let run = sdmg(&["schema"]);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    assert!(
        run.stdout == committed(),
        "`sdmg schema` differs from docs/scenario.schema.json: regenerate it with \
         `cargo run -p sdmg -- schema --out docs/scenario.schema.json`"
    );
    let schema: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    assert_eq!(schema["$schema"], "http://json-schema.org/draft-07/schema#");
    assert!(schema["properties"]["der"].is_object());
}

#[test]
fn out_writes_the_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("scenario.schema.json");
    let run = sdmg(&["schema", "--out", path.to_str().expect("UTF-8 path")]);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stdout.is_empty(), "stdout: {}", run.stdout);
    assert_eq!(
        std::fs::read_to_string(&path).expect("written"),
        committed()
    );
}

#[test]
fn an_unwritable_out_is_an_output_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("no-such-dir").join("s.json");
    let run = sdmg(&["schema", "--out", path.to_str().expect("UTF-8 path")]);
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(
        run.stderr.starts_with("sdmg: error: cannot write ") && run.stderr.contains("no-such-dir"),
        "stderr: {}",
        run.stderr
    );
    assert!(run.stdout.is_empty());
}

#[test]
fn a_stray_argument_is_bad_input() {
    let run = sdmg(&["schema", "scenario.toml"]);
    assert_eq!(run.code, 2, "stderr: {}", run.stderr);
    assert!(run.stdout.is_empty());
}
