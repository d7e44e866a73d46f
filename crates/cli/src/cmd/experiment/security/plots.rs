//! The matrix's plots: how often each attack reached its aim per defence (bars), and the time
//! series of each attack's worst run without a defence and with the strongest, re-simulated
//! with recording.

use super::super::attack::{Trace, plots};
use super::super::files;
use crate::error::{CliError, Result};
use crate::plot::bars::BarChart;
use crate::plot::timeseries::PALETTE;
use rayon::prelude::*;
use sdmg_experiments::attack::record;
use sdmg_experiments::security::matrix::{ATTACKS, DEFENCES};
use sdmg_experiments::security::result::SecurityOutput;
use sdmg_experiments::security::{Cell, SecurityMatrix};
use sdmg_sim::RunError;
use std::path::Path;

/// The strongest defence, the matrix's last column.
pub fn strongest() -> &'static str {
    DEFENCES[DEFENCES.len() - 1].name
}

/// `aim.{png,svg}`: the share of runs in which each attack reached its aim, per defence.
pub fn aim(out: &SecurityOutput) -> BarChart {
    let cells: Vec<_> = out
        .result
        .cells
        .iter()
        .filter(|c| c.aim.is_some())
        .collect();
    BarChart {
        title: format!(
            "Attacks that reached their aim, {} runs per cell, '{}'",
            out.result.runs, out.result.scenario
        ),
        value_label: "share of the runs in which the attack reached its aim".into(),
        category_label: "attack, defence".into(),
        bars: cells
            .iter()
            .map(|c| {
                let a = c.aim.expect("filtered");
                (
                    format!("{}, {}", c.attack, c.defence),
                    a.fraction.unwrap_or(0.0),
                )
            })
            .collect(),
        bar_text: cells
            .iter()
            .map(|c| {
                let a = c.aim.expect("filtered");
                format!("{}/{}", a.count, a.of)
            })
            .collect(),
        color: PALETTE[1],
    }
}

/// For every attack, its worst run of the undefended cell (`worst_run`) simulated again
/// with recording, without a defence and with the strongest, into
/// `dir/worst/ATTACK/DEFENCE/`.
pub fn worst_runs(
    m: &SecurityMatrix,
    out: &SecurityOutput,
    dir: &Path,
    record_every: f64,
    how: &files::TableFormat,
) -> Result<()> {
    let mut jobs = Vec::new();
    for (a, row) in ATTACKS.iter().enumerate().skip(1) {
        let Some(run) = out
            .result
            .cell(row.name, DEFENCES[0].name)
            .and_then(|c| c.worst_run)
        else {
            continue;
        };
        for d in [0, DEFENCES.len() - 1] {
            jobs.push(Cell {
                attack: a,
                defence: d,
                run,
            });
        }
    }
    jobs.par_iter()
        .map(|&cell| one(m, cell, dir, record_every, how))
        .collect::<Result<Vec<()>>>()?;
    Ok(())
}

fn one(
    m: &SecurityMatrix,
    cell: Cell,
    dir: &Path,
    record_every: f64,
    how: &files::TableFormat,
) -> Result<()> {
    let (a, d) = (ATTACKS[cell.attack].name, DEFENCES[cell.defence].name);
    let scenario = m
        .scenario_of(cell)
        .map_err(super::sweep::experiment_error)?;
    let record_every = record_every.max(scenario.control.primary_period);
    let (summary, series) = record(&scenario, record_every).map_err(|e| match e {
        RunError::Setup(msg) => CliError::input(msg),
        e => CliError::run(format!("the worst {a} run under {d}: {e}")),
    })?;
    let out = dir.join("worst").join(a).join(d);
    files::create_dir(&out)?;
    files::write_text(&out.join("summary.json"), &files::json_text(&summary)?)?;
    let trace = Trace::of(&series).map_err(CliError::run)?;
    let title = format!(
        "{a} (target DER {}), defence {d}, run {}",
        m.draw(cell.run).target,
        cell.run
    );
    plots(&scenario, &title, &summary, &trace, &out, how)
}
