//! What the campaign keeps of each simulated tertiary period, from the run's summary.
//!
//! With `O` the DERs online at the period's end, `V` the DERs in VSC mode at the period's end
//! (the summary's `vsc`: the set decided, without the VSCs that tripped since and with the
//! CSCs that took over by the watchdog), `P_{u,M}` the period's capacities and `L = Σ_k P_k`
//! the loads' power at v_ref at the period's end:
//! - **carriable**: `V ∩ O ≠ ∅`, `Σ_{u∈O} P_{u,M} ≥ L` and `Σ_{u∈O∖V} P_{u,M} ≤ L`; the CSCs
//!   inject their capacity, so the VSCs are left `L − Σ_{O∖V} P_{u,M}`, which they can supply
//!   within their capacity and without absorbing power;
//! - **all VSC**: `O ≠ ∅` and `O ⊆ V` (every online DER a voltage source);
//! - **no headroom** (dynamic policy): the least spare capacity during the power-talk
//!   channel, `Σ_{u∈O} P_{u,M} − L` at its worst, is below one symbol's power
//!   `v_ref·a^pt/r_u`: the converters together cannot answer a symbol, the channel is
//!   physically cut off for every DER.
//!
//! A period the run did not finish (it stopped early) has no `J^sc`, `L` or `O`: it is neither
//! carriable nor all VSC.

use sdmg_sim::summary::{Period, Summary};
use serde::{Deserialize, Serialize};

/// One tertiary period of one policy's run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodMeasure {
    /// k, from 0 (the summary's `index`).
    pub index: u64,
    /// V, the DERs in VSC mode at the period's end (sorted ids; the summary's `vsc`).
    pub vsc: Vec<u32>,
    /// J^cq of V with the period's true capacities over the DERs online at its end.
    pub j_cq: f64,
    /// J^sc [A] at the period's end (`null` if the run stopped before).
    pub j_sc: Option<f64>,
    /// `[min, max]` of every bus voltage over the period [V].
    pub v_band: [f64; 2],
    /// L = Σ_k P_k [W] at the period's end.
    pub load: Option<f64>,
    /// Whether V can carry L (module doc).
    pub carriable: bool,
    /// Whether every online DER is a VSC.
    pub all_vsc: bool,
    /// Every DER decoded the same complete view (dynamic policy; `null` when the power-talk
    /// channel did not end in the period).
    pub agreed: Option<bool>,
    /// DERs whose contention frames collided (dynamic policy).
    pub collisions: Option<u32>,
    /// DERs that took part in the channel and are absent from some of their decoded rosters
    /// (dynamic policy).
    pub missing: Option<Vec<u32>>,
    /// The least spare capacity during the power-talk channel [W] (the summary's
    /// `headroom`; dynamic policy).
    pub headroom: Option<f64>,
    /// DERs whose gossip was refused as implausible (the summary's `flagged`; only with
    /// `[security] plausibility`). Every DER of a campaign is honest: each is a false flag.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub flagged: Vec<u32>,
    /// DERs some view took out of the voltage-source candidates (the summary's `excluded`;
    /// `[security] exclude_flagged`). Every DER of a campaign is honest: each is a false
    /// exclusion.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub excluded: Vec<u32>,
}

/// One policy's run of a variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyRun {
    /// Every period the run started, in order.
    pub periods: Vec<PeriodMeasure>,
    /// Why the simulation stopped early (a numerical blow-up), if it did.
    pub error: Option<String>,
}

impl PolicyRun {
    /// The measures of every period of `summary`.
    pub fn of(summary: &Summary) -> PolicyRun {
        PolicyRun {
            periods: summary.periods.iter().map(measure).collect(),
            error: summary.error.clone(),
        }
    }
}

/// The measures of one period.
pub fn measure(p: &Period) -> PeriodMeasure {
    PeriodMeasure {
        index: p.index,
        vsc: p.vsc.clone(),
        j_cq: p.j_cq,
        j_sc: p.j_sc,
        v_band: p.v_band,
        load: p.load,
        carriable: carriable(p),
        all_vsc: all_vsc(p),
        agreed: p.agreed,
        collisions: p.collisions,
        missing: p.missing.clone(),
        headroom: p.headroom,
        flagged: p.flagged.clone(),
        excluded: p.excluded.clone(),
    }
}

/// Whether the period's set can carry its load (module doc).
pub fn carriable(p: &Period) -> bool {
    let (Some(online), Some(load)) = (&p.online, p.load) else {
        return false;
    };
    let capacity = |id: &u32| p.capacity.get(&id.to_string()).copied().unwrap_or(0.0);
    let in_v = |id: &&u32| p.vsc.contains(id);
    let total: f64 = online.iter().map(capacity).sum();
    let csc: f64 = online.iter().filter(|id| !in_v(id)).map(capacity).sum();
    online.iter().any(|id| in_v(&id)) && total >= load && csc <= load
}

/// Whether every DER online at the period's end is a VSC.
pub fn all_vsc(p: &Period) -> bool {
    p.online
        .as_ref()
        .is_some_and(|o| !o.is_empty() && o.iter().all(|id| p.vsc.contains(id)))
}
