//! Failure classes 1, 3 and 4 of docs/powertalk.md ("Resilient protocol") on the ideal bus,
//! each in one situation run under both protocols: the resilient protocol gets it right, the
//! paper protocol shows the failure. Classes 2, 4 and 5 on the simulated grid:
//! `crates/sim/tests/failure_classes.rs`.

use super::*;
use crate::powertalk::frame::CONTENTION_FRAME_BITS;
use crate::powertalk::resilient::channel::round_draw;
use crate::powertalk::resilient::frames::SLOT_CLAIM_BITS;
use crate::powertalk::resilient::ids::IdSet;
use crate::powertalk::resilient::layout::MAX_SOURCES;
use crate::testing::{CASE_CAPACITIES, CASE_LINKS, TPC};

/// Table II: σ [V].
const SIGMA: f64 = 0.01;
/// T^tc [s]: discovery and the longest resilient channel fit.
const PERIOD: f64 = 10.0;
/// Distinct back-off counters in B = 165 (U = 9, both protocols): 8, 99, 24, 132, 49, 156,
/// 74, 115, 33.
pub(super) const DRAWS: [f64; 9] = [0.05, 0.6, 0.15, 0.8, 0.3, 0.95, 0.45, 0.7, 0.2];

pub(super) fn resilient() -> Protocol {
    resilient_with(3)
}

/// The resilient protocol with `rounds` recovery rounds (R).
fn resilient_with(rounds: usize) -> Protocol {
    Protocol::Resilient(ResilientSettings {
        ders: 9,
        max_sources: MAX_SOURCES,
        sample_period: TPC,
        noise: SIGMA,
        rounds,
        recovery_window: 20,
        recovery_frames: 2,
        tertiary_period: PERIOD,
        commissioned: IdSet::first(9),
        tag: ClaimTag::NONE,
    })
}

/// The case study on the ideal bus with Table II's noise and the paper's initial V = 4
/// (a_eff = a^pt/4 for every transmitter).
pub(super) fn case_study(protocol: Protocol) -> Microgrid {
    let config = DvsssConfig {
        demand: Demand {
            mean: 14_440.0,
            std: 1200.0,
        },
        protocol,
        ..config()
    };
    let ders = (1..=9).zip(CASE_CAPACITIES).collect();
    Microgrid {
        links: CASE_LINKS
            .iter()
            .map(|&(a, b)| (a.into(), b.into()))
            .collect(),
        vscs: 4,
        sigma: SIGMA,
        ..Microgrid::new(config, ders, PERIOD)
    }
}

/// DER `der` (index) sees a flat bus during the first frame of DER `sender` (index) as sent
/// in `clean` (the resilient protocol's: its claim in its slot of the main round), from
/// `from` [s] after the frame's start to its end and guard.
pub(super) fn blind(
    protocol: Protocol,
    clean: &[Outcome],
    der: usize,
    sender: usize,
    from: f64,
) -> Blind {
    let bits = match protocol {
        Protocol::Paper => CONTENTION_FRAME_BITS,
        Protocol::Resilient(_) => SLOT_CLAIM_BITS,
    };
    let start = clean[sender]
        .sent_at
        .expect("the sender sent a frame")
        .secs();
    let phy = PhyParams::PAPER;
    Blind {
        der,
        from: start + from,
        to: start + bits as f64 * phy.symbol + phy.guard,
    }
}

/// The outcome without blindness and the one with DER `der` blind during the frame of
/// `sender` from `from` after its start.
fn with_a_miss(protocol: Protocol, der: usize, sender: usize, from: f64) -> [Vec<Outcome>; 2] {
    let mut grid = case_study(protocol);
    let clean = grid.run(&DRAWS);
    grid.blind = vec![blind(protocol, &clean, der, sender, from)];
    let missed = grid.run(&DRAWS);
    [clean, missed]
}

/// Every DER complete, with the view (roster, links, digest), selection and mode of `clean`.
pub(super) fn assert_decided_as_clean(clean: &[Outcome], outcomes: &[Outcome]) {
    for (u, (o, c)) in outcomes.iter().zip(clean).enumerate() {
        assert!(o.complete, "DER {}: {o:?}", u + 1);
        assert_eq!(
            (&o.roster, &o.edges, o.digest, &o.selected, o.vsc),
            (&c.roster, &c.edges, c.digest, &c.selected, c.vsc),
            "DER {}",
            u + 1
        );
    }
}

/// Class 1, one miss poisons everyone. A DER senses the carrier of another's frame but sees
/// a flat bus from its second symbol on (it cannot decode it), once with its own frame
/// already through (DER 5 misses DER 7's), once before sending (DER 3 misses DER 1's).
/// Resilient: the DER that missed the claim receives a well-formed announcement in that
/// interval's slot, asks for a repair, and the sender claims again after the announcements:
/// every DER, the one that missed included, decides as without the miss. Paper: its roster
/// lacks the sender, so its token schedule and digest differ from everyone else's, and every
/// view is incomplete.
#[test]
fn one_missed_frame_is_repaired() {
    let symbol = PhyParams::PAPER.symbol;
    for (der, sender) in [(4, 6), (2, 0)] {
        let [clean, missed] = with_a_miss(resilient(), der, sender, symbol);
        assert!(clean.iter().all(|o| o.complete && o.roster.len() == 9));
        assert_decided_as_clean(&clean, &missed);
        // The repair took one slot per interval and one claim, then the next round's idle
        // request slot (the first round's request slot is in the clean channel too): one
        // whole round, T^rep.
        let layout = case_study(resilient())
            .config
            .resilient_layout()
            .unwrap()
            .unwrap();
        let repair = 10.0 * layout.t_request + layout.t_dt;
        assert!((repair - layout.t_repair(9)).abs() < 1e-12);
        assert!((missed[der].ptch_end.secs() - clean[der].ptch_end.secs() - repair).abs() < 2e-4);

        let [clean, missed] = with_a_miss(Protocol::Paper, der, sender, symbol);
        assert!(clean.iter().all(|o| o.complete && o.roster.len() == 9));
        for (u, o) in missed.iter().enumerate() {
            assert!(!o.complete && o.vsc, "DER {}: {o:?}", u + 1);
        }
        let ids = |o: &Outcome| o.roster.iter().map(|r| r.0).collect::<Vec<_>>();
        assert!(!ids(&missed[der]).contains(&(sender as u32 + 1)));
    }
}

/// One DER misses two claims (DER 5 those of DERs 1 and 7; DER 3 those of DERs 1 and 9), and
/// then two DERs miss one claim each (DER 2 DER 4's, DER 8 DER 6's): a repair round sends one
/// claim again, so a second round follows, then an idle request. Every DER decides as
/// without the misses, after two whole rounds T^rep. (With one round a channel, DER 5 and
/// DER 3 held the voltage alone, and the others' views lacked their rows.)
#[test]
fn two_missed_claims_take_two_repair_rounds() {
    let symbol = PhyParams::PAPER.symbol;
    let layout = case_study(resilient())
        .config
        .resilient_layout()
        .unwrap()
        .unwrap();
    for misses in [[(4, 0), (4, 6)], [(2, 0), (2, 8)], [(1, 3), (7, 5)]] {
        let mut grid = case_study(resilient());
        let clean = grid.run(&DRAWS);
        grid.blind = misses
            .iter()
            .map(|&(der, sender)| blind(resilient(), &clean, der, sender, symbol))
            .collect();
        let missed = grid.run(&DRAWS);
        assert!(clean.iter().all(|o| o.complete && o.roster.len() == 9));
        assert_decided_as_clean(&clean, &missed);
        let longer = missed[0].ptch_end.secs() - clean[0].ptch_end.secs();
        assert!(
            (longer - 2.0 * layout.t_repair(9)).abs() < 2e-4,
            "{misses:?}: {longer} s longer"
        );
    }
}

/// Five of the nine DERs (1 to 5) miss DER 7's claim: they send their rows bound to a
/// roster without DER 7, ask for the repair and get the claim. Every DER then accepts a row
/// bound to its roster with or without the repaired claim, so the four that never missed it
/// accept the five rows too, and every DER decides as without the miss. (Checked against
/// each DER's present roster only, each group rejected the other's rows, and the views
/// differed in their links.)
#[test]
fn a_claim_missed_by_most_ders_is_repaired_for_all() {
    let symbol = PhyParams::PAPER.symbol;
    let mut grid = case_study(resilient());
    let clean = grid.run(&DRAWS);
    grid.blind = (0..5)
        .map(|der| blind(resilient(), &clean, der, 6, symbol))
        .collect();
    let missed = grid.run(&DRAWS);
    assert!(clean.iter().all(|o| o.complete && o.roster.len() == 9));
    assert_decided_as_clean(&clean, &missed);
}

/// Class 1 when the miss includes the carrier sense of the frame's first slot: the DER that
/// missed it counts the slot idle, its slot grid in the round slips and it misses the claim
/// (DER 1 blind during DER 3's claim; DER 3 blind during DER 1's, which it then sends into).
/// The announcement slots follow the commissioned ids, not the busy intervals each DER
/// counted, so the slip costs nothing there, and the repair brings the missed claim back:
/// every DER decides as without the miss. (Before, with one announcement slot per busy
/// interval, the DER ended complete with a wrong view; the paper protocol leaves every view
/// incomplete in the first case.)
#[test]
fn a_der_that_missed_a_busy_slot_is_repaired() {
    for (der, sender) in [(0, 2), (2, 0)] {
        let [clean, missed] = with_a_miss(resilient(), der, sender, 0.0);
        assert_decided_as_clean(&clean, &missed);
    }
}

/// Class 3, collided DERs dropped: DERs 2 and 6 draw the same back-off counter (99) of the
/// paper's contention and collide there. Paper: both are missing from every view, which is
/// complete everywhere (no DER in doubt), so both become current sources while absent from
/// the roster the others selected on. Resilient: the main round has a slot per DER, so the
/// same draws collide nowhere; and when both DERs' own claims are lost (blind during them)
/// and their counters meet in the first recovery round, they collide there and claim again
/// in the second: every DER decides as without.
#[test]
fn collided_ders_are_recovered_not_dropped() {
    let mut draws = DRAWS;
    draws[5] = 0.601;
    let collided = [1, 5];
    let grid = case_study(Protocol::Paper);
    let outcomes = grid.run(&draws);
    assert_eq!(outcomes[1].sent_at, outcomes[5].sent_at, "a collision");
    assert!(outcomes[1].sent_at.is_some());
    for (u, o) in outcomes.iter().enumerate() {
        assert!(o.complete, "DER {}: {o:?}", u + 1);
        assert!(o.roster.iter().all(|r| r.0 != 2 && r.0 != 6), "{o:?}");
    }
    for u in collided {
        assert!(!outcomes[u].vsc, "DER {} a CSC", u + 1);
    }

    let mut grid = case_study(resilient());
    let clean = grid.run(&DRAWS);
    let outcomes = grid.run(&draws);
    assert_ne!(outcomes[1].sent_at, outcomes[5].sent_at);
    assert_decided_as_clean(&clean, &outcomes);
    // A draw for DER 6 whose recovery counter meets DER 2's in round 1 but not in round 2.
    let counter = |u: f64, r: usize| (round_draw(u, r) * 20.0) as u64;
    let meets = (1..10_000)
        .map(|k| f64::from(k) / 10_000.0)
        .find(|&u| counter(u, 1) == counter(DRAWS[1], 1) && counter(u, 2) != counter(DRAWS[1], 2))
        .expect("such a draw");
    draws[5] = meets;
    let clean = grid.run(&draws);
    grid.blind = collided
        .iter()
        .map(|&u| blind(resilient(), &clean, u, u, 0.0))
        .collect();
    let outcomes = grid.run(&draws);
    assert_decided_as_clean(&clean, &outcomes);
    let layout = case_study(resilient())
        .config
        .resilient_layout()
        .unwrap()
        .unwrap();
    let longer = outcomes[0].ptch_end.secs() - clean[0].ptch_end.secs();
    assert!(
        (longer - 2.0 * (layout.t_request + layout.t_round)).abs() < 2e-4,
        "two recovery rounds: {longer} s longer"
    );
}

/// Class 4 on the ideal bus (the simulated grid: `crates/sim/tests/failure_classes.rs`): the
/// bus steps by ±0.3 V, as after a load step, in the middle of DER 9's frame. Resilient: the
/// step spoils the claim for everyone, DER 9 included, which sends it again in a recovery
/// round; differential sensing and midpoint decisions ride the new level, and every DER
/// decides as without the step. Paper: carrier sensing and symbols are taken against the
/// baseline, now off by more than θ, and every view is incomplete.
#[test]
fn a_load_step_during_a_claim_costs_a_recovery_round() {
    for level in [-0.3, 0.3] {
        for protocol in [resilient(), Protocol::Paper] {
            let mut grid = case_study(protocol);
            let clean = grid.run(&DRAWS);
            grid.steps = vec![(clean[8].sent_at.unwrap().secs() + 0.15, level)];
            let stepped = grid.run(&DRAWS);
            if protocol == Protocol::Paper {
                assert!(stepped.iter().all(|o| !o.complete && o.vsc), "{level} V");
                continue;
            }
            let layout = grid.config.resilient_layout().unwrap().unwrap();
            for (o, c) in stepped.iter().zip(&clean) {
                assert!(o.complete, "{level} V: {o:?}");
                assert_eq!(
                    (&o.roster, &o.edges, &o.selected, o.vsc),
                    (&c.roster, &c.edges, &c.selected, c.vsc)
                );
                assert!(
                    o.ptch_end.secs() - c.ptch_end.secs() > layout.t_round,
                    "a recovery round"
                );
            }
        }
    }
}

/// DER 9 is commissioned but off the bus, so its announcement slot (the last) stays empty;
/// a load step of −0.3 V inside that slot's first symbol reads as `1 0 0 … 0`. That is
/// energy without a frame's shape, not the announcement of a DER whose claim was missed:
/// every DER decides as without the step. (Taken for one, it would leave every DER in doubt:
/// "DER 9 announced itself but its claim was missed".)
#[test]
fn a_load_step_in_an_absent_ders_slot_is_not_an_announcement() {
    let mut grid = case_study(resilient());
    grid.ders.truncate(8);
    grid.links.retain(|&(a, b)| a != 9 && b != 9);
    let draws = &DRAWS[..8];
    let clean = grid.run(draws);
    let phy = PhyParams::PAPER;
    let layout = grid.config.resilient_layout().unwrap().unwrap();
    // The channel ends with the idle repair request after the nine slots; DER 9's is the last.
    let slot = layout.announce_slot(9);
    let last_slot = clean[0].ptch_end.secs() - layout.t_request - slot;
    grid.steps = vec![(last_slot + 0.5 * phy.symbol, -0.3)];
    let stepped = grid.run(draws);
    for (o, c) in stepped.iter().zip(&clean) {
        assert!(c.complete && c.roster.len() == 8, "{c:?}");
        assert!(o.complete, "{o:?}");
        assert_eq!(
            (&o.roster, &o.edges, &o.selected, o.vsc),
            (&c.roster, &c.edges, &c.selected, c.vsc)
        );
    }
}

/// A DER whose own claim never got through: DER 5 sees a flat bus during its claim (it cannot
/// decode it, the others can), and no recovery round follows (R = 0). It does not announce,
/// so its slot is empty at every DER and every DER drops it from the roster, also those that
/// decoded its claim. Finding its own slot empty, DER 5 takes that same view as a
/// non-member, a current source. (Before, it stayed in doubt and held the voltage outside the
/// set that every other DER agreed on: the campaign's last disagreements with headroom.)
#[test]
fn a_der_whose_own_claim_never_got_through_takes_the_common_view() {
    let protocol = resilient_with(0);
    let [clean, missed] = with_a_miss(protocol, 4, 4, PhyParams::PAPER.symbol);
    assert!(clean.iter().all(|o| o.complete && o.roster.len() == 9));
    let digest = missed[0].digest;
    for (u, o) in missed.iter().enumerate() {
        assert!(o.complete, "DER {}: {o:?}", u + 1);
        assert_eq!(o.digest, digest, "DER {}", u + 1);
        assert_eq!(o.roster.len(), 8, "DER {}", u + 1);
        assert!(!o.roster.iter().any(|(id, _)| *id == 5), "DER {}", u + 1);
    }
    assert!(!missed[4].vsc, "DER 5 is a current source");
    // The others decide on the eight, as one.
    assert!(missed.iter().all(|o| o.selected == missed[0].selected));
}

/// The same with the claims of DERs 1 to 6 failing at once, as when the converters sit on
/// their limits: six of the nine slots are silent, a view of a minority. Every DER is in
/// doubt, the three left in the roster do not select among themselves (a set of them could
/// not take the power of six more current sources), and each DER keeps the mode in force, the
/// commissioned set {1, 2, 4, 5}, its VSCs with their shares. (Before, the six held the
/// voltage beside the three's set;
/// with the simulated grid the three then selected a set beside six current sources.)
#[test]
fn ders_left_out_in_numbers_keep_their_modes() {
    let protocol = resilient_with(0);
    let mut grid = case_study(protocol);
    grid.vsc_ids = Some(vec![1, 2, 4, 5]);
    let clean = grid.run(&DRAWS);
    grid.blind = (0..6)
        .map(|u| blind(protocol, &clean, u, u, PhyParams::PAPER.symbol))
        .collect();
    let missed = grid.run(&DRAWS);
    for (u, o) in missed.iter().enumerate() {
        let id = u as u32 + 1;
        assert_eq!(
            o.roster.iter().map(|r| r.0).collect::<Vec<_>>(),
            [7, 8, 9],
            "DER {id}"
        );
        assert!(!o.complete, "DER {id}: {o:?}");
        assert!(
            o.doubt
                .as_deref()
                .is_some_and(|d| d.starts_with("half or more of the DERs' claims failed")),
            "DER {id}: {o:?}"
        );
        assert_eq!(o.vsc, [1, 2, 4, 5].contains(&id), "DER {id}");
        // A VSC keeps its share in the set too, not one from its partial view.
        if o.vsc {
            assert_eq!((o.alpha, o.vsc_count), (0.25, 4), "DER {id}");
        }
    }
}
