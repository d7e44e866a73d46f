//! The matrix's plots: how often each attack reached its aim per defence (bars), and the time
//! series of each attack's worst run without a defence and with the strongest (simulated
//! again with recording by the experiment,
//! [`sdmg_experiments::security::SecurityMatrix::worst_runs`]).

use super::super::attack::{Trace, plots};
use super::super::files;
use crate::error::{CliError, Result};
use crate::plot::bars::BarChart;
use crate::plot::timeseries::PALETTE;
use sdmg_experiments::security::result::SecurityOutput;
use sdmg_experiments::security::worst::WorstRun;
use std::path::Path;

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

/// The worst runs' summaries, time series and plots, each into `dir/worst/ATTACK/DEFENCE/`.
pub fn worst_runs(runs: &[WorstRun], dir: &Path, how: &files::TableFormat) -> Result<()> {
    for w in runs {
        let out = dir.join("worst").join(w.attack).join(w.defence);
        files::create_dir(&out)?;
        files::write_text(&out.join("summary.json"), &files::json_text(&w.summary)?)?;
        let trace = Trace::of(&w.series).map_err(CliError::run)?;
        let title = format!(
            "{} (target DER {}), defence {}, run {}",
            w.attack, w.target, w.defence, w.run
        );
        plots(&w.scenario, &title, &w.summary, &trace, &out, how)?;
    }
    Ok(())
}
