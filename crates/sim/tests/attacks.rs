//! The attacks of `crate::attack` on the simulated case study, each without its defence
//! (it reaches its aim) and with it (the authenticated data plane refuses every attacker
//! datagram and the run is the attack-free one, bit for bit).

mod common;
use common::{every_j_sc, j_sc, simulate_every};
use sdmg_sim::scenario::{CASE_STUDY, Scenario};
use sdmg_sim::summary::{SecurityCounts, Summary};

/// The case study with `security` (TOML lines of `[security]`) and `events` (TOML) added.
fn case_study(security: &str, events: &str) -> Scenario {
    let text = format!("{CASE_STUDY}\n[security]\n{security}\n{events}");
    Scenario::from_toml_str(&text, "case_study.toml").unwrap()
}

/// The summary and the time series (CSV text) of a run, a row every 10 ms.
fn simulate(s: &Scenario) -> (Summary, String) {
    simulate_every(s, 1e-2)
}

/// The bus voltage at the run's end [V].
fn final_bus(s: &Summary) -> f64 {
    s.final_state.bus_voltage.get("bus").copied().unwrap()
}

/// DER 1 compromised from 25 s, adding 25 V to the voltage estimate it gossips.
const INSIDER: &str = "[[event]]\nat = 25.0\nkind = \"insider\"\nder = 1\nv_bias = 25.0\n";

/// Asserts that the run `defended` had more than `min` attacker datagrams, refused every one
/// of them for the one reason `refused` counts, and is the attack-free run `clean` (the time
/// series to the bit).
#[track_caller]
fn all_refused(
    defended: &(Summary, String),
    clean: &(Summary, String),
    min: u64,
    refused: fn(&SecurityCounts) -> u64,
) {
    let c = defended.0.security.unwrap();
    assert!(c.injected > min, "{c:?}");
    assert_eq!(refused(&c), c.injected, "every one refused: {c:?}");
    let any = c.bad_tag + c.replayed + c.malformed + c.unknown_sender;
    assert_eq!(any, c.injected, "for that reason only: {c:?}");
    assert_eq!(defended.1, clean.1, "the attack-free time series");
}

const OFF: &str = "authentication = false";
const ON: &str = "authentication = true";

/// A forger impersonating VSC 1 from 25 s with `bias` (TOML).
fn forge(bias: &str) -> String {
    format!("[[event]]\nat = 25.0\nkind = \"forge\"\nder = 1\n{bias}\n")
}

/// A replayer recording from 5 to 9 s and sending it all again from 31 s.
const REPLAY: &str =
    "[[event]]\nat = 5.0\nkind = \"replay\"\nrecord_until = 9.0\nreplay_at = 31.0\n";

/// A jammer whose start falls between two steps (T^pc = 0.1 ms) is on from the step nearest
/// to it, like one starting on a step. (Were it switched on only when its start fell on or
/// after a step's time, about half of the campaign's jammers would never jam.)
#[test]
fn a_jammer_starting_between_two_steps_jams() {
    let on_step = simulate(&Scenario::case_study()).0;
    let text = CASE_STUDY.replace("at = 5.0\nkind = \"jam\"", "at = 5.00004\nkind = \"jam\"");
    assert_ne!(text, CASE_STUDY);
    let between = simulate(&Scenario::from_toml_str(&text, "c.toml").unwrap()).0;
    for (a, b) in on_step.periods.iter().zip(&between.periods) {
        assert_eq!(a.vsc, b.vsc);
        assert!(!b.vsc.contains(&2), "DER 2 is jammed: {:?}", b.vsc);
    }
}

/// Jamming neighbour discovery only (the first T^d = 10 s of each period) hides DER 2's links
/// from every selection although its packets flow the rest of the time: it is left out of
/// every set, as under the constant jammer, where it is in every set without a jammer.
#[test]
fn a_discovery_jammer_keeps_der_2_out_of_every_set() {
    let text = CASE_STUDY.replace(
        "at = 5.0\nkind = \"jam\"",
        "at = 0.0\nduring = \"discovery\"\nkind = \"jam\"",
    );
    assert_ne!(text, CASE_STUDY);
    let s = Scenario::from_toml_str(&text, "c.toml").unwrap();
    let summary = simulate(&s).0;
    for p in &summary.periods {
        assert!(!p.vsc.contains(&2), "period {}: {:?}", p.index + 1, p.vsc);
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
    }
    // Without the jammer DER 2 is in the sets of periods 1 and 3 (in period 2 the
    // robust rule prefers the triangle {1, 4, 7}).
    let mut free = Scenario::case_study();
    free.events.retain(|e| !e.kind.is_jam());
    let free = simulate(&free).0;
    let with_2: Vec<bool> = free.periods.iter().map(|p| p.vsc.contains(&2)).collect();
    assert_eq!(
        with_2,
        [true, false, true],
        "{:?}",
        free.periods.iter().map(|p| &p.vsc).collect::<Vec<_>>()
    );
}

/// False data injection without authentication: +25 V on the voltage estimate of DER 1's
/// gossip drags the bus 2 % below v_ref (the VSCs believe the average voltage high); +5 A on
/// the per-unit current estimate breaks the sharing (J^sc > 1 A). With authentication every
/// forged datagram is refused as a bad tag and the run is the attack-free one.
#[test]
fn forged_gossip_moves_the_bus_unless_authenticated() {
    let clean = simulate(&case_study(OFF, ""));
    let (voltage, _) = simulate(&case_study(OFF, &forge("v_bias = 25.0")));
    let v_end = final_bus(&voltage);
    assert!(v_end < 0.98 * 380.0, "bus at {v_end} V");
    let c = voltage.security.unwrap();
    assert!(c.injected > 1000 && c.bad_tag == 0, "{c:?}");
    let (current, _) = simulate(&case_study(OFF, &forge("i_bias = 5.0")));
    every_j_sc(&current, 1, |j| j > 1.0);
    every_j_sc(&clean.0, 0, |j| j < 0.1);

    for bias in ["v_bias = 25.0", "i_bias = 5.0"] {
        let defended = simulate(&case_study(ON, &forge(bias)));
        all_refused(&defended, &clean, 1000, |c| c.bad_tag);
        assert_eq!(j_sc(&defended.0), j_sc(&clean.0), "{bias}");
    }
}

/// Replay without authentication: the gossip and hellos of 5–9 s sent again from 31 s make
/// the secondary control regulate against the past (J^sc > 1 A in periods 2 and 3). With
/// authentication each replayed datagram is refused (its counter was seen, or it is older
/// than the freshness bound at the DERs that never heard its sender) and the run is the
/// attack-free one.
#[test]
fn replayed_packets_break_sharing_unless_authenticated() {
    let clean = simulate(&case_study(OFF, ""));
    let (replayed, _) = simulate(&case_study(OFF, REPLAY));
    every_j_sc(&replayed, 1, |j| j > 1.0);
    all_refused(&simulate(&case_study(ON, REPLAY)), &clean, 10_000, |c| {
        c.replayed
    });
}

/// Authentication changes nothing in a run without attackers: the default (on) gives the
/// same time series as off, and no security record.
#[test]
fn authentication_is_transparent_without_attackers() {
    let (on, csv_on) = simulate(&case_study(ON, ""));
    let (off, csv_off) = simulate(&case_study(OFF, ""));
    assert_eq!(csv_on, csv_off);
    assert!(on.security.is_none() && off.security.is_none());
    assert_eq!(j_sc(&on), j_sc(&off));
}

/// An insider (DER 1, valid keys) adding +25 V to the voltage estimate it gossips drags the
/// bus 3.0 % below v_ref whether or not the data plane is authenticated. With the
/// plausibility check at 5 % of v_ref its gossip is refused (its v̄ is 25 V from what every
/// VSC measures on the bus), DER 1 is flagged once that has lasted 1 s, in the periods it
/// gossips, and the bus and the sharing stay as without the attack; the check flags no one
/// without the insider, nor an insider implausible for half a second only.
#[test]
fn an_insider_is_flagged_and_its_bias_refused_by_the_plausibility_check() {
    let insider = INSIDER;
    let clean = simulate(&case_study(ON, ""));
    let (attacked, _) = simulate(&case_study(ON, insider));
    let v_end = final_bus(&attacked);
    // The attack succeeds: the bus more than 2 % below v_ref.
    assert!(v_end < 0.98 * 380.0, "bus at {v_end} V");
    assert!(attacked.periods.iter().all(|p| p.flagged.is_empty()));

    // The check alone: the reaction to a flag is tested in tests/powertalk_insider.rs.
    let checked = "authentication = true\nplausibility = 0.05\nexclude_flagged = false";
    let (defended, _) = simulate(&case_study(checked, insider));
    let v_end = final_bus(&defended);
    assert!((v_end - 380.0).abs() < 0.1, "bus at {v_end} V");
    // The others share without DER 1's states, not as without the attack.
    every_j_sc(&defended, 0, |j| j < 0.1);
    let flagged: Vec<&[u32]> = defended.periods.iter().map(|p| &p.flagged[..]).collect();
    assert_eq!(flagged, [&[][..], &[1][..], &[1][..]]);

    let (honest, csv) = simulate(&case_study(checked, ""));
    assert!(honest.periods.iter().all(|p| p.flagged.is_empty()));
    assert_eq!(csv, clean.1);

    // Implausible for less than FLAG_AFTER (1 s) in a row: refused, not flagged.
    let burst = insider.replace("v_bias", "until = 25.5\nv_bias");
    let (short, _) = simulate(&case_study(checked, &burst));
    assert!(short.periods.iter().all(|p| p.flagged.is_empty()));
    let v_end = final_bus(&short);
    assert!((v_end - 380.0).abs() < 0.1, "bus at {v_end} V");
}

/// Resilient consensus as `[security]` sets it up against an insider: W-MSR with F = 1 and
/// the plausibility check at 5 % of v_ref. Without any attack F = 1 changes nothing on the
/// case study, whose VSCs have one to three VSC neighbours: F_u = ⌊(R − 1)/2⌋ of the R states
/// received is 0 at most of them. (Before, a VSC with fewer than 2F + 1 neighbours dropped
/// every state unlike its own and J^sc rose to 3.2, 4.3 and 7.0 A.) Against the +25 V
/// insider, the bus stays within 1 % of v_ref of the attack-free run, J^sc below 0.5 A, and
/// DER 1 is flagged.
#[test]
fn resilient_consensus_f1_contains_an_insider_without_costing_the_attack_free_run() {
    // Without the exclusion (on by default), which would keep the flagged DER out of the
    // set of period 3 and so stop its gossip there (tests/powertalk_insider.rs).
    let resilient = "trim = 1\nplausibility = 0.05\nexclude_flagged = false";
    let clean = simulate(&case_study(ON, ""));
    let (honest, csv) = simulate(&case_study(resilient, ""));
    every_j_sc(&honest, 0, |j| j < 0.1);
    for (a, b) in j_sc(&honest).iter().zip(j_sc(&clean.0)) {
        assert!((a - b).abs() < 0.05, "{a} A against {b} A untrimmed");
    }
    assert!(honest.periods.iter().all(|p| p.flagged.is_empty()));
    // The F_u = 1 VSC (DER 4, three VSC neighbours in V = {1, 4, 5, 7}) trims, so the time
    // series is not the untrimmed one bit for bit.
    assert_ne!(csv, clean.1);

    let insider = INSIDER;
    let (attacked, _) = simulate(&case_study(resilient, insider));
    let v_end = final_bus(&attacked);
    assert!((v_end - 380.0).abs() < 0.01 * 380.0, "bus at {v_end} V");
    // Every period's voltage band within 1 % of v_ref of the attack-free run's.
    for (a, h) in attacked.periods.iter().zip(&honest.periods) {
        for k in 0..2 {
            let moved = (a.v_band[k] - h.v_band[k]).abs();
            assert!(
                moved < 0.01 * 380.0,
                "period {}: {a:?} against {h:?}",
                a.index + 1
            );
        }
    }
    every_j_sc(&attacked, 0, |j| j < 0.5);
    let flagged: Vec<&[u32]> = attacked.periods.iter().map(|p| &p.flagged[..]).collect();
    assert_eq!(flagged, [&[][..], &[1][..], &[1][..]]);
}

/// The delay attack on the channel: DERs 0, 1, 2 on a line 100 m apart (ρ = 150 m), the
/// attacker's radio covering DERs 0 and 1. What DER 1 sends reaches DER 2 (out of the radio's
/// range) at once and DER 0 (in range) only `delay` later, byte for byte; what DER 2 sends is
/// not captured; after `until` nothing is.
#[test]
fn delayed_gossip_arrives_delay_later_and_the_originals_are_suppressed_in_range() {
    use sdmg_agent::time::{Instant, Span};
    use sdmg_sim::attack::delay::Delay;
    use sdmg_sim::attack::set::Attacks;
    use sdmg_sim::attack::{Env, Spec};
    use sdmg_sim::channel::Channel;

    let positions = vec![[0.0, 0.0], [100.0, 0.0], [200.0, 0.0]];
    let ids = [1, 2, 3];
    let env = Env {
        positions: &positions,
        ids: &ids,
        secondary_period: Span::from_secs(1e-2),
        tertiary_period: Span::from_secs(20.0),
        discovery: Span::from_secs(10.0),
        range: 150.0,
        authenticated: false,
        symbol: Span::from_secs(1e-2),
        ptch: None,
        seed: 1,
        index: 0,
    };
    let spec = Spec::Delay(Delay {
        delay: 0.25,
        until: Some(3.0),
        position: Some([50.0, 0.0]),
        range: Some(60.0),
    });
    assert_eq!(spec.kind(), "delay");
    let mut channel = Channel::new(positions.clone(), 150.0, 0.0, 1);
    let mut attacks = Attacks::default();
    attacks.add(spec.build(Instant::from_secs(1.0), &env));
    let (at_positions, jammed) = channel.jammed_mut();
    attacks.jam(Instant::ZERO, at_positions, jammed);
    assert!(attacks.listening());

    // (time [s], sender, datagram) sent, and (time, receiver, datagram) received, over 4 s of
    // primary steps of 0.1 ms.
    let sent: [(f64, usize, &[u8]); 4] = [
        (0.5, 1, b"before"),
        (1.5, 1, b"gossip of 1"),
        (1.75, 2, b"gossip of 2"),
        (3.5, 0, b"after"),
    ];
    let mut received: Vec<(f64, usize, Vec<u8>)> = Vec::new();
    let mut injections = Vec::new();
    for k in 0..=40_000u64 {
        let now = Instant::from_nanos(k * 100_000);
        let t = now.secs();
        attacks.inject(now, &mut injections);
        channel.deliver(&mut injections, |to, wire| {
            received.push((t, to, wire.to_vec()))
        });
        for &(at, from, wire) in &sent {
            if Instant::from_secs(at) == now {
                attacks.overhear(now, from, wire);
                channel.broadcast(from, |to| {
                    if !attacks.suppresses(from, to) {
                        received.push((t, to, wire.to_vec()));
                    }
                });
            }
        }
    }
    let got: Vec<(String, usize, &[u8])> = received
        .iter()
        .map(|(t, to, w)| (format!("{t:.4}"), *to, &w[..]))
        .collect();
    let expected: Vec<(String, usize, &[u8])> = vec![
        // before `at`: as without the attack
        ("0.5000".into(), 0, b"before"),
        ("0.5000".into(), 2, b"before"),
        // DER 2, out of the radio's range, hears the original; DER 0 a copy 0.25 s later
        ("1.5000".into(), 2, b"gossip of 1"),
        ("1.7500".into(), 0, b"gossip of 1"),
        // a sender out of range is not captured
        ("1.7500".into(), 1, b"gossip of 2"),
        // after `until`: as without the attack
        ("3.5000".into(), 1, b"after"),
    ];
    assert_eq!(got, expected);
}

/// A radio over the case study delaying every datagram from 25 s (`delay` as given).
fn delay(seconds: f64) -> String {
    format!("[[event]]\nat = 25.0\nkind = \"delay\"\ndelay = {seconds}\n")
}

/// Delayed gossip is authentic and its counters fresh (the originals were suppressed): within
/// the 1 s freshness bound the authenticated data plane accepts every delayed datagram and
/// the run is the unauthenticated one, bit for bit, with the sharing broken (stale consensus
/// states); beyond it every delayed datagram is refused as stale, which leaves a denial of
/// service.
#[test]
fn delayed_gossip_breaks_sharing_within_the_freshness_bound_and_is_refused_beyond_it() {
    let clean = simulate(&case_study(ON, "")).0;
    every_j_sc(&clean, 0, |j| j < 0.05);

    let (off, csv_off) = simulate(&case_study(OFF, &delay(0.9)));
    let (on, csv_on) = simulate(&case_study(ON, &delay(0.9)));
    assert_eq!(
        csv_on, csv_off,
        "authentication does not see a delay under 1 s"
    );
    // Stale consensus states: the periods from the attack on share worse than without it by
    // more than the campaign's gap of 0.1 A (0.78 A and 0.45 A against 0.01 A; below the
    // security matrix's 1 A aim since the channel of a slot per DER decides 1.4 s earlier
    // and the secondary control has longer to pull the shares back).
    let (with, without) = (j_sc(&on), j_sc(&clean));
    for k in 1..3 {
        assert!(
            with[k] > without[k] + 0.1,
            "period {}: {with:?} vs {without:?}",
            k + 1
        );
    }
    let c = on.security.unwrap();
    assert!(c.injected > 10_000, "{c:?}");
    assert_eq!(
        c.replayed + c.bad_tag + c.malformed + c.unknown_sender,
        0,
        "{c:?}"
    );
    assert_eq!(off.security.unwrap().injected, c.injected);

    let (late, _) = simulate(&case_study(ON, &delay(2.0)));
    let c = late.security.unwrap();
    assert!(c.injected > 10_000, "{c:?}");
    assert_eq!(
        c.replayed, c.injected,
        "every delayed datagram refused: {c:?}"
    );
    assert_eq!(c.bad_tag + c.malformed + c.unknown_sender, 0, "{c:?}");
}
