//! Tests of the scenario format: the case study, the defaults of Table II, and valid scenarios
//! with their references resolved.

#[path = "common/scenario.rs"]
mod scenario_common;
use scenario_common::{DER1, fails, ok};
use sdmg_sim::attack::Spec;
use sdmg_sim::scenario::{
    Bus, Control, Demand, Der, EventKind, Generation, Line, Mode, Policy, PowerTalk, Scenario,
    SecondaryForm, Wireless,
};
use sdmg_sim::wireless::{components, in_disk};

#[test]
fn case_study_parses() {
    let s = Scenario::case_study();
    assert_eq!(s.name, "case-study");
    assert_eq!(s.seed, 1);
    assert_eq!(s.grid.buses.len(), 1);
    assert_eq!(s.grid.buses[0].capacitance, 2.2e-3);
    assert!(s.grid.lines.is_empty());
    let ids: Vec<u32> = s.ders.iter().map(|d| d.id).collect();
    assert_eq!(ids, (1..=9).collect::<Vec<u32>>());
    let caps: Vec<f64> = s.ders.iter().map(|d| d.capacity).collect();
    assert_eq!(
        caps,
        [
            3000.0, 3200.0, 2000.0, 2900.0, 3100.0, 2200.0, 1500.0, 1800.0, 2500.0
        ]
    );
    assert_eq!(s.ders[6].position, [-150.0, 75.0]);
    assert!(
        s.ders
            .iter()
            .all(|d| d.mode == Mode::Auto && d.online && d.bus == 0)
    );
    assert_eq!(s.loads.len(), 1);
    assert_eq!(s.loads[0].id, "pcc");
    assert_eq!(s.loads[0].power, 14_440.0);
    assert_eq!(s.loads[0].resistance(380.0), 10.0);
    assert_eq!(
        s.generation,
        Some(Generation {
            min: 1000.0,
            max: 4000.0
        })
    );
    assert_eq!(s.selection.policy, Policy::Dynamic);
    assert_eq!(s.selection.static_set.as_deref(), Some(&[1, 2, 4, 5][..]));
    assert_eq!(s.selection.fixed_set(), None);
    assert_eq!(s.run.duration, 60.0);
    // every value the file spells out is the default
    assert_eq!(s.control, Control::default());
    assert_eq!(s.powertalk, PowerTalk::default());
    assert_eq!(s.wireless, Wireless::default());
    assert_eq!(s.demand, Demand::default());
    // events: three load steps mid-period and a jammer from 5 s
    let by_time: Vec<f64> = s.events_by_time().iter().map(|e| e.at).collect();
    assert_eq!(by_time, [5.0, 10.0, 30.0, 50.0]);
    assert_eq!(
        s.load_steps(0),
        [(10.0, 17300.0), (30.0, 12500.0), (50.0, 15500.0)]
    );
}

#[test]
fn case_study_wireless_subgraphs() {
    let s = Scenario::case_study();
    let groups: Vec<Vec<u32>> = components(s.ders.len(), &s.wireless_links())
        .into_iter()
        .map(|c| c.into_iter().map(|i| s.ders[i].id).collect())
        .collect();
    assert_eq!(groups, vec![vec![1, 2, 4, 5, 7], vec![3, 6, 8], vec![9]]);
}

#[test]
fn case_study_jammer_covers_der_2_only() {
    let s = Scenario::case_study();
    let jams: Vec<(f64, [f64; 2], f64, Option<f64>)> = s
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Attack(Spec::Jam(j)) => Some((e.at, j.center, j.radius, j.until)),
            _ => None,
        })
        .collect();
    assert_eq!(jams, [(5.0, [170.0, -40.0], 60.0, None)]);
    let (_, center, radius, _) = jams[0];
    let inside: Vec<u32> = s
        .ders
        .iter()
        .filter(|d| in_disk(center, radius, d.position))
        .map(|d| d.id)
        .collect();
    assert_eq!(inside, [2]);
}

#[test]
fn defaults_are_table_ii() {
    let s = ok(DER1);
    assert_eq!(s.name, "unnamed");
    assert_eq!(s.seed, 0);
    assert_eq!(s.grid.v_ref, 380.0);
    assert_eq!(
        s.grid.buses,
        [Bus {
            id: "bus".into(),
            capacitance: 2.2e-3
        }]
    );
    assert!(s.grid.lines.is_empty());
    assert!(s.loads.is_empty());
    assert!(s.events.is_empty());
    assert_eq!(s.generation, None);
    assert_eq!(
        s.ders,
        [Der {
            id: 1,
            position: [0.0, 0.0],
            capacity: 3000.0,
            rating: 3000.0,
            bus: 0,
            droop: 0.385,
            mode: Mode::Auto,
            online: true,
        }]
    );
    let c = s.control;
    assert!(c.secondary);
    assert_eq!(c.droop, 0.385); // r_d
    assert_eq!(c.primary_period, 1e-4); // T^pc
    assert_eq!(c.secondary_period, 1e-2); // T^sc
    assert_eq!(c.tertiary_period, 20.0); // T^tc
    assert_eq!((c.kp_primary, c.ki_primary), (3.0, 170.0)); // K^pc_p, K^pc_i
    assert_eq!((c.kp_v, c.ki_v), (0.1, 20.0)); // K^sc_v,p, K^sc_v,i
    assert_eq!((c.kp_i, c.ki_i), (0.1, 20.0)); // K^sc_i,p, K^sc_i,i
    assert_eq!(c.primary_per_secondary(), 100);
    assert_eq!(c.secondary_per_tertiary(), 2000);
    assert_eq!(c.primary_per_tertiary(), 200_000);
    let p = s.powertalk;
    assert_eq!(p.slot, 0.003); // σ_s
    assert_eq!(p.bits, 8); // b
    assert_eq!(p.symbol, 0.01); // T^pt
    assert_eq!(p.amplitude, 0.5); // a^pt
    assert_eq!(p.guard, 0.0028); // τ
    assert_eq!(p.target_pc, 0.8); // p*_c
    assert_eq!(p.discovery, 10.0); // T^d
    assert_eq!(p.noise, 0.01);
    assert!((p.transmission_time() - 0.0828).abs() < 1e-12); // T^dt = b T^pt + τ
    assert_eq!(s.wireless.range, 175.0); // ρ
    assert_eq!(s.wireless.loss, 0.0);
    assert_eq!(s.selection.p_abs, 0.01);
    assert_eq!(s.selection.policy, Policy::Dynamic);
    assert_eq!(s.selection.static_set, None);
    assert_eq!(s.demand.mean, 14_440.0); // μ
    assert_eq!(s.demand.std, 1_200.0); // σ
    assert!((s.demand.variance() - 1.44e6).abs() < 1e-6); // σ² = 1.44 (kW)²
    assert_eq!(s.run.duration, 60.0); // 3 T^tc
    assert_eq!(Generation::default(), Generation { min: 1e3, max: 4e3 });
}

#[test]
fn only_ders_is_valid() {
    let s = ok("[[der]]\nid = 2\nposition = [10.0, 5]\ncapacity = 1500\n\n\
                [[der]]\nid = 1\nposition = [0, 0]\ncapacity = 0\n");
    assert_eq!(s.ders.len(), 2);
}

#[test]
fn empty_sections_take_defaults() {
    let text = format!(
        "{DER1}[grid]\n[demand]\n[generation]\n[selection]\n[wireless]\n[control]\n\
         [powertalk]\n[run]\n"
    );
    let s = ok(&text);
    assert_eq!(s.generation, Some(Generation::default()));
    assert_eq!(s.control, Control::default());
    assert_eq!(s.powertalk, PowerTalk::default());
    assert_eq!(s.run.duration, 60.0);
}

#[test]
fn secondary_form_defaults_to_consistent_and_reads_paper() {
    assert_eq!(ok(DER1).control.secondary_form, SecondaryForm::Consistent);
    assert_eq!(
        Scenario::case_study().control.secondary_form,
        SecondaryForm::Consistent
    );
    let form = |value: &str| {
        ok(&format!("{DER1}[control]\nsecondary_form = \"{value}\"\n"))
            .control
            .secondary_form
    };
    assert_eq!(form("consistent"), SecondaryForm::Consistent);
    assert_eq!(form("paper"), SecondaryForm::Paper);
    assert_eq!(SecondaryForm::Paper.as_str(), "paper");
    assert_eq!(SecondaryForm::Consistent.as_str(), "consistent");
    // Only the form changes: every other control parameter keeps its default.
    let c = ok(&format!("{DER1}[control]\nsecondary_form = \"paper\"\n")).control;
    assert_eq!(
        c,
        Control {
            secondary_form: SecondaryForm::Paper,
            ..Control::default()
        }
    );
    // A bad value names the key and the allowed values, at the value.
    fails(
        &format!("{DER1}[control]\nsecondary_form = \"printed\"\n"),
        6,
        18,
        Some("control.secondary_form"),
        &["unknown variant `printed`", "`consistent`", "`paper`"],
    );
    fails(
        &format!("{DER1}[control]\nsecondary_form = \"Paper\"\n"),
        6,
        18,
        Some("control.secondary_form"),
        &["unknown variant `Paper`", "`consistent`", "`paper`"],
    );
    fails(
        &format!("{DER1}[control]\nsecondary_form = true\n"),
        6,
        18,
        Some("control.secondary_form"),
        &["wanted string"],
    );
}

#[test]
fn duration_defaults_to_three_tertiary_periods() {
    let s = ok(&format!("{DER1}[control]\ntertiary_period = 30\n"));
    assert_eq!(s.run.duration, 90.0);
}

#[test]
fn ders_sorted_by_id_and_references_resolved() {
    let text = "\
[[grid.bus]]
id = \"a\"
[[grid.bus]]
id = \"b\"
capacitance = 1e-3
[[grid.line]]
from = \"a\"
to = \"b\"
resistance = 0.1
[[der]]
id = 7
position = [1, 0]
capacity = 1000
bus = \"b\"
droop = 0.5
mode = \"csc\"
[[der]]
id = 3
position = [0, 0]
capacity = 2000
bus = \"a\"
online = false
[[der]]
id = 5
position = [2, 0]
capacity = 2000
bus = \"a\"
mode = \"vsc\"
[[load]]
bus = \"b\"
power = 1000
[[load]]
id = \"big\"
bus = \"a\"
power = 5000
[[load]]
bus = \"a\"
power = 10
[[event]]
at = 3
kind = \"trip\"
der = 7
[[event]]
at = 1
kind = \"join\"
der = 3
[[event]]
at = 1
kind = \"load\"
load = \"load3\"
power = 20
";
    let s = ok(text);
    let ids: Vec<u32> = s.ders.iter().map(|d| d.id).collect();
    assert_eq!(ids, [3, 5, 7]);
    assert_eq!(s.ders[0].bus, 0);
    assert!(!s.ders[0].online);
    assert_eq!(s.ders[1].mode, Mode::Vsc);
    assert_eq!(s.ders[2].bus, 1);
    assert_eq!(s.ders[2].droop, 0.5);
    assert_eq!(s.ders[2].mode, Mode::Csc);
    assert_eq!(s.grid.buses[0].capacitance, 2.2e-3);
    assert_eq!(s.grid.buses[1].capacitance, 1e-3);
    assert_eq!(
        s.grid.lines,
        [Line {
            from: 0,
            to: 1,
            resistance: 0.1,
            inductance: 0.0
        }]
    );
    let loads: Vec<(&str, usize)> = s.loads.iter().map(|l| (l.id.as_str(), l.bus)).collect();
    assert_eq!(loads, [("load1", 1), ("big", 0), ("load3", 0)]);
    assert_eq!(s.der_index(7), Some(2));
    assert_eq!(s.der_index(4), None);
    assert_eq!(s.bus_index("b"), Some(1));
    assert_eq!(s.load_index("big"), Some(1));
    // file order is kept, the DER index (not id) is stored
    assert_eq!(s.events[0].kind, EventKind::Trip { der: 2 });
    assert_eq!(s.events[1].kind, EventKind::Join { der: 0 });
    assert_eq!(
        s.events[2].kind,
        EventKind::Load {
            load: 2,
            power: 20.0
        }
    );
    // sorted by time, stable for equal times
    let sorted: Vec<&EventKind> = s.events_by_time().into_iter().map(|e| &e.kind).collect();
    assert_eq!(
        sorted,
        [&s.events[1].kind, &s.events[2].kind, &s.events[0].kind]
    );
}

#[test]
fn static_policy_gives_a_fixed_set() {
    let text = format!(
        "{DER1}[[der]]\nid = 2\nposition = [1, 0]\ncapacity = 1\n\
         [selection]\npolicy = \"static\"\nstatic = [2, 1]\n"
    );
    let s = ok(&text);
    assert_eq!(s.selection.policy, Policy::Static);
    assert_eq!(s.selection.fixed_set(), Some(&[1, 2][..]));
}

#[test]
fn one_listed_bus_makes_bus_optional() {
    let s = ok(&format!(
        "[[grid.bus]]\nid = \"main\"\n{DER1}[[load]]\npower = 1\n"
    ));
    assert_eq!(s.grid.buses[0].id, "main");
    assert_eq!(s.loads[0].bus, 0);
}

#[test]
fn join_after_trip_and_trip_after_join_are_fine() {
    let text = format!(
        "{DER1}[[der]]\nid = 2\nposition = [1, 0]\ncapacity = 1\nonline = false\n\
         [[event]]\nat = 2\nkind = \"trip\"\nder = 1\n\
         [[event]]\nat = 1\nkind = \"join\"\nder = 2\n\
         [[event]]\nat = 3\nkind = \"join\"\nder = 1\n\
         [[event]]\nat = 4\nkind = \"trip\"\nder = 2\n"
    );
    assert_eq!(ok(&text).events.len(), 4);
}

#[test]
fn examples_in_docs_are_valid() {
    let doc = include_str!("../../../docs/scenario.md");
    let mut blocks = 0;
    let mut rest = doc;
    while let Some(start) = rest.find("```toml\n") {
        let body = &rest[start + 8..];
        let end = body.find("```").expect("closed code block");
        let text = &body[..end];
        if let Err(e) = Scenario::from_toml_str(text, "docs/scenario.md") {
            panic!("a ```toml block of docs/scenario.md is invalid: {e}\n{text}");
        }
        blocks += 1;
        rest = &body[end..];
    }
    assert!(
        blocks >= 2,
        "docs/scenario.md should show a minimal and a multi-bus example"
    );
}
