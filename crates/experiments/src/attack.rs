//! The attack experiment (Figs. 7–8, Table III of the paper): the scenario run three times
//! ([`RUNS`]: the static set without and with the jammer, and DVSSS with it), compared
//! period by period. [`run`] simulates the three in parallel, keeping their time series;
//! [`AttackResult::new`] builds `result.json` from their summaries. The CLI's
//! `sdmg experiment attack` writes the outputs, the Python package returns them.
//!
//! The fields of the result are in alphabetical order, the order of the file's keys.

use rayon::prelude::*;
use schemars::JsonSchema;
use sdmg_sim::scenario::{Policy, Scenario};
use sdmg_sim::series::recorder;
use sdmg_sim::summary::{Period, PtchWindow, Summary};
use sdmg_sim::table::{Table, id_set};
use sdmg_sim::{Options, RunError};
use serde::{Deserialize, Serialize};

/// One of the three runs of the experiment.
#[derive(Clone, Copy, Debug)]
pub struct RunSpec {
    /// Its subdirectory and name in `result.json`.
    pub name: &'static str,
    /// What the figures say it is.
    pub title: &'static str,
    /// Its selection policy.
    pub policy: Policy,
    /// Whether the scenario's jammers are kept.
    pub jammer: bool,
}

/// The three runs, in the order of `result.json`'s `runs`.
pub const RUNS: [RunSpec; 3] = [
    RunSpec {
        name: "static-no-jam",
        title: "static V, no jammer",
        policy: Policy::Static,
        jammer: false,
    },
    RunSpec {
        name: "static-jam",
        title: "static V, with the jammer",
        policy: Policy::Static,
        jammer: true,
    },
    RunSpec {
        name: "dynamic-jam",
        title: "DVSSS, with the jammer",
        policy: Policy::Dynamic,
        jammer: true,
    },
];

impl RunSpec {
    /// The scenario of this run: `base` with its policy, without its jammers if need be.
    pub fn scenario(&self, base: &Scenario) -> Scenario {
        let mut s = base.clone();
        s.selection.policy = self.policy;
        if !self.jammer {
            s.events.retain(|e| !e.kind.is_jam());
        }
        s
    }

    /// Its entry in `result.json`.
    pub fn describe(&self) -> AttackRun {
        AttackRun {
            jammer: self.jammer,
            name: self.name.to_string(),
            policy: match self.policy {
                Policy::Static => "static",
                Policy::Dynamic => "dynamic",
            }
            .to_string(),
            title: self.title.to_string(),
        }
    }
}

/// Why the attack experiment cannot run, or stopped.
#[derive(Debug, thiserror::Error)]
pub enum AttackError {
    /// The scenario has no `[selection] static`.
    #[error("{origin}: the attack experiment needs [selection] static (the static run's set)")]
    NoStaticSet {
        /// The scenario file.
        origin: String,
    },
    /// The scenario has no jammer.
    #[error("{origin}: the attack experiment needs a jammer ([[event]] with kind = \"jam\")")]
    NoJammer {
        /// The scenario file.
        origin: String,
    },
    /// The simulator refuses the scenario (before its first step).
    #[error("{origin}: {message}")]
    Setup {
        /// The scenario file.
        origin: String,
        /// The simulator's reason.
        message: String,
    },
    /// A run stopped early (a numerical blow-up, or its rows could not be kept).
    #[error("the {run} run: {error}")]
    Run {
        /// Its name ([`RunSpec::name`]).
        run: &'static str,
        /// Why.
        error: RunError,
    },
}

impl AttackError {
    /// Whether the input is at fault (everything but a run that stopped early).
    pub fn is_input(&self) -> bool {
        !matches!(self, AttackError::Run { .. })
    }
}

/// One run with its time series.
#[derive(Clone, Debug)]
pub struct RecordedRun {
    /// `summary.json`.
    pub summary: Summary,
    /// `timeseries.csv`: the columns of [`recorder::columns`], a row every `record_every`.
    pub timeseries: Table,
}

/// Everything the attack experiment gives.
#[derive(Clone, Debug)]
pub struct AttackOutput {
    /// `result.json`.
    pub result: AttackResult,
    /// The runs, in the order of [`RUNS`].
    pub runs: Vec<RecordedRun>,
}

impl AttackOutput {
    /// `table` (Table III, [`AttackResult::table`]): the experiment's one table.
    pub fn tables(&self) -> super::tables::Tables {
        vec![("table", self.result.table())]
    }
}

/// The static set the static runs use; an error unless the scenario has one and a jammer.
pub fn check(scenario: &Scenario, origin: &str) -> Result<Vec<u32>, AttackError> {
    let static_set =
        scenario
            .selection
            .static_set
            .clone()
            .ok_or_else(|| AttackError::NoStaticSet {
                origin: origin.to_string(),
            })?;
    if !scenario.events.iter().any(|e| e.kind.is_jam()) {
        return Err(AttackError::NoJammer {
            origin: origin.to_string(),
        });
    }
    Ok(static_set)
}

/// Simulates `scenario`, keeping its time series (a row every `record_every` [s]) in memory.
pub fn record(scenario: &Scenario, record_every: f64) -> Result<(Summary, Table), RunError> {
    let mut series = recorder::Collect::default();
    let summary = sdmg_sim::run_to(
        scenario,
        &Options { record_every },
        &mut series,
        &mut |_, _| {},
    )
    .map_err(|f| f.error)?;
    // The recorder hands the sink its first chunk (the columns) even without rows.
    let table = series
        .table
        .ok_or_else(|| RunError::Io(std::io::Error::other("the run gave no columns")))?;
    Ok((summary, table))
}

/// The experiment on `scenario` (`origin` names it in messages): the three runs of [`RUNS`]
/// in parallel (in the installed rayon pool), each recorded every `record_every` [s] (at
/// least one primary period, checked by the caller), and their result. On failure, the
/// error of the first failing run in [`RUNS`] order.
pub fn run(
    scenario: &Scenario,
    origin: &str,
    record_every: f64,
) -> Result<AttackOutput, AttackError> {
    let static_set = check(scenario, origin)?;
    let runs: Vec<Result<RecordedRun, AttackError>> = RUNS
        .par_iter()
        .map(|spec| {
            let (summary, timeseries) =
                record(&spec.scenario(scenario), record_every).map_err(|e| match e {
                    RunError::Setup(message) => AttackError::Setup {
                        origin: origin.to_string(),
                        message,
                    },
                    error => AttackError::Run {
                        run: spec.name,
                        error,
                    },
                })?;
            Ok(RecordedRun {
                summary,
                timeseries,
            })
        })
        .collect();
    let runs: Vec<RecordedRun> = runs.into_iter().collect::<Result<_, _>>()?;
    let result = AttackResult::new(
        &scenario.name,
        scenario.seed,
        scenario.run.duration,
        static_set,
        RUNS.iter().map(RunSpec::describe).collect(),
        [&runs[0].summary, &runs[1].summary, &runs[2].summary],
    );
    Ok(AttackOutput { result, runs })
}

/// The `experiment` tag of the attack experiment's result: always `"attack"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum AttackTag {
    #[default]
    Attack,
}

/// `result.json` of the attack experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AttackResult {
    /// The scenario's `[run] duration` [s].
    pub duration: f64,
    /// `"attack"`.
    pub experiment: AttackTag,
    /// One entry per tertiary period of the three runs.
    pub periods: Vec<AttackPeriod>,
    /// The three runs, in the order `static-no-jam`, `static-jam`, `dynamic-jam`.
    pub runs: Vec<AttackRun>,
    /// The scenario's name.
    pub scenario: String,
    pub seed: u64,
    /// The static runs' set V (`[selection] static`).
    pub static_set: Vec<u32>,
}

/// One of the three runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AttackRun {
    /// Whether the scenario's jammers were kept.
    pub jammer: bool,
    /// Its subdirectory (`static-no-jam`, `static-jam`, `dynamic-jam`).
    pub name: String,
    /// `static` or `dynamic`.
    pub policy: String,
    /// What the figures say it is.
    pub title: String,
}

/// One tertiary period of the three runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AttackPeriod {
    /// DVSSS with the jammer.
    pub dynamic: DynamicPeriod,
    /// The period, from 1.
    pub period: u64,
    /// Its start [s].
    pub start: f64,
    /// The static set with the jammer.
    pub static_jam: StaticPeriod,
    /// The static set without the jammer.
    pub static_no_jam: StaticPeriod,
}

/// A period of a static run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StaticPeriod {
    /// `J^cq` of its set.
    pub j_cq: f64,
    /// `J^sc` at its end [A] (`null` when it has none).
    pub j_sc: Option<f64>,
    /// The VSC set at its end.
    pub vsc: Vec<u32>,
}

/// A period of the DVSSS run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DynamicPeriod {
    /// Whether every view agreed (`null` when the power-talk channel did not end in it).
    pub agreed: Option<bool>,
    pub j_cq: f64,
    /// [A]
    pub j_sc: Option<f64>,
    /// Its power-talk channel (`null` when none).
    pub ptch: Option<PtchOut>,
    pub vsc: Vec<u32>,
}

/// A power-talk channel's window [s].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PtchOut {
    pub duration: f64,
    pub start: f64,
}

impl From<PtchWindow> for PtchOut {
    fn from(w: PtchWindow) -> PtchOut {
        PtchOut {
            duration: w.duration,
            start: w.start,
        }
    }
}

impl StaticPeriod {
    fn of(p: &Period) -> StaticPeriod {
        StaticPeriod {
            j_cq: p.j_cq,
            j_sc: p.j_sc,
            vsc: p.vsc.clone(),
        }
    }
}

impl AttackResult {
    /// The result of the three runs' summaries `[static_no_jam, static_jam, dynamic_jam]`,
    /// described by `runs`, of the scenario `scenario` (name), `seed`, `duration` [s] and
    /// static set; the periods are those all three runs have.
    pub fn new(
        scenario: &str,
        seed: u64,
        duration: f64,
        static_set: Vec<u32>,
        runs: Vec<AttackRun>,
        [a, b, c]: [&Summary; 3],
    ) -> AttackResult {
        let periods = a
            .periods
            .iter()
            .zip(&b.periods)
            .zip(&c.periods)
            .map(|((pa, pb), pc)| AttackPeriod {
                dynamic: DynamicPeriod {
                    agreed: pc.agreed,
                    j_cq: pc.j_cq,
                    j_sc: pc.j_sc,
                    ptch: pc.ptch.map(PtchOut::from),
                    vsc: pc.vsc.clone(),
                },
                period: pa.index + 1,
                start: pa.start,
                static_jam: StaticPeriod::of(pb),
                static_no_jam: StaticPeriod::of(pa),
            })
            .collect();
        AttackResult {
            duration,
            experiment: AttackTag::Attack,
            periods,
            runs,
            scenario: scenario.to_string(),
            seed,
            static_set,
        }
    }
}

impl AttackResult {
    /// `table.csv` (Table III): one row per period, `period,start`, J^cq and J^sc of the
    /// static runs without and with the jammer, then the DVSSS run's `V`, J^cq, J^sc and
    /// whether its views agreed; a missing J^sc or agreement is empty.
    pub fn table(&self) -> Table {
        let mut t = crate::schema::empty_table("attack", "table", 0);
        for p in &self.periods {
            t.row(vec![
                p.period.into(),
                p.start.into(),
                p.static_no_jam.j_cq.into(),
                p.static_no_jam.j_sc.into(),
                p.static_jam.j_cq.into(),
                p.static_jam.j_sc.into(),
                id_set(&p.dynamic.vsc).into(),
                p.dynamic.j_cq.into(),
                p.dynamic.j_sc.into(),
                p.dynamic.agreed.into(),
            ]);
        }
        t
    }
}
