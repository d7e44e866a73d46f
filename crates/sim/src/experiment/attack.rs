//! `result.json` of the attack experiment (Figs. 7–8, Table III of the paper): the scenario
//! run three times, the static set without and with the jammer and DVSSS with it, compared
//! period by period. The runs themselves are three ordinary simulations (the CLI's
//! `sdmg experiment attack`); [`AttackResult::new`] builds the result from their summaries.
//!
//! The fields are in alphabetical order, the order of the file's keys.

use crate::summary::{Period, PtchWindow, Summary};
use crate::table::{Table, Type, id_set};
use serde::{Deserialize, Serialize};

/// The `experiment` tag of the attack experiment's result: always `"attack"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AttackTag {
    #[default]
    Attack,
}

/// `result.json` of the attack experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
        let mut t = Table::new([
            ("period", Type::U64),
            ("start", Type::F64),
            ("static_no_jam_j_cq", Type::F64),
            ("static_no_jam_j_sc", Type::F64),
            ("static_jam_j_cq", Type::F64),
            ("static_jam_j_sc", Type::F64),
            ("dynamic_vsc", Type::Str),
            ("dynamic_j_cq", Type::F64),
            ("dynamic_j_sc", Type::F64),
            ("agreed", Type::Bool),
        ]);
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
