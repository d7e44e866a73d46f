//! Tests of the JSON Schema ([`json_schema`]): it is the committed `docs/scenario.schema.json`,
//! a valid draft-07 schema, it accepts every scenario of the repo and every scenario these
//! tests accept (the `parse` helper of `common/scenario.rs` checks each one it validates), it
//! rejects mutated ones naming the key by its path, and its `[[event]]` kinds have exactly the
//! keys of the kinds' parsers.

mod common;
#[path = "common/mutation.rs"]
mod mutation;
#[path = "common/scenario.rs"]
mod scenario_common;
use proptest::prelude::*;
use scenario_common::{DER1, assert_accepted, ok, parse, schema_errors, to_json};
use sdmg_sim::scenario::{CASE_STUDY, Scenario, json_schema};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const COMMITTED: &str = "docs/scenario.schema.json";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

// ---------------------------------------------------------------------------------------------
// The schema itself

#[test]
fn committed_schema_is_the_generated_one() {
    let path = repo().join(COMMITTED);
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    let mut generated = serde_json::to_string_pretty(&json_schema()).expect("JSON");
    generated.push('\n');
    assert!(
        committed == generated,
        "{COMMITTED} is not what the code generates (it is never edited by hand); regenerate \
         it with `cargo run -p sdmg -- schema --out {COMMITTED}` and commit it"
    );
}

#[test]
fn schema_is_valid_draft_07() {
    let schema = json_schema();
    assert_eq!(schema["$schema"], "http://json-schema.org/draft-07/schema#");
    if let Err(e) = jsonschema::meta::validate(&schema) {
        panic!("not a valid draft-07 schema: {e}");
    }
    // TOML has no null: no schema in it admits one.
    let text = schema.to_string();
    assert!(!text.contains("\"null\""), "a null type in {text}");
}

#[test]
fn every_key_has_a_description() {
    fn walk(path: &str, schema: &Value, missing: &mut Vec<String>) {
        let Some(obj) = schema.as_object() else {
            return;
        };
        if let Some(Value::Object(props)) = obj.get("properties") {
            for (key, s) in props {
                // `kind` inside an `if`/`then` is the tag, described once on the event
                if s.get("description").is_none() && !(key == "kind" && s.get("const").is_some()) {
                    missing.push(format!("{path}/{key}"));
                }
            }
        }
        for (k, v) in obj {
            match v {
                Value::Object(_) => walk(&format!("{path}/{k}"), v, missing),
                Value::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        walk(&format!("{path}/{k}/{i}"), item, missing);
                    }
                }
                _ => {}
            }
        }
    }
    let mut missing = Vec::new();
    walk("", &json_schema(), &mut missing);
    assert!(
        missing.is_empty(),
        "keys without a description: {missing:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// Every scenario of the repo validates

/// Every `*.toml` file of the repo (outside `target/` and hidden folders) with a `[[der]]`
/// table, relative to the repo.
fn scenario_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            if path.is_dir() {
                if !name.starts_with('.') && name != "target" {
                    walk(&path, out);
                }
            } else if name.ends_with(".toml")
                && std::fs::read_to_string(&path)
                    .is_ok_and(|t| t.lines().any(|l| l.trim_start().starts_with("[[der]]")))
            {
                out.push(path);
            }
        }
    }
    let root = repo();
    let mut out = Vec::new();
    walk(&root, &mut out);
    let mut files: Vec<PathBuf> = out
        .into_iter()
        .map(|p| p.strip_prefix(&root).expect("under the repo").to_path_buf())
        .collect();
    files.sort();
    files
}

/// The ```toml blocks of a Markdown file.
fn toml_blocks(doc: &str) -> Vec<&str> {
    let mut blocks = Vec::new();
    let mut rest = doc;
    while let Some(start) = rest.find("```toml\n") {
        let body = &rest[start + 8..];
        let end = body.find("```").expect("closed code block");
        blocks.push(&body[..end]);
        rest = &body[end..];
    }
    blocks
}

#[test]
fn every_scenario_file_of_the_repo_validates() {
    let files = scenario_files();
    let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    for known in [
        "crates/sim/src/input/scenario/case_study.toml",
        "crates/sim/tests/fixtures/short-campaign.toml",
        "examples/fourteen-ders.toml",
        "examples/meshed.toml",
        "examples/sixty-four-ders.toml",
        "examples/two-hundred-fifty-five-ders.toml",
    ] {
        assert!(names.iter().any(|n| n == known), "{known} not in {names:?}");
    }
    for (path, name) in files.iter().zip(&names) {
        let text = std::fs::read_to_string(repo().join(path)).expect("readable");
        if let Err(e) = Scenario::from_toml_str(&text, name) {
            panic!("{name} is not a valid scenario: {e}");
        }
        assert_accepted(name, &text);
    }
}

/// `.taplo.toml` points editors at the committed schema for every scenario file of the repo.
#[test]
fn taplo_config_covers_every_scenario_file() {
    let text = std::fs::read_to_string(repo().join(".taplo.toml")).expect(".taplo.toml");
    let config: toml::Table = toml::from_str(&text).expect("TOML");
    let rules = config["rule"].as_array().expect("[[rule]]");
    let rule = rules
        .iter()
        .find(|r| r.get("schema").is_some())
        .expect("a rule with a schema");
    let path = rule["schema"]["path"].as_str().expect("schema.path");
    assert_eq!(path.trim_start_matches("./"), COMMITTED);
    let include: Vec<&str> = rule["include"]
        .as_array()
        .expect("include")
        .iter()
        .map(|p| p.as_str().expect("a glob"))
        .collect();
    // the globs used there: exact paths and `dir/*.toml`
    let matches = |glob: &str, file: &str| match glob.split_once("*") {
        None => glob == file,
        Some((dir, ext)) => file
            .strip_prefix(dir)
            .and_then(|rest| rest.strip_suffix(ext))
            .is_some_and(|stem| !stem.contains('/')),
    };
    for file in scenario_files() {
        let file = file.display().to_string();
        assert!(
            include.iter().any(|g| matches(g, &file)),
            "{file} is not in .taplo.toml's include {include:?}"
        );
    }
}

#[test]
fn the_docs_examples_validate() {
    let scenario_md = include_str!("../../../docs/scenario.md");
    let blocks = toml_blocks(scenario_md);
    assert!(blocks.len() >= 2, "docs/scenario.md has its examples");
    for text in blocks {
        assert!(parse(text).is_ok(), "{text}");
        assert_accepted("a ```toml block of docs/scenario.md", text);
    }
    // the README's events are added to the case study
    let readme = include_str!("../../../docs/cli.md");
    let blocks = toml_blocks(readme);
    assert!(!blocks.is_empty(), "docs/cli.md shows events");
    for block in blocks {
        let text = format!("{CASE_STUDY}\n{block}");
        assert!(parse(&text).is_ok(), "{text}");
        assert_accepted("the case study with a ```toml block of docs/cli.md", &text);
    }
}

#[test]
fn the_shared_test_scenarios_validate() {
    for (name, text) in [("MESHED", common::MESHED), ("SOLE_VSC", common::SOLE_VSC)] {
        assert!(Scenario::from_toml_str(text, name).is_ok(), "{name}");
        assert_accepted(name, text);
    }
}

/// The closed ends of the ranges that `validate.rs` accepts: the schema accepts them too
/// (`parse` checks it), so no bound of the schema is stricter than sdmg's.
#[test]
fn the_edges_sdmg_accepts_validate() {
    let two = "[[der]]\nid = 2\nposition = [10, 0]\ncapacity = 0\n";
    let cases: Vec<String> = vec![
        format!("seed = 0\n{DER1}"),
        format!("seed = 9223372036854775807\n{DER1}"),
        format!("{DER1}\n{two}"),
        format!("{DER1}rating = 1e-9\ncapacity = 0\n").replacen("capacity = 3000\n", "", 1),
        format!("{DER1}\n[security]\ntrim = 0\nplausibility = 0\nframe_tag = 0\n"),
        format!("{DER1}\n[security]\ntrim = 8\nplausibility = 0.999\n"),
        format!("{DER1}\n[security]\nframe_tag = 64\n[control]\ntertiary_period = 100\n"),
        format!("{DER1}\n[wireless]\nloss = 0\n"),
        format!("{DER1}\n[powertalk]\nbits = 1\nrecovery_rounds = 0\nrecovery_window = 2\n"),
        format!(
            "{DER1}\n[powertalk]\nbits = 64\nrecovery_rounds = 8\nrecovery_window = 10000\nprotocol = \"paper\"\n"
        ),
        format!("{DER1}\n[powertalk]\nguard = 0\nnoise = 0\n"),
        format!(
            "{DER1}\n[control]\nkp_primary = 0\nki_primary = 0\nkp_v = 0\nki_v = 0\nkp_i = 0\n\
             ki_i = 0\ncurrent_filter = 0\n"
        ),
        format!("{DER1}\n[demand]\nmean = 0\n"),
        format!("{DER1}\n[generation]\nmin = 0\nmax = 0\n"),
        format!(
            "[[der]]\nid = 4294967295\nposition = [0, 0]\ncapacity = 1\n\n\
                 [selection]\npolicy = \"static\"\nstatic = [4294967295]\n"
        ),
        format!(
            "[[grid.bus]]\nid = \"a\"\n[[grid.bus]]\nid = \"b\"\n\
             [[grid.line]]\nfrom = \"a\"\nto = \"b\"\nresistance = 1\ninductance = 0\n\
             {DER1}bus = \"a\"\n"
        ),
        with_event("at = 0\nkind = \"jam\"\ncenter = [0, 0]\nradius = 5\nperiod = 1\nduty = 1"),
        with_event("at = 0\nkind = \"insider\"\nder = 1\ncapacity = 0"),
        with_event(
            "at = 0\nkind = \"insider\"\nder = 1\ncapacity_factor = 0\nv_bias = 1\nramp = 0",
        ),
        with_event(
            "at = 0\nkind = \"interference\"\nbus = \"bus\"\npower = 1\npattern = \"imitate\"\n\
             der = 1\ncapacity = 1e6",
        ),
    ];
    for text in &cases {
        ok(text);
    }
}

/// A scenario that sdmg accepts is accepted by the schema, also at the edges of the checks:
/// the fuzz mutations of the case study and the examples.
mod accepted {
    use super::*;
    use mutation::mutated;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(sdmg_agent::fuzz::cases()))]

        #[test]
        fn schema_accepts_what_sdmg_accepts((name, mutated) in mutated(4)) {
            if Scenario::from_toml_str(&mutated, name).is_ok() {
                let errors = schema_errors(&mutated);
                prop_assert!(
                    errors.is_empty(),
                    "sdmg accepts it, the schema does not: {:?}\n--- text:\n{}",
                    errors,
                    mutated
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Mutated scenarios are rejected, naming the key

/// `CASE_STUDY` with `from` replaced by `to` (once, and it must be there).
fn edited(from: &str, to: &str) -> String {
    assert!(CASE_STUDY.contains(from), "`{from}` not in the case study");
    CASE_STUDY.replacen(from, to, 1)
}

/// The index of the case study's first event of `kind`.
fn event_index(kind: &str) -> usize {
    to_json(CASE_STUDY)["event"]
        .as_array()
        .expect("the case study has events")
        .iter()
        .position(|e| e["kind"] == kind)
        .unwrap_or_else(|| panic!("no {kind} event in the case study"))
}

#[test]
fn mutated_scenarios_are_rejected_at_the_key() {
    let jam = event_index("jam");
    let cases: Vec<(String, String, &str)> = vec![
        // (scenario, instance path of an error, a word of its message)
        (
            edited("v_ref = 380.0", "v_ref = \"high\""),
            "/grid/v_ref".into(),
            "high",
        ),
        (
            format!(
                "{CASE_STUDY}\n[[der]]\nid = 10\nposition = [0, 0]\ncapacity = 1\nmode = \"maybe\"\n"
            ),
            "/der/9/mode".into(),
            "maybe",
        ),
        (
            edited("v_ref = 380.0", "vref = 380.0"),
            "/grid".into(),
            "vref",
        ),
        (
            edited("p_abs = 0.01", "p_abs = 1.5"),
            "/selection/p_abs".into(),
            "1.5",
        ),
        (edited("id = 1\n", "id = 0\n"), "/der/0/id".into(), "0"),
        (
            format!("{CASE_STUDY}\n[[der]]\nid = 10\nposition = [0, 0, 0]\ncapacity = 1\n"),
            "/der/9/position".into(),
            "more than 2",
        ),
        (
            format!("{CASE_STUDY}\n[[der]]\nid = 10\nposition = [0, 0]\n"),
            "/der/9".into(),
            "capacity",
        ),
        (
            edited("radius = 60.0", "radius = \"big\""),
            format!("/event/{jam}/radius"),
            "big",
        ),
        (
            edited("kind = \"jam\"", "kind = \"nuke\""),
            format!("/event/{jam}/kind"),
            "nuke",
        ),
        (
            edited("radius = 60.0", "radius = 60.0\nspeedy = 2"),
            format!("/event/{jam}"),
            "speedy",
        ),
    ];
    for (text, path, word) in &cases {
        assert!(
            parse(text).is_err(),
            "sdmg accepts the mutation, so the schema must too:\n{text}"
        );
        let errors = schema_errors(text);
        assert!(
            errors.iter().any(|(p, m)| p == path && m.contains(word)),
            "no error at {path} mentioning `{word}`: {errors:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// `[[event]]`: the kinds and their keys are the parsers'

/// A valid event of every grid kind; the attacks' are their registered examples
/// ([`attack_events`]).
const EVENTS: &[&str] = &[
    "at = 1\nkind = \"load\"\nload = \"load1\"\npower = 10",
    "at = 1\nkind = \"trip\"\nder = 1",
    "at = 1\nkind = \"join\"\nder = 2",
];

/// Every registered attack's examples (`AttackKind::EXAMPLES`, together every key and every
/// branch that reads keys of its own) as events at 1 s, with the attack.
fn attack_events() -> Vec<(sdmg_sim::attack::Registered, Vec<String>)> {
    sdmg_sim::attack::registry()
        .into_iter()
        .map(|a| {
            let events = a
                .examples
                .iter()
                .map(|keys| format!("at = 1\nkind = \"{}\"\n{keys}", a.kind))
                .collect();
            (a, events)
        })
        .collect()
}

/// DERs 1 (online) and 2 (offline, for `join`), a load, then `event`.
fn with_event(event: &str) -> String {
    format!(
        "{DER1}\n[[der]]\nid = 2\nposition = [10, 0]\ncapacity = 3000\nonline = false\n\n\
         [[load]]\npower = 100\n\n[[event]]\n{event}\n"
    )
}

/// The keys the parser of `event`'s kind takes, from its message on a key it does not.
fn parser_keys(event: &str) -> (String, BTreeSet<String>) {
    let text = with_event(&format!("{event}\nzz_not_a_key = 0"));
    let e = parse(&text).expect_err("an unknown key");
    let m = e.message();
    let (kind, takes) = m
        .split_once("event (it takes ")
        .unwrap_or_else(|| panic!("not the unknown-key message: {m}"));
    let kind = kind.rsplit('"').nth(1).expect("kind = \"…\"").to_owned();
    let keys = takes.trim_end_matches(')').split(", ").map(str::to_owned);
    (kind, keys.collect())
}

/// Per kind, the keys of its `then` schema.
fn schema_keys() -> BTreeMap<String, BTreeSet<String>> {
    let schema = json_schema();
    let rules = schema["definitions"]["Event"]["allOf"]
        .as_array()
        .expect("one rule per kind")
        .clone();
    rules
        .iter()
        .map(|r| {
            let kind = r["if"]["properties"]["kind"]["const"]
                .as_str()
                .expect("kind")
                .to_owned();
            let keys = r["then"]["properties"]
                .as_object()
                .expect("properties")
                .keys()
                .cloned()
                .collect();
            (kind, keys)
        })
        .collect()
}

#[test]
fn each_kind_has_the_keys_of_its_parser() {
    let mut parsers: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let attacks: Vec<String> = attack_events().into_iter().flat_map(|(_, e)| e).collect();
    for event in EVENTS
        .iter()
        .copied()
        .chain(attacks.iter().map(String::as_str))
    {
        let text = with_event(event);
        if let Err(e) = parse(&text) {
            panic!("the sample event is invalid: {e}\n{text}");
        }
        let (kind, keys) = parser_keys(event);
        parsers.entry(kind).or_default().extend(keys);
    }
    assert_eq!(schema_keys(), parsers);
}

#[test]
fn the_kinds_are_the_parsers() {
    let e = parse(&with_event("at = 1\nkind = \"zz\"")).expect_err("unknown kind");
    let listed = e
        .message()
        .split_once("expected one of ")
        .expect("the kinds listed")
        .1;
    let parser: BTreeSet<String> = listed
        .split(", ")
        .map(|k| k.trim_matches('`').to_owned())
        .collect();
    let schema: BTreeSet<String> = schema_keys().into_keys().collect();
    assert_eq!(schema, parser);
    let enumerated: BTreeSet<String> = json_schema()["definitions"]["Event"]["properties"]["kind"]
        ["enum"]
        .as_array()
        .expect("kind is an enum")
        .iter()
        .map(|k| k.as_str().expect("a string").to_owned())
        .collect();
    assert_eq!(enumerated, parser);
}

/// Per kind, its `then` schema.
fn schema_of(kind: &str) -> Value {
    let schema = json_schema();
    let rules = schema["definitions"]["Event"]["allOf"]
        .as_array()
        .expect("one rule per kind");
    rules
        .iter()
        .find(|r| r["if"]["properties"]["kind"]["const"] == kind)
        .unwrap_or_else(|| panic!("no rule for kind {kind}"))["then"]
        .clone()
}

/// Every registered attack: its schema has exactly its declared keys, required as declared,
/// each described with its declared unit; its parser takes exactly them (over its examples);
/// its examples use them all, pass the schema and round-trip through the canonical TOML, which
/// writes no other key.
#[test]
fn every_registered_attack_agrees_with_its_declaration() {
    let registered = attack_events();
    assert_eq!(
        registered.iter().map(|(a, _)| a.kind).collect::<Vec<_>>(),
        sdmg_sim::attack::KINDS,
    );
    for (attack, events) in &registered {
        let kind = attack.kind;
        let declared: Vec<&str> = attack.keys.iter().map(|k| k.name).collect();
        let mut all: BTreeSet<String> = ["at", "kind"].map(str::to_owned).into();
        all.extend(declared.iter().map(|k| k.to_string()));

        let then = schema_of(kind);
        let properties = then["properties"].as_object().expect("properties");
        let in_schema: BTreeSet<String> = properties.keys().cloned().collect();
        assert_eq!(in_schema, all, "{kind}: the schema's keys");
        let mut required = vec!["kind", "at"];
        required.extend(attack.keys.iter().filter(|k| k.required).map(|k| k.name));
        assert_eq!(then["required"], serde_json::json!(required), "{kind}");
        for key in attack.keys.iter().filter(|k| !k.unit.is_empty()) {
            let description = properties[key.name]["description"].as_str().unwrap();
            assert!(
                description.contains(&format!("[{}]", key.unit)),
                "{kind}.{}: the doc `{description}` does not give the unit [{}]",
                key.name,
                key.unit
            );
        }

        let mut taken = BTreeSet::new();
        let mut used = BTreeSet::new();
        for event in events {
            let text = with_event(event);
            let s = match parse(&text) {
                Ok(s) => s,
                Err(e) => panic!("{kind}: the example is invalid: {e}\n{text}"),
            };
            let (parsed_kind, keys) = parser_keys(event);
            assert_eq!(parsed_kind, kind);
            taken.extend(keys);
            used.extend(
                to_json(&text)["event"][0]
                    .as_object()
                    .unwrap()
                    .keys()
                    .cloned(),
            );
            // write → parse gives the event back, and writes only declared keys
            let written = s.to_toml();
            let back = Scenario::from_toml_str(&written, "written.toml")
                .unwrap_or_else(|e| panic!("{kind}: the written TOML does not parse: {e}"));
            assert_eq!(back, s, "{kind}: the round trip changed\n{written}");
            let json = to_json(&written);
            let event = json["event"].as_array().unwrap().last().unwrap();
            for key in event.as_object().unwrap().keys() {
                assert!(all.contains(key), "{kind}: `{key}` written, not declared");
            }
            assert_accepted("a written example", &written);
        }
        assert_eq!(taken, all, "{kind}: the keys its parser takes");
        assert_eq!(used, all, "{kind}: its examples use every key");
    }
}

/// Every registered attack is documented: a row of the attacks table of docs/security.md,
/// and each of its keys in the `[[event]]` table of docs/scenario.md with the kind among the
/// row's kinds.
#[test]
fn every_registered_attack_is_documented() {
    let security = include_str!("../../../docs/security.md");
    let scenario = include_str!("../../../docs/scenario.md");
    let events = &scenario[scenario.find("### `[[event]]`").expect("the event section")..];
    let events = &events[..events.find("\n## ").unwrap_or(events.len())];
    for attack in sdmg_sim::attack::registry() {
        let kind = attack.kind;
        assert!(
            security.contains(&format!("\n| `{kind}` |")),
            "docs/security.md's attacks table has no row for `{kind}`"
        );
        for key in attack.keys {
            let documented = events.lines().any(|l| {
                let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                cells.get(1) == Some(&format!("`{}`", key.name).as_str())
                    && cells.get(5).is_some_and(|kinds| kinds.contains(kind))
            });
            assert!(
                documented,
                "docs/scenario.md's [[event]] table has no row for `{}` listing `{kind}`",
                key.name
            );
        }
    }
}
