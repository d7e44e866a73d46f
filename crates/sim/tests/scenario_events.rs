//! Tests of the scenario format's `[[event]]` tables: references to loads and DERs, their keys
//! and values, joins and trips, each checking the file name, line, column and key of the
//! message.

#[path = "common/scenario.rs"]
mod scenario_common;
use scenario_common::{DER1, EV, fails, ok};
use sdmg_sim::attack::Spec;
use sdmg_sim::scenario::EventKind;

#[test]
fn event_unknown_load() {
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"load\"\nload = \"pc\"\npower = 3\n"),
        11,
        8,
        Some("event.load"),
        &["unknown load \"pc\" (loads: \"pcc\")"],
    );
    fails(
        &format!("{DER1}[[event]]\nat = 1\nkind = \"load\"\nload = \"load1\"\npower = 3\n"),
        8,
        8,
        Some("event.load"),
        &["unknown load \"load1\"", "no [[load]]"],
    );
}

#[test]
fn event_unknown_der() {
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"trip\"\nder = 3\n"),
        11,
        7,
        Some("event.der"),
        &["unknown der id 3 (ders: 1)"],
    );
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"join\"\nder = -3\n"),
        11,
        7,
        Some("event.der"),
        &["positive integer", "got -3"],
    );
}

#[test]
fn event_missing_or_foreign_keys() {
    fails(
        &format!("{DER1}{EV}kind = \"trip\"\nder = 1\n"),
        8,
        1,
        Some("event.at"),
        &["missing"],
    );
    fails(
        &format!("{DER1}{EV}at = 2\n"),
        8,
        1,
        Some("event.kind"),
        &["missing", "\"jam\""],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"load\"\nload = \"pcc\"\n"),
        8,
        1,
        Some("event.power"),
        &["missing"],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"jam\"\ncenter = [0, 0]\n"),
        8,
        1,
        Some("event.radius"),
        &["missing"],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"jam\"\nradius = 5\n"),
        8,
        1,
        Some("event.center"),
        &["missing"],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"trip\"\n"),
        8,
        1,
        Some("event.der"),
        &["missing"],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"trip\"\nder = 1\npower = 5\n"),
        12,
        9,
        Some("event.power"),
        &[
            "`power` does not belong to a kind = \"trip\" event",
            "at, kind, der",
        ],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"load\"\nload = \"pcc\"\npower = 5\nradius = 3\n"),
        13,
        10,
        Some("event.radius"),
        &["does not belong to a kind = \"load\" event"],
    );
}

/// A delay event: `delay` required and > 0, its keys named when a foreign one is given.
#[test]
fn delay_event_keys() {
    let s = ok(&format!(
        "{DER1}{EV}at = 2\nkind = \"delay\"\ndelay = 0.25\nuntil = 9\nrange = 40\n"
    ));
    let EventKind::Attack(Spec::Delay(d)) = &s.events[0].kind else {
        panic!("{:?}", s.events[0].kind);
    };
    assert_eq!(
        *d,
        sdmg_sim::attack::delay::Delay {
            delay: 0.25,
            until: Some(9.0),
            position: None,
            range: Some(40.0),
        }
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"delay\"\nuntil = 9\n"),
        8,
        1,
        Some("event.delay"),
        &["missing; a delay event needs `delay` in s, how late it delivers what it captures"],
    );
    for (bad, got) in [("0", "got 0"), ("-0.5", "got -0.5")] {
        fails(
            &format!("{DER1}{EV}at = 2\nkind = \"delay\"\ndelay = {bad}\n"),
            11,
            9,
            Some("event.delay"),
            &["must be > 0 s", got],
        );
    }
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"delay\"\ndelay = \"long\"\n"),
        11,
        9,
        Some("event.delay"),
        &["invalid type: string `\"long\"`, expected a number"],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"delay\"\ndelay = 1\nuntil = 1.5\n"),
        12,
        9,
        Some("event.until"),
        &["must be later than at = 2 s, got 1.5"],
    );
    fails(
        &format!("{DER1}{EV}at = 2\nkind = \"delay\"\ndelay = 1\nrecord_until = 3\n"),
        12,
        16,
        Some("event.record_until"),
        &[
            "`record_until` does not belong to a kind = \"delay\" event \
             (it takes at, kind, delay, until, position, range)",
        ],
    );
}

#[test]
fn event_bad_values() {
    fails(
        &format!("{DER1}{EV}at = -1\nkind = \"trip\"\nder = 1\n"),
        9,
        6,
        Some("event.at"),
        &["must be >= 0 s, got -1"],
    );
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"load\"\nload = \"pcc\"\npower = -100\n"),
        12,
        9,
        Some("event.power"),
        &["must be > 0 W"],
    );
    fails(
        &format!("{DER1}{EV}at = 5\nkind = \"jam\"\ncenter = [0, 0]\nradius = 0\n"),
        12,
        10,
        Some("event.radius"),
        &["> 0 m"],
    );
    fails(
        &format!("{DER1}{EV}at = 5\nkind = \"jam\"\ncenter = [0]\nradius = 1\n"),
        11,
        10,
        Some("event.center"),
        &["[x, y]"],
    );
    fails(
        &format!("{DER1}{EV}at = 5\nkind = \"jam\"\ncenter = [0, 0]\nradius = 1\nuntil = 5\n"),
        13,
        9,
        Some("event.until"),
        &["must be later than at = 5 s, got 5"],
    );
}

#[test]
fn join_of_an_online_der() {
    fails(
        &format!("{DER1}{EV}at = 1\nkind = \"join\"\nder = 1\n"),
        11,
        7,
        Some("event.der"),
        &[
            "der 1 cannot join at t = 1 s: it is already online",
            "set online = false in its [[der]] (line 1)",
        ],
    );
    // joined once, joining again
    let text = format!(
        "{DER1}[[der]]\nid = 2\nposition = [1, 0]\ncapacity = 1\nonline = false\n\
         [[event]]\nat = 1\nkind = \"join\"\nder = 2\n\
         [[event]]\nat = 0.5\nkind = \"join\"\nder = 2\n"
    );
    // in time order the event at line 14 (t = 0.5) comes first, so the one at line 10 is the
    // second join
    fails(
        &text,
        13,
        7,
        Some("event.der"),
        &[
            "der 2 cannot join at t = 1 s",
            "it joined at t = 0.5 s, line 17",
        ],
    );
}

#[test]
fn trip_of_an_offline_der() {
    let text = format!(
        "{DER1}[[der]]\nid = 2\nposition = [1, 0]\ncapacity = 1\nonline = false\n\
         [[event]]\nat = 1\nkind = \"trip\"\nder = 2\n"
    );
    fails(
        &text,
        13,
        7,
        Some("event.der"),
        &[
            "der 2 cannot trip at t = 1 s: it is offline",
            "online = false (line 5)",
        ],
    );
    let text = format!(
        "{DER1}{EV}at = 1\nkind = \"trip\"\nder = 1\n[[event]]\nat = 2\nkind = \"trip\"\nder = 1\n"
    );
    fails(
        &text,
        15,
        7,
        Some("event.der"),
        &["cannot trip at t = 2 s", "it tripped at t = 1 s, line 11"],
    );
}
