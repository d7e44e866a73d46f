//! The campaign's reduction: `result.json`, the CDF of `J^sc` and the agreement by period,
//! from every run's record in index order.
//!
//! Counts are over the periods of all runs. A period "agreed" when its `agreed` is `true`;
//! one whose power-talk channel never ended in it (`agreed` is `null`) did not. A policy's
//! `J^sc` statistics take the periods with a `J^sc` (those the run finished); the comparison
//! takes the periods with a `J^sc` under both policies.

use super::measure::{PeriodMeasure, PolicyRun};
use super::variant::Variant;
use super::{Campaign, RunRecord};
use crate::draw::Area;
use crate::result::runs_result;
pub use crate::stats::Share;
use crate::stats::{BoxStats, Cdf, box_stats, log_grid_to, sorted};
use crate::{Experiment, Kind};
use schemars::JsonSchema;
use sdmg_sim::summary::OrderedMap;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A period shares well when `J^sc` is below this [A].
pub const J_SC_OK: f64 = 0.1;
/// DVSSS is worse than the static set in a period when its `J^sc` exceeds the static set's
/// by more than this [A].
pub const GAP: f64 = 0.1;
/// The CDF's grid reaches at most `10^MAX_DECADE` A.
const MAX_DECADE: i32 = 6;

/// The thresholds of the counts [A].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// [`J_SC_OK`] [A]
    pub j_sc: f64,
    /// [`GAP`] [A]
    pub gap: f64,
    /// One symbol's power `v_ref·a^pt/r_u` [W] (the smallest `r_u` of the scenario's DERs):
    /// a channel with less spare capacity has no headroom (docs/experiments.md).
    pub symbol_power: f64,
}

/// How often the DERs agreed (dynamic runs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Agreement {
    /// Periods agreed, of all periods of the dynamic runs.
    pub periods: Share,
    /// Periods whose power-talk channel did not end within them (`agreed` null).
    pub undecided: u64,
    /// Periods agreed among those right after a period of the same run that did not agree.
    pub after_failure: Share,
    /// Runs in which every period agreed, of all runs (a run that stopped early never does).
    pub runs: Share,
    /// Per period index: the share of the runs that agreed in it.
    pub by_period: Vec<PeriodAgreement>,
    /// Periods agreed, of those whose channel had headroom (spare capacity of at least
    /// [`Thresholds::symbol_power`]; a period without a channel counts in).
    pub with_headroom: Share,
    /// Periods with every online DER a VSC among those whose channel had headroom.
    pub all_vsc_with_headroom: u64,
    /// Periods whose channel had no headroom.
    pub no_headroom: u64,
}

/// The agreement in period `period` over the runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PeriodAgreement {
    /// The period, from 1 (the summary's `index` + 1).
    pub period: u64,
    /// Runs that agreed in it, of those that reached it.
    #[serde(flatten)]
    pub share: Share,
}

/// One policy over all periods.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolicyStats {
    /// Runs whose simulation stopped early (numerical blow-up), by index.
    pub failed_runs: Vec<u64>,
    /// Periods with a J^sc.
    pub periods: u64,
    /// Carriable periods with J^sc < [`J_SC_OK`], of the carriable periods with a J^sc.
    pub carriable_j_sc_ok: Share,
    /// Periods whose set could not carry the load.
    pub not_carriable: u64,
    /// Periods with every online DER a VSC.
    pub all_vsc: u64,
    /// The distribution of J^sc [A] over the periods with one (`null` when none).
    pub j_sc: Option<BoxStats>,
    /// The lowest and highest bus voltage of all periods [V] (`null` when no period).
    pub v_band: Option<[f64; 2]>,
}

/// Where DVSSS did worst against the static set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Gap {
    /// The run.
    pub run: u64,
    /// The period, from 1.
    pub period: u64,
    /// J^sc_dyn − J^sc_static [A]
    pub gap: f64,
    /// J^sc of DVSSS [A]
    pub dynamic: f64,
    /// J^sc of the static set [A]
    #[serde(rename = "static")]
    pub static_policy: f64,
}

/// DVSSS against the static set, period by period.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Comparison {
    /// Periods with J^sc_dyn − J^sc_static > [`GAP`], of the periods with both.
    pub dynamic_worse: Share,
    /// Periods with J^sc_static − J^sc_dyn > [`GAP`], of the same.
    pub static_worse: Share,
    /// The period of the largest J^sc_dyn − J^sc_static (first in run, period order), `null`
    /// when no period has both.
    pub largest_gap: Option<Gap>,
}

/// Collisions in the power-talk channels (dynamic runs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Collisions {
    /// Σ of the periods' collided DERs.
    pub total: u64,
    /// Periods with at least one collision.
    pub periods: u64,
    /// The most collided DERs in one period.
    pub max: u32,
}

/// Online DERs missing from decoded rosters (dynamic runs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Missing {
    /// Periods with at least one missing DER.
    pub periods: u64,
    /// Σ over the periods of their missing DERs.
    pub der_periods: u64,
    /// DER id → periods it was missing in (only DERs that ever were), ascending id.
    pub by_der: OrderedMap<u64>,
}

runs_result! {
    /// `result.json` of the campaign.
    pub struct CampaignResult {
        /// Whether the variants draw trips (false with `--no-trips`).
        pub trips: bool,
        /// The static runs' set V.
        pub static_set: Vec<u32>,
        /// The box the jammer's centre is drawn in [m].
        pub jammer_area: Area,
        /// ρ [m]
        pub range: f64,
        pub thresholds: Thresholds,
        /// How often the DERs agreed.
        pub agreement: Agreement,
        /// DVSSS.
        pub dynamic: PolicyStats,
        /// The static set.
        #[serde(rename = "static")]
        pub static_policy: PolicyStats,
        /// DVSSS against the static set.
        pub comparison: Comparison,
        pub collisions: Collisions,
        pub missing: Missing,
        /// Periods, of both policies, in which some DER was flagged as implausible: false flags,
        /// every DER of a campaign being honest. Left out when there were none.
        #[serde(default, skip_serializing_if = "is_zero")]
        pub flagged_periods: u64,
        /// Periods of the DVSSS runs in which some DER was taken out of the voltage-source
        /// candidates (`[security] exclude_flagged`): false exclusions. Left out when there were
        /// none.
        #[serde(default, skip_serializing_if = "is_zero")]
        pub excluded_periods: u64,
    }
}
fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// Everything the campaign reports.
#[derive(Clone, Debug, PartialEq)]
pub struct CampaignOutput {
    /// `result.json`.
    pub result: CampaignResult,
    /// Every run's record, in index order.
    pub runs: Vec<RunRecord>,
    /// Every run's variant, in index order.
    pub variants: Vec<Variant>,
    /// The empirical `P(J^sc < x)` of both policies over the periods with a `J^sc`.
    pub cdf: Cdf,
}

/// The reduction of `records` (one per run, in index order).
pub(super) fn reduce(c: &Campaign, records: &[RunRecord]) -> CampaignOutput {
    let periods_per_run = c.params().periods;
    let s = c.scenario();
    let dynamic: Vec<&PolicyRun> = records.iter().map(|r| &r.dynamic).collect();
    let fixed: Vec<&PolicyRun> = records.iter().map(|r| &r.static_policy).collect();
    let j_dynamic = j_sc_sample(&dynamic);
    let j_static = j_sc_sample(&fixed);
    let symbol_power = s.grid.v_ref * s.powertalk.amplitude
        / s.ders.iter().map(|d| d.droop).fold(f64::INFINITY, f64::min);
    let result = CampaignResult {
        experiment: Kind::Campaign,
        scenario: s.name.clone(),
        seed: c.header().seed,
        runs: c.len(),
        periods_per_run,
        tertiary_period: s.control.tertiary_period,
        duration: c.duration(),
        trips: c.params().trips,
        static_set: c.static_set.clone(),
        jammer_area: c.space().area,
        range: s.wireless.range,
        thresholds: Thresholds {
            j_sc: J_SC_OK,
            gap: GAP,
            symbol_power,
        },
        agreement: agreement(&dynamic, periods_per_run, symbol_power),
        dynamic: policy_stats(records, &dynamic, &j_dynamic),
        static_policy: policy_stats(records, &fixed, &j_static),
        comparison: comparison(records),
        collisions: collisions(&dynamic),
        missing: missing(&dynamic),
        flagged_periods: all_periods(&dynamic)
            .chain(all_periods(&fixed))
            .filter(|p| !p.flagged.is_empty())
            .count() as u64,
        excluded_periods: all_periods(&dynamic)
            .filter(|p| !p.excluded.is_empty())
            .count() as u64,
    };
    let (j_dynamic, j_static) = (sorted(&j_dynamic), sorted(&j_static));
    let cdf = Cdf::on(cdf_grid(&j_dynamic, &j_static), &j_dynamic, &j_static);
    CampaignOutput {
        result,
        runs: records.to_vec(),
        variants: (0..c.len()).map(|i| c.variant(i)).collect(),
        cdf,
    }
}

fn all_periods<'a>(runs: &'a [&'a PolicyRun]) -> impl Iterator<Item = &'a PeriodMeasure> {
    runs.iter().flat_map(|r| r.periods.iter())
}

/// The finite J^sc of every period, in run and period order.
fn j_sc_sample(runs: &[&PolicyRun]) -> Vec<f64> {
    all_periods(runs)
        .filter_map(|p| p.j_sc)
        .filter(|j| j.is_finite())
        .collect()
}

/// The grid of the J^sc CDF: 50 points per decade from the decade of the smallest positive
/// value (clamped to 1e-12 ..= 1e-3) to the first power of ten above the largest (at least 1 A).
fn cdf_grid(a: &[f64], b: &[f64]) -> Vec<f64> {
    let largest = a.iter().chain(b).copied().fold(0.0, f64::max);
    let top = if largest > 0.0 {
        (libm::floor(libm::log10(largest)) as i32 + 1).clamp(0, MAX_DECADE)
    } else {
        0
    };
    log_grid_to(&[a, b], top)
}

fn agreed(p: &PeriodMeasure) -> bool {
    p.agreed == Some(true)
}

fn agreement(runs: &[&PolicyRun], periods_per_run: u64, symbol_power: f64) -> Agreement {
    let total = all_periods(runs).count() as u64;
    let roomy = |p: &&PeriodMeasure| p.headroom.is_none_or(|h| h >= symbol_power);
    let with_headroom = Share::new(
        all_periods(runs)
            .filter(roomy)
            .filter(|p| agreed(p))
            .count() as u64,
        all_periods(runs).filter(roomy).count() as u64,
    );
    let all_vsc_with_headroom = all_periods(runs)
        .filter(roomy)
        .filter(|p| p.all_vsc)
        .count() as u64;
    let yes = all_periods(runs).filter(|p| agreed(p)).count() as u64;
    let undecided = all_periods(runs).filter(|p| p.agreed.is_none()).count() as u64;
    let (mut after, mut after_yes) = (0, 0);
    for r in runs {
        for w in r.periods.windows(2) {
            if !agreed(&w[0]) {
                after += 1;
                after_yes += u64::from(agreed(&w[1]));
            }
        }
    }
    let complete = |r: &&&PolicyRun| {
        r.error.is_none()
            && r.periods.len() as u64 == periods_per_run
            && r.periods.iter().all(agreed)
    };
    let by_period = (0..periods_per_run)
        .map(|k| {
            let reached: Vec<&PeriodMeasure> = runs
                .iter()
                .filter_map(|r| r.periods.iter().find(|p| p.index == k))
                .collect();
            let yes = reached.iter().filter(|p| agreed(p)).count() as u64;
            PeriodAgreement {
                period: k + 1,
                share: Share::new(yes, reached.len() as u64),
            }
        })
        .collect();
    Agreement {
        periods: Share::new(yes, total),
        undecided,
        after_failure: Share::new(after_yes, after),
        runs: Share::new(
            runs.iter().filter(complete).count() as u64,
            runs.len() as u64,
        ),
        by_period,
        no_headroom: total - with_headroom.of,
        with_headroom,
        all_vsc_with_headroom,
    }
}

fn policy_stats(records: &[RunRecord], runs: &[&PolicyRun], j_sc: &[f64]) -> PolicyStats {
    let measured = || all_periods(runs).filter(|p| p.j_sc.is_some());
    let carriable = measured().filter(|p| p.carriable).count() as u64;
    let ok = measured()
        .filter(|p| p.carriable && p.j_sc.is_some_and(|j| j < J_SC_OK))
        .count() as u64;
    let band = all_periods(runs)
        .map(|p| p.v_band)
        .reduce(|a, b| [a[0].min(b[0]), a[1].max(b[1])]);
    PolicyStats {
        failed_runs: records
            .iter()
            .zip(runs)
            .filter(|(_, r)| r.error.is_some())
            .map(|(rec, _)| rec.index)
            .collect(),
        periods: measured().count() as u64,
        carriable_j_sc_ok: Share::new(ok, carriable),
        not_carriable: measured().filter(|p| !p.carriable).count() as u64,
        all_vsc: all_periods(runs).filter(|p| p.all_vsc).count() as u64,
        j_sc: (!j_sc.is_empty()).then(|| box_stats(j_sc).0),
        v_band: band,
    }
}

fn comparison(records: &[RunRecord]) -> Comparison {
    let mut pairs = 0;
    let (mut worse, mut better) = (0, 0);
    let mut largest: Option<Gap> = None;
    for r in records {
        for d in &r.dynamic.periods {
            let Some(s) = r.static_policy.periods.iter().find(|s| s.index == d.index) else {
                continue;
            };
            let (Some(jd), Some(js)) = (d.j_sc, s.j_sc) else {
                continue;
            };
            pairs += 1;
            let gap = jd - js;
            worse += u64::from(gap > GAP);
            better += u64::from(-gap > GAP);
            if largest.is_none_or(|g| gap > g.gap) {
                largest = Some(Gap {
                    run: r.index,
                    period: d.index + 1,
                    gap,
                    dynamic: jd,
                    static_policy: js,
                });
            }
        }
    }
    Comparison {
        dynamic_worse: Share::new(worse, pairs),
        static_worse: Share::new(better, pairs),
        largest_gap: largest,
    }
}

fn collisions(runs: &[&PolicyRun]) -> Collisions {
    let counts: Vec<u32> = all_periods(runs).filter_map(|p| p.collisions).collect();
    Collisions {
        total: counts.iter().map(|&c| u64::from(c)).sum(),
        periods: counts.iter().filter(|&&c| c > 0).count() as u64,
        max: counts.iter().copied().max().unwrap_or(0),
    }
}

fn missing(runs: &[&PolicyRun]) -> Missing {
    let mut by_der: BTreeMap<u32, u64> = BTreeMap::new();
    let mut periods = 0;
    for p in all_periods(runs) {
        let Some(m) = p.missing.as_ref().filter(|m| !m.is_empty()) else {
            continue;
        };
        periods += 1;
        for &id in m {
            *by_der.entry(id).or_default() += 1;
        }
    }
    Missing {
        periods,
        der_periods: by_der.values().sum(),
        by_der: OrderedMap(
            by_der
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        ),
    }
}
