//! `sdmg report DIR`: one self-contained `DIR/report.html` with the tables and figures of
//! every experiment found in DIR and its immediate subdirectories (by the `experiment`
//! field of their `result.json`). Figures are inlined as base64 PNG data URIs: the file
//! opens anywhere, offline, with no external reference.

use crate::error::{CliError, Result};
use serde_json::Value;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Directory holding experiment outputs (itself or its immediate subdirectories)
    dir: PathBuf,
}

pub fn run(args: &Args) -> Result<()> {
    let path = write(&args.dir)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Writes `dir/report.html`; returns its path.
pub fn write(dir: &Path) -> Result<PathBuf> {
    if !dir.is_dir() {
        return Err(CliError::input(format!(
            "{}: not a directory",
            dir.display()
        )));
    }
    let mut candidates = vec![dir.to_path_buf()];
    let mut subdirs: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(|e| CliError::input(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    subdirs.sort();
    candidates.extend(subdirs);

    let mut body = String::new();
    let mut found = 0;
    for d in &candidates {
        let Ok(text) = fs::read_to_string(d.join("result.json")) else {
            continue;
        };
        let Ok(result) = serde_json::from_str::<Value>(&text) else {
            continue;
        };
        let name = d
            .strip_prefix(dir)
            .ok()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or(".".to_string(), |p| p.display().to_string());
        let section = match result["experiment"].as_str() {
            Some("realizations") => realizations(d, &name, &result)?,
            Some("topologies") => topologies(d, &name, &result)?,
            Some("attack") => attack(d, &name, &result)?,
            Some("campaign") => campaign(d, &name, &result)?,
            Some("security") => security(d, &name, &result)?,
            _ => continue,
        };
        body.push_str(&section);
        found += 1;
    }
    if found == 0 {
        return Err(CliError::input(format!(
            "{}: no experiment outputs (result.json of realizations, topologies, attack, \
             campaign or security) in it or its subdirectories",
            dir.display()
        )));
    }
    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>sdmg report</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n\
         <h1>sdmg report</h1>\n<p>Software-defined control of DC microgrids under cyber attack: \
         the experiments found in <code>{}</code> ({found}). Every figure's data is in the CSV of \
         the same name beside it.</p>\n{body}</body>\n</html>\n",
        escape(&dir.display().to_string())
    );
    let path = dir.join("report.html");
    super::experiment::write_text(&path, &html)?;
    Ok(path)
}

const CSS: &str = "body { font-family: sans-serif; max-width: 72em; margin: 2em auto; padding: 0 1em; \
color: #222; line-height: 1.45; }\nh1 { border-bottom: 2px solid #0072b2; }\n\
h2 { margin-top: 2.5em; border-bottom: 1px solid #ccc; }\n\
table { border-collapse: collapse; margin: 1em 0; font-size: 0.92em; }\n\
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }\n\
th { background: #eef4f8; }\nfigure { margin: 1.5em 0; }\n\
figure img { max-width: 100%; border: 1px solid #ddd; }\n\
figcaption { color: #444; font-size: 0.92em; }\ncode { background: #f4f4f4; padding: 0 0.2em; }\n";

/// `s` as HTML text or attribute value: every character that could end either escaped.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// A value of `result.json` as escaped HTML text: a string as it is, anything else as JSON.
/// Every value taken from a result file reaches the page through this or [`escape`].
fn text(v: &Value) -> String {
    match v {
        Value::String(s) => escape(s),
        other => escape(&other.to_string()),
    }
}

/// A value of `result.json` as plain text, not yet escaped (for [`table`], which escapes):
/// a string as it is, anything else as JSON.
fn raw(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A `<figure>` with the PNG inlined, or a note if it is missing.
fn figure(dir: &Path, file: &str, caption: &str) -> String {
    match fs::read(dir.join(file)) {
        Ok(bytes) => format!(
            "<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\">\
             <figcaption>{2}</figcaption></figure>\n",
            escape(file),
            base64(&bytes),
            caption
        ),
        Err(_) => format!("<p><em>{} is missing.</em></p>\n", escape(file)),
    }
}

fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>\n<tr>");
    for h in header {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s.push_str("</tr>\n");
    for r in rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{}</td>", escape(c));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table>\n");
    s
}

/// A set of ids as `{1, 2, 4}`, not yet escaped.
fn set(v: &Value) -> String {
    let ids: Vec<String> = v
        .as_array()
        .into_iter()
        .flatten()
        .map(|x| match x {
            Value::String(s) => s.clone(),
            other => other.to_string(),
        })
        .collect();
    format!("{{{}}}", ids.join(", "))
}

fn f3(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.3}"))
}

fn e2(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.2e}"))
}

fn heading(title: &str, name: &str, r: &Value) -> String {
    format!(
        "<h2>{} <small>(<code>{}</code>)</small></h2>\n<p>Scenario <code>{}</code>, seed {}.</p>\n",
        title,
        escape(name),
        escape(r["scenario"].as_str().unwrap_or("?")),
        text(&r["seed"])
    )
}

fn realizations(dir: &Path, name: &str, r: &Value) -> Result<String> {
    let mut s = heading("Realizations of P<sub>M</sub> (Fig. 9)", name, r);
    s.push_str(&table(
        &[
            "",
            "DVSSS",
            &format!("static V = {}", set(&r["static"]["set"])),
        ],
        &[
            vec![
                "P(J^cq < p_abs)".into(),
                f3(&r["dynamic"]["p_below_p_abs"]),
                f3(&r["static"]["p_below_p_abs"]),
            ],
            vec![
                "median J^cq".into(),
                e2(&r["dynamic"]["j_cq"]["median"]),
                e2(&r["static"]["j_cq"]["median"]),
            ],
        ],
    ));
    let _ = writeln!(
        s,
        "<p>{} realizations, p<sub>abs</sub> = {}; the static set had the lower J<sup>cq</sup> in {} \
         draws; {} distinct DVSSS sets.</p>",
        text(&r["realizations"]),
        text(&r["p_abs"]),
        text(&r["static_better"]),
        text(&r["distinct_sets"])
    );
    s.push_str(&figure(
        dir,
        "histogram.png",
        "Fig. 9a: how often DVSSS selected each voltage-source set over the draws of the \
         capacities P<sub>M</sub>.",
    ));
    s.push_str(&figure(
        dir,
        "cdf.png",
        "Fig. 9b: empirical probability that J<sup>cq</sup> (probability that the CSC capacity \
         cannot cover the demand) is below x, for DVSSS and for the static set; the dashed line \
         is p<sub>abs</sub>.",
    ));
    Ok(s)
}

fn topologies(dir: &Path, name: &str, r: &Value) -> Result<String> {
    let mut s = heading("Random wireless topologies (Fig. 10)", name, r);
    let rows: Vec<Vec<String>> = r["per_graph"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|g| {
            vec![
                g["graph"].to_string(),
                g["subgraphs"].to_string(),
                g["links"].to_string(),
                set(&g["static_set"]),
                f3(&g["dynamic"]["p_below_p_abs"]),
                f3(&g["static"]["p_below_p_abs"]),
                e2(&g["dynamic"]["j_cq"]["median"]),
                e2(&g["static"]["j_cq"]["median"]),
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "graph",
            "subgraphs",
            "links",
            "static V",
            "DVSSS P(J^cq<p_abs)",
            "static P(J^cq<p_abs)",
            "DVSSS median J^cq",
            "static median J^cq",
        ],
        &rows,
    ));
    let _ = writeln!(
        s,
        "<p>{} graphs × {} realizations; overall P(J<sup>cq</sup> &lt; p<sub>abs</sub>): DVSSS {}, \
         static {}.</p>",
        text(&r["graphs"]),
        text(&r["realizations"]),
        f3(&r["overall"]["dynamic"]["p_below_p_abs"]),
        f3(&r["overall"]["static"]["p_below_p_abs"])
    );
    s.push_str(&figure(
        dir,
        "boxplots.png",
        "Fig. 10: J<sup>cq</sup> per wireless layout for its most frequent set (static) and for \
         DVSSS: median, quartiles, whiskers and outliers.",
    ));
    Ok(s)
}

fn attack(dir: &Path, name: &str, r: &Value) -> Result<String> {
    let mut s = heading("Jamming attack (Figs. 7–8, Table III)", name, r);
    let _ = writeln!(
        s,
        "<p>{} s simulated three times: the static set V = {} without and with the jammer, and \
         DVSSS (the set chosen over power talk every tertiary period) with it. J<sup>sc</sup> \
         [A] is the current-sharing error at the end of each period.</p>",
        text(&r["duration"]),
        escape(&set(&r["static_set"]))
    );
    let rows: Vec<Vec<String>> = r["periods"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|p| {
            vec![
                p["period"].to_string(),
                e2(&p["static_no_jam"]["j_cq"]),
                f3(&p["static_no_jam"]["j_sc"]),
                e2(&p["static_jam"]["j_cq"]),
                f3(&p["static_jam"]["j_sc"]),
                set(&p["dynamic"]["vsc"]),
                e2(&p["dynamic"]["j_cq"]),
                f3(&p["dynamic"]["j_sc"]),
                p["dynamic"]["agreed"]
                    .as_bool()
                    .map_or("-".into(), |x| if x { "yes" } else { "no" }.into()),
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "period",
            "static, no jam: J^cq",
            "J^sc [A]",
            "static, jam: J^cq",
            "J^sc [A]",
            "DVSSS V",
            "J^cq",
            "J^sc [A]",
            "agreed",
        ],
        &rows,
    ));
    for run in r["runs"].as_array().into_iter().flatten() {
        let (Some(sub), Some(title)) = (run["name"].as_str(), run["title"].as_str()) else {
            continue;
        };
        // A run's figures are in a subdirectory of its own: a name that is not one plain
        // directory name (`..`, `/etc`) would read files from elsewhere into the page.
        let mut parts = Path::new(sub).components();
        if !matches!(
            (parts.next(), parts.next()),
            (Some(std::path::Component::Normal(_)), None)
        ) {
            continue;
        }
        let d = dir.join(sub);
        let _ = writeln!(s, "<h3>{}</h3>", escape(title));
        s.push_str(&figure(
            &d,
            "voltage.png",
            "Voltage at the PCC (the first bus) over time. Shaded: the power-talk channels \
             (secondary control suspended while the DERs exchange their capacities by modulating \
             the bus voltage); dotted lines: period starts; dashed lines: the voltage-source set V \
             in force from there.",
        ));
        s.push_str(&figure(
            &d,
            "currents.png",
            "Output currents of the DERs over time, with the same marks. Under the jammer a \
             static VSC that cannot talk to the others fails to share the load; DVSSS leaves it \
             out of V.",
        ));
    }
    Ok(s)
}

/// `count/of (x %)` of a `{of, count, fraction}` share.
fn share(v: &Value) -> String {
    match v["fraction"].as_f64() {
        Some(f) => format!("{}/{} ({:.1} %)", v["count"], v["of"], 100.0 * f),
        None => format!("{}/{}", v["count"], v["of"]),
    }
}

fn band(v: &Value) -> String {
    match (v[0].as_f64(), v[1].as_f64()) {
        (Some(lo), Some(hi)) => format!("{lo:.2} – {hi:.2}"),
        _ => "-".into(),
    }
}

fn campaign(dir: &Path, name: &str, r: &Value) -> Result<String> {
    let mut s = heading("Fault campaign", name, r);
    let _ = writeln!(
        s,
        "<p>{} random variants of the scenario ({} s, {} tertiary periods each; trips {}), each \
         simulated with DVSSS and with the static set V = {}: a jammer of random centre, radius \
         and start, random packet loss, random load steps{}. J<sup>sc</sup> [A] is the \
         current-sharing error at the end of each period; a period is carriable when its VSCs \
         can supply what the CSCs leave of the load without absorbing power.</p>",
        text(&r["runs"]),
        text(&r["duration"]),
        text(&r["periods_per_run"]),
        if r["trips"] == true { "on" } else { "off" },
        escape(&set(&r["static_set"])),
        if r["trips"] == true {
            " and a DER that may trip and rejoin"
        } else {
            ""
        }
    );
    let gap = &r["comparison"]["largest_gap"];
    let largest = match gap["gap"].as_f64() {
        Some(g) => format!("{g:.3} A (run {}, period {})", gap["run"], gap["period"]),
        None => "-".into(),
    };
    let (d, st) = (&r["dynamic"], &r["static"]);
    let j_ok = format!(
        "J^sc < {} A, of the carriable periods",
        r["thresholds"]["j_sc"]
    );
    let rows = vec![
        vec![
            "periods agreed".into(),
            share(&r["agreement"]["periods"]),
            "".into(),
        ],
        vec![
            "agreed right after a failed period".into(),
            share(&r["agreement"]["after_failure"]),
            "".into(),
        ],
        vec![
            j_ok,
            share(&d["carriable_j_sc_ok"]),
            share(&st["carriable_j_sc_ok"]),
        ],
        vec![
            "periods with every DER a VSC".into(),
            d["all_vsc"].to_string(),
            st["all_vsc"].to_string(),
        ],
        vec![
            "bus-voltage band [V]".into(),
            band(&d["v_band"]),
            band(&st["v_band"]),
        ],
        vec![
            format!("DVSSS worse by > {} A", r["thresholds"]["gap"]),
            share(&r["comparison"]["dynamic_worse"]),
            "".into(),
        ],
        vec![
            "largest gap J^sc_dyn − J^sc_static".into(),
            largest,
            "".into(),
        ],
        vec![
            "collisions (periods with any)".into(),
            format!(
                "{} ({})",
                r["collisions"]["total"], r["collisions"]["periods"]
            ),
            "".into(),
        ],
        vec![
            "periods with DERs missing from a roster".into(),
            r["missing"]["periods"].to_string(),
            "".into(),
        ],
    ];
    s.push_str(&table(
        &[
            "",
            "DVSSS",
            &format!("static V = {}", set(&r["static_set"])),
        ],
        &rows,
    ));
    s.push_str(&figure(
        dir,
        "cdf.png",
        "Empirical probability that the current-sharing error J<sup>sc</sup> at the end of a \
         period is below x, over every period of every run, for DVSSS and for the static set; \
         the dashed line is the 0.1 A threshold.",
    ));
    s.push_str(&figure(
        dir,
        "agreement.png",
        "Fraction of the runs in which every DER decoded the same complete view in the power-talk \
         channel of each tertiary period.",
    ));
    Ok(s)
}

/// Whether `name` is one plain directory name (not `..`, `/etc` or `a/b`): names taken from
/// a result file must not lead the report to read files from elsewhere.
fn plain(name: &str) -> bool {
    let mut parts = Path::new(name).components();
    matches!(
        (parts.next(), parts.next()),
        (Some(std::path::Component::Normal(_)), None)
    )
}

/// `count/of` of a `{count, of, fraction}`, or `-`.
fn share_of(v: &Value) -> String {
    match (v["count"].as_u64(), v["of"].as_u64()) {
        (Some(k), Some(n)) => format!("{k}/{n}"),
        _ => "-".into(),
    }
}

/// `mean / max` of a `{runs, mean, max}` spread.
fn spread(v: &Value) -> String {
    match (v["mean"].as_f64(), v["max"].as_f64()) {
        (Some(a), Some(b)) => format!("{a:.2} / {b:.2}"),
        _ => "-".into(),
    }
}

fn security(dir: &Path, name: &str, r: &Value) -> Result<String> {
    let mut s = heading("Attack × defence matrix", name, r);
    let _ = writeln!(
        s,
        "<p>Every attack against every defence, {} runs per cell of {} s ({} policy); each run \
         draws its seed, the target DER among the static set V = {} and the attack's start. An \
         attack on the voltage reaches its aim when a bus ends more than {} V from v_ref; an \
         attack on the sharing when J<sup>sc</sup> exceeds {} A at the end of some period. \
         |Δv| is max |v − v_ref| over every bus and primary step from {} s to {} s (mean / max \
         over the runs); refused counts the attacker datagrams the data plane refused, of those \
         injected.</p>",
        text(&r["runs"]),
        text(&r["duration"]),
        text(&r["policy"]),
        escape(&set(&r["static_set"])),
        r["thresholds"]["voltage"]
            .as_f64()
            .map_or("-".into(), |v| format!("{v:.2}")),
        text(&r["thresholds"]["j_sc"]),
        text(&r["window"][0]),
        text(&r["window"][1])
    );
    let rows: Vec<Vec<String>> = r["cells"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|c| {
            let max_j = c["j_sc"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| p["j_sc"]["max"].as_f64())
                .reduce(f64::max);
            let x = &c["rejected"];
            let refused = ["bad_tag", "replayed", "malformed", "unknown_sender"]
                .iter()
                .map(|k| x[k].as_u64())
                .try_fold(0u64, |acc, n| n.map(|n| acc.saturating_add(n)));
            vec![
                raw(&c["attack"]),
                raw(&c["defence"]),
                share_of(&c["aim"]),
                share_of(&c["voltage_moved"]),
                share_of(&c["sharing_broken"]),
                spread(&c["max_deviation"]),
                spread(&c["end_deviation"]),
                max_j.map_or("-".into(), |j| format!("{j:.3}")),
                match refused {
                    Some(n) => format!("{n}/{}", raw(&x["injected"])),
                    None => "-".into(),
                },
                raw(&c["flagged_runs"]),
                c["target_flagged"]
                    .as_u64()
                    .map_or("-".into(), |n| n.to_string()),
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "attack",
            "defence",
            "aim reached",
            "v moved > 2 %",
            "J^sc > 1 A",
            "|Δv| [V]",
            "end |Δv| [V]",
            "max J^sc [A]",
            "refused",
            "runs with a DER flagged",
            "target flagged",
        ],
        &rows,
    ));
    let alarms: Vec<Vec<String>> = r["false_alarms"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|f| {
            vec![
                raw(&f["defence"]),
                format!("{}/{}", raw(&f["runs"]["count"]), raw(&f["runs"]["of"])),
                format!(
                    "{}/{}",
                    raw(&f["periods"]["count"]),
                    raw(&f["periods"]["of"])
                ),
            ]
        })
        .collect();
    s.push_str("<p>False alarms: DERs flagged in the attack-free runs.</p>\n");
    s.push_str(&table(
        &["defence", "runs with a flag", "periods with a flag"],
        &alarms,
    ));
    s.push_str(&figure(
        dir,
        "aim.png",
        "Share of the runs in which each attack reached its aim, per defence.",
    ));
    let defences: Vec<&str> = r["defences"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|d| d["name"].as_str())
        .collect();
    let shown: Vec<&str> = match (defences.first(), defences.last()) {
        (Some(a), Some(b)) if a != b => vec![a, b],
        (Some(a), _) => vec![a],
        _ => vec![],
    };
    for a in r["attacks"].as_array().into_iter().flatten().skip(1) {
        let Some(attack) = a["name"].as_str().filter(|n| plain(n)) else {
            continue;
        };
        let _ = writeln!(
            s,
            "<h3>{}: its worst run without a defence and with the strongest</h3>\n<p>{}</p>",
            escape(attack),
            text(&a["what"])
        );
        for d in shown.iter().filter(|d| plain(d)) {
            let sub = dir.join("worst").join(attack).join(d);
            if !sub.is_dir() {
                continue;
            }
            s.push_str(&figure(
                &sub,
                "voltage.png",
                &format!(
                    "Bus voltage over time, attack {}, defence {}.",
                    escape(attack),
                    escape(d)
                ),
            ));
            s.push_str(&figure(
                &sub,
                "currents.png",
                &format!(
                    "DER output currents over time, attack {}, defence {}.",
                    escape(attack),
                    escape(d)
                ),
            ));
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use scraper::{Html, Selector};
    use serde_json::json;

    /// What an attacker writes into every field of a result file.
    const PAYLOAD: &str = "<script>alert(1)</script>\"'><img src=x onerror=alert(2)>";

    /// A result file of each experiment the report reads, with `p` in every field it shows.
    fn results(p: &Value) -> [(&'static str, Value); 5] {
        let share = json!({"count": p, "of": p, "fraction": p});
        [
            (
                "realizations",
                json!({
                    "experiment": "realizations", "scenario": p, "seed": p, "realizations": p,
                    "p_abs": p, "static_better": p, "distinct_sets": p,
                    "dynamic": {"p_below_p_abs": p, "j_cq": {"median": p}},
                    "static": {"set": [p, 1], "p_below_p_abs": p, "j_cq": {"median": p}},
                }),
            ),
            (
                "topologies",
                json!({
                    "experiment": "topologies", "scenario": p, "seed": p, "graphs": p,
                    "realizations": p,
                    "per_graph": [{"graph": p, "subgraphs": p, "links": p, "static_set": [p]}],
                    "overall": {"dynamic": {"p_below_p_abs": p}, "static": {"p_below_p_abs": p}},
                }),
            ),
            (
                "attack",
                json!({
                    "experiment": "attack", "scenario": p, "seed": p, "duration": p,
                    "static_set": [p],
                    "periods": [{"period": p, "dynamic": {"vsc": [p], "agreed": p}}],
                    "runs": [{"name": p, "title": p}, {"name": "../../etc", "title": "up"}],
                }),
            ),
            (
                "campaign",
                json!({
                    "experiment": "campaign", "scenario": p, "seed": p, "runs": p,
                    "duration": p, "periods_per_run": p, "trips": true, "static_set": [p],
                    "comparison": {"largest_gap": {"gap": 1.0, "run": p, "period": p},
                                   "dynamic_worse": share},
                    "agreement": {"periods": share, "after_failure": share},
                    "thresholds": {"j_sc": p, "gap": p},
                    "dynamic": {"carriable_j_sc_ok": share, "all_vsc": p, "v_band": [p, p]},
                    "static": {"carriable_j_sc_ok": share, "all_vsc": p},
                    "collisions": {"total": p, "periods": p},
                    "missing": {"periods": p},
                }),
            ),
            (
                "security",
                json!({
                    "experiment": "security", "scenario": p, "seed": p, "runs": p,
                    "duration": p, "policy": p, "static_set": [p],
                    "thresholds": {"voltage": p, "j_sc": p}, "window": [p, p],
                    "cells": [{"attack": p, "defence": p, "aim": {"count": p, "of": p},
                               "voltage_moved": {"count": p, "of": p},
                               "max_deviation": {"mean": p, "max": p},
                               "end_deviation": {"mean": p, "max": p},
                               "j_sc": [{"j_sc": {"max": p}}],
                               "rejected": {"injected": p, "bad_tag": p},
                               "flagged_runs": p, "target_flagged": p}],
                    "false_alarms": [{"defence": p, "runs": {"count": p, "of": p},
                                      "periods": {"count": p, "of": p}}],
                    "defences": [{"name": p}, {"name": "../.."}],
                    "attacks": [{"name": "none"}, {"name": p, "what": p},
                                {"name": "../../etc", "what": p}],
                }),
            ),
        ]
    }

    /// Writes the result files into subdirectories of a fresh directory (one named `name`
    /// when it is a valid directory name) and returns the report's HTML.
    fn report_of(results: &[(&str, Value)], name: &str) -> String {
        let tmp = tempfile::tempdir().unwrap();
        for (k, (kind, result)) in results.iter().enumerate() {
            let sub = tmp.path().join(format!("{k}-{kind}-{name}"));
            fs::create_dir_all(&sub).unwrap();
            fs::write(sub.join("result.json"), result.to_string()).unwrap();
        }
        let path = write(tmp.path()).unwrap();
        fs::read_to_string(path).unwrap()
    }

    /// The elements of `html` (parsed as a browser does) that a result file could have
    /// injected: scripts, and any element with an event-handler attribute.
    fn injected(html: &str) -> Vec<String> {
        let doc = Html::parse_document(html);
        let mut found: Vec<String> = doc
            .select(&Selector::parse("script, iframe, object, embed").unwrap())
            .map(|e| e.html())
            .collect();
        for e in doc.select(&Selector::parse("*").unwrap()) {
            if e.value().attrs().any(|(a, _)| a.starts_with("on")) {
                found.push(e.html());
            }
        }
        found
    }

    /// `sdmg report` escapes everything it takes from a result file: a `<script>` in every
    /// field, and in a directory name, is text on the page, never an element; a run name that
    /// leaves the directory is not followed.
    #[test]
    fn injected_markup_stays_text() {
        let html = report_of(&results(&json!(PAYLOAD)), "<script>alert(3)");
        assert_eq!(injected(&html), Vec::<String>::new(), "{html}");
        let doc = Html::parse_document(&html);
        let page_text: String = doc.root_element().text().collect();
        for kind in [
            "realizations",
            "topologies",
            "attack",
            "campaign",
            "security",
        ] {
            assert!(
                html.contains(&format!("-{kind}-")),
                "{kind} section missing"
            );
        }
        // Shown, not dropped: the page's text holds the payload as written.
        assert!(page_text.matches(PAYLOAD).count() >= 20, "{page_text}");
        assert!(page_text.contains("<script>alert(3)"), "{page_text}");
        assert!(
            !html.contains("../../etc"),
            "a run name outside the directory was used"
        );
        // Without escaping the same page would have the elements: the check can fail.
        let raw = html
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"");
        assert!(!injected(&raw).is_empty());
    }

    fn config() -> ProptestConfig {
        ProptestConfig::with_cases(sdmg_agent::fuzz::cases())
    }

    /// A value for a field: mostly text built of markup fragments, sometimes another type.
    fn field() -> impl Strategy<Value = Value> {
        let fragment = prop::sample::select(
            &[
                "<",
                ">",
                "\"",
                "'",
                "&",
                "<script>",
                "</script>",
                "<img src=x onerror=f()>",
                "<!--",
                "-->",
                "<![CDATA[",
                "]]>",
                "</td>",
                "</table>",
                "<svg onload=f()>",
                "javascript:",
                "&lt;",
                "\u{0}",
                "\n",
                " ",
                "x",
            ][..],
        );
        prop_oneof![
            6 => prop::collection::vec(fragment, 0..8).prop_map(|v| json!(v.concat())),
            2 => "\\PC{0,20}".prop_map(|s| json!(s)),
            1 => any::<f64>().prop_map(|x| json!(x)),
            1 => any::<i64>().prop_map(|x| json!(x)),
            1 => Just(json!(null)),
            1 => prop::collection::vec("\\PC{0,5}", 0..3).prop_map(|v| json!(v)),
        ]
    }

    proptest! {
        #![proptest_config(config())]

        /// Fuzz target of the result files read by `sdmg report`: any field values give a
        /// report (never a panic) in which nothing became an element.
        #[test]
        fn fuzz_report_results(
            values in prop::collection::vec(field(), 5),
            which in 0usize..5,
        ) {
            let mut chosen: Vec<(&str, Value)> = Vec::new();
            for (k, v) in values.iter().enumerate() {
                let (kind, result) = results(v)[if k == 0 { which } else { k }].clone();
                chosen.push((kind, result));
            }
            let html = report_of(&chosen, "d");
            prop_assert_eq!(injected(&html), Vec::<String>::new());
        }
    }

    #[test]
    fn base64_matches_rfc4648() {
        for (input, expected) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(super::base64(input.as_bytes()), expected);
        }
    }
}
