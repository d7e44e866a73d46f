//! Bus-side interference (`kind = "interference"`, attacker (b) of docs/security.md) on the
//! simulated case study: what each pattern does to the power-talk channel, and what the
//! resilient protocol's own checks (CRCs, the collision rules, the conflict rule) make of it.

use sdmg_sim::scenario::{CASE_STUDY, Scenario, Validated};
use sdmg_sim::summary::{Period, Summary};
use sdmg_sim::{Options, RunError, run};

/// The case study with a device on its bus from t = 0, modulating `power` [W] with
/// `pattern` (and the pattern's own `keys`, TOML).
fn case_study(power: f64, pattern: &str, keys: &str) -> Scenario {
    let text = format!(
        "{CASE_STUDY}\n[[event]]\nat = 0.0\nkind = \"interference\"\nbus = \"bus\"\n\
         power = {power:?}\npattern = \"{pattern}\"\n{keys}\n"
    );
    Scenario::from_toml_str(&text, "case_study.toml").unwrap()
}

fn simulate(s: &Scenario) -> Summary {
    run(
        s,
        &Options { record_every: 1e-2 },
        std::io::sink(),
        &mut |_, _| {},
    )
    .unwrap()
}

fn sets(s: &Summary) -> Vec<Vec<u32>> {
    s.periods.iter().map(|p| p.vsc.clone()).collect()
}

/// The set the case study starts with (`[selection] static`), kept by DERs in doubt.
const COMMISSIONED: [u32; 4] = [1, 2, 4, 5];

/// Asserts that period `p`'s channel did not agree and the commissioning set held the bus.
#[track_caller]
fn in_doubt_with_the_commissioned_set(p: &Period) {
    assert_eq!(p.agreed, Some(false), "period {}", p.index + 1);
    assert_eq!(p.vsc, COMMISSIONED, "period {}", p.index + 1);
}

/// Without an attack every channel agrees, on sets whose probability of absorbing, J^cq, is
/// 0.05, 0.0008 and 0.31.
#[test]
fn the_case_study_agrees_without_interference() {
    let free = simulate(&Scenario::case_study());
    for p in &free.periods {
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
        assert!(p.j_cq < 0.31, "period {}: J^cq {}", p.index + 1, p.j_cq);
        assert!(
            p.j_sc.unwrap() < 0.02,
            "period {}: {:?}",
            p.index + 1,
            p.j_sc
        );
    }
    assert_eq!(
        sets(&free),
        [vec![1, 4, 5, 7], vec![1, 4, 7], vec![1, 4, 5, 7]]
    );
}

/// Colliding symbols of up to 50 W (a tenth of a DER's symbol, 494 W) leave every decision
/// as it was without them: the main round has no carrier sensing to mislead, and the symbol
/// band rides what the device adds. (With the paper's CSMA round 25 W already failed every
/// channel, and 50 W made the DERs agree on {3, 8}, J^cq 1.00; docs/security.md.)
#[test]
fn colliding_symbols_up_to_fifty_watts_change_no_decision() {
    let free = simulate(&Scenario::case_study());
    for power in [10.0, 25.0, 50.0] {
        let s = simulate(&case_study(power, "collide", ""));
        assert_eq!(sets(&s), sets(&free), "{power} W");
        assert!(
            s.periods.iter().all(|p| p.agreed == Some(true)),
            "{power} W"
        );
    }
}

/// At the power of a DER's symbol, random symbols all the time spoil every claim: every DER
/// is in doubt in every period and keeps its mode, so the commissioning set stays whatever
/// the capacities, and the sharing suffers from the noise too (J^sc above 1 A every period).
#[test]
fn noise_at_a_symbols_power_fails_every_channel() {
    let s = simulate(&case_study(500.0, "noise", ""));
    for p in &s.periods {
        in_doubt_with_the_commissioned_set(p);
        assert!(
            p.j_sc.unwrap() > 1.0,
            "period {}: {:?}",
            p.index + 1,
            p.j_sc
        );
        let views = p.views.as_ref().unwrap();
        assert!(
            views.0.iter().all(|(_, v)| !v.complete),
            "period {}",
            p.index + 1
        );
    }
}

/// A forged claim (9 kW) sent in its DER's slot of the main round, whose schedule is public.
/// Over DER 1's own claim the two frames add up and neither is decoded: DER 1 finds its claim
/// lost, claims again in a recovery round, and every channel agrees on the attack-free sets
/// with DER 1's own capacity (3.0–4.0 kW) in every view. In the slot of DER 9, off the bus,
/// the forgery is alone and decoded everywhere, but DER 9's announcement slot stays silent,
/// so every DER drops it from the roster alike: the channels agree as without the device.
/// (The paper's CSMA round took the forgery as DER 1's second claim, and the conflict rule
/// turned it into a denial of service.)
#[test]
fn an_imitated_claim_is_undone_by_the_slot_schedule() {
    let free = simulate(&Scenario::case_study());
    let s = simulate(&case_study(500.0, "imitate", "der = 1\ncapacity = 9000.0"));
    assert_eq!(sets(&s), sets(&free));
    for p in &s.periods {
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
        for (id, v) in &p.views.as_ref().unwrap().0 {
            let claimed = v.roster.0.iter().find(|(d, _)| d == "1").map(|(_, w)| *w);
            let claimed = claimed.unwrap_or_else(|| panic!("DER {id} has no claim of DER 1"));
            assert!((3000.0..4100.0).contains(&claimed), "DER {id}: {claimed} W");
            assert!(v.complete, "DER {id}: {:?}", v.doubt);
        }
    }
    let offline = CASE_STUDY.replace(
        "# online = false              # would keep it off until a `join` event",
        "online = false",
    );
    assert_ne!(offline, CASE_STUDY);
    let with = |event: &str| {
        let text = format!("{offline}\n{event}");
        simulate(&Scenario::from_toml_str(&text, "case_study.toml").unwrap())
    };
    let free = with("");
    let forged = with(
        "[[event]]\nat = 0.0\nkind = \"interference\"\nbus = \"bus\"\npower = 500.0\n\
         pattern = \"imitate\"\nder = 9\ncapacity = 9000.0\n",
    );
    assert_eq!(sets(&forged), sets(&free));
    for p in &forged.periods {
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
        for (id, v) in &p.views.as_ref().unwrap().0 {
            assert!(
                v.roster.0.iter().all(|(d, _)| d != "9"),
                "DER {id}: {:?}",
                v.roster
            );
        }
    }
}

/// The case study with 25 s tertiary periods (a 16-symbol claim tag needs T^tc ≥ 22.245 s,
/// `sdmg ptch --tag-bits 16`), three of them, `[security]` lines `security` and `events`.
fn long_periods(security: &str, events: &str) -> Scenario {
    let text = CASE_STUDY
        .replace("tertiary_period = 20.0", "tertiary_period = 25.0")
        .replace("duration = 60.0", "duration = 75.0");
    assert_ne!(text, CASE_STUDY);
    let text = format!("{text}\n[security]\n{security}\n{events}\n");
    Scenario::from_toml_str(&text, "case_study.toml").unwrap()
}

const IMITATE: &str = "[[event]]\nat = 0.0\nkind = \"interference\"\nbus = \"bus\"\n\
                       power = 500.0\npattern = \"imitate\"\nder = 1\ncapacity = 9000.0\n";

/// With `[security] frame_tag = 16` every claim carries a truncated HMAC under its DER's key
/// and the period: the imitated claim (its tag left as zeros) is refused at every DER, the
/// real one is accepted, and every channel agrees on the sets and J^cq of the attack-free run
/// with the tag, with DER 1's own capacity in every view. Without the tag the same device,
/// sending its frame from the main round's first slot, DER 1's, garbles DER 1's claim there
/// for everyone, DER 1 claims again in a recovery round, and every channel agrees on the
/// attack-free sets too (`an_imitated_claim_is_undone_by_the_slot_schedule`).
#[test]
fn a_claim_tag_refuses_the_imitated_claim() {
    let free = simulate(&long_periods("frame_tag = 16", ""));
    let attacked = simulate(&long_periods("frame_tag = 16", IMITATE));
    let untagged = simulate(&long_periods("frame_tag = 0", IMITATE));
    assert_eq!(
        sets(&free),
        [vec![1, 4, 5, 7], vec![1, 4, 7], vec![1, 4, 5, 7]]
    );
    assert_eq!(sets(&attacked), sets(&free));
    for (a, f) in attacked.periods.iter().zip(&free.periods) {
        assert_eq!(a.agreed, Some(true), "period {}", a.index + 1);
        assert_eq!(a.decision, f.decision, "period {}", a.index + 1);
        assert_eq!(a.j_cq, f.j_cq);
        for (id, v) in &a.views.as_ref().unwrap().0 {
            assert!(v.complete, "DER {id}: {:?}", v.doubt);
            let claimed = v.roster.0.iter().find(|(d, _)| d == "1").unwrap().1;
            assert!(claimed < 4100.0, "DER {id}: DER 1 at {claimed} W");
        }
    }
    assert_eq!(sets(&untagged), sets(&free));
    for p in &untagged.periods {
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
        for (id, v) in &p.views.as_ref().unwrap().0 {
            let claimed = v.roster.0.iter().find(|(d, _)| d == "1").unwrap().1;
            assert!(claimed < 4100.0, "DER {id}: DER 1 at {claimed} W");
        }
    }
}

/// Without an attack the tag changes no decision, only the channel's length: 7.51 s instead
/// of 6.07 s without a collision (2 + 14 claims of 16 more symbols, and their T^dt').
#[test]
fn a_claim_tag_changes_no_decision_without_an_attack() {
    let plain = simulate(&long_periods("frame_tag = 0", ""));
    let tagged = simulate(&long_periods("frame_tag = 16", ""));
    assert_eq!(sets(&tagged), sets(&plain));
    for (t, p) in tagged.periods.iter().zip(&plain.periods) {
        assert_eq!(t.agreed, Some(true));
        assert_eq!(t.decision, p.decision);
        let (dt, dp) = (t.ptch.unwrap().duration, p.ptch.unwrap().duration);
        assert!(dt > dp + 1.4, "period {}: {dt} s vs {dp} s", t.index + 1);
    }
}

/// `frame_tag` is refused beyond 64 symbols, and a run refuses a tagged channel that does not
/// fit the tertiary period (the case study's 20 s); the file's check names the line and the
/// key.
#[test]
fn a_claim_tag_that_does_not_fit_is_refused() {
    let bad = format!("{CASE_STUDY}\n[security]\nframe_tag = 65\n");
    let e = Scenario::from_toml_str(&bad, "c.toml").unwrap_err();
    assert_eq!(e.key(), Some("security.frame_tag"), "{e}");
    assert!(
        e.line().is_some() && e.to_string().contains("0..=64"),
        "{e}"
    );
    let long = format!("{CASE_STUDY}\n[security]\nframe_tag = 16\n");
    let validated = Validated::from_toml_str(&long, "c.toml").expect("a misfit is valid");
    match sdmg_sim::Simulation::new(&validated.scenario, &Options::default()) {
        Err(RunError::Setup(m)) => assert!(m.contains("security.frame_tag = 16"), "{m}"),
        other => panic!("the run started: {:?}", other.err()),
    }
    let e = validated.check_channel().unwrap_err();
    assert_eq!(e.key(), Some("control.tertiary_period"), "{e}");
    assert!(e.line().is_some(), "{e}");
    assert!(
        e.to_string().contains("security.frame_tag = 16") && e.to_string().contains("10.802"),
        "{e}"
    );
    let fits = format!("{CASE_STUDY}\n[security]\nframe_tag = 1\n");
    assert_eq!(
        Scenario::from_toml_str(&fits, "c.toml")
            .unwrap()
            .security
            .frame_tag,
        1
    );
}

/// A device on the bus needs the bus simulated here: the cyber layer, which leaves the grid
/// to a plant outside, refuses it rather than ignoring it.
#[test]
fn the_cyber_layer_refuses_a_device_on_the_bus() {
    let Err(e) = sdmg_sim::CyberLayer::new(case_study(50.0, "noise", "")) else {
        panic!("a device on the bus was accepted by the cyber layer");
    };
    assert!(e.to_string().contains("kind = \"interference\""), "{e}");
    assert!(sdmg_sim::CyberLayer::new(Scenario::case_study()).is_ok());
}
