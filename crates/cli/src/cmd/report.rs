//! `sdmg report DIR`: one self-contained `DIR/report.html` with the tables and figures of
//! every experiment found in DIR and its immediate subdirectories (by the `experiment`
//! field of their `result.json`). Figures are inlined as base64 PNG data URIs: the file
//! opens anywhere, offline, with no external reference.

use super::experiment::attack::table_iii_row;
use crate::error::{CliError, Result};
use crate::table::compact_set;
use sdmg_experiments::attack::AttackResult;
use sdmg_experiments::campaign::result::CampaignResult;
use sdmg_experiments::realizations::RealizationsResult;
use sdmg_experiments::result::ExperimentResult;
use sdmg_experiments::security::result::{SecurityResult, Spread};
use sdmg_experiments::stats::Share;
use sdmg_experiments::topologies::TopologiesResult;
use serde::Serialize;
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
        let file = d.join("result.json");
        let Ok(text) = fs::read_to_string(&file) else {
            continue;
        };
        // A result.json of an experiment must be that experiment's result, whole: a field
        // missing or renamed is an error here, not a "-" on the page.
        let result = match ExperimentResult::from_json(&text) {
            Ok(Some(result)) => result,
            Ok(None) => continue,
            Err(e) => return Err(CliError::input(format!("{}: {e}", file.display()))),
        };
        let name = d
            .strip_prefix(dir)
            .ok()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or(".".to_string(), |p| p.display().to_string());
        let section = match &result {
            ExperimentResult::Realizations(r) => realizations(d, &name, r),
            ExperimentResult::Topologies(r) => topologies(d, &name, r),
            ExperimentResult::Attack(r) => attack(d, &name, r),
            ExperimentResult::Campaign(r) => campaign(d, &name, r),
            ExperimentResult::Security(r) => security(d, &name, r),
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

/// A value of `result.json` as plain text, not yet escaped: a string as it is, anything
/// else as its JSON (`1.0`, `[1, 2]` as `[1,2]`, `null`).
fn raw<T: Serialize + ?Sized>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => "-".into(),
    }
}

/// [`raw`], escaped as HTML text. Every value taken from a result file reaches the page
/// through this, [`escape`] or [`table`] (which escapes).
fn text<T: Serialize + ?Sized>(v: &T) -> String {
    escape(&raw(v))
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

fn f3(x: f64) -> String {
    format!("{x:.3}")
}

fn e2(x: f64) -> String {
    format!("{x:.2e}")
}

fn opt3(x: Option<f64>) -> String {
    x.map_or("-".into(), f3)
}

/// What a section's heading names of its result: the scenario and the seed it ran with.
trait Provenance {
    fn scenario(&self) -> &str;
    fn seed(&self) -> u64;
}

/// Every experiment's result has its `scenario` and `seed` fields.
macro_rules! provenance {
    ($($result:ty),*) => {$(
        impl Provenance for $result {
            fn scenario(&self) -> &str {
                &self.scenario
            }
            fn seed(&self) -> u64 {
                self.seed
            }
        }
    )*};
}
provenance!(
    RealizationsResult,
    TopologiesResult,
    AttackResult,
    CampaignResult,
    SecurityResult
);

/// A section's heading: `title`, the result's directory `name`, scenario and seed.
fn heading(title: &str, name: &str, r: &impl Provenance) -> String {
    format!(
        "<h2>{} <small>(<code>{}</code>)</small></h2>\n<p>Scenario <code>{}</code>, seed {}.</p>\n",
        title,
        escape(name),
        escape(r.scenario()),
        r.seed()
    )
}

fn realizations(dir: &Path, name: &str, r: &RealizationsResult) -> String {
    let mut s = heading("Realizations of P<sub>M</sub> (Fig. 9)", name, r);
    let static_set = r.static_policy.set.as_deref().unwrap_or(&[]);
    s.push_str(&table(
        &[
            "",
            "DVSSS",
            &format!("static V = {}", compact_set(static_set)),
        ],
        &[
            vec![
                "P(J^cq < p_abs)".into(),
                f3(r.dynamic.p_below_p_abs),
                f3(r.static_policy.p_below_p_abs),
            ],
            vec![
                "median J^cq".into(),
                e2(r.dynamic.j_cq.median),
                e2(r.static_policy.j_cq.median),
            ],
        ],
    ));
    let _ = writeln!(
        s,
        "<p>{} realizations, p<sub>abs</sub> = {}; the static set had the lower J<sup>cq</sup> in {} \
         draws; {} distinct DVSSS sets.</p>",
        r.realizations,
        text(&r.p_abs),
        r.static_better,
        r.distinct_sets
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
    s
}

fn topologies(dir: &Path, name: &str, r: &TopologiesResult) -> String {
    let mut s = heading("Random wireless topologies (Fig. 10)", name, r);
    let median = |p: &sdmg_experiments::topologies::PolicyResult| {
        p.j_cq.map_or("-".into(), |b| e2(b.median))
    };
    let rows: Vec<Vec<String>> = r
        .per_graph
        .iter()
        .map(|g| {
            vec![
                g.graph.to_string(),
                g.subgraphs.to_string(),
                g.links.to_string(),
                compact_set(&g.static_set),
                f3(g.dynamic.p_below_p_abs),
                f3(g.static_policy.p_below_p_abs),
                median(&g.dynamic),
                median(&g.static_policy),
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
        r.graphs,
        r.realizations,
        f3(r.overall.dynamic.p_below_p_abs),
        f3(r.overall.static_policy.p_below_p_abs)
    );
    s.push_str(&figure(
        dir,
        "boxplots.png",
        "Fig. 10: J<sup>cq</sup> per wireless layout for its most frequent set (static) and for \
         DVSSS: median, quartiles, whiskers and outliers.",
    ));
    s
}

fn attack(dir: &Path, name: &str, r: &AttackResult) -> String {
    let mut s = heading("Jamming attack (Figs. 7–8, Table III)", name, r);
    let _ = writeln!(
        s,
        "<p>{} s simulated three times: the static set V = {} without and with the jammer, and \
         DVSSS (the set chosen over power talk every tertiary period) with it. J<sup>sc</sup> \
         [A] is the current-sharing error at the end of each period.</p>",
        text(&r.duration),
        escape(&compact_set(&r.static_set))
    );
    let rows: Vec<Vec<String>> = r.periods.iter().map(|p| table_iii_row(p).into()).collect();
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
    for run in &r.runs {
        // A run's figures are in a subdirectory of its own: a name that is not one plain
        // directory name (`..`, `/etc`) would read files from elsewhere into the page.
        if !plain(&run.name) {
            continue;
        }
        let d = dir.join(&run.name);
        let _ = writeln!(s, "<h3>{}</h3>", escape(&run.title));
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
    s
}

/// `count/of (x %)` of a share.
fn share(v: &Share) -> String {
    match v.fraction {
        Some(f) => format!("{}/{} ({:.1} %)", v.count, v.of, 100.0 * f),
        None => format!("{}/{}", v.count, v.of),
    }
}

fn band(v: Option<[f64; 2]>) -> String {
    v.map_or("-".into(), |[lo, hi]| format!("{lo:.2} – {hi:.2}"))
}

fn campaign(dir: &Path, name: &str, r: &CampaignResult) -> String {
    let mut s = heading("Fault campaign", name, r);
    let _ = writeln!(
        s,
        "<p>{} random variants of the scenario ({} s, {} tertiary periods each; trips {}), each \
         simulated with DVSSS and with the static set V = {}: a jammer of random centre, radius \
         and start, random packet loss, random load steps{}. J<sup>sc</sup> [A] is the \
         current-sharing error at the end of each period; a period is carriable when its VSCs \
         can supply what the CSCs leave of the load without absorbing power.</p>",
        r.runs,
        text(&r.duration),
        r.periods_per_run,
        if r.trips { "on" } else { "off" },
        escape(&compact_set(&r.static_set)),
        if r.trips {
            " and a DER that may trip and rejoin"
        } else {
            ""
        }
    );
    let largest = match r.comparison.largest_gap {
        Some(g) => format!("{:.3} A (run {}, period {})", g.gap, g.run, g.period),
        None => "-".into(),
    };
    let (d, st) = (&r.dynamic, &r.static_policy);
    let j_ok = format!(
        "J^sc < {} A, of the carriable periods",
        raw(&r.thresholds.j_sc)
    );
    let rows = vec![
        vec![
            "periods agreed".into(),
            share(&r.agreement.periods),
            "".into(),
        ],
        vec![
            "agreed right after a failed period".into(),
            share(&r.agreement.after_failure),
            "".into(),
        ],
        vec![
            j_ok,
            share(&d.carriable_j_sc_ok),
            share(&st.carriable_j_sc_ok),
        ],
        vec![
            "periods with every DER a VSC".into(),
            d.all_vsc.to_string(),
            st.all_vsc.to_string(),
        ],
        vec![
            "bus-voltage band [V]".into(),
            band(d.v_band),
            band(st.v_band),
        ],
        vec![
            format!("DVSSS worse by > {} A", raw(&r.thresholds.gap)),
            share(&r.comparison.dynamic_worse),
            "".into(),
        ],
        vec![
            "largest gap J^sc_dyn − J^sc_static".into(),
            largest,
            "".into(),
        ],
        vec![
            "collisions (periods with any)".into(),
            format!("{} ({})", r.collisions.total, r.collisions.periods),
            "".into(),
        ],
        vec![
            "periods with DERs missing from a roster".into(),
            r.missing.periods.to_string(),
            "".into(),
        ],
    ];
    s.push_str(&table(
        &[
            "",
            "DVSSS",
            &format!("static V = {}", compact_set(&r.static_set)),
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
    s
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

/// `count/of` of a share, or `-`.
fn share_of(v: Option<Share>) -> String {
    v.map_or("-".into(), |v| format!("{}/{}", v.count, v.of))
}

/// `mean / max` of a spread, or `-`.
fn spread(v: Option<Spread>) -> String {
    v.map_or("-".into(), |v| format!("{:.2} / {:.2}", v.mean, v.max))
}

fn security(dir: &Path, name: &str, r: &SecurityResult) -> String {
    let mut s = heading("Attack × defence matrix", name, r);
    let _ = writeln!(
        s,
        "<p>Every attack against every defence, {} runs per cell of {} s ({} policy); each run \
         draws its seed, the target DER among the static set V = {} and the attack's start. An \
         attack on the voltage reaches its aim when a bus ends more than {:.2} V from v_ref; an \
         attack on the sharing when J<sup>sc</sup> exceeds {} A at the end of some period. \
         |Δv| is max |v − v_ref| over every bus and primary step from {} s to {} s (mean / max \
         over the runs); refused counts the attacker datagrams the data plane refused, of those \
         injected.</p>",
        r.runs,
        text(&r.duration),
        escape(&r.policy),
        escape(&compact_set(&r.static_set)),
        r.thresholds.voltage,
        text(&r.thresholds.j_sc),
        text(&r.window[0]),
        text(&r.window[1])
    );
    let rows: Vec<Vec<String>> = r
        .cells
        .iter()
        .map(|c| {
            let max_j = c
                .j_sc
                .iter()
                .filter_map(|p| p.j_sc.map(|j| j.max))
                .reduce(f64::max);
            let x = &c.rejected;
            let refused = [x.bad_tag, x.replayed, x.malformed, x.unknown_sender]
                .into_iter()
                .fold(0u64, u64::saturating_add);
            vec![
                c.attack.clone(),
                c.defence.clone(),
                share_of(c.aim),
                share_of(Some(c.voltage_moved)),
                share_of(Some(c.sharing_broken)),
                spread(c.max_deviation),
                spread(c.end_deviation),
                opt3(max_j),
                format!("{refused}/{}", x.injected),
                c.flagged_runs.to_string(),
                c.target_flagged.map_or("-".into(), |n| n.to_string()),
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
    let alarms: Vec<Vec<String>> = r
        .false_alarms
        .iter()
        .map(|f| {
            vec![
                f.defence.clone(),
                format!("{}/{}", f.runs.count, f.runs.of),
                format!("{}/{}", f.periods.count, f.periods.of),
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
    let shown: Vec<&str> = match (r.defences.first(), r.defences.last()) {
        (Some(a), Some(b)) if a.name != b.name => vec![&a.name, &b.name],
        (Some(a), _) => vec![&a.name],
        _ => vec![],
    };
    for a in r.attacks.iter().skip(1) {
        if !plain(&a.name) {
            continue;
        }
        let attack = &a.name;
        let _ = writeln!(
            s,
            "<h3>{}: its worst run without a defence and with the strongest</h3>\n<p>{}</p>",
            escape(attack),
            escape(&a.what)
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
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use scraper::{Html, Selector};
    use sdmg_experiments::attack::{
        AttackPeriod, AttackRun, AttackTag, DynamicPeriod, PtchOut, StaticPeriod,
    };
    use sdmg_experiments::campaign::Campaign;
    use sdmg_experiments::realizations::Realizations;
    use sdmg_experiments::security::SecurityMatrix;
    use sdmg_experiments::topologies::Topologies;
    use sdmg_experiments::{CampaignParams, Header, Kind, run};
    use sdmg_sim::scenario::CASE_STUDY;
    use serde_json::{Value, json};
    use std::sync::OnceLock;

    /// What an attacker writes into every field of a result file.
    const PAYLOAD: &str = "<script>alert(1)</script>\"'><img src=x onerror=alert(2)>";

    /// The case study shortened to two 10 s tertiary periods.
    const SHORT: &str = include_str!("../../../sim/tests/fixtures/short-campaign.toml");

    /// A real result of each experiment the report reads, as JSON: small runs of the
    /// library's experiments, and an attack result of two periods. Computed once.
    fn templates() -> &'static [(&'static str, Value); 5] {
        static T: OnceLock<[(&'static str, Value); 5]> = OnceLock::new();
        T.get_or_init(|| {
            let none = |_: u64| {};
            let header = |kind, text: &str, n, g| Header::new(kind, text.into(), 3, n, g);
            let realizations =
                Realizations::new(header(Kind::Realizations, CASE_STUDY, 4, None), "t").unwrap();
            let realizations = run(&realizations, &none).unwrap().result;
            let topologies =
                Topologies::new(header(Kind::Topologies, CASE_STUDY, 3, Some(2)), "t").unwrap();
            let topologies = run(&topologies, &none).unwrap().result;
            let params = CampaignParams {
                periods: 2,
                trips: true,
            };
            let campaign =
                Campaign::new(Header::campaign(SHORT.into(), 3, 2, params), "t").unwrap();
            let campaign = run(&campaign, &none).unwrap().result;
            let security =
                SecurityMatrix::new(header(Kind::Security, SHORT, 1, None), "t").unwrap();
            let security = run(&security, &none).unwrap().result;
            let period = |k: u64, agreed, j_sc| AttackPeriod {
                dynamic: DynamicPeriod {
                    agreed,
                    j_cq: 1e-3,
                    j_sc,
                    ptch: Some(PtchOut {
                        duration: 0.5,
                        start: 20.0 * k as f64,
                    }),
                    vsc: vec![1, 2],
                },
                period: k + 1,
                start: 20.0 * k as f64,
                static_jam: StaticPeriod {
                    j_cq: 0.5,
                    j_sc: None,
                    vsc: vec![4],
                },
                static_no_jam: StaticPeriod {
                    j_cq: 0.25,
                    j_sc: Some(0.125),
                    vsc: vec![4, 5],
                },
            };
            let attack = AttackResult {
                duration: 40.0,
                experiment: AttackTag::Attack,
                periods: vec![period(0, Some(true), Some(2.5)), period(1, None, None)],
                runs: vec![AttackRun {
                    jammer: true,
                    name: "static-jam".into(),
                    policy: "static".into(),
                    title: "static V, with the jammer".into(),
                }],
                scenario: "s".into(),
                seed: 7,
                static_set: vec![4, 5],
            };
            let v = |r: &dyn erased::Json| r.json();
            [
                ("realizations", v(&realizations)),
                ("topologies", v(&topologies)),
                ("attack", v(&attack)),
                ("campaign", v(&campaign)),
                ("security", v(&security)),
            ]
        })
    }

    mod erased {
        /// Any result as JSON (the templates are of five types).
        pub trait Json {
            fn json(&self) -> serde_json::Value;
        }
        impl<T: serde::Serialize> Json for T {
            fn json(&self) -> serde_json::Value {
                serde_json::to_value(self).unwrap()
            }
        }
    }

    /// What replaces the leaves of a result: strings, integers (in the range of every
    /// integer field, `u32`) and finite floats, taken in turn.
    #[derive(Clone, Debug)]
    struct Fill {
        strings: Vec<String>,
        ints: Vec<u64>,
        floats: Vec<f64>,
    }

    /// `v` with every string (but the `experiment` tag), integer and float leaf replaced
    /// from `fill`: a result of the same types with other values.
    fn fill(v: &Value, f: &Fill, k: &mut usize) -> Value {
        *k += 1;
        let pick = |n: usize| *k % n.max(1);
        match v {
            Value::String(_) => json!(f.strings[pick(f.strings.len())]),
            Value::Number(n) if n.is_u64() => json!(f.ints[pick(f.ints.len())]),
            Value::Number(_) => json!(f.floats[pick(f.floats.len())]),
            Value::Array(a) => Value::Array(a.iter().map(|x| fill(x, f, k)).collect()),
            Value::Object(o) => Value::Object(
                o.iter()
                    .map(|(key, x)| {
                        let x = if key == "experiment" {
                            x.clone()
                        } else {
                            fill(x, f, k)
                        };
                        (key.clone(), x)
                    })
                    .collect(),
            ),
            other => other.clone(),
        }
    }

    /// Every result with `PAYLOAD` in every string field.
    fn payload_results() -> Vec<(&'static str, Value)> {
        let f = Fill {
            strings: vec![PAYLOAD.into()],
            ints: vec![3],
            floats: vec![0.5],
        };
        templates()
            .iter()
            .map(|(kind, v)| (*kind, fill(v, &f, &mut 0)))
            .collect()
    }

    /// Writes the result files into subdirectories of a fresh directory (one named `name`
    /// when it is a valid directory name) and returns the report (its HTML, or the error).
    fn try_report(results: &[(&str, Value)], name: &str) -> Result<String> {
        let tmp = tempfile::tempdir().unwrap();
        for (k, (kind, result)) in results.iter().enumerate() {
            let sub = tmp.path().join(format!("{k}-{kind}-{name}"));
            fs::create_dir_all(&sub).unwrap();
            fs::write(sub.join("result.json"), result.to_string()).unwrap();
        }
        write(tmp.path()).map(|path| fs::read_to_string(path).unwrap())
    }

    fn report_of(results: &[(&str, Value)], name: &str) -> String {
        try_report(results, name).unwrap()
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

    /// The templates are results of their experiments: each reads back as its type, and as
    /// that experiment.
    #[test]
    fn templates_are_typed_results() {
        for (kind, v) in templates() {
            let r = ExperimentResult::from_json(&v.to_string())
                .unwrap()
                .unwrap();
            assert_eq!(r.experiment(), *kind);
            assert_eq!(&serde_json::to_value(&r).unwrap(), v, "{kind}");
        }
    }

    /// `sdmg report` escapes everything it takes from a result file: a `<script>` in every
    /// field, and in a directory name, is text on the page, never an element; a run name that
    /// leaves the directory is not followed.
    #[test]
    fn injected_markup_stays_text() {
        let mut results = payload_results();
        results[2].1["runs"]
            .as_array_mut()
            .unwrap()
            .push(json!({"jammer": true, "name": "../../etc", "policy": "static", "title": "up"}));
        results[4].1["attacks"][1]["name"] = json!("../../etc");
        let html = report_of(&results, "<script>alert(3)");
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

    /// A result.json of an experiment that lacks a field, has one of the wrong type or an
    /// unknown one is an input error naming the file, not a page with "-" in it; one of
    /// another program (no known `experiment`) is skipped.
    #[test]
    fn a_result_that_does_not_match_is_an_error() {
        let (_, good) = &templates()[0];
        let mut missing = good.clone();
        missing.as_object_mut().unwrap().remove("p_abs");
        let mut wrong = good.clone();
        wrong["seed"] = json!("seven");
        let mut unknown = good.clone();
        unknown["renamed"] = json!(1);
        for (bad, needle) in [
            (missing, "missing field `p_abs`"),
            (wrong, "invalid type: string \"seven\""),
            (unknown, "unknown field `renamed`"),
        ] {
            let e = try_report(&[("realizations", bad)], "d").unwrap_err();
            assert_eq!(e.exit_code(), 2);
            let msg = e.to_string();
            assert!(msg.contains("result.json") && msg.contains(needle), "{msg}");
            assert!(msg.contains("realizations experiment"), "{msg}");
        }
        // Another program's result.json beside a good one is left out.
        let html = report_of(
            &[
                ("other", json!({"experiment": "something-else", "x": 1})),
                ("untagged", json!({"x": 1})),
                ("realizations", good.clone()),
            ],
            "d",
        );
        assert!(html.contains("-realizations-") && !html.contains("-other-"));
    }

    fn config() -> ProptestConfig {
        ProptestConfig::with_cases(sdmg_agent::fuzz::cases())
    }

    /// A value for a string field: mostly text built of markup fragments.
    fn string_field() -> impl Strategy<Value = String> {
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
            6 => prop::collection::vec(fragment, 0..8).prop_map(|v| v.concat()),
            2 => "\\PC{0,20}",
        ]
    }

    fn fill_strategy() -> impl Strategy<Value = Fill> {
        (
            prop::collection::vec(string_field(), 1..6),
            prop::collection::vec(any::<u32>().prop_map(u64::from), 1..4),
            prop::collection::vec(
                prop_oneof![
                    any::<f64>().prop_filter("finite", |x| x.is_finite()),
                    -1e3..1e3
                ],
                1..4,
            ),
        )
            .prop_map(|(strings, ints, floats)| Fill {
                strings,
                ints,
                floats,
            })
    }

    /// How a result file is broken: cut short, or one leaf of another JSON type.
    #[derive(Clone, Debug)]
    enum Break {
        Cut(usize),
        Retype(usize),
    }

    /// The number of leaves of `v`, but the `experiment` tag.
    fn leaves(v: &Value) -> usize {
        match v {
            Value::Array(a) => a.iter().map(leaves).sum(),
            Value::Object(o) => o
                .iter()
                .filter(|(k, _)| *k != "experiment")
                .map(|(_, x)| leaves(x))
                .sum(),
            _ => 1,
        }
    }

    /// Gives the `n`-th leaf of `v` (in document order, the `experiment` tag left out)
    /// another JSON type; whether it found it.
    fn retype(v: &mut Value, n: &mut usize) -> bool {
        match v {
            Value::Array(a) => a.iter_mut().any(|x| retype(x, n)),
            Value::Object(o) => o
                .iter_mut()
                .filter(|(k, _)| *k != "experiment")
                .any(|(_, x)| retype(x, n)),
            leaf if *n == 0 => {
                *leaf = match leaf {
                    Value::String(_) => json!([1]),
                    _ => json!({"x": "y"}),
                };
                true
            }
            _ => {
                *n -= 1;
                false
            }
        }
    }

    proptest! {
        #![proptest_config(config())]

        /// Fuzz target of the result files read by `sdmg report`: results of every type with
        /// any strings and numbers in their fields give a report (never a panic) in which
        /// nothing became an element; a result file broken (cut short, a value of another
        /// type) is an input error naming the file, never a panic.
        #[test]
        fn fuzz_report_results(
            fills in prop::collection::vec(fill_strategy(), 5),
            which in 0usize..5,
            broken in prop_oneof![
                (0usize..1 << 20).prop_map(Break::Cut),
                (0usize..1 << 20).prop_map(Break::Retype),
            ],
        ) {
            let mut chosen: Vec<(&str, Value)> = Vec::new();
            for (k, f) in fills.iter().enumerate() {
                let (kind, v) = &templates()[if k == 0 { which } else { k }];
                let v = fill(v, f, &mut 0);
                // Of its type still: the report cannot refuse it.
                prop_assert!(ExperimentResult::from_json(&v.to_string()).is_ok());
                chosen.push((kind, v));
            }
            let html = report_of(&chosen, "d");
            prop_assert_eq!(injected(&html), Vec::<String>::new());

            let (kind, mut v) = chosen[0].clone();
            let tmp = tempfile::tempdir().unwrap();
            let text = match broken {
                Break::Cut(n) => {
                    let text = v.to_string();
                    let mut cut = n % text.len();
                    while !text.is_char_boundary(cut) {
                        cut -= 1;
                    }
                    text[..cut].to_string()
                }
                Break::Retype(n) => {
                    let mut n = n % leaves(&v);
                    prop_assert!(retype(&mut v, &mut n));
                    v.to_string()
                }
            };
            fs::write(tmp.path().join("result.json"), &text).unwrap();
            let e = write(tmp.path());
            prop_assert!(e.is_err(), "{kind}: {text}");
            let e = e.unwrap_err();
            prop_assert_eq!(e.exit_code(), 2);
            prop_assert!(e.to_string().contains("result.json"), "{}", e);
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
