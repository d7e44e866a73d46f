//! `sdmg experiment attack` and `sdmg report`: outputs, Table III, plots, the HTML report.

mod common;

use common::plots::{check_png, check_svg};
use common::{
    assert_both_write_the_same, assert_input_error, experiment, json, report, sdmg, sdmg_with_env,
    write,
};
use sdmg_sim::scenario::CASE_STUDY;
use std::fs;
use std::path::Path;

/// The case study shortened to two tertiary periods.
fn short_case_study(dir: &Path) -> String {
    let text = CASE_STUDY.replace("duration = 60.0", "duration = 40.0");
    assert_ne!(text, CASE_STUDY);
    write(dir, "short.toml", &text).display().to_string()
}

#[test]
fn attack_reproduces_table_iii_with_plots_and_a_report() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = short_case_study(tmp.path());
    let out = tmp.path().join("attack");
    let out_s = out.display().to_string();
    let r = experiment("attack", &out_s, &["--scenario", &scenario, "--json"]);
    let result = json(&r);
    assert_eq!(result["experiment"], "attack");
    let periods = result["periods"].as_array().unwrap();
    assert_eq!(periods.len(), 2);
    for p in periods {
        // Without the jammer the static set shares; with it, it cannot; DVSSS leaves DER 2
        // out and shares.
        assert!(p["static_no_jam"]["j_sc"].as_f64().unwrap() < 0.1, "{p}");
        assert!(p["static_jam"]["j_sc"].as_f64().unwrap() > 0.5, "{p}");
        assert!(p["dynamic"]["j_sc"].as_f64().unwrap() < 0.1, "{p}");
        let set: Vec<u64> = p["dynamic"]["vsc"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        assert!(!set.contains(&2), "{p}");
        assert_eq!(p["dynamic"]["agreed"], true);
        assert!(p["dynamic"]["ptch"]["duration"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(
        fs::read_to_string(out.join("result.json")).unwrap(),
        r.stdout,
        "result.json is what --json prints"
    );

    // table.csv: the same numbers, one row per period.
    let table = fs::read_to_string(out.join("table.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<String>> = lines
        .map(|l| {
            // The set column is quoted ("{1, 4, 5}"); drop it before splitting.
            let (a, rest) = l.split_once('"').unwrap();
            let (_, b) = rest.split_once('"').unwrap();
            format!("{a}SET{b}").split(',').map(String::from).collect()
        })
        .collect();
    assert_eq!(rows.len(), 2);
    for row in &rows {
        let x = |name: &str| row[col(name)].parse::<f64>().unwrap();
        assert!(x("static_jam_j_sc") > 0.5, "{row:?}");
        assert!(x("dynamic_j_sc") < 0.1, "{row:?}");
        assert_eq!(row[col("agreed")], "true");
    }

    for run in ["static-no-jam", "static-jam", "dynamic-jam"] {
        let d = out.join(run);
        let ts = fs::read_to_string(d.join("timeseries.csv")).unwrap();
        assert!(ts.starts_with("time,v_bus,i_1"), "{run}");
        assert!(ts.lines().count() > 1000, "{run}");
        let summary: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["periods"].as_array().unwrap().len(), 2);
        for stem in ["voltage", "currents"] {
            check_png(&d.join(format!("{stem}.png")));
            let needles: &[&str] = if stem == "voltage" {
                &["time t [s]", "bus voltage v [V]", "period 2", "V = {"]
            } else {
                &["time t [s]", "output current i [A]", "DER 9"]
            };
            check_svg(&d.join(format!("{stem}.svg")), needles);
            let csv = fs::read_to_string(d.join(format!("{stem}.csv"))).unwrap();
            assert!(csv.starts_with("time,"), "{run}/{stem}.csv");
        }
    }
    let dynamic_svg = fs::read_to_string(out.join("dynamic-jam/voltage.svg")).unwrap();
    assert!(dynamic_svg.contains("PTCh"), "PTCh windows in the legend");

    // The report, from the parent directory (the attack is a subdirectory).
    let html = report(tmp.path());
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.contains("<title>"));
    assert!(html.contains("Jamming attack"));
    assert_eq!(html.matches("<img").count(), 6);
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 6);
    assert!(html.contains("<table>") && html.contains("DVSSS V"));
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert!(!html.contains("<link"), "no external stylesheet");
}

#[test]
fn report_covers_the_sweep_experiments_too() {
    let tmp = tempfile::tempdir().unwrap();
    let real = tmp.path().join("real").display().to_string();
    let r = experiment("realizations", &real, &["--realizations", "20"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let html = report(tmp.path());
    assert!(html.contains("Realizations"));
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 2);
}

#[test]
fn bad_input_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o").display().to_string();
    let bad = write(tmp.path(), "bad.toml", "[run]\nduration = -1\n");
    let r = experiment("attack", &out, &["--scenario", &bad.display().to_string()]);
    assert_input_error(&r, &["bad.toml"]);

    let no_jam = CASE_STUDY.replace("kind = \"jam\"", "kind = \"trip\"\nder = 9");
    let no_jam = no_jam
        .replace("center = [170.0, -40.0]       # [m]\n", "")
        .replace("radius = 60.0                 # [m]\n", "");
    let path = write(tmp.path(), "nojam.toml", &no_jam);
    let r = experiment("attack", &out, &["--scenario", &path.display().to_string()]);
    assert_input_error(&r, &["jammer"]);

    let r = experiment("attack", &out, &["--record-every", "0"]);
    assert_input_error(&r, &["--record-every"]);

    let empty = tmp.path().join("empty");
    fs::create_dir(&empty).unwrap();
    let r = sdmg(&["report", &empty.display().to_string()]);
    assert_input_error(&r, &["no experiment outputs"]);
    let r = sdmg(&["report", &tmp.path().join("missing").display().to_string()]);
    assert_input_error(&r, &["not a directory"]);
}

/// The three runs go through rayon; the outputs must not depend on how many threads it has.
#[test]
fn attack_outputs_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = short_case_study(tmp.path());
    let on_threads = |threads: &str, out: &Path| {
        let o = out.display().to_string();
        sdmg_with_env(
            &["experiment", "attack", "--scenario", &scenario, "--out", &o],
            &[("RAYON_NUM_THREADS", threads)],
        )
    };
    let files = [
        "result.json",
        "table.csv",
        "dynamic-jam/summary.json",
        "dynamic-jam/timeseries.csv",
    ];
    assert_both_write_the_same(tmp.path(), ["1", "2"], &on_threads, &files);
}
