//! `sdmg select` and `sdmg example` through the binary, and the bad-input contract.

mod common;
use common::*;
use std::collections::BTreeSet;

fn case_study(dir: &std::path::Path) -> std::path::PathBuf {
    let example = sdmg(&["example"]);
    assert_eq!(example.code, 0, "{}", example.stderr);
    write(dir, "case.toml", &example.stdout)
}

/// Is `set` connected in the graph given by `links`?
fn connected(set: &[u64], links: &[(u64, u64)]) -> bool {
    let Some(&start) = set.first() else {
        return false;
    };
    let members: BTreeSet<u64> = set.iter().copied().collect();
    let mut seen = BTreeSet::from([start]);
    let mut stack = vec![start];
    while let Some(v) = stack.pop() {
        for &(a, b) in links {
            for (x, y) in [(a, b), (b, a)] {
                if x == v && members.contains(&y) && seen.insert(y) {
                    stack.push(y);
                }
            }
        }
    }
    seen.len() == members.len()
}

fn links_of(v: &serde_json::Value) -> Vec<(u64, u64)> {
    v["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| (l[0].as_u64().unwrap(), l[1].as_u64().unwrap()))
        .collect()
}

fn ids_of(v: &serde_json::Value) -> Vec<u64> {
    v["vsc"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect()
}

#[test]
fn case_study_selects_a_connected_set() {
    let dir = tempfile::tempdir().unwrap();
    let path = case_study(dir.path());
    let v = json(&sdmg(&["select", "--json", path.to_str().unwrap()]));
    let links = links_of(&v);
    assert_eq!(
        links,
        [
            (1, 2),
            (1, 4),
            (1, 7),
            (2, 5),
            (3, 6),
            (3, 8),
            (4, 5),
            (4, 7),
            (6, 8)
        ]
    );
    let vsc = ids_of(&v);
    assert!(connected(&vsc, &links), "{vsc:?} is not connected");
    // With the listed capacities only the cycle {1, 2, 4, 5} reaches p_abs with four DERs
    // (see the selection's oracle tests); J^cq = Φ((10000 − 14440)/1200).
    assert_eq!(vsc, [1, 2, 4, 5]);
    assert_eq!(v["feasible"], true);
    let j = v["j_cq"].as_f64().unwrap();
    assert!((j - 1.0780e-4).abs() < 1e-7, "J^cq = {j}");
    let keys: BTreeSet<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        BTreeSet::from(["feasible", "j_cq", "links", "robust", "vsc"])
    );
    // The cycle survives the loss of any member: DVSSS's robust rule takes it too.
    assert_eq!(v["robust"]["vsc"], v["vsc"]);
}

#[test]
fn exhaustive_and_fast_agree_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let path = case_study(dir.path());
    let fast = sdmg(&["select", "--json", path.to_str().unwrap()]);
    let slow = sdmg(&["select", "--json", "--exhaustive", path.to_str().unwrap()]);
    assert_eq!(fast.code, 0);
    assert_eq!(fast.stdout, slow.stdout);
}

#[test]
fn readable_table() {
    let dir = tempfile::tempdir().unwrap();
    let path = case_study(dir.path());
    let r = sdmg(&["select", path.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("subgraphs {1, 2, 4, 5, 7} {3, 6, 8} {9}"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("VSC set V = {1, 2, 4, 5}"),
        "{}",
        r.stdout
    );
}

#[test]
fn ders_alone_are_enough_for_select() {
    let (_dir, path) = scenario_in_temp_dir(
        "two.toml",
        "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 20000\n\n\
         [[der]]\nid = 2\nposition = [100, 0]\ncapacity = 1000\n",
    );
    let v = json(&sdmg(&["select", "--json", path.to_str().unwrap()]));
    // DER 1 alone leaves 1 kW of CSC production against 14.44 kW of demand.
    assert_eq!(ids_of(&v), [1]);
    assert_eq!(v["feasible"], true);
    assert_eq!(links_of(&v), [(1, 2)]);
}

#[test]
fn infeasible_problems_report_the_lowest_j_cq() {
    // Two isolated DERs whose capacities both exceed the mean demand by far: keeping either
    // one as CSC makes the VSC absorb power with high probability.
    let (_dir, path) = scenario_in_temp_dir(
        "far.toml",
        "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 30000\n\n\
         [[der]]\nid = 2\nposition = [1000, 0]\ncapacity = 29000\n",
    );
    let v = json(&sdmg(&["select", "--json", path.to_str().unwrap()]));
    assert_eq!(ids_of(&v), [1]);
    assert_eq!(v["feasible"], false);
    assert!(v["j_cq"].as_f64().unwrap() > 0.99);
}

#[test]
fn example_is_a_valid_scenario_with_the_paper_case_study() {
    let r = sdmg(&["example"]);
    assert_eq!(r.code, 0);
    for needle in ["[[der]]", "[generation]", "kind = \"jam\"", "175"] {
        assert!(r.stdout.contains(needle), "{needle:?} missing");
    }
}

const BASE: &str = "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 3000\n";

/// Each bad input: (file name, contents, substrings the message must contain).
fn bad_inputs() -> Vec<(&'static str, String, Vec<&'static str>)> {
    vec![
        (
            "syntax.toml",
            format!("{BASE}capacity = = 3\n"),
            vec!["syntax.toml", "5:"],
        ),
        (
            "unknown_key.toml",
            format!("{BASE}colour = \"red\"\n"),
            vec!["unknown_key.toml", "colour", "5:"],
        ),
        (
            "wrong_type.toml",
            "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = \"big\"\n".into(),
            vec!["wrong_type.toml", "4:", "capacity"],
        ),
        (
            "dup.toml",
            format!("{BASE}\n[[der]]\nid = 1\nposition = [10, 0]\ncapacity = 1000\n"),
            vec!["dup.toml", "id 1", "7:"],
        ),
        (
            "negative.toml",
            "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = -5\n".into(),
            vec!["negative.toml", "4:", "capacity"],
        ),
        (
            "nan.toml",
            "[[der]]\nid = 1\nposition = [0, nan]\ncapacity = 5\n".into(),
            vec!["nan.toml", "3:", "position"],
        ),
        (
            "p_abs.toml",
            format!("{BASE}\n[selection]\np_abs = 1.5\n"),
            vec!["p_abs.toml", "7:", "p_abs"],
        ),
        (
            "range.toml",
            format!("{BASE}\n[wireless]\nrange = 0\n"),
            vec!["range.toml", "7:", "range"],
        ),
        (
            "no_der.toml",
            "name = \"empty\"\n".into(),
            vec!["no_der.toml", "der"],
        ),
        (
            "zero_id.toml",
            "[[der]]\nid = 0\nposition = [0, 0]\ncapacity = 5\n".into(),
            vec!["zero_id.toml", "2:", "id"],
        ),
        (
            "unknown_bus.toml",
            "[[grid.bus]]\nid = \"a\"\ncapacitance = 0.001\n\n\
             [[der]]\nid = 1\nposition = [0, 0]\ncapacity = 5\nbus = \"b\"\n"
                .into(),
            vec!["unknown_bus.toml", "9:7", "\"b\""],
        ),
        (
            "unknown_load.toml",
            format!("{BASE}\n[[event]]\nat = 1.0\nkind = \"load\"\nload = \"nope\"\npower = 100\n"),
            vec!["unknown_load.toml", "nope"],
        ),
        (
            "floating.toml",
            "[[grid.bus]]\nid = \"a\"\n\n[[grid.bus]]\nid = \"b\"\n\n\
             [[der]]\nid = 1\nposition = [0, 0]\ncapacity = 5\nbus = \"a\"\n"
                .into(),
            vec!["floating.toml", "\"b\""],
        ),
        (
            "static_unknown.toml",
            format!("{BASE}\n[selection]\npolicy = \"static\"\nstatic = [1, 9]\n"),
            vec!["static_unknown.toml", "9"],
        ),
    ]
}

#[test]
fn every_bad_input_is_a_clear_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text, needles) in bad_inputs() {
        let path = write(dir.path(), name, &text);
        let p = path.to_str().unwrap();
        for run in [sdmg(&["select", p]), sdmg(&["ptch", "--scenario", p])] {
            assert_input_error(&run, &needles);
            assert_eq!(run.stdout, "", "{name}: nothing on stdout");
            assert!(
                run.stderr.starts_with("sdmg: error: "),
                "{name}: {}",
                run.stderr
            );
        }
    }
}

#[test]
fn a_missing_file_is_a_clear_exit_2() {
    assert_input_error(
        &sdmg(&["select", "/nonexistent/missing.toml"]),
        &["missing.toml"],
    );
}

#[test]
fn all_csc_is_an_input_error() {
    let (_dir, path) = scenario_in_temp_dir("csc.toml", &format!("{BASE}mode = \"csc\"\n"));
    assert_input_error(&sdmg(&["select", path.to_str().unwrap()]), &["csc.toml"]);
}
