//! The scenario parser's test helpers: a parse that checks the JSON Schema accepts whatever
//! sdmg accepts, the checks of an error's position and key, and the lines most test files
//! start with.
#![allow(dead_code)]

use jsonschema::Validator;
use sdmg_sim::scenario::{ErrorKind, Scenario, ScenarioError, Validated, json_schema};
use serde_json::Value;
use std::sync::OnceLock;

pub const FILE: &str = "scenario.toml";

/// Lines 1–4 of most test files: one valid DER.
pub const DER1: &str = "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 3000\n";

/// Lines 5–8 of the event tests: a load `pcc` and the `[[event]]` header.
pub const EV: &str = "[[load]]\nid = \"pcc\"\npower = 1000\n[[event]]\n";

/// Parses `text`; when sdmg accepts it, checks that the JSON Schema does too.
pub fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    let parsed = Scenario::from_toml_str(text, FILE);
    if parsed.is_ok() {
        assert_accepted("a scenario of the tests", text);
    }
    parsed
}

pub fn ok(text: &str) -> Scenario {
    match parse(text) {
        Ok(s) => s,
        Err(e) => panic!("expected a valid scenario, got: {e}\n--- text:\n{text}"),
    }
}

/// Asserts that `text` fails at `line:column` on `key` (None: no key) with a message containing
/// every `needle`, and that Display is one line starting with `scenario.toml:line:column: `.
#[track_caller]
pub fn fails(text: &str, line: usize, column: usize, key: Option<&str>, needles: &[&str]) {
    let e = match parse(text) {
        Ok(_) => panic!("expected an error, the scenario is valid:\n{text}"),
        Err(e) => e,
    };
    assert_at(&e, line, column, key, needles);
}

/// Asserts that `text` is valid but its power-talk channel does not fit (`sdmg_sim::fit`):
/// the error of the check is as [`fails`] says.
#[track_caller]
pub fn misfits(text: &str, line: usize, column: usize, key: Option<&str>, needles: &[&str]) {
    parse(text).expect("a misfit is a valid scenario");
    let v = Validated::from_toml_str(text, FILE).expect("valid");
    let e = match v.check_channel() {
        Ok(()) => panic!("expected the channel not to fit:\n{text}"),
        Err(e) => e,
    };
    assert_at(&e, line, column, key, needles);
}

/// Asserts that `e` is at `line:column` on `key` with a message containing every `needle`,
/// and that Display is one line starting with `scenario.toml:line:column: `.
#[track_caller]
fn assert_at(e: &ScenarioError, line: usize, column: usize, key: Option<&str>, needles: &[&str]) {
    let shown = e.to_string();
    let mut prefix = format!("{FILE}:{line}:{column}: ");
    if let Some(key) = key {
        prefix.push_str(key);
        prefix.push_str(": ");
    }
    assert!(
        shown.starts_with(&prefix),
        "expected `{prefix}…`, got `{shown}`"
    );
    assert_eq!(e.origin(), FILE);
    assert_eq!(
        (e.line(), e.column()),
        (Some(line), Some(column)),
        "{shown}"
    );
    assert_eq!(e.key(), key, "{shown}");
    assert!(!shown.contains('\n'), "not one line: {shown}");
    for needle in needles {
        assert!(shown.contains(needle), "`{needle}` not in `{shown}`");
    }
    assert!(e.snippet().is_some());
}

#[track_caller]
pub fn kind_of(text: &str) -> ErrorKind {
    parse(text).expect_err("should fail").kind()
}

pub fn validator() -> &'static Validator {
    static VALIDATOR: OnceLock<Validator> = OnceLock::new();
    VALIDATOR.get_or_init(|| match jsonschema::validator_for(&json_schema()) {
        Ok(v) => v,
        Err(e) => panic!("the generated schema does not compile: {e}"),
    })
}

/// The TOML document `text` as the JSON value a TOML editor validates.
pub fn to_json(text: &str) -> Value {
    let table: toml::Table = match toml::from_str(text) {
        Ok(t) => t,
        Err(e) => panic!("not TOML: {e}\n--- text:\n{text}"),
    };
    serde_json::to_value(table).expect("a TOML table is a JSON object")
}

/// The schema's errors on `text`, as (instance path, message).
pub fn schema_errors(text: &str) -> Vec<(String, String)> {
    let json = to_json(text);
    validator()
        .iter_errors(&json)
        .map(|e| (e.instance_path().to_string(), e.to_string()))
        .collect()
}

/// Panics unless the schema accepts `text` (`origin` names it).
#[track_caller]
pub fn assert_accepted(origin: &str, text: &str) {
    let errors = schema_errors(text);
    assert!(
        errors.is_empty(),
        "the schema rejects {origin}, which sdmg accepts: {errors:?}\n--- text:\n{text}"
    );
}
