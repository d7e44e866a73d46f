//! The DVSSS timeline on the ideal bus of [`crate::testing::Microgrid`]: views, selection and
//! the safe rule, and (in [`classes`]) the failure classes of docs/powertalk.md ("Resilient
//! protocol") under both protocols.

mod classes;
mod plausibility;

use super::*;
use crate::testing::{Blind, Microgrid};

fn config() -> DvsssConfig {
    crate::testing::dvsss_config()
}

/// Start of the paper protocol's token phase in period 0 [s], `ders` the U it is dimensioned
/// for.
fn token_phase(c: &DvsssConfig, ders: usize) -> f64 {
    let layout = dimension_layout(&c.paper_params(ders)).unwrap();
    c.discovery + c.settle.max(c.phy.guard) + c.baseline + layout.contention().duration
}

/// Three DERs on a noiseless bus (one VSC: a_eff = a^pt), all wireless neighbours, distinct
/// draws (no collision). DER index `blind` sees a flat bus during the token phase.
fn run(blind: Option<usize>) -> Vec<Outcome> {
    let mut grid = Microgrid::new(config(), vec![(1, 4000.0), (2, 3000.0), (3, 2000.0)], 20.0);
    grid.links = vec![(1, 2), (1, 3), (2, 3)];
    grid.blind = blind
        .map(|der| Blind {
            der,
            from: token_phase(&grid.config, 3),
            to: f64::INFINITY,
        })
        .into_iter()
        .collect();
    grid.run(&[0.1, 0.5, 0.9])
}

#[test]
fn identical_complete_views_select_the_same_set() {
    let outcomes = run(None);
    for o in &outcomes {
        assert!(o.complete, "{o:?}");
        assert_eq!(o.roster.len(), 3);
        assert_eq!(o.edges, [(1, 2), (1, 3), (2, 3)]);
        // 9 kW of capacity against 5 kW of demand: DER 1 alone leaves 5 kW of CSC
        // production, J^cq = 0.5; {1, 2} leaves 2 kW, J^cq = Φ(−6).
        assert_eq!(o.selected.as_deref(), Some(&[1, 2][..]));
    }
    assert_eq!(
        outcomes.iter().map(|o| o.vsc).collect::<Vec<_>>(),
        [true, true, false]
    );
    assert!(outcomes.iter().all(|o| o.digest == outcomes[0].digest));
}

#[test]
fn a_der_in_doubt_holds_the_voltage() {
    // DER 3 (a CSC by the selection) misses the token phase: its view is incomplete, so
    // it becomes a VSC; the others still apply the selection.
    let outcomes = run(Some(2));
    assert!(!outcomes[2].complete);
    assert!(outcomes[2].vsc);
    assert!(outcomes[0].vsc);
}
