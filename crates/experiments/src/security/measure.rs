//! What the matrix keeps of one simulated cell run, from the run's summary.

use schemars::JsonSchema;
use sdmg_sim::summary::{Period, Summary};
use serde::{Deserialize, Serialize};

/// One tertiary period of a cell run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodFigures {
    /// k, from 0 (the summary's `index`).
    pub index: u64,
    /// V, the DERs in VSC mode at the period's end (the summary's `vsc`).
    pub vsc: Vec<u32>,
    /// J^sc [A] at the period's end (`null` if the run stopped before).
    pub j_sc: Option<f64>,
    /// `[min, max]` of every bus voltage over the period, every primary step [V].
    pub v_band: [f64; 2],
    /// DERs some VSC flagged as implausible in the period, sorted ids.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub flagged: Vec<u32>,
}

/// What the data plane refused over the run (the summary's `security`; all zero when it has
/// none: no attacker datagram and no refusal).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Rejected {
    /// Attacker datagrams that reached an online DER.
    pub injected: u64,
    /// Refused: a tag that does not match (forged or altered).
    pub bad_tag: u64,
    /// Refused: a counter seen already, behind the window, or stale (replayed).
    pub replayed: u64,
    /// Refused: too short or not decodable.
    pub malformed: u64,
    /// Refused: a sender that is not commissioned.
    pub unknown_sender: u64,
}

impl Rejected {
    /// Every refusal.
    pub fn total(&self) -> u64 {
        self.bad_tag + self.replayed + self.malformed + self.unknown_sender
    }

    /// The sums of `self` and `o`, saturating.
    pub fn add(&self, o: &Rejected) -> Rejected {
        Rejected {
            injected: self.injected.saturating_add(o.injected),
            bad_tag: self.bad_tag.saturating_add(o.bad_tag),
            replayed: self.replayed.saturating_add(o.replayed),
            malformed: self.malformed.saturating_add(o.malformed),
            unknown_sender: self.unknown_sender.saturating_add(o.unknown_sender),
        }
    }
}

/// One cell run: attack `attack`, defence `defence`, run `run`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellRun {
    /// Every period the run started, in order.
    pub periods: Vec<PeriodFigures>,
    /// max over the buses of |v − v_ref| at the run's end [V] (`null` if it stopped early).
    pub end_deviation: Option<f64>,
    /// What the data plane refused.
    pub rejected: Rejected,
    /// Why the simulation stopped early (a numerical blow-up), if it did.
    pub error: Option<String>,
}

impl CellRun {
    /// The figures of `summary` on a grid of reference voltage `v_ref` [V].
    pub fn of(summary: &Summary, v_ref: f64) -> CellRun {
        let finished = summary.error.is_none();
        CellRun {
            periods: summary.periods.iter().map(period).collect(),
            end_deviation: finished.then(|| {
                summary
                    .final_state
                    .bus_voltage
                    .0
                    .iter()
                    .map(|(_, v)| (v - v_ref).abs())
                    .fold(0.0, f64::max)
            }),
            rejected: summary.security.map_or(Rejected::default(), |c| Rejected {
                injected: c.injected,
                bad_tag: c.bad_tag,
                replayed: c.replayed,
                malformed: c.malformed,
                unknown_sender: c.unknown_sender,
            }),
            error: summary.error.clone(),
        }
    }

    /// max |v − v_ref| over every bus and primary step from the end of the first period to
    /// the end of the run, i.e. over the bands of the periods from the second on [V]
    /// (`null` for a run that did not reach its second period).
    pub fn max_deviation(&self, v_ref: f64) -> Option<f64> {
        self.periods
            .iter()
            .filter(|p| p.index >= 1)
            .map(|p| (p.v_band[0] - v_ref).abs().max((p.v_band[1] - v_ref).abs()))
            .reduce(f64::max)
    }

    /// The largest J^sc of the periods that have one [A].
    pub fn max_j_sc(&self) -> Option<f64> {
        self.periods.iter().filter_map(|p| p.j_sc).reduce(f64::max)
    }

    /// Every DER flagged in some period, ascending.
    pub fn flagged(&self) -> Vec<u32> {
        let mut ids: Vec<u32> = self
            .periods
            .iter()
            .flat_map(|p| p.flagged.clone())
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}

fn period(p: &Period) -> PeriodFigures {
    PeriodFigures {
        index: p.index,
        vsc: p.vsc.clone(),
        j_sc: p.j_sc,
        v_band: p.v_band,
        flagged: p.flagged.clone(),
    }
}
