//! The matrix's reduction: `result.json`, one entry per cell, from every cell run's record in
//! index order.
//!
//! Per cell, over its N runs: the largest bus-voltage deviation `max |v − v_ref|` over every
//! bus and primary step from the end of the first tertiary period to the end of the run
//! (the first period is left out: the grid settles from its initial state there, and no
//! attack has started), the deviation at the run's end, J^sc at the end of each period, how
//! often the attack reached its aim ([`super::matrix::Aim`]), the datagrams refused, and the
//! DERs flagged as implausible. Flags in the attack-free row are false alarms. Means and
//! maxima take the runs that have the figure (a run that stopped early has no end
//! deviation, and no J^sc for the periods it did not finish).

use super::matrix::{ATTACKS, Aim, DEFENCES, SHARING_AIM, VOLTAGE_AIM};
use super::measure::{CellRun, Rejected};
use super::{RunRecord, SecurityMatrix};
use crate::result::runs_result;
pub use crate::stats::Share;
use crate::{Experiment, Kind};
use schemars::JsonSchema;
use sdmg_sim::scenario::Policy;
use serde::{Deserialize, Serialize};

/// The mean and the largest of a figure over runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// Runs that have the figure.
    pub runs: u64,
    /// Their mean (summed in run order).
    pub mean: f64,
    /// Their largest.
    pub max: f64,
}

impl Spread {
    fn of(values: impl IntoIterator<Item = f64>) -> Option<Spread> {
        let (mut n, mut sum, mut max) = (0u64, 0.0, f64::NEG_INFINITY);
        for v in values {
            n += 1;
            sum += v;
            max = max.max(v);
        }
        (n > 0).then(|| Spread {
            runs: n,
            mean: sum / n as f64,
            max,
        })
    }
}

/// J^sc at the end of one period over the runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PeriodJsc {
    /// The period, from 1.
    pub period: u64,
    /// J^sc [A] over the runs that finished it (`null` when none did).
    pub j_sc: Option<Spread>,
}

/// How often a DER was flagged in a cell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Flags {
    /// The DER.
    pub der: u32,
    /// Runs in which some VSC flagged it.
    pub runs: u64,
}

/// One cell: an attack against a defence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CellResult {
    /// The attack (row).
    pub attack: String,
    /// The defence (column).
    pub defence: String,
    /// Runs whose simulation stopped early (numerical blow-up).
    pub failed_runs: Vec<u64>,
    /// max |v − v_ref| [V] from the end of the first period on (module doc).
    pub max_deviation: Option<Spread>,
    /// max over the buses of |v − v_ref| at the run's end [V].
    pub end_deviation: Option<Spread>,
    /// J^sc per period.
    pub j_sc: Vec<PeriodJsc>,
    /// Runs in which the attack reached its aim, of the runs that finished (`null` for the
    /// attack-free row): `voltage_moved` or `sharing_broken`, whichever its aim is.
    pub aim: Option<Share>,
    /// Runs that ended with a bus more than [`VOLTAGE_AIM`]·v_ref from v_ref, of the runs
    /// that finished, whatever the attack (in the attack-free row: without any).
    pub voltage_moved: Share,
    /// Runs with J^sc > [`SHARING_AIM`] at the end of some period, of the runs that
    /// finished, whatever the attack (in the attack-free row, the defence's own effect).
    pub sharing_broken: Share,
    /// The datagrams refused over all runs, by kind, and the attacker's injected.
    pub rejected: Rejected,
    /// Runs in which some DER was flagged as implausible.
    pub flagged_runs: u64,
    /// Periods, over all runs, in which some DER was flagged.
    pub flagged_periods: u64,
    /// Runs in which the attack's target (the DER jammed, impersonated or compromised) was
    /// flagged (`null` for the rows without a target: none, replay).
    pub target_flagged: Option<u64>,
    /// Every DER flagged, ascending id.
    pub flagged: Vec<Flags>,
    /// The run that went worst for the defender: the largest end deviation (voltage aim),
    /// the largest J^sc (sharing aim) or the largest deviation (attack-free); the first on a
    /// tie; `null` when no run has the figure.
    pub worst_run: Option<u64>,
}

/// A row as run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AttackOut {
    pub name: String,
    /// What it does.
    pub what: String,
    /// Its aim, in words.
    pub aim: String,
    /// Its `[[event]]` tables in run 0 (TOML).
    pub events: String,
}

/// A column as run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DefenceOut {
    pub name: String,
    /// Its `[security]` keys.
    pub keys: String,
}

/// What run r drew.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DrawOut {
    pub run: u64,
    /// The run's scenario seed.
    pub seed: u64,
    /// The target DER.
    pub target: u32,
    /// The attack's start [s].
    pub start: f64,
}

/// False alarms of a defence: flags in the attack-free runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FalseAlarms {
    pub defence: String,
    /// Attack-free runs with some DER flagged, of all.
    pub runs: Share,
    /// Attack-free periods with some DER flagged, of all periods of those runs.
    pub periods: Share,
}

/// The aims' thresholds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// [`VOLTAGE_AIM`]·v_ref [V]
    pub voltage: f64,
    /// [`SHARING_AIM`] [A]
    pub j_sc: f64,
}

runs_result! {
    /// `result.json` of the matrix.
    pub struct SecurityResult {
        /// The scenario's policy, `dynamic` or `static`.
        pub policy: String,
        /// v_ref [V]
        pub v_ref: f64,
        /// The static set, which the targets are drawn from.
        pub static_set: Vec<u32>,
        pub thresholds: Thresholds,
        /// The window of `max_deviation` [s]: from the end of the first period to the run's end.
        pub window: [f64; 2],
        /// The rows.
        pub attacks: Vec<AttackOut>,
        /// The columns.
        pub defences: Vec<DefenceOut>,
        /// Every run's draw.
        pub draws: Vec<DrawOut>,
        /// Every cell, row by row.
        pub cells: Vec<CellResult>,
        /// Per defence, the flags of the attack-free row.
        pub false_alarms: Vec<FalseAlarms>,
    }
}

impl SecurityResult {
    /// The cell of `attack` and `defence`.
    pub fn cell(&self, attack: &str, defence: &str) -> Option<&CellResult> {
        self.cells
            .iter()
            .find(|c| c.attack == attack && c.defence == defence)
    }
}

/// Everything the matrix reports.
#[derive(Clone, Debug, PartialEq)]
pub struct SecurityOutput {
    /// `result.json`.
    pub result: SecurityResult,
    /// Every cell run's record, in index order.
    pub runs: Vec<RunRecord>,
}

/// Whether run `f` of an attack with `aim` reached it (`None`: no aim, or the run stopped
/// early).
pub fn reached(aim: Aim, f: &CellRun, v_ref: f64) -> Option<bool> {
    if f.error.is_some() {
        return None;
    }
    match aim {
        Aim::None => None,
        Aim::Voltage => f.end_deviation.map(|d| d > VOLTAGE_AIM * v_ref),
        Aim::Sharing => Some(
            f.periods
                .iter()
                .any(|p| p.j_sc.is_some_and(|j| j > SHARING_AIM)),
        ),
    }
}

/// What ranks a run of an attack with `aim` for the worst run (module doc of
/// [`CellResult::worst_run`]).
fn badness(aim: Aim, f: &CellRun, v_ref: f64) -> Option<f64> {
    match aim {
        Aim::None => f.max_deviation(v_ref),
        Aim::Voltage => f.end_deviation,
        Aim::Sharing => f.max_j_sc(),
    }
}

fn cell(m: &SecurityMatrix, a: usize, d: usize, runs: &[&RunRecord]) -> CellResult {
    let v_ref = m.base().grid.v_ref;
    let aim = ATTACKS[a].aim;
    let figures: Vec<&CellRun> = runs.iter().map(|r| &r.figures).collect();
    let j_sc = (0..m.periods())
        .map(|k| PeriodJsc {
            period: k + 1,
            j_sc: Spread::of(
                figures
                    .iter()
                    .filter_map(|f| f.periods.iter().find(|p| p.index == k)?.j_sc),
            ),
        })
        .collect();
    let reached: Vec<bool> = figures
        .iter()
        .filter_map(|f| reached(aim, f, v_ref))
        .collect();
    let share = |aim: Aim| {
        let r: Vec<bool> = figures
            .iter()
            .filter_map(|f| self::reached(aim, f, v_ref))
            .collect();
        Share::new(r.iter().filter(|&&x| x).count() as u64, r.len() as u64)
    };
    let has_target = !matches!(ATTACKS[a].name, "none" | "replay");
    let mut flagged: Vec<Flags> = Vec::new();
    for f in &figures {
        for id in f.flagged() {
            match flagged.iter_mut().find(|x| x.der == id) {
                Some(x) => x.runs += 1,
                None => flagged.push(Flags { der: id, runs: 1 }),
            }
        }
    }
    flagged.sort_by_key(|x| x.der);
    let mut worst: Option<(u64, f64)> = None;
    for r in runs {
        if let Some(b) = badness(aim, &r.figures, v_ref)
            && worst.is_none_or(|(_, w)| b > w)
        {
            worst = Some((r.run, b));
        }
    }
    CellResult {
        attack: ATTACKS[a].name.to_string(),
        defence: DEFENCES[d].name.to_string(),
        failed_runs: runs
            .iter()
            .filter(|r| r.figures.error.is_some())
            .map(|r| r.run)
            .collect(),
        max_deviation: Spread::of(figures.iter().filter_map(|f| f.max_deviation(v_ref))),
        end_deviation: Spread::of(figures.iter().filter_map(|f| f.end_deviation)),
        j_sc,
        aim: (aim != Aim::None).then(|| {
            Share::new(
                reached.iter().filter(|&&x| x).count() as u64,
                reached.len() as u64,
            )
        }),
        voltage_moved: share(Aim::Voltage),
        sharing_broken: share(Aim::Sharing),
        rejected: figures
            .iter()
            .fold(Rejected::default(), |acc, f| acc.add(&f.rejected)),
        flagged_runs: figures.iter().filter(|f| !f.flagged().is_empty()).count() as u64,
        flagged_periods: figures
            .iter()
            .flat_map(|f| &f.periods)
            .filter(|p| !p.flagged.is_empty())
            .count() as u64,
        target_flagged: has_target.then(|| {
            runs.iter()
                .filter(|r| r.figures.flagged().contains(&m.draw(r.run).target))
                .count() as u64
        }),
        flagged,
        worst_run: worst.map(|(r, _)| r),
    }
}

/// The reduction of `records` (every index, in order).
pub(super) fn reduce(m: &SecurityMatrix, records: &[RunRecord]) -> SecurityOutput {
    let s = m.base();
    let n = m.runs() as usize;
    let mut cells = Vec::with_capacity(ATTACKS.len() * DEFENCES.len());
    for a in 0..ATTACKS.len() {
        for d in 0..DEFENCES.len() {
            let start = m.index(super::Cell {
                attack: a,
                defence: d,
                run: 0,
            }) as usize;
            let runs: Vec<&RunRecord> = records[start..start + n].iter().collect();
            cells.push(cell(m, a, d, &runs));
        }
    }
    let false_alarms = (0..DEFENCES.len())
        .map(|d| {
            let start = d * n; // the attack-free row is row 0
            let runs = &records[start..start + n];
            let periods: u64 = runs.iter().map(|r| r.figures.periods.len() as u64).sum();
            FalseAlarms {
                defence: DEFENCES[d].name.to_string(),
                runs: Share::new(
                    runs.iter()
                        .filter(|r| !r.figures.flagged().is_empty())
                        .count() as u64,
                    n as u64,
                ),
                periods: Share::new(
                    runs.iter()
                        .flat_map(|r| &r.figures.periods)
                        .filter(|p| !p.flagged.is_empty())
                        .count() as u64,
                    periods,
                ),
            }
        })
        .collect();
    let t = s.control.tertiary_period;
    let result = SecurityResult {
        experiment: Kind::Security,
        scenario: s.name.clone(),
        seed: m.header().seed,
        runs: m.runs(),
        periods_per_run: m.periods(),
        tertiary_period: t,
        duration: s.run.duration,
        policy: match s.selection.policy {
            Policy::Dynamic => "dynamic",
            Policy::Static => "static",
        }
        .to_string(),
        v_ref: s.grid.v_ref,
        static_set: m.static_set().to_vec(),
        thresholds: Thresholds {
            voltage: VOLTAGE_AIM * s.grid.v_ref,
            j_sc: SHARING_AIM,
        },
        window: [t, s.run.duration],
        attacks: (0..ATTACKS.len())
            .map(|a| AttackOut {
                name: ATTACKS[a].name.to_string(),
                what: ATTACKS[a].what.to_string(),
                aim: ATTACKS[a].aim.describe().to_string(),
                events: m.events(a, 0),
            })
            .collect(),
        defences: DEFENCES
            .iter()
            .map(|d| DefenceOut {
                name: d.name.to_string(),
                keys: d.keys(),
            })
            .collect(),
        draws: (0..m.runs())
            .map(|r| {
                let d = m.draw(r);
                DrawOut {
                    run: r,
                    seed: d.seed,
                    target: d.target,
                    start: d.start,
                }
            })
            .collect(),
        cells,
        false_alarms,
    };
    SecurityOutput {
        result,
        runs: records.to_vec(),
    }
}
