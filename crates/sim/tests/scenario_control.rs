//! Tests of the scenario format's checks across sections: the static set and the voltage
//! sources, the nesting of the control periods, and the power-talk channel and symbol against
//! the tertiary period and the bus.

#[path = "common/scenario.rs"]
mod scenario_common;
use scenario_common::{DER1, fails, misfits, ok, parse};
use sdmg_sim::scenario::{CASE_STUDY, Validated};

#[test]
fn static_policy_problems() {
    fails(
        &format!("{DER1}[selection]\npolicy = \"static\"\n"),
        6,
        10,
        Some("selection.static"),
        &["missing", "policy = \"static\" needs the list"],
    );
    fails(
        &format!("{DER1}[selection]\npolicy = \"static\"\nstatic = [1, 3]\n"),
        7,
        14,
        Some("selection.static"),
        &["unknown der id 3 (ders: 1)"],
    );
    fails(
        &format!("{DER1}[selection]\nstatic = [1, 1]\n"),
        6,
        14,
        Some("selection.static"),
        &["der id 1 is listed twice"],
    );
    fails(
        &format!("{DER1}[selection]\nstatic = []\n"),
        6,
        10,
        Some("selection.static"),
        &["at least one"],
    );
    let two = format!("{DER1}[[der]]\nid = 2\nposition = [1, 0]\ncapacity = 1\n");
    fails(
        &format!("{two}mode = \"csc\"\n[selection]\npolicy = \"static\"\nstatic = [1, 2]\n"),
        12,
        14,
        Some("selection.static"),
        &["der 2 has mode = \"csc\" (line 5)"],
    );
    fails(
        &format!("{two}mode = \"vsc\"\n[selection]\npolicy = \"static\"\nstatic = [1]\n"),
        12,
        10,
        Some("selection.static"),
        &["der 2 has mode = \"vsc\"", "not in the static"],
    );
    fails(
        &format!("{two}online = false\n[selection]\npolicy = \"static\"\nstatic = [2]\n"),
        12,
        10,
        Some("selection.static"),
        &["no DER of the static set is online"],
    );
}

#[test]
fn a_static_set_against_a_fixed_mode_is_refused_under_every_policy() {
    // Under "dynamic" (explicit or by default) `static` is the commissioning set: a run must
    // not start with a fixed CSC as a voltage source, or a fixed VSC as a current source.
    let two = format!("{DER1}[[der]]\nid = 2\nposition = [1, 0]\ncapacity = 1\n");
    for (policy, line) in [
        ("policy = \"static\"\n", 12),
        ("policy = \"dynamic\"\n", 12),
        ("", 11),
    ] {
        fails(
            &format!("{two}mode = \"csc\"\n[selection]\n{policy}static = [1, 2]\n"),
            line,
            14,
            Some("selection.static"),
            &[
                "der 2 has mode = \"csc\" (line 5)",
                "cannot be in the static",
            ],
        );
        fails(
            &format!("{two}mode = \"vsc\"\n[selection]\n{policy}static = [1]\n"),
            line,
            10,
            Some("selection.static"),
            &["der 2 has mode = \"vsc\" (line 5)", "not in the static"],
        );
        // Consistent with the fixed modes, the same sets are fine.
        ok(&format!(
            "{two}mode = \"csc\"\n[selection]\n{policy}static = [1]\n"
        ));
        ok(&format!(
            "{two}mode = \"vsc\"\n[selection]\n{policy}static = [1, 2]\n"
        ));
    }
}

#[test]
fn no_voltage_source() {
    fails(
        &format!("{DER1}mode = \"csc\"\n"),
        1,
        1,
        Some("der"),
        &["no DER can hold the bus voltage"],
    );
}

#[test]
fn control_periods_must_nest() {
    let e = parse(&format!("{DER1}[control]\nsecondary_period = 0.01005\n")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "scenario.toml:6:20: control.secondary_period: must be a whole multiple of \
         control.primary_period = 0.0001 s (T^sc = n·T^pc, n >= 1), got 0.01005 s = 100.5 × T^pc"
    );
    fails(
        &format!("{DER1}[control]\ntertiary_period = 20.005\n"),
        6,
        19,
        Some("control.tertiary_period"),
        &[
            "whole multiple of control.secondary_period = 0.01 s",
            "2000.5 × T^sc",
        ],
    );
    // only the shorter period is set: point at it and name the other
    fails(
        &format!("{DER1}[control]\nprimary_period = 3e-3\n"),
        6,
        18,
        Some("control.primary_period"),
        &["control.secondary_period = 0.01 s must be a whole multiple of this period"],
    );
    fails(
        &format!("{DER1}[control]\nsecondary_period = 5e-5\n"),
        6,
        20,
        Some("control.secondary_period"),
        &["0.5 × T^pc"],
    );
    // rounding noise within 1e-9 relative is accepted
    let s = ok(&format!(
        "{DER1}[control]\nprimary_period = 0.0001\nsecondary_period = 0.0030000000000001\n\
         tertiary_period = 0.3\n[powertalk]\ndiscovery = 0.1\nprotocol = \"paper\"\n"
    ));
    assert_eq!(s.control.primary_per_secondary(), 30);
    assert_eq!(s.control.secondary_per_tertiary(), 100);
    fails(
        &format!("{DER1}[control]\nprimary_period = 1e-300\nsecondary_period = 1\n"),
        7,
        20,
        Some("control.secondary_period"),
        &["at most"],
    );
}

/// The resilient channel (for one DER a few s, 9.69 s for the case study) must end inside
/// T^tc − T^d (a check of its own, for a DVSSS run); the error names the tertiary period and
/// says what the channel is made of.
#[test]
fn the_resilient_channel_must_fit_a_tertiary_period() {
    misfits(
        &format!("{DER1}[control]\ntertiary_period = 12\n[powertalk]\ndiscovery = 10\n"),
        6,
        19,
        Some("control.tertiary_period"),
        &[
            "the resilient power-talk channel of 1 DERs lasts",
            "more than control.tertiary_period − powertalk.discovery = 2.000 s",
        ],
    );
    let mut text = CASE_STUDY.replace("discovery = 10.0 ", "discovery = 12.0 ");
    assert_ne!(text, CASE_STUDY);
    misfits(
        &text,
        108,
        19,
        Some("control.tertiary_period"),
        &[
            "of 9 DERs lasts 8.242 s",
            "announcements in 9 slots, a repair of 0.815 s, a cut-off report of 0.471 s",
            "than control.tertiary_period − powertalk.discovery = 8.000 s",
        ],
    );
    // The paper protocol is dimensioned each period and is not checked here.
    text = text.replace("noise = 0.01 ", "noise = 0.01\nprotocol = \"paper\" ");
    ok(&text);
    let paper = Validated::from_toml_str(&text, "paper.toml").expect("valid");
    assert_eq!(paper.check_channel(), Ok(()));
    ok(CASE_STUDY);
}

#[test]
fn discovery_must_fit_a_tertiary_period() {
    fails(
        &format!("{DER1}[powertalk]\ndiscovery = 25\n"),
        6,
        13,
        Some("powertalk.discovery"),
        &["T^d = 25 s must be shorter than the tertiary period"],
    );
    fails(
        &format!("{DER1}[control]\ntertiary_period = 5\n"),
        6,
        19,
        Some("control.tertiary_period"),
        &["T^d = 10 s"],
    );
}

/// A power-talk symbol the bus can carry: a^pt at most 5 % of v_ref, τ shorter than T^pt.
/// (An amplitude of 1e308 V would run into infinite currents; a guard of 1e300 s into
/// channels of 1e302 s.)
#[test]
fn symbols_the_bus_cannot_carry() {
    let line = DER1.lines().count() + 2;
    fails(
        &format!("{DER1}[powertalk]\namplitude = 1e308\n"),
        line,
        13,
        Some("powertalk.amplitude"),
        &["a^pt = 1e308 V is more than 5 % of v_ref (19.0 V)"],
    );
    fails(
        &format!("{DER1}[powertalk]\nguard = 0.01\n"),
        line,
        9,
        Some("powertalk.guard"),
        &["τ = 0.01 s is not shorter than the symbol period powertalk.symbol = 0.01 s"],
    );
    fails(
        &format!("{DER1}[powertalk]\nslot = 1e-9\n"),
        line,
        8,
        Some("powertalk.slot"),
        &["σ_s = 1e-9 s is shorter than one sample, control.primary_period = 0.0001 s"],
    );
    // The default a^pt = 0.5 V on a 5 V bus: the key is named though absent.
    let e = parse(&format!("[grid]\nv_ref = 5.0\n{DER1}")).unwrap_err();
    assert_eq!(e.key(), Some("powertalk.amplitude"), "{e}");
    assert!(
        parse(&format!(
            "{DER1}[powertalk]\namplitude = 19.0\nguard = 0.0099\n"
        ))
        .is_ok()
    );
    // Without power talk (the static policy) the symbol is not used and not checked.
    let fixed = "[selection]\npolicy = \"static\"\nstatic = [1]\n";
    assert!(parse(&format!("{DER1}{fixed}[powertalk]\nslot = 1e-9\n")).is_ok());
}

/// A symbol check that fails on a default value names the power-talk key and points at the
/// `[powertalk]` table, or without one at the value it is compared with, so that these
/// errors have a line too.
#[test]
fn symbol_checks_on_defaults_name_a_line() {
    // a^pt = 0.5 V (default) on a 5 V bus: at grid.v_ref.
    fails(
        &format!("[grid]\nv_ref = 5.0\n{DER1}"),
        2,
        9,
        Some("powertalk.amplitude"),
        &["a^pt = 0.5 V is more than 5 % of v_ref (0.25 V)"],
    );
    // ... and at the [powertalk] table when there is one.
    let pt_line = 2 + DER1.lines().count() + 1;
    fails(
        &format!("[grid]\nv_ref = 5.0\n{DER1}[powertalk]\nnoise = 0.0\n"),
        pt_line,
        1,
        Some("powertalk.amplitude"),
        &["more than 5 % of v_ref"],
    );
    // σ_s = 3 ms (default) shorter than T^pc = 10 ms: at control.primary_period.
    fails(
        &format!(
            "{DER1}[control]\nprimary_period = 0.01\nsecondary_period = 0.01\n\
             tertiary_period = 20.0\n"
        ),
        DER1.lines().count() + 2,
        18,
        Some("powertalk.slot"),
        &["σ_s = 0.003 s is shorter than one sample"],
    );
}

/// Under the dynamic policy more than 255 DERs are refused before any `[[der]]` is read, not
/// after seconds of validating 10 000 of them until the channel's length refuses them. The
/// first DER here is invalid, and the limit is reported, not that.
#[test]
fn too_many_ders_are_refused_before_they_are_read() {
    let der = |id: u32| format!("[[der]]\nid = {id}\nposition = [{id}, 0]\ncapacity = -1\n");
    let text: String = (1..=10_000).map(der).collect();
    fails(
        &text,
        4 * 255 + 1,
        1,
        Some("der"),
        &["10000 [[der]] entries, more than the limit of 255 DERs under policy = \"dynamic\""],
    );
    // The limit is 255 DERs, ids 1 ..= 255 (the first DER's capacity is then reported).
    let at_limit: String = (1..=255).map(der).collect();
    let e = parse(&at_limit).unwrap_err();
    assert_eq!((e.key(), e.line()), (Some("der.capacity"), Some(4)), "{e}");
    // The static policy runs no power talk and has no such limit.
    let many: String = (1..=300)
        .map(|id| format!("[[der]]\nid = {id}\nposition = [{id}, 0]\ncapacity = 1000\n"))
        .collect();
    let fixed = "[selection]\npolicy = \"static\"\nstatic = [1]\n";
    assert_eq!(ok(&format!("{many}{fixed}")).ders.len(), 300);
}

/// A channel too long for the default periods names control.tertiary_period and a line
/// (fourteen-ders.toml without its tertiary_period and discovery, a case of
/// fuzz_scenario_mutated): it points at [control], else [powertalk], else the last [[der]].
#[test]
fn a_channel_too_long_for_default_periods_names_a_line() {
    let ders: String = (1..=14)
        .map(|id| format!("[[der]]\nid = {id}\nposition = [{id}, 0]\ncapacity = 1000\n"))
        .collect();
    let needle = "more than control.tertiary_period − powertalk.discovery = 10.000 s";
    misfits(&ders, 53, 1, Some("control.tertiary_period"), &[needle]);
    misfits(
        &format!("{ders}[powertalk]\nnoise = 0.01\n"),
        57,
        1,
        Some("control.tertiary_period"),
        &[needle],
    );
    misfits(
        &format!("{ders}[powertalk]\nnoise = 0.01\n[control]\nsecondary = true\n"),
        59,
        1,
        Some("control.tertiary_period"),
        &[needle],
    );
}
