//! `sdmg experiment security`: its files and their agreement with each other, shards,
//! threads, the report, and bad input. On the short case study (two 10 s periods), two runs
//! per cell.

mod common;

use common::plots::{check_png, check_svg};
use common::{
    SHORT_CAMPAIGN, assert_input_error, assert_shards_merge_whatever_the_threads, experiment,
    experiment_on_short, json, read, report, table, write,
};
use std::fs;
use std::path::Path;

/// `sdmg experiment security --scenario SHORT --runs N --out DIR` and `more` flags.
fn security(dir: &Path, runs: &str, more: &[&str]) -> common::Run {
    experiment_on_short("security", dir, runs, more)
}

/// The data files of the matrix's directory, the worst runs' included.
fn data(dir: &Path) -> Vec<String> {
    let mut files = vec![
        "result.json".to_string(),
        "security.csv".into(),
        "runs.csv".into(),
        "aim.csv".into(),
    ];
    for a in ["jam", "forge-v", "forge-i", "replay", "insider-v"] {
        for d in ["none", "all"] {
            for f in ["summary.json", "voltage.csv", "currents.csv"] {
                files.push(format!("worst/{a}/{d}/{f}"));
            }
        }
    }
    for f in &files {
        assert!(dir.join(f).is_file(), "{}/{f}", dir.display());
    }
    files
}

#[test]
fn the_matrix_writes_every_file_and_they_agree() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let r = security(&dir, "2", &["--json"]);
    let v = json(&r);
    assert_eq!(r.stdout.as_bytes(), read(&dir, "result.json"));
    assert_eq!(v["experiment"], "security");
    assert_eq!(v["runs"], 2);
    assert_eq!(v["periods_per_run"], 2);
    assert_eq!(v["window"], serde_json::json!([10.0, 20.0]));
    data(&dir);

    // security.csv: one row per cell, as in result.json.
    let cells = table(&dir, "security.csv");
    assert_eq!(cells.rows.len(), 32);
    let cell_json = v["cells"].as_array().unwrap();
    assert_eq!(
        cells.column("attack"),
        cell_json
            .iter()
            .map(|c| c["attack"].as_str().unwrap())
            .collect::<Vec<_>>()
    );
    for (k, c) in cell_json.iter().enumerate() {
        assert_eq!(
            cells.numbers("max_deviation_max")[k],
            c["max_deviation"]["max"].as_f64()
        );
        assert_eq!(
            cells.numbers("j_sc_max_2")[k],
            c["j_sc"][1]["j_sc"]["max"].as_f64()
        );
        assert_eq!(
            cells.numbers("bad_tag")[k],
            c["rejected"]["bad_tag"].as_f64()
        );
    }
    // runs.csv: one row per cell run; its aims add up to the cells'.
    let runs = table(&dir, "runs.csv");
    assert_eq!(runs.rows.len(), 64);
    let reached = runs.column("aim_reached");
    for (k, c) in cell_json.iter().enumerate() {
        let here = &reached[2 * k..2 * k + 2];
        match c["aim"]["count"].as_u64() {
            Some(n) => assert_eq!(here.iter().filter(|x| **x == "true").count() as u64, n),
            None => assert_eq!(here, ["", ""]),
        }
    }
    // The undefended forger moves the bus, authentication stops it.
    let cell = |a: &str, d: &str| {
        cell_json
            .iter()
            .find(|c| c["attack"] == a && c["defence"] == d)
            .unwrap()
    };
    assert_eq!(cell("forge-v", "none")["aim"]["count"], 2);
    assert_eq!(cell("forge-v", "auth")["aim"]["count"], 0);

    check_png(&dir.join("aim.png"));
    check_svg(
        &dir.join("aim.svg"),
        &["forge-v, none", "replay, auth", "2/2"],
    );
    check_png(&dir.join("worst/forge-v/none/voltage.png"));
    check_svg(
        &dir.join("worst/insider-v/all/currents.svg"),
        &["insider-v", "defence all"],
    );

    // The report shows the matrix, its plot and the worst runs.
    let html = report(tmp.path());
    assert!(html.contains("Attack × defence matrix"));
    assert!(html.contains("<td>forge-v</td><td>auth+resilient</td>"));
    assert!(html.contains("False alarms"));
    // aim.png and, for seven attacks, voltage and currents without and with the defence.
    assert_eq!(
        html.matches("src=\"data:image/png;base64,").count(),
        1 + 7 * 2 * 2
    );
}

#[test]
fn shards_merge_into_a_single_run_whatever_the_threads() {
    let tmp = tempfile::tempdir().unwrap();
    assert_shards_merge_whatever_the_threads(
        tmp.path(),
        ("security", "1"),
        "Security matrix on 'short-case-study': 8 attacks × 4 defences, 1 runs",
        &["1/3", "2/3", "3/3"],
        &data,
    );
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let o = t.join("o");
    let r = security(&o, "0", &[]);
    assert_input_error(&r, &["--runs"]);
    let short = fs::read_to_string(SHORT_CAMPAIGN).unwrap();
    // The matrix on the short case study with `from` replaced by `to`, written to `name`.
    let edited = |name: &str, from: &str, to: &str| {
        let file = write(t, name, &short.replace(from, to));
        let out = o.display().to_string();
        experiment(
            "security",
            &out,
            &["--scenario", &file.display().to_string()],
        )
    };
    let r = edited("no-static.toml", "static = [1, 2, 4, 5]", "");
    assert_input_error(&r, &["no-static.toml", "no static set", "security"]);
    let r = edited("one.toml", "duration = 20.0", "duration = 10.0");
    assert_input_error(&r, &["one.toml: run.duration", "at least 2"]);
}
