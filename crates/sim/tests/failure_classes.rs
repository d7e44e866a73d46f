//! Failure classes 2, 4 and 5 of the paper's power-talk channel (docs/powertalk.md, "Why the
//! paper's channel fails") on the simulated case study, each run under both power-talk
//! protocols: the resilient protocol agrees, the paper protocol shows the failure. Classes 1
//! and 3: `crates/agent/src/dvsss/tests/classes.rs`.
//!
//! The power-talk channel of period k starts at k·20 + 10 s (after discovery) and lasts
//! about 5 s (paper) or 6 s (resilient).

use sdmg_sim::scenario::{CASE_STUDY, Protocol, Scenario};
use sdmg_sim::summary::{Period, Summary};
use sdmg_sim::{Options, run};

/// The case study under `protocol` with `seed`, `periods` tertiary periods, `events` (TOML)
/// added, and with every DER a voltage source at commissioning if `all_vsc` (`[selection]
/// static` = all DERs).
fn case_study(
    protocol: Protocol,
    seed: u64,
    periods: u32,
    all_vsc: bool,
    events: &str,
) -> Scenario {
    let text = format!("{CASE_STUDY}\n{events}");
    let mut s = Scenario::from_toml_str(&text, "case_study.toml").unwrap();
    s.powertalk.protocol = protocol;
    s.seed = seed;
    s.run.duration = f64::from(periods) * s.control.tertiary_period;
    if all_vsc {
        s.selection.static_set = Some(s.ders.iter().map(|d| d.id).collect());
    }
    s
}

fn simulate(s: &Scenario) -> Summary {
    run(s, &Options::default(), &mut std::io::sink(), &mut |_, _| {}).unwrap()
}

/// The DERs in VSC mode after the period's channel, by their own decision.
fn vscs(p: &Period) -> Vec<u32> {
    let views = p.views.as_ref().expect("a channel in the period");
    views
        .0
        .iter()
        .filter(|(_, v)| v.mode == "vsc")
        .map(|(id, _)| id.parse().unwrap())
        .collect()
}

fn roster(p: &Period, der: &str) -> Vec<u32> {
    let v = p.views.as_ref().unwrap().get(der).unwrap();
    v.roster
        .0
        .iter()
        .map(|(id, _)| id.parse().unwrap())
        .collect()
}

const ALL: [u32; 9] = [1, 2, 3, 4, 5, 6, 7, 8, 9];

/// Class 2, DERs missing from every view with no collision. Seed 8, every DER a VSC at
/// commissioning. The paper protocol's channel of period 1 (10 s) fails (DER 5 misses the
/// carrier of DER 8's frame, receives it a slot late and drops it: every view incomplete), so
/// every DER is a VSC again; each then sets
/// the carrier-sense threshold of period 2 (30 s) for V = 9, θ = 0.7·a^pt/9 = 39 mV. But five
/// of the nine are on their current limit and do not hold the voltage, so a frame moves the
/// bus by up to 0.25 V, and right after two frames its settling tail reads as a busy slot:
/// two phantom frames freeze every DER for 2·T^dt, and DERs 2 and 4, whose counters (156,
/// 132) come last, run out of contention phase. No frame collided, every view is complete
/// and identical, and DERs 2 and 4 are current sources absent from the roster the others
/// selected on. The resilient protocol (differential sensing, settling after every frame, θ
/// for U) misses nobody in either period.
#[test]
fn no_der_goes_missing_without_a_collision() {
    let paper = simulate(&case_study(Protocol::Paper, 8, 2, true, ""));
    let p = &paper.periods[1];
    assert_eq!(paper.periods[0].agreed, Some(false));
    assert_eq!(vscs(&paper.periods[0]), ALL);
    assert_eq!(p.collisions, Some(0));
    assert_eq!(p.missing.as_deref(), Some(&[2, 4][..]));
    assert_eq!(
        p.agreed,
        Some(true),
        "complete, identical views without 2 and 4"
    );
    assert_eq!(roster(p, "1"), [1, 3, 5, 6, 7, 8, 9]);
    for der in ["2", "4"] {
        assert_eq!(p.views.as_ref().unwrap().get(der).unwrap().mode, "csc");
    }

    let resilient = simulate(&case_study(Protocol::Resilient, 8, 2, true, ""));
    for p in &resilient.periods {
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
        assert_eq!(
            p.missing.as_deref(),
            Some(&[][..]),
            "period {}",
            p.index + 1
        );
        assert_eq!(roster(p, "1"), ALL);
    }
}

/// Class 4, a load step during the channel: the load falls from 17.3 kW to 14 kW at 12 s,
/// inside period 1's channel (10 s to ~16 s), seeds 1 to 3. With the paper protocol the bus
/// rises above the baseline by more than θ: every later slot is sensed busy (phantom frames
/// dropped as bad preambles) and the DERs still waiting never send; no period-1 view is
/// complete. The resilient protocol's differential sensing and midpoint decisions ride the
/// step (a claim it spoils is sent again in a recovery round): every DER agrees.
#[test]
fn a_load_step_during_the_channel_does_not_break_it() {
    let step = "[[event]]\nat = 12.0\nkind = \"load\"\nload = \"pcc\"\npower = 14000.0\n";
    for seed in 1..=3 {
        let resilient = simulate(&case_study(Protocol::Resilient, seed, 1, false, step));
        let p = &resilient.periods[0];
        assert_eq!(p.agreed, Some(true), "seed {seed}");
        assert_eq!(p.missing.as_deref(), Some(&[][..]), "seed {seed}");

        let paper = simulate(&case_study(Protocol::Paper, seed, 1, false, step));
        let p = &paper.periods[0];
        assert_eq!(p.agreed, Some(false), "seed {seed}");
        let views = p.views.as_ref().unwrap();
        assert!(views.0.iter().all(|(_, v)| !v.complete), "seed {seed}");
        assert!(!p.missing.as_ref().unwrap().is_empty(), "seed {seed}");
    }
    // Without the step both agree (seed 1): the step is the cause.
    for protocol in [Protocol::Paper, Protocol::Resilient] {
        let p = &simulate(&case_study(protocol, 1, 1, false, "")).periods[0];
        assert_eq!(p.agreed, Some(true), "{protocol:?} without the step");
    }
}

/// Class 5, sticky failure. Seed 10, every DER a VSC at commissioning. With the paper
/// protocol each transmitter moves the bus by a^pt/9 at most (less on its current limit),
/// 30 % above θ = 0.7·a^pt/9, sensed on two samples a slot: in period 1 DERs 5 and 7 miss the
/// carrier of DER 8's frame and drop it, received a slot late, so every view is incomplete and
/// every DER a VSC again; in period 2 DERs 3 and 6 miss DER 4's the same way, and it fails
/// again. The resilient protocol (θ = a^pt/(2·1.25·9) for any V, sensed on 15 samples
/// against the 15 before the slot) agrees in both periods.
#[test]
fn a_period_with_every_der_a_vsc_is_followed_by_agreement() {
    let paper = simulate(&case_study(Protocol::Paper, 10, 2, true, ""));
    for p in &paper.periods {
        assert_eq!(p.agreed, Some(false), "period {}", p.index + 1);
        assert_eq!(vscs(p), ALL, "period {}", p.index + 1);
    }
    let resilient = simulate(&case_study(Protocol::Resilient, 10, 2, true, ""));
    for p in &resilient.periods {
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
        assert!(vscs(p).len() < 9, "period {}: {:?}", p.index + 1, vscs(p));
    }
}

/// [`case_study`] with fixed capacities of 18.46 kW in all instead of drawn ones, the
/// capacities of the tests of converters on their current limits.
fn on_their_limit(protocol: Protocol, seed: u64, periods: u32, steps: &str) -> Scenario {
    let caps = [
        1091.0, 1422.0, 2665.0, 1739.0, 3130.0, 1179.0, 3209.0, 1774.0, 2250.0,
    ];
    let mut s = case_study(protocol, seed, periods, false, steps);
    s.generation = None;
    for (d, c) in s.ders.iter_mut().zip(caps) {
        d.capacity = c;
    }
    s
}

/// Class 4, converters on their current limit: the static set {1, 2, 4, 5} with the period's
/// capacities of campaign run 55 (1.1, 1.4, 1.7 and 3.1 kW; the CSCs 11.1 kW), and the load
/// stepping from 12.5 to 17.3 kW as the channel starts (10 s). The set can carry it (7.4 kW
/// for 6.2 kW) but droop alone shares the step equally while the secondary control is held:
/// DERs 1, 2 and 4 sit on their limits for the whole channel and DER 5 alone holds the bus.
/// A VSC that signals by stepping its droop reference then moves the bus by however much its
/// own loop follows — nothing at the limit, or after it leaves it — so its claim fails in
/// every round. Under the resilient protocol every transmitter, VSC or CSC, adds the same
/// current step after its loop (which sees the current without it), and the bus answers all
/// alike: every DER's claim gets through and the views agree, seeds 1 to 3.
#[test]
fn converters_on_their_limit_get_their_claims_through() {
    let steps = "[[event]]\nat = 4.0\nkind = \"load\"\nload = \"pcc\"\npower = 12500.0\n";
    for seed in 1..=3 {
        let summary = simulate(&on_their_limit(Protocol::Resilient, seed, 1, steps));
        let p = &summary.periods[0];
        assert_eq!(p.agreed, Some(true), "seed {seed}");
        assert_eq!(p.missing.as_deref(), Some(&[][..]), "seed {seed}");
        assert!(p.v_band[0] > 377.0, "seed {seed}: {:?}", p.v_band);
    }
}

/// Class 4 near the rating: the capacities of `converters_on_their_limit_get_their_claims_through`
/// (18.46 kW in all) and the load stepping to 18.2 kW as the channel starts, 260 W below
/// them: less than one symbol's power (`v_ref·a^pt/r_u` = 494 W). With antipodal current
/// steps a `0` asked the others for current they did not have, the bus dived on the load's
/// 18 ms and the claims failed; with upward-only steps the others give current back, and
/// every DER agrees.
#[test]
fn a_channel_within_one_symbol_of_the_rating_agrees() {
    let steps = "[[event]]\nat = 10.5\nkind = \"load\"\nload = \"pcc\"\npower = 18200.0\n\
                 [[event]]\nat = 17.0\nkind = \"load\"\nload = \"pcc\"\npower = 12500.0\n";
    for seed in 1..=3 {
        let summary = simulate(&on_their_limit(Protocol::Resilient, seed, 2, steps));
        let p = &summary.periods[0];
        let headroom = p.headroom.unwrap();
        assert!((0.0..494.0).contains(&headroom), "seed {seed}: {headroom}");
        assert_eq!(p.agreed, Some(true), "seed {seed}");
        assert_eq!(p.missing.as_deref(), Some(&[][..]), "seed {seed}");
    }
}

/// Class 5 from overload: the capacities of `converters_on_their_limit_get_their_claims_through`
/// (18.46 kW in all) and the load stepping to 18.6 kW as the channel starts (10.5 s) and back
/// to 12.5 kW after it (17 s). Every converter sits on its current limit during the frames
/// (the bus sags to about 378.6 V, inside the watchdog's band). Under the resilient protocol
/// the channel either agrees (the slot channel's shorter main round gets claims through on
/// some seeds) or leaves every DER in doubt, each keeping the mode in force, so the static
/// set {1, 2, 4, 5} holds the bus; either way no DER takes the bus over, not every DER ends a
/// VSC, and the next period agrees. Holding the voltage in doubt (the paper protocol's rule,
/// and the resilient one's before) makes all nine VSCs.
#[test]
fn every_der_in_doubt_keeps_the_set_in_force() {
    let steps = "[[event]]\nat = 10.5\nkind = \"load\"\nload = \"pcc\"\npower = 18600.0\n\
                 [[event]]\nat = 17.0\nkind = \"load\"\nload = \"pcc\"\npower = 12500.0\n";
    let overloaded = |protocol, seed| simulate(&on_their_limit(protocol, seed, 2, steps));
    for seed in 1..=3 {
        let summary = overloaded(Protocol::Resilient, seed);
        let p = &summary.periods[0];
        assert!(p.headroom.unwrap() < 0.0, "seed {seed}: {:?}", p.headroom);
        if p.agreed != Some(true) {
            assert_eq!(vscs(p), [1, 2, 4, 5], "seed {seed}");
            assert_eq!(p.vsc, [1, 2, 4, 5], "seed {seed}");
        }
        assert_ne!(vscs(p), ALL, "seed {seed}");
        assert!(p.takeovers.is_empty(), "seed {seed}: {:?}", p.takeovers);
        assert_eq!(summary.periods[1].agreed, Some(true), "seed {seed}");
    }
    assert_eq!(vscs(&overloaded(Protocol::Paper, 1).periods[0]), ALL);
}
