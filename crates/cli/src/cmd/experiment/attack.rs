//! `sdmg experiment attack` (Figs. 7–8, Table III): the scenario run three times, the
//! static set without and with the jammer and DVSSS with it, written to a directory:
//! per run `timeseries.csv`, `summary.json`, `voltage.{csv,png,svg}` and
//! `currents.{csv,png,svg}`; then `table.csv` and `result.json` with J^cq and J^sc per period.

use super::files::{self, Format, TableFormat};
use super::sweep;
use crate::error::{CliError, Result};
use crate::plot::lines::Series;
use crate::plot::timeseries::{Event, PALETTE, TimePlot, padded_range};
use crate::plot::{self};
use crate::table::Table;
use crate::table::compact_set;
use rayon::prelude::*;
use sdmg_experiments::attack::{
    self, AttackError, AttackPeriod, AttackResult, RUNS, RecordedRun, RunSpec,
};
use sdmg_sim::scenario::Scenario;
use sdmg_sim::series::Quantity;
use sdmg_sim::summary::Summary;
use sdmg_sim::table::{Column, Table as SimTable, Values};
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
    /// File format of the tables and time series: .csv, or .parquet with the seed, the sdmg
    /// version and the scenario's SHA-256 in its metadata
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
}

pub fn run(args: &Args) -> Result<()> {
    let src = sweep::source(args.scenario.as_deref())?;
    // Its DVSSS run is of any scenario, whatever the scenario's policy.
    src.check_dvsss()?;
    let h = src.scenario.control.primary_period;
    let record_every = crate::cmd::record_interval(args.record_every, 5e-3, h)?;
    let how = TableFormat {
        format: args.format,
        metadata: sdmg_sim::table::provenance(src.scenario.seed, src.text.as_bytes(), None),
    };
    let result = execute(&src.scenario, &src.origin, &args.out, record_every, &how)?;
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

/// Runs the three simulations ([`attack::run`]) and writes every output to `dir`; returns
/// `result.json`'s value.
pub fn execute(
    scenario: &Scenario,
    origin: &str,
    dir: &Path,
    record_every: f64,
    how: &TableFormat,
) -> Result<AttackResult> {
    let record_every = crate::cmd::record_interval(
        Some(record_every),
        record_every,
        scenario.control.primary_period,
    )?;
    attack::check(scenario, origin).map_err(attack_error)?;
    files::create_dir(dir)?;
    let out = attack::run(scenario, origin, record_every).map_err(attack_error)?;
    RUNS.par_iter()
        .zip(&out.runs)
        .map(|(spec, run)| write_run(scenario, spec, run, dir, record_every, how))
        .collect::<Vec<Result<()>>>()
        .into_iter()
        .collect::<Result<()>>()?;
    files::write_tables(dir, &out.tables(), how)?;
    files::write_text(&dir.join("result.json"), &files::json_text(&out.result)?)?;
    Ok(out.result)
}

/// Bad input (exit 2), or a run that stopped (exit 1).
fn attack_error(e: AttackError) -> CliError {
    if e.is_input() {
        CliError::input(e)
    } else {
        CliError::run(e)
    }
}

/// Writes the subdirectory of one run.
fn write_run(
    base: &Scenario,
    spec: &RunSpec,
    run: &RecordedRun,
    dir: &Path,
    record_every: f64,
    how: &TableFormat,
) -> Result<()> {
    let scenario = spec.scenario(base);
    let out = dir.join(spec.name);
    files::create_dir(&out)?;
    files::write_tables(
        &out,
        &[("timeseries", run.timeseries.clone())],
        &how.with_record_every(record_every),
    )?;
    files::write_text(&out.join("summary.json"), &files::json_text(&run.summary)?)?;
    let trace = Trace::of(&run.timeseries).map_err(CliError::run)?;
    plots(&scenario, spec.title, &run.summary, &trace, &out, how)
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
    /// The plotted columns of a time series ([`sdmg_sim::series::Schema`]'s columns).
    pub(super) fn of(table: &SimTable) -> std::result::Result<Trace, String> {
        let numbers = |c: &Column| match &c.values {
            Values::F64(v) => Ok(v.iter().map(|x| x.unwrap_or(f64::NAN)).collect()),
            _ => Err(format!(
                "column {} of the time series is not numeric",
                c.name
            )),
        };
        let columns = table.columns();
        let of = |q: Quantity| {
            columns
                .iter()
                .filter_map(move |c| match Quantity::of(&c.name) {
                    Some((k, owner)) if k == q => Some((owner, c)),
                    _ => None,
                })
        };
        let (_, time) = of(Quantity::Time)
            .next()
            .ok_or("no time in the time series")?;
        let (bus, v) = of(Quantity::Voltage)
            .next()
            .ok_or("no bus voltage in the time series")?;
        Ok(Trace {
            time: numbers(time)?,
            pcc: (bus.to_string(), numbers(v)?),
            currents: of(Quantity::Current)
                .map(|(der, c)| Ok((der.to_string(), numbers(c)?)))
                .collect::<std::result::Result<_, String>>()?,
        })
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
                label: format!("V = {}", compact_set(decided)),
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
    how: &TableFormat,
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

    let column = |name: String, x: &[f64]| {
        Column::new(name, Values::F64(x.iter().copied().map(Some).collect()))
    };
    let voltage = SimTable::from_columns(vec![
        column(Quantity::Time.column(""), &t.time),
        column(Quantity::Voltage.column(&t.pcc.0), &t.pcc.1),
    ])
    .map_err(CliError::run)?;
    files::write_tables(dir, &[("voltage", voltage)], how)?;
    let voltage = TimePlot {
        title: format!(
            "PCC voltage (bus '{}'), {}, '{}'",
            t.pcc.0, title, scenario.name
        ),
        y_label: "bus voltage v [V]".into(),
        x_range: x_range.clone(),
        y_range: padded_range(t.pcc.1.iter().copied(), 2.0),
        series: vec![Series {
            label: Quantity::Voltage.column(&t.pcc.0),
            color: PALETTE[0],
            points: points(&t.pcc.1),
        }],
        windows: windows.clone(),
        events: events.clone(),
    };
    plot::save(&voltage, dir, "voltage").map_err(CliError::run)?;

    let currents = SimTable::from_columns(
        std::iter::once(column(Quantity::Time.column(""), &t.time))
            .chain(
                t.currents
                    .iter()
                    .map(|(id, i)| column(Quantity::Current.column(id), i)),
            )
            .collect(),
    )
    .map_err(CliError::run)?;
    files::write_tables(dir, &[("currents", currents)], how)?;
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
fn describe(result: &AttackResult) -> String {
    let mut s = format!(
        "Attack on '{}': static V = {} without and with the jammer, and DVSSS with it\n",
        result.scenario,
        serde_json::to_string(&result.static_set).unwrap_or_default()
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
    for p in &result.periods {
        t.row(table_iii_row(p));
    }
    s.push_str(&t.render());
    s
}

/// A period's row of Table III, on the terminal and in the report: the period, `J^cq` and
/// `J^sc` [A] of the static set without and with the jammer, DVSSS's set `V`, its `J^cq`,
/// `J^sc` [A] and whether the DERs agreed on `V`.
pub fn table_iii_row(p: &AttackPeriod) -> [String; 9] {
    let f = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.3}"));
    let e = |x: f64| format!("{x:.2e}");
    [
        p.period.to_string(),
        e(p.static_no_jam.j_cq),
        f(p.static_no_jam.j_sc),
        e(p.static_jam.j_cq),
        f(p.static_jam.j_sc),
        compact_set(&p.dynamic.vsc),
        e(p.dynamic.j_cq),
        f(p.dynamic.j_sc),
        p.dynamic
            .agreed
            .map_or("-".into(), |x| if x { "yes" } else { "no" }.into()),
    ]
}
