//! `sdmg experiment attack` and `sdmg report`: outputs, Table III, plots, the HTML report.

mod common;

use common::{assert_input_error, json, sdmg, write};
use sdmg_sim::scenario::CASE_STUDY;
use std::fs;
use std::path::Path;

/// The case study shortened to two tertiary periods.
fn short_case_study(dir: &Path) -> String {
    let text = CASE_STUDY.replace("duration = 60.0", "duration = 40.0");
    assert_ne!(text, CASE_STUDY);
    write(dir, "short.toml", &text).display().to_string()
}

fn check_png(path: &Path) {
    let file = fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().expect("a valid PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a sane size")];
    let info = reader.next_frame(&mut buf).expect("valid PNG data");
    let channels = info.color_type.samples();
    let (w, h) = (info.width as usize, info.height as usize);
    assert!(w >= 800 && h >= 500, "{}: {w}×{h}", path.display());
    let dark = |x0: usize, x1: usize, y0: usize, y1: usize| {
        let mut n = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let p = &buf[y * info.line_size + x * channels..][..3];
                if p.iter().map(|&c| u32::from(c)).sum::<u32>() < 3 * 150 {
                    n += 1;
                }
            }
        }
        n
    };
    // Title, y tick labels, x axis description: text is rendered with the embedded font.
    assert!(
        dark(w / 4, 3 * w / 4, 0, 60) > 200,
        "{}: title",
        path.display()
    );
    assert!(
        dark(0, 100, 60, h - 100) > 200,
        "{}: y labels",
        path.display()
    );
    assert!(dark(100, w, h - 70, h) > 200, "{}: x label", path.display());
    assert!(
        dark(0, w, 0, h) < w * h / 2,
        "{}: mostly dark",
        path.display()
    );
}

fn check_svg(path: &Path, needles: &[&str]) {
    let text = fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{}: not XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    for n in needles {
        assert!(
            texts.iter().any(|t| t.contains(n)),
            "{}: no <text> with {n:?}",
            path.display()
        );
    }
}

#[test]
fn attack_reproduces_table_iii_with_plots_and_a_report() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = short_case_study(tmp.path());
    let out = tmp.path().join("attack");
    let out_s = out.display().to_string();
    let r = sdmg(&[
        "experiment",
        "attack",
        "--scenario",
        &scenario,
        "--out",
        &out_s,
        "--json",
    ]);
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
    let r = sdmg(&["report", &tmp.path().display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let html = fs::read_to_string(tmp.path().join("report.html")).unwrap();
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
    let r = sdmg(&[
        "experiment",
        "realizations",
        "--realizations",
        "20",
        "--out",
        &real,
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = sdmg(&["report", &tmp.path().display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let html = fs::read_to_string(tmp.path().join("report.html")).unwrap();
    assert!(html.contains("Realizations"));
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 2);
}

#[test]
fn bad_input_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o").display().to_string();
    let bad = write(tmp.path(), "bad.toml", "[run]\nduration = -1\n");
    let r = sdmg(&[
        "experiment",
        "attack",
        "--scenario",
        &bad.display().to_string(),
        "--out",
        &out,
    ]);
    assert_input_error(&r, &["bad.toml"]);

    let no_jam = CASE_STUDY.replace("kind = \"jam\"", "kind = \"trip\"\nder = 9");
    let no_jam = no_jam
        .replace("center = [170.0, -40.0]       # [m]\n", "")
        .replace("radius = 60.0                 # [m]\n", "");
    let path = write(tmp.path(), "nojam.toml", &no_jam);
    let r = sdmg(&[
        "experiment",
        "attack",
        "--scenario",
        &path.display().to_string(),
        "--out",
        &out,
    ]);
    assert_input_error(&r, &["jammer"]);

    let r = sdmg(&["experiment", "attack", "--out", &out, "--record-every", "0"]);
    assert_input_error(&r, &["--record-every"]);

    let empty = tmp.path().join("empty");
    fs::create_dir(&empty).unwrap();
    let r = sdmg(&["report", &empty.display().to_string()]);
    assert_input_error(&r, &["no experiment outputs"]);
    let r = sdmg(&["report", &tmp.path().join("missing").display().to_string()]);
    assert_input_error(&r, &["not a directory"]);
}
