//! `sdmg simulate` through the binary: outputs, determinism, faults and bad input.

mod common;
use common::*;
use sdmg_sim::scenario::CASE_STUDY;
use std::fs;

fn case_study(dir: &std::path::Path) -> std::path::PathBuf {
    let example = sdmg(&["example"]);
    assert_eq!(example.code, 0);
    // Shorter than the paper's 60 s to keep the test quick: one tertiary period and a half.
    let text = example.stdout.replace("duration = 60.0", "duration = 30.0");
    write(dir, "case.toml", &text)
}

#[test]
fn writes_timeseries_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = case_study(dir.path());
    let out = dir.path().join("out");
    let r = simulate(&scenario, &out, &["--record-every", "0.01", "--json"]);
    let printed = json(&r);
    let file = read_json(&out.join("summary.json"));
    assert_eq!(printed, file, "--json prints summary.json");

    let fin = &file["final"];
    let v = fin["bus_voltage"]["bus"].as_f64().unwrap();
    assert!((v - 380.0).abs() < 1.0, "bus voltage {v}");
    for id in 1..=9 {
        let id = id.to_string();
        assert!(fin["der_current"][&id].is_f64(), "current of DER {id}");
        let mode = fin["der_mode"][&id].as_str().unwrap();
        assert!(mode == "vsc" || mode == "csc", "mode {mode}");
    }
    let periods = file["periods"].as_array().unwrap();
    assert_eq!(periods.len(), 2);
    for (k, p) in periods.iter().enumerate() {
        assert_eq!(p["index"], k as u64);
        assert_eq!(p["start"].as_f64().unwrap(), 20.0 * k as f64);
        assert!(p["vsc"].as_array().is_some_and(|v| !v.is_empty()));
        assert!(p["j_cq"].is_f64() && p["j_sc"].is_f64());
    }

    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert_eq!(header[1], "v_bus");
    assert_eq!(header[2], "i_1");
    assert_eq!(header[11], "mode_1");
    assert_eq!(header.len(), 1 + 1 + 9 + 9);
    let rows: Vec<&str> = lines.collect();
    // 30 s at one row per 10 ms, both ends included.
    assert_eq!(rows.len(), 3001);
    let last: Vec<&str> = rows[3000].split(',').collect();
    assert_eq!(last[0], "30.0");
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    // Nothing left under temporary names.
    assert_eq!(file_names(&out), ["summary.json", "timeseries.csv"]);
}

#[test]
fn same_scenario_and_seed_give_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = case_study(dir.path());
    let first = assert_both_write_the_same(
        dir.path(),
        ["a", "b"],
        &|_, out| simulate(&scenario, out, &[]),
        &["summary.json", "timeseries.csv"],
    );
    // A different seed draws other capacities.
    let text = fs::read_to_string(&scenario)
        .unwrap()
        .replace("seed = 1 ", "seed = 2 ");
    let other = write(dir.path(), "seed2.toml", &text);
    let out = dir.path().join("c");
    assert_eq!(simulate(&other, &out, &[]).code, 0);
    assert!(read(&out, "summary.json") != first[0]);
}

#[test]
fn a_blow_up_stops_with_time_and_quantity_and_keeps_the_data() {
    // An earlier good run's outputs in the same directory are kept.
    let (_dir, out, r) = blow_up_over(
        &[("timeseries.csv", "earlier"), ("summary.json", "{}")],
        &[],
    );
    assert!(!r.stderr.contains("panicked"));
    assert!(r.stderr.contains("t = 0.0005 s"), "{}", r.stderr);
    assert!(r.stderr.contains("voltage of bus \"bus\""), "{}", r.stderr);
    assert!(r.stderr.contains("timeseries.partial.csv"), "{}", r.stderr);
    assert_eq!(
        fs::read_to_string(out.join("timeseries.csv")).unwrap(),
        "earlier"
    );
    assert_eq!(fs::read_to_string(out.join("summary.json")).unwrap(), "{}");
    let csv = fs::read_to_string(out.join("timeseries.partial.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(!rows.is_empty());
    for row in rows {
        for x in row.split(',').take(3) {
            let x: f64 = x.parse().unwrap();
            assert!(x.is_finite() && x.abs() < 3800.0, "garbage {x} in {row}");
        }
    }
    let summary = read_json(&out.join("summary.partial.json"));
    assert!(summary["error"].as_str().unwrap().contains("blow-up"));
}

#[test]
fn a_run_in_which_every_der_trips_exits_3_with_complete_outputs() {
    let (dir, scenario) = scenario_in_temp_dir(
        "dark.toml",
        "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 6000\n\n\
         [[der]]\nid = 2\nposition = [10, 0]\ncapacity = 6000\n\n\
         [[load]]\npower = 5000\n\n[selection]\npolicy = \"static\"\nstatic = [1]\n\n\
         [control]\ntertiary_period = 1.0\n\n[run]\nduration = 2.0\n\n\
         [[event]]\nat = 0.5\nkind = \"trip\"\nder = 2\n\n\
         [[event]]\nat = 1.25\nkind = \"trip\"\nder = 1\n",
    );
    let out = dir.path().join("out");
    let r = simulate(&scenario, &out, &[]);
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert_eq!(r.stderr.lines().count(), 1, "one line: {}", r.stderr);
    assert!(
        r.stderr
            .contains("every DER was offline from t = 1.25 s to the end of the run"),
        "{}",
        r.stderr
    );
    // Both outputs are complete: every row to the end, both periods in the summary.
    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 2001);
    assert!(rows[2000].starts_with("2.0,"), "{}", rows[2000]);
    assert!(rows[1250..].iter().all(|r| r.ends_with(",off,off")));
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(
        summary["blackouts"],
        serde_json::json!([{ "start": 1.25, "end": null }])
    );
    assert!(summary.get("error").is_none());
    assert_eq!(summary["periods"].as_array().unwrap().len(), 2);
    assert_eq!(summary["final"]["der_mode"]["1"], "off");
    assert_eq!(file_names(&out), ["summary.json", "timeseries.csv"]);
    // --json still prints the summary.
    let r = simulate(&scenario, &out, &["--json"]);
    assert_eq!(r.code, 3, "{}", r.stderr);
    let printed: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(printed, summary);
}

#[test]
fn bad_input_is_exit_2_and_touches_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = case_study(dir.path());
    let out = dir.path().join("out");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("summary.json"), "earlier run").unwrap();
    for every in ["0", "abc"] {
        assert_input_error(
            &simulate(&scenario, &out, &["--record-every", every]),
            &["--record-every"],
        );
    }
    assert_input_error(&sdmg(&["simulate", scenario.to_str().unwrap()]), &["--out"]);
    // `text` written to `name` is an input error whose message has every needle.
    let refused = |name: &str, text: &str, needles: &[&str]| {
        let path = write(dir.path(), name, text);
        assert_input_error(&simulate(&path, &out, &[]), needles);
    };
    refused(
        "floating.toml",
        "[[grid.bus]]\nid = \"a\"\n[[grid.bus]]\nid = \"b\"\n\n\
         [[der]]\nid = 1\nposition = [0, 0]\ncapacity = 5\nbus = \"a\"\n",
        &["floating.toml", "\"b\""],
    );
    refused(
        "unknown.toml",
        "[[grid.bus]]\nid = \"a\"\n\n[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 5\nbus = \"z\"\n",
        &["unknown.toml", "\"z\""],
    );
    refused(
        "no_vsc.toml",
        "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 5\nmode = \"csc\"\n",
        &["no_vsc.toml", "voltage source"],
    );
    refused(
        "apart.toml",
        "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 9000\nmode = \"vsc\"\n\n\
         [[der]]\nid = 2\nposition = [900, 0]\ncapacity = 9000\nmode = \"vsc\"\n",
        &["apart.toml", "no voltage-source set is possible"],
    );
    // A commissioning set that makes a fixed CSC a voltage source, under the default policy.
    refused(
        "against.toml",
        "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 9000\n\n\
         [[der]]\nid = 2\nposition = [10, 0]\ncapacity = 9000\nmode = \"csc\"\n\n\
         [selection]\nstatic = [1, 2]\n",
        &[
            "against.toml:13:14: selection.static",
            "der 2 has mode = \"csc\" (line 6)",
        ],
    );
    refused(
        "big_id.toml",
        "[[der]]\nid = 300\nposition = [0, 0]\ncapacity = 9000\n",
        &["big_id.toml", "DER id 300", "power-talk frame"],
    );
    // The earlier output is intact.
    assert_eq!(
        fs::read_to_string(out.join("summary.json")).unwrap(),
        "earlier run"
    );
    assert!(!out.join("timeseries.csv").exists());
}

/// A reader that stops early (`sdmg simulate … --json | head -c 100`) ends sdmg by SIGPIPE,
/// quietly, as any Unix filter, not with a panic; the files written are complete. A 600 s run
/// prints about 330 KB of summary, more than a pipe holds.
#[cfg(unix)]
#[test]
fn a_reader_that_stops_early_ends_it_quietly() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    let text = CASE_STUDY.replace("duration = 60.0 ", "duration = 600.0 ");
    assert_ne!(text, CASE_STUDY);
    let (tmp, scenario) = scenario_in_temp_dir("long.toml", &text);
    let out = tmp.path().join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sdmg"))
        .args(["simulate", scenario.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--json", "--record-every", "1.0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = [0u8; 100];
    child.stdout.take().unwrap().read_exact(&mut head).unwrap();
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(status.signal(), Some(libc::SIGPIPE), "{status:?}: {stderr}");
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["periods"].as_array().unwrap().len(), 30);
}

/// The default `--record-every` (1 ms) is never an error: with a step of 10 ms the rows come
/// every step, and stderr says so; an explicit interval below a step is refused.
#[test]
fn the_default_record_interval_follows_a_long_step() {
    let text = CASE_STUDY
        .replace("duration = 60.0", "duration = 0.1")
        .replace("primary_period = 1e-4", "primary_period = 1e-2")
        .replace("policy = \"dynamic\"", "policy = \"static\"");
    let (tmp, scenario) = scenario_in_temp_dir("long-step.toml", &text);
    let out = tmp.path().join("out");
    let r = simulate(&scenario, &out, &[]);
    assert_eq!(r.code, 0, "stderr: {}", r.stderr);
    assert!(
        r.stderr.contains("recording every primary period, 0.01 s"),
        "{}",
        r.stderr
    );
    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(&times[..3], ["0.0", "0.01", "0.02"]);
    let r = simulate(&scenario, &out, &["--record-every", "1e-3"]);
    assert_input_error(&r, &["--record-every", "0.01 s"]);
}
