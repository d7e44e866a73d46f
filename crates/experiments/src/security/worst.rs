//! The worst run of each attack, simulated again with its time series recorded: what the
//! matrix's time-series plots show, computed here so that a writer only writes.

use super::Cell;
use super::SecurityMatrix;
use super::matrix::{ATTACKS, DEFENCES};
use super::result::SecurityOutput;
use crate::ExperimentError;
use crate::attack::record;
use rayon::prelude::*;
use sdmg_sim::RunError;
use sdmg_sim::scenario::Scenario;
use sdmg_sim::summary::Summary;
use sdmg_sim::table::Table;

/// One cell run of the matrix, simulated again with recording.
#[derive(Debug)]
pub struct WorstRun {
    /// The attack's name (a row of [`ATTACKS`]).
    pub attack: &'static str,
    /// The defence's name (a column of [`DEFENCES`]).
    pub defence: &'static str,
    /// r, the run: the undefended cell's worst ([`super::result::CellResult::worst_run`]).
    pub run: u64,
    /// The DER the attack targets in this run.
    pub target: u32,
    /// The scenario simulated: the matrix's, with the run's seed, attack and defence.
    pub scenario: Scenario,
    /// Its summary.
    pub summary: Summary,
    /// Its time series (the columns of [`sdmg_sim::series::Schema`]).
    pub series: Table,
}

/// Why a worst run could not be simulated again.
#[derive(Debug, thiserror::Error)]
pub enum WorstRunError {
    /// The cell's scenario is not valid (it was when the matrix ran it: a bug or an edit).
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// The simulation failed.
    #[error("the worst {attack} run under {defence}: {source}")]
    Run {
        attack: &'static str,
        defence: &'static str,
        source: RunError,
    },
}

impl SecurityMatrix {
    /// The strongest defence, the matrix's last column.
    pub fn strongest() -> &'static str {
        DEFENCES[DEFENCES.len() - 1].name
    }

    /// For every attack, the worst run of its undefended cell, simulated again with its time
    /// series recorded every `record_every` [s] (at least one primary period), without a
    /// defence and with the strongest; in attack order, then defence order. The runs go in
    /// parallel in the installed rayon pool.
    pub fn worst_runs(
        &self,
        out: &SecurityOutput,
        record_every: f64,
    ) -> Result<Vec<WorstRun>, WorstRunError> {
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
            .map(|&cell| self.worst_run(cell, record_every))
            .collect()
    }

    fn worst_run(&self, cell: Cell, record_every: f64) -> Result<WorstRun, WorstRunError> {
        let (attack, defence) = (ATTACKS[cell.attack].name, DEFENCES[cell.defence].name);
        let scenario = self.scenario_of(cell)?;
        let record_every = record_every.max(scenario.control.primary_period);
        let (summary, series) =
            record(&scenario, record_every).map_err(|source| WorstRunError::Run {
                attack,
                defence,
                source,
            })?;
        Ok(WorstRun {
            attack,
            defence,
            run: cell.run,
            target: self.draw(cell.run).target,
            scenario,
            summary,
            series,
        })
    }
}
