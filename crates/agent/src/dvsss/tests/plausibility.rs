//! Power-talk plausibility on the ideal bus (docs/security.md, "Power-talk plausibility"): a
//! compromised DER lies about its capacity or its links, and the checks keep the selection
//! of the honest run, in every DER's view alike; flagged DERs lose their links and, disowned
//! by two, their candidacy.

use super::classes::{DRAWS, assert_decided_as_clean, blind, case_study, resilient};
use super::*;
use crate::dvsss::claims::{ClaimChecks, Lie};
use crate::testing::CASE_CAPACITIES;

/// Every check on, with the case study's capacities as the ratings.
fn checked() -> ClaimChecks {
    ClaimChecks {
        ratings: (1..=9).zip(CASE_CAPACITIES).collect(),
        mutual_links: true,
        exclude_flagged: true,
    }
}

/// The case study under `protocol` with `claims`, DER `liar` (index) compromised with `lie`.
fn run(protocol: Protocol, claims: ClaimChecks, liar: usize, lie: Option<Lie>) -> Vec<Outcome> {
    let mut grid = case_study(protocol);
    grid.config.claims = claims;
    grid.lies = lie.map(|l| (liar, l)).into_iter().collect();
    grid.run(&DRAWS)
}

/// Every DER decided on a complete view; the one set they all selected.
fn common_set(outcomes: &[Outcome]) -> Vec<u32> {
    let set = outcomes[0].selected.clone().expect("a selection");
    for (u, o) in outcomes.iter().enumerate() {
        assert!(o.complete, "DER {}: {o:?}", u + 1);
        assert_eq!(o.selected.as_ref(), Some(&set), "DER {}", u + 1);
    }
    set
}

fn inflated() -> Lie {
    Lie {
        capacity: Some(9000.0),
        ..Lie::default()
    }
}

/// DER 9, a CSC of the honest set {1, 2, 4, 5}, claims 9 kW (2.5 kW rated): unchecked, the
/// CSCs' claimed production exceeds what any set can leave them, and every view selects the
/// lowest-J^cq set instead; checked, the claim is capped at 2.5 kW in every view and the
/// honest set stands. The checks change nothing on the honest run.
#[test]
fn a_capacity_claim_above_the_rating_does_not_change_the_selection() {
    for protocol in [resilient(), Protocol::Paper] {
        let honest = run(protocol, ClaimChecks::default(), 8, None);
        let set = common_set(&honest);
        assert_eq!(set, [1, 2, 4, 5]);
        assert_eq!(run(protocol, checked(), 8, None), honest);

        let unchecked = run(protocol, ClaimChecks::default(), 8, Some(inflated()));
        assert_eq!(common_set(&unchecked), [1, 2, 4, 5, 7]);
        let defended = run(protocol, checked(), 8, Some(inflated()));
        assert_eq!(common_set(&defended), set);
        for o in &defended {
            assert_eq!(
                o.roster, honest[0].roster,
                "DER {}: claim capped",
                o.roster[0].0
            );
        }
    }
}

/// A claim below the rating is not a lie the check can see: DER 1 claiming its rating of
/// 4 kW (3 kW available) is kept as 4 kW.
#[test]
fn a_claim_within_the_rating_is_kept() {
    let mut claims = checked();
    claims.ratings = (1..=9).map(|id| (id, 4000.0)).collect();
    let lie = Lie {
        capacity: Some(4000.0),
        ..Lie::default()
    };
    let outcomes = run(resilient(), claims, 0, Some(lie));
    common_set(&outcomes);
    for o in &outcomes {
        let p = o.roster.iter().find(|(id, _)| *id == 1).unwrap().1;
        assert!((p - 4000.0).abs() < 4000.0 * 0.00169, "{p}");
    }
}

/// DER 3 with 3.5 kW makes {1, 2, 3, 5} the best set of four, were DER 3 linked to DER 1.
/// DER 1 claims that link (it does not exist: DER 3 is in the other subgraph, {3, 6, 8}):
/// unchecked, every view has it and selects {1, 2, 3, 5}, a set whose consensus has no
/// path to DER 3. With the both-ends rule the link is not in any view: the honest set.
#[test]
fn a_one_sided_link_claim_does_not_change_the_selection() {
    let grid = |claims: ClaimChecks, lie: Option<Lie>| {
        let mut g = case_study(resilient());
        g.ders[2].1 = 3500.0;
        g.config.claims = ClaimChecks {
            ratings: g.ders.clone(),
            ..claims
        };
        g.lies = lie.map(|l| (0, l)).into_iter().collect();
        g.run(&DRAWS)
    };
    let merge = Lie {
        claim_links: vec![3],
        ..Lie::default()
    };
    let honest = grid(ClaimChecks::default(), None);
    assert_eq!(common_set(&honest), [1, 2, 4, 5]);
    let unchecked = grid(ClaimChecks::default(), Some(merge.clone()));
    assert_eq!(common_set(&unchecked), [1, 2, 3, 5]);
    assert!(unchecked.iter().all(|o| o.edges.contains(&(1, 3))));
    let defended = grid(checked(), Some(merge));
    assert_eq!(common_set(&defended), [1, 2, 4, 5]);
    for o in &defended {
        assert_eq!(o.edges, honest[0].edges);
        assert!(o.excluded.is_empty(), "one one-sided claim excludes no one");
    }
}

/// DER 1's neighbours in the case study are 2, 4 and 7. Flagged by 4 and 7, who claim no
/// link to it any more, it claims links two DERs disown: no view keeps it as a candidate, and
/// the set is chosen without it. Flagged by DER 4 alone, it only loses that link: one DER (an
/// insider, say) cannot exclude another on its own.
#[test]
fn a_der_disowned_by_two_of_its_neighbours_is_no_candidate() {
    let flagged_by = |flaggers: &[usize]| {
        let mut g = case_study(resilient());
        g.config.claims = checked();
        g.distrusts = flaggers.iter().map(|&u| (u, 1)).collect();
        g.run(&DRAWS)
    };
    let two = flagged_by(&[3, 6]);
    let set = common_set(&two);
    assert!(!set.contains(&1), "{set:?}");
    for o in &two {
        assert_eq!(o.excluded, [1]);
        assert!(!o.edges.contains(&(1, 4)) && !o.edges.contains(&(1, 7)));
        assert!(o.edges.contains(&(1, 2)));
    }
    assert!(!two[0].vsc);

    let one = flagged_by(&[3]);
    assert_eq!(common_set(&one), [1, 2, 4, 5]);
    for o in &one {
        assert!(o.excluded.is_empty());
        assert!(!o.edges.contains(&(1, 4)) && o.edges.contains(&(1, 7)));
    }

    // Without `exclude_flagged` a flag changes no claim.
    let mut g = case_study(resilient());
    g.config.claims = ClaimChecks {
        exclude_flagged: false,
        ..checked()
    };
    g.distrusts = vec![(3, 1), (6, 1)];
    assert_eq!(common_set(&g.run(&DRAWS)), [1, 2, 4, 5]);
}

/// DERs 1 to 5 miss DER 7's claim and announce before the repair brings it back: the rows of
/// DERs 1 and 4, DER 7's neighbours, have no link to it, which here means "unknown", not
/// "no". A claim sent again in a repair is not denied by a missing link: every DER keeps the
/// links (1, 7) and (4, 7), excludes no one and decides as without the miss.
#[test]
fn a_row_composed_before_a_repair_denies_no_link() {
    let symbol = PhyParams::PAPER.symbol;
    let mut grid = case_study(resilient());
    grid.config.claims = checked();
    let clean = grid.run(&DRAWS);
    grid.blind = (0..5)
        .map(|der| blind(resilient(), &clean, der, 6, symbol))
        .collect();
    let missed = grid.run(&DRAWS);
    assert_decided_as_clean(&clean, &missed);
    for o in &missed {
        assert!(
            o.edges.contains(&(1, 7)) && o.edges.contains(&(4, 7)),
            "{:?}",
            o.edges
        );
        assert!(o.excluded.is_empty());
    }
}
