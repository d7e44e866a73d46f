//! `sdmg experiment attack` (Figs. 7–8, Table III): the scenario run three times, the
//! static set without and with the jammer and DVSSS with it, written to a directory:
//! per run `timeseries.csv`, `summary.json`, `voltage.{csv,png,svg}` and
//! `currents.{csv,png,svg}`; then `table.csv` and `result.json` with J^cq and J^sc per period.

use super::files::{self, Csv, num, set_label};
use super::sweep;
use crate::error::{CliError, Result};
use crate::plot::lines::Series;
use crate::plot::timeseries::{Event, PALETTE, TimePlot, padded_range};
use crate::plot::{self};
use crate::table::Table;
use rayon::prelude::*;
use sdmg_sim::scenario::{Policy, Scenario};
use sdmg_sim::summary::Summary;
use sdmg_sim::{Options, RunError};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML) with a jammer event and [selection] static [default: the
    /// embedded case study]
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Output directory (result.json, table.csv, one subdirectory per run)
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Interval between recorded samples of the time series [s]; by default 5 ms, or every
    /// primary period when a step is longer
    #[arg(long, value_name = "S")]
    record_every: Option<f64>,
    /// Also print result.json to stdout
    #[arg(long)]
    json: bool,
}

/// One of the three runs.
struct Spec {
    /// Its subdirectory and key in result.json.
    name: &'static str,
    title: &'static str,
    policy: Policy,
    jammer: bool,
}

const RUNS: [Spec; 3] = [
    Spec {
        name: "static-no-jam",
        title: "static V, no jammer",
        policy: Policy::Static,
        jammer: false,
    },
    Spec {
        name: "static-jam",
        title: "static V, with the jammer",
        policy: Policy::Static,
        jammer: true,
    },
    Spec {
        name: "dynamic-jam",
        title: "DVSSS, with the jammer",
        policy: Policy::Dynamic,
        jammer: true,
    },
];

pub fn run(args: &Args) -> Result<()> {
    let src = sweep::source(args.scenario.as_deref())?;
    let h = src.scenario.control.primary_period;
    let record_every = crate::cmd::record_interval(args.record_every, 5e-3, h)?;
    let result = execute(&src.scenario, &src.origin, &args.out, record_every)?;
    if args.json {
        print!("{}", files::json_text(&result)?);
    } else {
        print!("{}", describe(&result));
        println!(
            "wrote {}: result.json, table.csv, and per run (static-no-jam, static-jam, \
             dynamic-jam) timeseries.csv, summary.json, voltage.{{csv,png,svg}}, currents.{{csv,png,svg}}",
            args.out.display()
        );
    }
    Ok(())
}

/// Runs the three simulations in parallel and writes every output to `dir`; returns
/// `result.json`'s value.
pub fn execute(scenario: &Scenario, origin: &str, dir: &Path, record_every: f64) -> Result<Value> {
    let record_every = crate::cmd::record_interval(
        Some(record_every),
        record_every,
        scenario.control.primary_period,
    )?;
    let static_set = scenario.selection.static_set.clone().ok_or_else(|| {
        CliError::input(format!(
            "{origin}: the attack experiment needs [selection] static (the static run's set)"
        ))
    })?;
    if !scenario.events.iter().any(|e| e.kind.is_jam()) {
        return Err(CliError::input(format!(
            "{origin}: the attack experiment needs a jammer ([[event]] with kind = \"jam\")"
        )));
    }
    files::create_dir(dir)?;
    let summaries: Vec<Summary> = RUNS
        .par_iter()
        .map(|spec| one_run(scenario, origin, spec, dir, record_every))
        .collect::<Result<_>>()?;

    let [a, b, c] = [&summaries[0], &summaries[1], &summaries[2]];
    let mut table = Csv::new(&[
        "period",
        "start",
        "static_no_jam_j_cq",
        "static_no_jam_j_sc",
        "static_jam_j_cq",
        "static_jam_j_sc",
        "dynamic_vsc",
        "dynamic_j_cq",
        "dynamic_j_sc",
        "agreed",
    ]);
    let opt = |x: Option<f64>| x.map_or(String::new(), num);
    let mut rows = Vec::new();
    for ((pa, pb), pc) in a.periods.iter().zip(&b.periods).zip(&c.periods) {
        table.row([
            (pa.index + 1).to_string(),
            num(pa.start),
            num(pa.j_cq),
            opt(pa.j_sc),
            num(pb.j_cq),
            opt(pb.j_sc),
            set_label(&pc.vsc),
            num(pc.j_cq),
            opt(pc.j_sc),
            pc.agreed.map_or(String::new(), |x| x.to_string()),
        ]);
        rows.push(json!({
            "period": pa.index + 1,
            "start": pa.start,
            "static_no_jam": {"vsc": pa.vsc, "j_cq": pa.j_cq, "j_sc": pa.j_sc},
            "static_jam": {"vsc": pb.vsc, "j_cq": pb.j_cq, "j_sc": pb.j_sc},
            "dynamic": {
                "vsc": pc.vsc, "j_cq": pc.j_cq, "j_sc": pc.j_sc, "agreed": pc.agreed,
                "ptch": pc.ptch.map(|w| json!({"start": w.start, "duration": w.duration})),
            },
        }));
    }
    table.write(&dir.join("table.csv"))?;
    let result = json!({
        "experiment": "attack",
        "scenario": scenario.name,
        "seed": scenario.seed,
        "duration": scenario.run.duration,
        "static_set": static_set,
        "runs": RUNS.iter().map(|s| json!({
            "name": s.name, "title": s.title, "jammer": s.jammer,
            "policy": match s.policy { Policy::Static => "static", Policy::Dynamic => "dynamic" },
        })).collect::<Vec<_>>(),
        "periods": rows,
    });
    files::write_text(&dir.join("result.json"), &files::json_text(&result)?)?;
    Ok(result)
}

/// Simulates one variant and writes its subdirectory.
fn one_run(
    base: &Scenario,
    origin: &str,
    spec: &Spec,
    dir: &Path,
    record_every: f64,
) -> Result<Summary> {
    let mut scenario = base.clone();
    scenario.selection.policy = spec.policy;
    if !spec.jammer {
        scenario.events.retain(|e| !e.kind.is_jam());
    }
    let mut csv = Vec::new();
    let summary = sdmg_sim::run(
        &scenario,
        &Options { record_every },
        &mut csv,
        &mut |_, _| {},
    )
    .map_err(|e| match e {
        RunError::Setup(m) => CliError::input(format!("{origin}: {m}")),
        e => CliError::run(format!("the {} run: {e}", spec.name)),
    })?;
    let out = dir.join(spec.name);
    files::create_dir(&out)?;
    let text = String::from_utf8(csv).map_err(CliError::run)?;
    files::write_text(&out.join("timeseries.csv"), &text)?;
    files::write_text(&out.join("summary.json"), &files::json_text(&summary)?)?;
    let trace = Trace::parse(&text).map_err(CliError::run)?;
    plots(&scenario, spec.title, &summary, &trace, &out)?;
    Ok(summary)
}

/// The columns of `timeseries.csv` that are plotted.
pub(super) struct Trace {
    time: Vec<f64>,
    /// Name and samples of the first bus' voltage.
    pcc: (String, Vec<f64>),
    /// DER id and current samples.
    currents: Vec<(String, Vec<f64>)>,
}

impl Trace {
    pub(super) fn parse(text: &str) -> std::result::Result<Trace, String> {
        let mut lines = text.lines();
        let header: Vec<&str> = lines
            .next()
            .ok_or("empty time series")?
            .split(',')
            .collect();
        let v = header
            .iter()
            .position(|h| h.starts_with("v_"))
            .ok_or("no bus voltage in the time series")?;
        let i: Vec<usize> = (0..header.len())
            .filter(|&k| header[k].starts_with("i_"))
            .collect();
        let mut t = Trace {
            time: Vec::new(),
            pcc: (header[v][2..].to_string(), Vec::new()),
            currents: i
                .iter()
                .map(|&k| (header[k][2..].to_string(), Vec::new()))
                .collect(),
        };
        for line in lines {
            let cells: Vec<&str> = line.split(',').collect();
            let x = |k: usize| cells.get(k).and_then(|c| c.parse::<f64>().ok());
            t.time.push(x(0).ok_or("bad time")?);
            t.pcc.1.push(x(v).unwrap_or(f64::NAN));
            for (slot, &k) in t.currents.iter_mut().zip(&i) {
                slot.1.push(x(k).unwrap_or(f64::NAN));
            }
        }
        Ok(t)
    }
}

/// The PTCh windows, and the lines at period starts and set changes.
fn annotations(summary: &Summary) -> (Vec<(f64, f64)>, Vec<Event>) {
    let mut windows = Vec::new();
    let mut events = Vec::new();
    let mut previous: Option<&[u32]> = None;
    for p in &summary.periods {
        events.push(Event {
            x: p.start,
            label: format!("period {}", p.index + 1),
            strong: false,
        });
        let at = match p.ptch {
            Some(w) => {
                windows.push((w.start, w.start + w.duration));
                w.start + w.duration
            }
            None => p.start,
        };
        // The set that takes over there is the one decided (V at the period's end may differ
        // after a trip or a watchdog takeover).
        let decided = p.decision.as_ref().map_or(&p.vsc, |d| &d.vsc);
        if previous != Some(&decided[..]) {
            events.push(Event {
                x: at,
                label: format!("V = {}", set_label(decided)),
                strong: true,
            });
        }
        previous = Some(decided);
    }
    (windows, events)
}

/// `voltage.{csv,png,svg}` and `currents.{csv,png,svg}` of a run titled `title` in `dir`.
pub(super) fn plots(
    scenario: &Scenario,
    title: &str,
    summary: &Summary,
    t: &Trace,
    dir: &Path,
) -> Result<()> {
    let (windows, events) = annotations(summary);
    let x_range = 0.0..scenario.run.duration;
    let points = |y: &[f64]| -> Vec<(f64, f64)> {
        t.time
            .iter()
            .copied()
            .zip(y.iter().copied())
            .filter(|(_, y)| y.is_finite())
            .collect()
    };

    let mut csv = Csv::new(&["time", &format!("v_{}", t.pcc.0)]);
    for (k, &time) in t.time.iter().enumerate() {
        csv.row([num(time), num(t.pcc.1[k])]);
    }
    csv.write(&dir.join("voltage.csv"))?;
    let voltage = TimePlot {
        title: format!(
            "PCC voltage (bus '{}'), {}, '{}'",
            t.pcc.0, title, scenario.name
        ),
        y_label: "bus voltage v [V]".into(),
        x_range: x_range.clone(),
        y_range: padded_range(t.pcc.1.iter().copied(), 2.0),
        series: vec![Series {
            label: format!("v_{}", t.pcc.0),
            color: PALETTE[0],
            points: points(&t.pcc.1),
        }],
        windows: windows.clone(),
        events: events.clone(),
    };
    plot::save(&voltage, dir, "voltage").map_err(CliError::run)?;

    let header: Vec<String> = std::iter::once("time".to_string())
        .chain(t.currents.iter().map(|(id, _)| format!("i_{id}")))
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut csv = Csv::new(&header);
    for (k, &time) in t.time.iter().enumerate() {
        csv.row(std::iter::once(num(time)).chain(t.currents.iter().map(|(_, i)| num(i[k]))));
    }
    csv.write(&dir.join("currents.csv"))?;
    let currents = TimePlot {
        title: format!("DER currents, {title}, '{}'", scenario.name),
        y_label: "output current i [A]".into(),
        x_range,
        y_range: padded_range(t.currents.iter().flat_map(|(_, i)| i.iter().copied()), 1.0),
        series: t
            .currents
            .iter()
            .enumerate()
            .map(|(k, (id, i))| Series {
                label: format!("DER {id}"),
                color: PALETTE[k % PALETTE.len()],
                points: points(i),
            })
            .collect(),
        windows,
        events,
    };
    plot::save(&currents, dir, "currents").map_err(CliError::run)?;
    Ok(())
}

/// Table III on the terminal.
fn describe(result: &Value) -> String {
    let mut s = format!(
        "Attack on '{}': static V = {} without and with the jammer, and DVSSS with it\n",
        result["scenario"].as_str().unwrap_or(""),
        result["static_set"]
    );
    let mut t = Table::new([
        "period",
        "no jam J^cq",
        "J^sc [A]",
        "jam J^cq",
        "J^sc [A]",
        "DVSSS V",
        "J^cq",
        "J^sc [A]",
        "agreed",
    ]);
    let f = |v: &Value| v.as_f64().map_or("-".into(), |x| format!("{x:.3}"));
    let e = |v: &Value| v.as_f64().map_or("-".into(), |x| format!("{x:.2e}"));
    for p in result["periods"].as_array().into_iter().flatten() {
        let set: Vec<u32> = p["dynamic"]["vsc"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|x| x.as_u64().map(|x| x as u32))
            .collect();
        t.row([
            p["period"].to_string(),
            e(&p["static_no_jam"]["j_cq"]),
            f(&p["static_no_jam"]["j_sc"]),
            e(&p["static_jam"]["j_cq"]),
            f(&p["static_jam"]["j_sc"]),
            set_label(&set),
            e(&p["dynamic"]["j_cq"]),
            f(&p["dynamic"]["j_sc"]),
            p["dynamic"]["agreed"]
                .as_bool()
                .map_or("-".into(), |x| if x { "yes" } else { "no" }.into()),
        ]);
    }
    s.push_str(&t.render());
    s
}
