//! `sdmg experiment campaign`: its files and their agreement with each other, shards, threads,
//! the report, and bad input. On the short case study (two 10 s periods), a few runs.

mod common;

use common::plots::{check_png, check_svg};
use common::{
    SHORT_CAMPAIGN, assert_input_error, assert_merge_refused_with_shard_1_of_2,
    assert_shards_merge_whatever_the_threads, experiment, experiment_on_short, json, read, report,
    table, write,
};
use std::fs;
use std::path::Path;

/// `sdmg experiment campaign --scenario SHORT --runs N --out DIR` and `more` flags.
fn campaign(dir: &Path, runs: &str, more: &[&str]) -> common::Run {
    experiment_on_short("campaign", dir, runs, more)
}

/// The data files of a campaign's directory (the plots are drawn from them).
const DATA: [&str; 6] = [
    "result.json",
    "periods.csv",
    "runs.csv",
    "load_steps.csv",
    "cdf.csv",
    "agreement.csv",
];

fn count(cells: &[&str], value: &str) -> u64 {
    cells.iter().filter(|c| **c == value).count() as u64
}

#[test]
fn a_campaign_writes_every_file_and_they_agree() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("c");
    let r = campaign(&dir, "3", &["--seed", "2", "--json"]);
    let v = json(&r);
    assert_eq!(r.stdout.as_bytes(), read(&dir, "result.json"));
    assert_eq!(v["experiment"], "campaign");
    assert_eq!((v["runs"].as_u64(), v["seed"].as_u64()), (Some(3), Some(2)));
    assert_eq!(v["periods_per_run"], 2);
    assert_eq!(v["duration"], 20.0);
    assert_eq!(v["static_set"], serde_json::json!([1, 2, 4, 5]));

    // periods.csv: one row per run × period; result.json counts what it holds.
    let p = table(&dir, "periods.csv");
    assert_eq!(p.rows.len(), 3 * 2);
    assert_eq!(p.column("run"), ["0", "0", "1", "1", "2", "2"]);
    assert_eq!(p.column("period"), ["1", "2", "1", "2", "1", "2"]);
    let agreed = p.column("agreed");
    let a = &v["agreement"];
    assert_eq!(a["periods"]["of"], 6);
    assert_eq!(a["periods"]["count"], count(&agreed, "true"));
    assert_eq!(a["undecided"], count(&agreed, ""));
    for (k, period) in a["by_period"].as_array().unwrap().iter().enumerate() {
        let in_k: Vec<&str> = agreed.iter().skip(k).step_by(2).copied().collect();
        assert_eq!(period["period"], k + 1);
        assert_eq!(period["count"], count(&in_k, "true"), "{period}");
    }
    for (policy, key) in [("dynamic", "dynamic"), ("static", "static")] {
        let j = p.numbers(&format!("{policy}_j_sc"));
        let carriable = p.column(&format!("{policy}_carriable"));
        let ok = j
            .iter()
            .zip(&carriable)
            .filter(|(j, c)| **c == "true" && j.is_some_and(|j| j < 0.1))
            .count();
        let s = &v[key];
        assert_eq!(s["carriable_j_sc_ok"]["count"], ok, "{policy}");
        assert_eq!(s["carriable_j_sc_ok"]["of"], count(&carriable, "true"));
        assert_eq!(
            s["all_vsc"],
            count(&p.column(&format!("{policy}_all_vsc")), "true")
        );
        let lo = p.numbers(&format!("{policy}_v_min"));
        let hi = p.numbers(&format!("{policy}_v_max"));
        let lo = lo.iter().flatten().copied().fold(f64::INFINITY, f64::min);
        let hi = hi
            .iter()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(s["v_band"], serde_json::json!([lo, hi]), "{policy}");
        assert!(lo > 300.0 && hi < 460.0, "{lo} {hi}");
        let max = j
            .iter()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(s["j_sc"]["max"], max);
    }
    let (jd, js) = (p.numbers("dynamic_j_sc"), p.numbers("static_j_sc"));
    let gaps: Vec<f64> = jd
        .iter()
        .zip(&js)
        .map(|(d, s)| d.unwrap() - s.unwrap())
        .collect();
    let worse = gaps.iter().filter(|&&g| g > 0.1).count();
    assert_eq!(v["comparison"]["dynamic_worse"]["count"], worse);
    let largest = gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(v["comparison"]["largest_gap"]["gap"], largest);
    let collisions: u64 = p.numbers("collisions").iter().flatten().sum::<f64>() as u64;
    assert_eq!(v["collisions"]["total"], collisions);
    let missing = p.column("missing");
    let with_missing = missing
        .iter()
        .filter(|m| !m.is_empty() && **m != "{}")
        .count();
    assert_eq!(v["missing"]["periods"], with_missing);

    // runs.csv: the variants; load_steps.csv: their steps.
    let runs = table(&dir, "runs.csv");
    assert_eq!(runs.column("run"), ["0", "1", "2"]);
    for loss in runs.numbers("loss") {
        assert!((0.0..=0.5).contains(&loss.unwrap()));
    }
    let agreed_by_run: u64 = runs.numbers("agreed_periods").iter().flatten().sum::<f64>() as u64;
    assert_eq!(a["periods"]["count"], agreed_by_run);
    // Two periods: 2 to 6 steps a run.
    let steps: Vec<f64> = runs.numbers("load_steps").into_iter().flatten().collect();
    assert!(steps.iter().all(|k| (2.0..=6.0).contains(k)), "{steps:?}");
    let load_steps = table(&dir, "load_steps.csv");
    assert_eq!(load_steps.rows.len(), steps.iter().sum::<f64>() as usize);
    for power in load_steps.numbers("power") {
        assert!((10_830.0..=18_050.0).contains(&power.unwrap()));
    }

    // The plots' data and the plots.
    let cdf = table(&dir, "cdf.csv");
    assert_eq!(cdf.header, ["x", "dynamic", "static"]);
    let last = cdf.rows.last().unwrap();
    assert_eq!((last[1].as_str(), last[2].as_str()), ("1.0", "1.0"));
    let agreement = table(&dir, "agreement.csv");
    assert_eq!(agreement.header, ["period", "runs", "agreed", "fraction"]);
    assert_eq!(agreement.column("runs"), ["3", "3"]);
    check_png(&dir.join("cdf.png"));
    check_png(&dir.join("agreement.png"));
    check_svg(
        &dir.join("cdf.svg"),
        &[
            "P(J^sc < x) over 3 runs × 2 periods",
            "DVSSS",
            "static V = {1, 2, 4, 5}",
            "J^sc = 0.1 A",
        ],
    );
    check_svg(
        &dir.join("agreement.svg"),
        &["runs whose DERs agreed", "tertiary period", "1", "2"],
    );

    // The report shows the campaign with both figures.
    let html = report(tmp.path());
    assert!(html.contains("Fault campaign"));
    assert!(html.contains("periods agreed"));
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 2);
}

/// `--export-run K` writes run K's two scenarios; simulated on their own they end every
/// period with the campaign's J^sc and bus band for that run.
#[test]
fn an_exported_run_simulates_as_in_the_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, exported) = (tmp.path().join("c"), tmp.path().join("e"));
    campaign(&dir, "3", &["--seed", "2"]);
    let r = campaign(&exported, "3", &["--seed", "2", "--export-run", "1"]);
    assert!(r.stdout.contains("run-1-dynamic.toml"), "{}", r.stdout);
    assert!(
        !exported.join("result.json").exists(),
        "nothing is simulated"
    );
    let p = table(&dir, "periods.csv");
    let of_run_1: Vec<usize> = (0..p.rows.len()).filter(|&k| p.rows[k][0] == "1").collect();
    assert_eq!(of_run_1.len(), 2);
    for policy in ["dynamic", "static"] {
        let scenario = exported.join(format!("run-1-{policy}.toml"));
        let out = tmp.path().join(format!("sim-{policy}"));
        let run = common::simulate(&scenario, &out, &[]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let summary = common::read_json(&out.join("summary.json"));
        let periods = summary["periods"].as_array().unwrap();
        assert_eq!(periods.len(), 2, "{policy}");
        let alone = |period: &serde_json::Value, column: &str| match column {
            "v_min" => period["v_band"][0].as_f64(),
            "v_max" => period["v_band"][1].as_f64(),
            _ => period["j_sc"].as_f64(),
        };
        for column in ["j_sc", "v_min", "v_max"] {
            let campaign = p.numbers(&format!("{policy}_{column}"));
            for (period, &row) in periods.iter().zip(&of_run_1) {
                let alone = alone(period, column).unwrap();
                let there = campaign[row].unwrap();
                assert!(
                    (alone - there).abs() <= 1e-9 * there.abs().max(1.0),
                    "{policy} {column}: alone {alone}, in the campaign {there}"
                );
            }
        }
    }
    let r = campaign(&exported, "3", &["--export-run", "3"]);
    assert_input_error(&r, &["--export-run 3", "runs 0..2"]);
}

#[test]
fn shards_merge_into_a_single_run_whatever_the_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let merged = assert_shards_merge_whatever_the_threads(
        t,
        ("campaign", "3"),
        "Campaign on 'short-case-study': 3 runs",
        &["1/2", "2/2"],
        &|_| DATA.map(String::from).to_vec(),
    );
    for f in ["cdf.png", "cdf.svg", "agreement.png", "agreement.svg"] {
        assert!(merged.join(f).is_file(), "{f}");
    }

    // A shard of a campaign with other parameters does not merge.
    let other = t.join("other");
    let r = campaign(&other, "3", &["--shard", "2/2", "--duration", "10"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_merge_refused_with_shard_1_of_2(
        &t.join("shards"),
        &other,
        &t.join("bad"),
        &[
            "does not belong to the same experiment",
            "1 tertiary periods (--duration) with trips rather than 2",
        ],
    );
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let o = t.join("o");
    let short = fs::read_to_string(SHORT_CAMPAIGN).unwrap();

    let r = campaign(&o, "0", &[]);
    assert_input_error(&r, &["--runs"]);
    let r = experiment("campaign", &o.display().to_string(), &[]);
    assert_input_error(&r, &["--runs"]);
    let r = campaign(&o, "2", &["--duration", "15"]);
    assert_input_error(
        &r,
        &[
            "--duration must be a positive whole number of tertiary periods",
            "15 s = 1.5 × T^tc",
            "T^tc = 10 s",
        ],
    );
    for bad in ["0", "-10", "nan", "inf"] {
        let r = campaign(&o, "2", &["--duration", bad]);
        assert_input_error(&r, &["--duration"]);
    }
    let r = campaign(&o, "2", &["--duration", "ten"]);
    assert_input_error(&r, &["--duration", "ten"]);
    for bad in ["0/2", "3/2", "x"] {
        let r = campaign(&o, "2", &["--shard", bad]);
        assert_input_error(&r, &["--shard", "K/N"]);
    }
    let r = campaign(&o, "2", &["--threads", "0"]);
    assert_input_error(&r, &["--threads"]);

    let scenario = |name: &str, text: &str| write(t, name, text).display().to_string();
    let run = |file: &str| {
        experiment(
            "campaign",
            &o.display().to_string(),
            &["--scenario", file, "--runs", "2"],
        )
    };
    let f = scenario("nostatic.toml", &short.replace("static = [1, 2, 4, 5]", ""));
    assert_input_error(
        &run(&f),
        &[
            "nostatic.toml: the scenario has no static set, but the campaign experiment",
            "`static = [1, 2, 4, 5]` (DER ids) under [selection]",
        ],
    );
    let f = scenario(
        "odd.toml",
        &short.replace("duration = 20.0", "duration = 25.0"),
    );
    assert_input_error(
        &run(&f),
        &[
            "odd.toml: run.duration",
            "whole number of tertiary periods",
            "--duration",
        ],
    );
    let f = scenario(
        "broken.toml",
        &short.replace("capacity = 3000.0", "capacity = -5.0"),
    );
    assert_input_error(&run(&f), &["broken.toml:", "der.capacity"]);
    // The power-talk frames carry ids up to 255: the dynamic runs cannot start.
    let f = scenario("big-id.toml", &short.replace("id = 9\n", "id = 300\n"));
    assert_input_error(
        &run(&f),
        &[
            "big-id.toml: cannot simulate the dynamic runs",
            "DER id 300",
        ],
    );
    assert!(
        !o.join("result.json").exists(),
        "nothing written on bad input"
    );
}
