//! Tests of the scenario format's attack events and `[security]` section: the specs they parse
//! into and the keys they refuse.

#[path = "common/scenario.rs"]
mod scenario_common;
use scenario_common::{DER1, EV, fails, parse};
use sdmg_sim::attack::Spec;
use sdmg_sim::scenario::{EventKind, Security};

#[test]
fn attack_events_parse_into_their_specs() {
    let s = parse(&format!(
        "{DER1}[[event]]\nat = 1\nkind = \"jam\"\ncenter = [0, 0]\nradius = 5\npath = [[10, 0], [10, 10]]\nspeed = 2\n\
         [[event]]\nat = 2\nkind = \"jam\"\ncenter = [0, 0]\nradius = 5\nperiod = 4\nduty = 0.5\n\
         [[event]]\nat = 3\nkind = \"forge\"\nder = 1\nv_bias = -3\nramp = 10\n\
         [[event]]\nat = 4\nkind = \"replay\"\nrecord_until = 6\nreplay_at = 8\nuntil = 9\n"
    ))
    .unwrap();
    let specs: Vec<&Spec> = s
        .events
        .iter()
        .map(|e| match &e.kind {
            EventKind::Attack(a) => a,
            other => panic!("{other:?}"),
        })
        .collect();
    let Spec::Jam(mobile) = specs[0] else {
        panic!()
    };
    assert_eq!(
        (mobile.path.clone(), mobile.speed),
        (vec![[10.0, 0.0], [10.0, 10.0]], 2.0)
    );
    let Spec::Jam(duty) = specs[1] else { panic!() };
    assert_eq!(
        duty.schedule,
        sdmg_sim::attack::jammer::Schedule::Duty {
            period: 4.0,
            duty: 0.5
        }
    );
    let Spec::Forge(f) = specs[2] else { panic!() };
    assert_eq!(
        (f.der, f.bias.v, f.bias.i, f.bias.ramp),
        (0, -3.0, 0.0, 10.0)
    );
    let Spec::Replay(r) = specs[3] else { panic!() };
    assert_eq!(
        (r.record_until, r.replay_at, r.until),
        (6.0, 8.0, Some(9.0))
    );
}

#[test]
fn attack_events_refuse_bad_keys() {
    let jam = "at = 1\nkind = \"jam\"\ncenter = [0, 0]\nradius = 5\n"; // lines 8-11
    fails(
        &format!("{DER1}{EV}{jam}period = 4\n"),
        8,
        1,
        Some("event.duty"),
        &["missing", "duty-cycled"],
    );
    fails(
        &format!("{DER1}{EV}{jam}during = \"always\"\n"),
        13,
        10,
        Some("event.during"),
        &["unknown value \"always\"", "`discovery`"],
    );
    fails(
        &format!("{DER1}{EV}{jam}speed = 3\n"),
        13,
        9,
        Some("event.speed"),
        &["needs a `path`"],
    );
    fails(
        &format!("{DER1}{EV}{jam}duty = 1.5\nperiod = 2\n"),
        13,
        8,
        Some("event.duty"),
        &["(0, 1]", "1.5"],
    );
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"forge\"\nv_bias = 2\n"),
        8,
        1,
        Some("event.der"),
        &["missing", "impersonates"],
    );
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"forge\"\nder = 1\n"),
        8,
        1,
        Some("event.v_bias"),
        &["missing", "non-zero"],
    );
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"forge\"\nder = 1\nv_bias = \"x\"\n"),
        12,
        10,
        Some("event.v_bias"),
        &["invalid type: string", "expected a number"],
    );
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"replay\"\nrecord_until = 5\nreplay_at = 4\n"),
        12,
        13,
        Some("event.replay_at"),
        &["must be >= record_until = 5 s, got 4"],
    );
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"replay\"\nrecord_until = 5\nreplay_at = 6\nder = 1\n"),
        13,
        7,
        Some("event.der"),
        &[
            "does not belong to a kind = \"replay\" event",
            "record_until, replay_at",
        ],
    );
}

#[test]
fn security_section() {
    let s = parse(DER1).unwrap();
    assert_eq!(s.security, Security::default());
    assert!(s.security.authentication);
    let s = parse(&format!(
        "{DER1}[security]\nauthentication = false\nsecret = \"x\"\n"
    ))
    .unwrap();
    assert_eq!(
        s.security,
        Security {
            authentication: false,
            secret: "x".into(),
            ..Security::default()
        }
    );
    fails(
        &format!("{DER1}[security]\nsecret = \"\"\n"),
        6,
        10,
        Some("security.secret"),
        &["must not be empty"],
    );
    let s = parse(&format!(
        "{DER1}[security]\ntrim = 1\nplausibility = 0.05\n"
    ))
    .unwrap();
    assert_eq!((s.security.trim, s.security.plausibility), (1, 0.05));
    fails(
        &format!("{DER1}[security]\ntrim = 9\n"),
        6,
        8,
        Some("security.trim"),
        &["0..=8", "got 9"],
    );
    fails(
        &format!("{DER1}[security]\nplausibility = 1.5\n"),
        6,
        16,
        Some("security.plausibility"),
        &["[0, 1)"],
    );
    fails(
        &format!("{DER1}[security]\nauth = true\n"),
        6,
        1,
        Some("security.auth"),
        &["unknown key `auth`", "`authentication`"],
    );
}

/// The insider's power-talk keys: a claimed capacity (a factor or watts, not both) and
/// claimed or denied links to other DERs; at least one lie, gossip or power talk.
#[test]
fn insider_power_talk_keys() {
    let ders = format!("{DER1}[[der]]\nid = 2\nposition = [1, 0]\ncapacity = 2000\n");
    // Lines 9-12: [[event]], at, kind, der; the keys under test from line 13.
    let head = format!("{ders}[[event]]\nat = 1\nkind = \"insider\"\nder = 1\n");
    let s = parse(&format!("{head}capacity_factor = 3\nclaim_links = [2]\n")).unwrap();
    let EventKind::Attack(Spec::Insider(i)) = &s.events[0].kind else {
        panic!("{:?}", s.events[0]);
    };
    assert_eq!(i.bias, None);
    assert_eq!(
        i.capacity,
        Some(sdmg_sim::attack::insider::Claimed::Factor(3.0))
    );
    assert_eq!((&i.claim_links[..], &i.deny_links[..]), (&[1][..], &[][..]));
    let s = parse(&format!(
        "{head}capacity = 0\ndeny_links = [2]\nv_bias = 5\n"
    ))
    .unwrap();
    let EventKind::Attack(Spec::Insider(i)) = &s.events[0].kind else {
        panic!()
    };
    assert_eq!(
        i.capacity,
        Some(sdmg_sim::attack::insider::Claimed::Watts(0.0))
    );
    assert_eq!(i.deny_links, [1]);
    assert_eq!(i.bias.map(|b| b.v), Some(5.0));

    fails(
        &format!("{head}capacity_factor = 3\ncapacity = 5000\n"),
        14,
        12,
        Some("event.capacity"),
        &["either `capacity_factor`", "not both"],
    );
    fails(
        &format!("{head}capacity_factor = -1\n"),
        13,
        19,
        Some("event.capacity_factor"),
        &[">= 0"],
    );
    fails(
        &format!("{head}claim_links = [1]\n"),
        13,
        15,
        Some("event.claim_links"),
        &["the insider, DER 1, itself"],
    );
    fails(
        &format!("{head}claim_links = [2]\ndeny_links = [2]\n"),
        14,
        14,
        Some("event.deny_links"),
        &["DER 2 is in both"],
    );
    fails(
        &format!("{head}claim_links = [7]\n"),
        13,
        15,
        Some("event.claim_links"),
        &["unknown der id 7"],
    );
    fails(
        &format!("{head}claim_links = [2, 2]\n"),
        13,
        15,
        Some("event.claim_links"),
        &["lists DER 2 twice"],
    );
    fails(
        &format!("{head}claim_links = []\n"),
        13,
        15,
        Some("event.claim_links"),
        &["at least one DER id"],
    );
    fails(
        &format!("{head}deny_links = 2\n"),
        13,
        14,
        Some("event.deny_links"),
        &["invalid type: integer", "a list of DER ids"],
    );
    fails(
        &head,
        9,
        1,
        Some("event.v_bias"),
        &["needs a lie", "claim_links"],
    );
    fails(
        &format!("{head}ramp = 3\n"),
        13,
        8,
        Some("event.ramp"),
        &["non-zero `v_bias`"],
    );
}
