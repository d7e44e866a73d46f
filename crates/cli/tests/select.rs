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
    // The case study's e = 9 links within ρ = 175 m.
    let listed: Vec<String> = links.iter().map(|(a, b)| format!("{a}-{b}")).collect();
    assert_eq!(listed.join(" "), "1-2 1-4 1-7 2-5 3-6 3-8 4-5 4-7 6-8");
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
        BTreeSet::from([
            "feasible",
            "j_cq",
            "j_cq_bound",
            "links",
            "optimal",
            "robust",
            "size_bound",
            "vsc"
        ])
    );
    // Nine DERs: the search is exact, and its bounds are the set's own.
    assert_eq!(v["optimal"], true);
    assert_eq!(v["size_bound"], 4);
    assert_eq!(v["j_cq_bound"], v["j_cq"]);
    // The cycle survives the loss of any member: DVSSS's robust rule takes it too.
    assert_eq!(v["robust"]["vsc"], v["vsc"]);
}

/// 255 DERs on a 16 x 16 grid of 150 m x 140 m (linked to their grid neighbours within
/// 175 m), capacities 1000 W + 10 W * (37 * u mod 301), the demand scaled from the case
/// study; a static policy, so that no power-talk channel is dimensioned.
fn lattice_of_255() -> (tempfile::TempDir, std::path::PathBuf) {
    let mut text = String::new();
    for u in 0..255u32 {
        let (x, y) = (150 * (u % 16), 140 * (u / 16));
        let capacity = 1000 + 10 * (37 * u % 301);
        text += &format!(
            "[[der]]\nid = {}\nposition = [{x}, {y}]\ncapacity = {capacity}\n\n",
            u + 1
        );
    }
    text +=
        "[demand]\nmean = 409133\nstd = 6387\n\n[selection]\npolicy = \"static\"\nstatic = [1]\n";
    scenario_in_temp_dir("lattice.toml", &text)
}

#[test]
fn beyond_64_ders_the_json_reports_what_the_search_proved() {
    let (_dir, path) = lattice_of_255();
    let select = || sdmg(&["select", "--json", path.to_str().unwrap()]);
    let v = json(&select());
    let vsc = ids_of(&v);
    assert!(connected(&vsc, &links_of(&v)), "{vsc:?} is not connected");
    assert_eq!(v["feasible"], true);
    let j = v["j_cq"].as_f64().unwrap();
    let j_lb = v["j_cq_bound"].as_f64().unwrap();
    let k_lb = v["size_bound"].as_u64().unwrap();
    assert!(j < 0.01 && j_lb <= j, "J^cq = {j}, bound {j_lb}");
    assert!(
        k_lb >= 1 && k_lb <= vsc.len() as u64,
        "{k_lb} against |V| = {}",
        vsc.len()
    );
    // An optimal set is its own bound.
    if v["optimal"] == true {
        assert_eq!((k_lb, j_lb), (vsc.len() as u64, j), "{v}");
    }
    // Every agent must reach the same set: the same answer twice.
    assert_eq!(json(&select()), v);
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

/// `sdmg select --json` of DERs 1 at [0, 0] and 2 at [x, 0] with `capacities` [W], and no
/// other table.
fn select_two_ders(x: f64, capacities: [f64; 2]) -> serde_json::Value {
    let [c1, c2] = capacities;
    let (_dir, path) = scenario_in_temp_dir(
        "two.toml",
        &format!(
            "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = {c1}\n\n\
             [[der]]\nid = 2\nposition = [{x}, 0]\ncapacity = {c2}\n"
        ),
    );
    json(&sdmg(&["select", "--json", path.to_str().unwrap()]))
}

#[test]
fn ders_alone_are_enough_for_select() {
    let v = select_two_ders(100.0, [20000.0, 1000.0]);
    // DER 1 alone leaves 1 kW of CSC production against 14.44 kW of demand.
    assert_eq!(ids_of(&v), [1]);
    assert_eq!(v["feasible"], true);
    assert_eq!(links_of(&v), [(1, 2)]);
}

#[test]
fn infeasible_problems_report_the_lowest_j_cq() {
    // Two isolated DERs whose capacities both exceed the mean demand by far: keeping either
    // one as CSC makes the VSC absorb power with high probability.
    let v = select_two_ders(1000.0, [30000.0, 29000.0]);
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

/// Each bad input: (file name, contents, what the message must contain besides the file
/// name, which every message starts with).
fn bad_inputs() -> Vec<(&'static str, String, &'static [&'static str])> {
    vec![
        ("syntax.toml", format!("{BASE}capacity = = 3\n"), &["5:"]),
        (
            "unknown_key.toml",
            format!("{BASE}colour = \"red\"\n"),
            &["colour", "5:"],
        ),
        (
            "wrong_type.toml",
            "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = \"big\"\n".into(),
            &["4:", "capacity"],
        ),
        (
            "dup.toml",
            format!("{BASE}\n[[der]]\nid = 1\nposition = [10, 0]\ncapacity = 1000\n"),
            &["id 1", "7:"],
        ),
        (
            "negative.toml",
            "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = -5\n".into(),
            &["4:", "capacity"],
        ),
        (
            "nan.toml",
            "[[der]]\nid = 1\nposition = [0, nan]\ncapacity = 5\n".into(),
            &["3:", "position"],
        ),
        (
            "p_abs.toml",
            format!("{BASE}\n[selection]\np_abs = 1.5\n"),
            &["7:", "p_abs"],
        ),
        (
            "range.toml",
            format!("{BASE}\n[wireless]\nrange = 0\n"),
            &["7:", "range"],
        ),
        ("no_der.toml", "name = \"empty\"\n".into(), &["der"]),
        (
            "zero_id.toml",
            "[[der]]\nid = 0\nposition = [0, 0]\ncapacity = 5\n".into(),
            &["2:", "id"],
        ),
        (
            "unknown_bus.toml",
            "[[grid.bus]]\nid = \"a\"\ncapacitance = 0.001\n\n\
             [[der]]\nid = 1\nposition = [0, 0]\ncapacity = 5\nbus = \"b\"\n"
                .into(),
            &["9:7", "\"b\""],
        ),
        (
            "unknown_load.toml",
            format!("{BASE}\n[[event]]\nat = 1.0\nkind = \"load\"\nload = \"nope\"\npower = 100\n"),
            &["nope"],
        ),
        (
            "floating.toml",
            "[[grid.bus]]\nid = \"a\"\n\n[[grid.bus]]\nid = \"b\"\n\n\
             [[der]]\nid = 1\nposition = [0, 0]\ncapacity = 5\nbus = \"a\"\n"
                .into(),
            &["\"b\""],
        ),
        (
            "static_unknown.toml",
            format!("{BASE}\n[selection]\npolicy = \"static\"\nstatic = [1, 9]\n"),
            &["9"],
        ),
    ]
}

#[test]
fn every_bad_input_is_a_clear_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text, rest) in bad_inputs() {
        let path = write(dir.path(), name, &text);
        let needles = [&[name][..], rest].concat();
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
