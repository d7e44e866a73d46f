//! `sdmg experiment`: outputs, plots, shards and merge, bad input.

mod common;

use common::plots::{check_png, check_svg};
use common::{
    assert_input_error, assert_merge_refused_with_shard_1_of_2, experiment, json, merge, sdmg,
    write,
};
use sdmg_sim::scenario::CASE_STUDY;
use std::fs;
use std::path::Path;

fn out(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

fn read(dir: &str, name: &str) -> Vec<u8> {
    fs::read(Path::new(dir).join(name)).unwrap_or_else(|e| panic!("{dir}/{name}: {e}"))
}

/// `sdmg experiment KIND --out DIR --json` and `more` flags: DIR, the run, and the
/// result.json it printed, which names KIND.
fn result_json(tmp: &Path, kind: &str, more: &[&str]) -> (String, common::Run, serde_json::Value) {
    let dir = out(tmp, kind);
    let run = experiment(kind, &dir, &[more, &["--json"]].concat());
    let v = json(&run);
    assert_eq!(v["experiment"], kind);
    (dir, run, v)
}

#[test]
fn realizations_writes_json_csvs_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, run, v) = result_json(
        tmp.path(),
        "realizations",
        &["--realizations", "60", "--seed", "4"],
    );
    assert_eq!(
        (v["realizations"].as_u64(), v["seed"].as_u64()),
        (Some(60), Some(4))
    );
    let sets = v["sets"].as_object().unwrap();
    assert_eq!(sets.values().map(|c| c.as_u64().unwrap()).sum::<u64>(), 60);
    assert!(
        sets.keys()
            .all(|k| k.split(',').all(|id| id.parse::<u32>().is_ok())),
        "{sets:?}"
    );
    let below = v["dynamic"]["below_p_abs"].as_u64().unwrap();
    assert_eq!(
        v["dynamic"]["p_below_p_abs"].as_f64(),
        Some(below as f64 / 60.0)
    );
    let p_static = v["static"]["p_below_p_abs"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p_static));
    assert_eq!(v["static"]["set"], serde_json::json!([1, 2, 4, 5]));
    assert!(v["static_better"].as_u64().unwrap() <= 60);
    // stdout is result.json.
    assert_eq!(run.stdout.as_bytes(), read(&dir, "result.json"));

    let histogram = String::from_utf8(read(&dir, "histogram.csv")).unwrap();
    let mut lines = histogram.lines();
    assert_eq!(lines.next(), Some("set,count,frequency"));
    assert_eq!(lines.count(), sets.len());
    let cdf = String::from_utf8(read(&dir, "cdf.csv")).unwrap();
    assert!(cdf.starts_with("x,dynamic,static\n"));
    let last = cdf.lines().last().unwrap();
    assert!(last.starts_with("1.0,"), "{last}");
    assert_eq!(
        String::from_utf8(read(&dir, "samples.csv"))
            .unwrap()
            .lines()
            .count(),
        61
    );

    let d = Path::new(&dir);
    for stem in ["histogram", "cdf"] {
        check_png(&d.join(format!("{stem}.png")));
    }
    check_svg(
        &d.join("histogram.svg"),
        &[
            "DVSSS sets selected in 60 realizations",
            "relative frequency",
            "{1, 2, 4, 5, 7}",
        ],
    );
    check_svg(
        &d.join("cdf.svg"),
        &[
            "P(J^cq < x) over 60 realizations",
            "DVSSS",
            "static V = {1, 2, 4, 5}",
            "p_abs = 0.01",
            "0.01",
        ],
    );
}

#[test]
fn topologies_writes_json_csvs_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, run, v) = result_json(
        tmp.path(),
        "topologies",
        &["--graphs", "3", "--realizations", "40"],
    );
    assert_eq!(v["seed"], 1, "the scenario's seed by default");
    let graphs = v["per_graph"].as_array().unwrap();
    assert_eq!(graphs.len(), 3);
    assert_eq!(
        graphs[0]["subgraphs"], 3,
        "graph 1 is the case study's layout"
    );
    for g in graphs {
        assert!(g["subgraphs"].as_u64().unwrap() >= 1);
        assert!(!g["static_set"].as_array().unwrap().is_empty());
        for policy in ["static", "dynamic"] {
            let b = &g[policy]["j_cq"];
            let q = |k: &str| b[k].as_f64().unwrap();
            assert!(
                q("min") <= q("whisker_low") && q("whisker_low") <= q("q1"),
                "{b}"
            );
            assert!(q("q1") <= q("median") && q("median") <= q("q3"), "{b}");
            assert!(
                q("q3") <= q("whisker_high") && q("whisker_high") <= q("max"),
                "{b}"
            );
        }
    }
    assert_eq!(run.stdout.as_bytes(), read(&dir, "result.json"));
    let boxes = String::from_utf8(read(&dir, "boxplots.csv")).unwrap();
    assert!(boxes.starts_with("graph,subgraphs,policy,static_set,p_below_p_abs,min,whisker_low,q1,median,q3,whisker_high,max,mean,outliers\n"));
    assert_eq!(boxes.lines().count(), 1 + 2 * 3);
    assert_eq!(
        String::from_utf8(read(&dir, "samples.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 3 * 40
    );
    assert_eq!(
        String::from_utf8(read(&dir, "layouts.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 3 * 9
    );
    assert!(
        String::from_utf8(read(&dir, "outliers.csv"))
            .unwrap()
            .starts_with("graph,policy,j_cq\n")
    );
    let d = Path::new(&dir);
    check_png(&d.join("boxplots.png"));
    check_svg(
        &d.join("boxplots.svg"),
        &[
            "J^cq on 3 wireless layouts",
            "(a) static V",
            "(b) DVSSS",
            "ω=3",
            "wireless graph",
        ],
    );
}

/// Every data file of an output directory (plots may differ only by being redrawn).
const DATA: [&str; 4] = ["result.json", "histogram.csv", "cdf.csv", "samples.csv"];
const TOPO_DATA: [&str; 5] = [
    "result.json",
    "boxplots.csv",
    "outliers.csv",
    "layouts.csv",
    "samples.csv",
];

#[test]
fn shards_in_separate_directories_merge_into_a_single_run() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let whole = out(t, "whole");
    let args = ["--realizations", "45", "--seed", "9"];
    let r = sdmg(&[&["experiment", "realizations", "--out", &whole][..], &args].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
    // A job array: one directory per job, shards of 3.
    for k in 1..=3 {
        let dir = out(t, &format!("job{k}"));
        let shard = format!("{k}/3");
        let r = sdmg(
            &[
                &[
                    "experiment",
                    "realizations",
                    "--out",
                    &dir,
                    "--shard",
                    &shard,
                    "--threads",
                    "1",
                ][..],
                &args,
            ]
            .concat(),
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(
            r.stdout.contains(&format!("shard {k}/3: indices")),
            "{}",
            r.stdout
        );
        assert!(
            Path::new(&dir)
                .join(format!("shard-{k}-of-3.json"))
                .is_file()
        );
        assert!(
            !Path::new(&dir).join("result.json").exists(),
            "a shard writes only its shard file"
        );
    }
    let merged = out(t, "merged");
    let m = merge(
        &[&out(t, "job3"), &out(t, "job1"), &out(t, "job2")],
        &merged,
    );
    assert_eq!(m.code, 0, "{}", m.stderr);
    for f in DATA {
        assert_eq!(read(&merged, f), read(&whole, f), "{f}");
    }
    for f in ["histogram.png", "histogram.svg", "cdf.png", "cdf.svg"] {
        assert!(Path::new(&merged).join(f).is_file(), "{f}");
    }
    // --json on merge prints result.json too.
    let m = sdmg(&[
        "experiment",
        "merge",
        &out(t, "job1"),
        &out(t, "job2"),
        &out(t, "job3"),
        "--out",
        &merged,
        "--json",
    ]);
    assert_eq!(m.stdout.as_bytes(), read(&whole, "result.json"));
}

#[test]
fn topology_shards_in_one_directory_and_thread_counts() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let args = ["--graphs", "2", "--realizations", "25"];
    let one = out(t, "one");
    let two = out(t, "two");
    for (dir, threads) in [(&one, "1"), (&two, "2")] {
        let r = sdmg(
            &[
                &[
                    "experiment",
                    "topologies",
                    "--out",
                    dir,
                    "--threads",
                    threads,
                ][..],
                &args,
            ]
            .concat(),
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    for f in TOPO_DATA {
        assert_eq!(read(&one, f), read(&two, f), "{f}: 1 vs 2 threads");
    }
    let shards = out(t, "shards");
    for k in ["1/2", "2/2"] {
        let r = sdmg(
            &[
                &["experiment", "topologies", "--out", &shards, "--shard", k][..],
                &args,
            ]
            .concat(),
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let merged = out(t, "merged");
    let m = merge(&[&shards], &merged);
    assert_eq!(m.code, 0, "{}", m.stderr);
    for f in TOPO_DATA {
        assert_eq!(read(&merged, f), read(&one, f), "{f}: merged vs single run");
    }
    // One shard alone leaves a gap.
    assert_merge_refused_with_shard_1_of_2(
        Path::new(&shards),
        &t.join("lone"),
        &t.join("bad"),
        &[
            "shard-1-of-2.json covers indices 25..50 of 0..50",
            "run the missing --shard K/N slice(s)",
        ],
    );
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let o = out(t, "o");

    let no_gen = CASE_STUDY.replace("[generation]\nmin = 1000.0                  # p_min [W]\nmax = 4000.0                  # p_max [W]\n", "");
    assert_ne!(no_gen, CASE_STUDY);
    let f = write(t, "nogen.toml", &no_gen);
    let f = f.to_str().unwrap();
    for kind in ["realizations", "topologies"] {
        let r = sdmg(&["experiment", kind, "--scenario", f, "--out", &o]);
        assert_input_error(
            &r,
            &[
                "nogen.toml: the scenario has no [generation] section",
                "add `[generation]`",
            ],
        );
    }
    let no_static = CASE_STUDY.replace("static = [1, 2, 4, 5]", "");
    let f = write(t, "nostatic.toml", &no_static);
    let r = experiment("realizations", &o, &["--scenario", f.to_str().unwrap()]);
    assert_input_error(
        &r,
        &[
            "nostatic.toml: the scenario has no static set",
            "under [selection]",
        ],
    );
    // The topologies experiment makes its own static sets.
    let r = experiment(
        "topologies",
        &o,
        &[
            "--scenario",
            f.to_str().unwrap(),
            "--graphs",
            "1",
            "--realizations",
            "3",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);

    let f = write(
        t,
        "broken.toml",
        "[[der]]\nid = 1\nposition = [0.0, 0.0]\ncapacity = -5.0\n",
    );
    let r = experiment("realizations", &o, &["--scenario", f.to_str().unwrap()]);
    assert_input_error(&r, &["broken.toml:4:12: der.capacity"]);

    for bad in ["0/2", "3/2", "1/0", "two/3"] {
        let r = experiment("realizations", &o, &["--shard", bad]);
        assert_input_error(&r, &["--shard", "K/N"]);
    }
    let r = experiment("realizations", &o, &["--shard", "3/2"]);
    assert_input_error(&r, &["K = 3 is not one of the 2 slices"]);
    let r = experiment("topologies", &o, &["--graphs", "0"]);
    assert_input_error(&r, &["--graphs"]);
    let r = experiment("realizations", &o, &["--realizations", "0"]);
    assert_input_error(&r, &["--realizations"]);
    let r = experiment("realizations", &o, &["--threads", "0"]);
    assert_input_error(&r, &["--threads"]);
    // 4096 threads under a memory limit ended in a worker thread's panic: at most 256.
    for kind in ["realizations", "topologies", "campaign"] {
        let r = sdmg(&["experiment", kind, "--threads", "4096", "--out", &o]);
        assert_input_error(&r, &["--threads", "4096 is not in 1..=256"]);
    }
}

#[test]
fn merge_refuses_what_does_not_belong_together() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let a = out(t, "a");
    let b = out(t, "b");
    for (dir, seed, k) in [(&a, "1", "1/2"), (&b, "2", "2/2")] {
        let r = experiment(
            "realizations",
            dir,
            &["--realizations", "10", "--seed", seed, "--shard", k],
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let r = merge(&[&a, &b], &out(t, "m"));
    assert_input_error(
        &r,
        &[
            "shard-2-of-2.json does not belong to the same experiment as",
            "seed 2 rather than 1",
        ],
    );

    let c = out(t, "c");
    let r = experiment(
        "topologies",
        &c,
        &["--graphs", "1", "--realizations", "10", "--shard", "2/2"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = merge(&[&a, &c], &out(t, "m"));
    assert_input_error(&r, &["it is a topologies shard, not a realizations shard"]);

    // The same shard twice overlaps.
    let r = merge(&[&a, &a], &out(t, "m"));
    assert_input_error(&r, &["overlap"]);

    let empty = out(t, "empty");
    fs::create_dir_all(&empty).unwrap();
    let r = merge(&[&empty], &out(t, "m"));
    assert_input_error(&r, &["holds no shard-K-of-N.json file"]);
    let r = merge(&[&out(t, "missing")], &out(t, "m"));
    assert_input_error(&r, &["cannot read shard directory"]);
    let junk = write(t, "shard-1-of-1.json", "{\"format\": \"something else\"}");
    let r = merge(&[junk.to_str().unwrap()], &out(t, "m"));
    assert_input_error(&r, &["not an sdmg experiment shard file"]);
}

/// `merge` refuses edited shards (a DER that does not exist, an empty set, a J^cq of -1 or
/// 1e308) and a header claiming 2^32 realizations: exit 2, naming the file.
#[test]
fn merge_refuses_tampered_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let dir = out(t, "s");
    let r = experiment(
        "realizations",
        &dir,
        &["--realizations", "5", "--shard", "1/1"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = fs::read_to_string(Path::new(&dir).join("shard-1-of-1.json")).unwrap();
    let good: serde_json::Value = serde_json::from_str(&text).unwrap();
    let merge = |name: &str, v: &serde_json::Value| {
        let f = write(t, name, &v.to_string());
        merge(&[f.to_str().unwrap()], &out(t, "m"))
    };
    assert_eq!(merge("good.json", &good).code, 0);
    let cases: [(&str, &str, serde_json::Value, &str); 4] = [
        (
            "unknown.json",
            "vsc",
            serde_json::json!([1, 99]),
            "has DER 99",
        ),
        ("empty.json", "vsc", serde_json::json!([]), "is empty"),
        (
            "negative.json",
            "j_dynamic",
            serde_json::json!(-1.0),
            "is not a probability",
        ),
        (
            "huge.json",
            "j_static",
            serde_json::json!(1e308),
            "is not a probability",
        ),
    ];
    for (name, key, value, needle) in cases {
        let mut v = good.clone();
        v["records"][3][key] = value;
        let r = merge(name, &v);
        assert_input_error(
            &r,
            &[
                &format!("{name}: not an sdmg experiment shard file: record 3"),
                needle,
            ],
        );
    }
    let mut v = good.clone();
    v["header"]["realizations"] = 4294967296u64.into();
    v["shard"]["end"] = 4294967296u64.into();
    let r = merge("claims.json", &v);
    assert_input_error(
        &r,
        &[
            "claims.json: ",
            "it has 5 records for the 4294967296 indices",
        ],
    );
}
