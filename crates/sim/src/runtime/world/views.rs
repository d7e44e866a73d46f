//! The record of each power-talk channel in the summary: every DER's view, the channel's
//! window, its collisions and whether the views agreed.

use crate::summary::{DerView, OrderedMap};
use sdmg_agent::Instant;
use sdmg_agent::dvsss::Outcome;

/// The summary's record of one DER's view.
pub fn der_view(o: &Outcome) -> DerView {
    DerView {
        roster: OrderedMap(
            o.roster
                .iter()
                .map(|(id, p)| (id.to_string(), *p))
                .collect(),
        ),
        edges: o.edges.iter().map(|&(a, b)| [a, b]).collect(),
        neighbours: o.neighbours.clone(),
        complete: o.complete,
        doubt: o.doubt.clone(),
        cut_off: o.cut_off.clone(),
        excluded: o.excluded.clone(),
        digest: o.digest,
        selected: o.selected.clone(),
        mode: if o.vsc { "vsc" } else { "csc" }.to_string(),
    }
}

/// The PTCh window over all DERs' outcomes: earliest start to latest end.
pub fn window(outcomes: &[&Outcome]) -> Option<(Instant, Instant)> {
    let start = outcomes.iter().map(|o| o.ptch_start).min()?;
    let end = outcomes.iter().map(|o| o.ptch_end).max()?;
    Some((start, end))
}

/// DERs whose contention frame started in the same slot as another's (a collision: none of
/// them is heard), counted from the transmitters' own record.
pub fn collisions(outcomes: &[&Outcome]) -> u32 {
    let starts: Vec<Instant> = outcomes.iter().filter_map(|o| o.sent_at).collect();
    starts
        .iter()
        .filter(|&&a| starts.iter().filter(|&&b| a == b).count() > 1)
        .count() as u32
}

/// All views complete, identical and with someone in the roster.
pub fn agreed(outcomes: &[&Outcome]) -> bool {
    let Some(first) = outcomes.first().filter(|o| !o.roster.is_empty()) else {
        return false;
    };
    outcomes
        .iter()
        .all(|o| o.complete && o.roster == first.roster && o.edges == first.edges)
}
