//! Tests of the scenario format: the case study, the defaults, and one test per class of bad
//! input, each checking the file name, line, column and key of the message.

use super::*;
use crate::attack::Spec;
use crate::wireless::{components, in_disk};

mod fuzz;
mod schema;

const FILE: &str = "scenario.toml";

/// Lines 1–4 of most test files: one valid DER.
const DER1: &str = "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 3000\n";

/// Parses `text`; when sdmg accepts it, checks that the JSON Schema does too.
fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    let parsed = Scenario::from_toml_str(text, FILE);
    if parsed.is_ok() {
        schema::assert_accepted("a scenario of the tests", text);
    }
    parsed
}

fn ok(text: &str) -> Scenario {
    match parse(text) {
        Ok(s) => s,
        Err(e) => panic!("expected a valid scenario, got: {e}\n--- text:\n{text}"),
    }
}

/// Asserts that `text` fails at `line:column` on `key` (None: no key) with a message containing
/// every `needle`, and that Display is one line starting with `scenario.toml:line:column: `.
#[track_caller]
fn fails(text: &str, line: usize, column: usize, key: Option<&str>, needles: &[&str]) {
    let e = match parse(text) {
        Ok(_) => panic!("expected an error, the scenario is valid:\n{text}"),
        Err(e) => e,
    };
    let shown = e.to_string();
    let mut prefix = format!("{FILE}:{line}:{column}: ");
    if let Some(key) = key {
        prefix.push_str(key);
        prefix.push_str(": ");
    }
    assert!(
        shown.starts_with(&prefix),
        "expected `{prefix}…`, got `{shown}`"
    );
    assert_eq!(e.origin(), FILE);
    assert_eq!(
        (e.line(), e.column()),
        (Some(line), Some(column)),
        "{shown}"
    );
    assert_eq!(e.key(), key, "{shown}");
    assert!(!shown.contains('\n'), "not one line: {shown}");
    for needle in needles {
        assert!(shown.contains(needle), "`{needle}` not in `{shown}`");
    }
    assert!(e.snippet().is_some());
}

#[track_caller]
fn kind_of(text: &str) -> ErrorKind {
    parse(text).expect_err("should fail").kind()
}

// ---------------------------------------------------------------------------------------------
// The case study and the defaults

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
    let steps: Vec<(f64, f64)> = s
        .events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::Load { load: 0, power } => Some((e.at, power)),
            _ => None,
        })
        .collect();
    assert_eq!(steps, [(10.0, 17300.0), (30.0, 12500.0), (50.0, 15500.0)]);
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
    let doc = include_str!("../../../../docs/scenario.md");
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

// ---------------------------------------------------------------------------------------------
// Bad input: one test per class

#[test]
fn io_error_names_the_file() {
    let e = Scenario::from_path(Path::new("/nonexistent/dir/scenario.toml")).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Io(std::io::ErrorKind::NotFound));
    assert_eq!(e.line(), None);
    let shown = e.to_string();
    assert!(
        shown.starts_with("/nonexistent/dir/scenario.toml: cannot read file: "),
        "{shown}"
    );
}

#[test]
fn not_utf8_is_an_error() {
    let dir = std::env::temp_dir().join(format!("sdmg-scenario-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, b"name = \"a\"\nseed = \xff\n").unwrap();
    let e = Scenario::from_path(&path).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(e.kind(), ErrorKind::Io(std::io::ErrorKind::InvalidData));
    assert_eq!((e.line(), e.column()), (Some(2), Some(8)));
    assert!(e.to_string().contains("not valid UTF-8"), "{e}");
}

#[test]
fn from_path_reads_a_file() {
    let dir = std::env::temp_dir().join(format!("sdmg-scenario-ok-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, CASE_STUDY).unwrap();
    let s = Scenario::from_path(&path);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(s.unwrap(), Scenario::case_study());
}

#[test]
fn toml_syntax_error() {
    let text = format!("{DER1}[grid\nv_ref = 380\n");
    fails(&text, 5, 6, None, &["expected `]`"]);
    assert_eq!(kind_of(&text), ErrorKind::Syntax);
    fails(
        "name = unquoted\n",
        1,
        8,
        None,
        &["string values must be quoted"],
    );
    fails(
        "[[der]]\nid = 1\nposition = [0, 0\ncapacity = 5\n",
        4,
        1,
        None,
        &["comma"],
    );
}

#[test]
fn duplicate_key_is_named() {
    fails(
        &format!("{DER1}[grid]\nv_ref = 380\nv_ref = 400\n"),
        7,
        1,
        None,
        &["duplicate key `v_ref`"],
    );
    fails(
        &format!("[grid]\n{DER1}[grid]\n"),
        6,
        2,
        None,
        &["duplicate key `grid`"],
    );
}

#[test]
fn unknown_key() {
    let text = format!("{DER1}droop_resistance = 0.3\n");
    fails(
        &text,
        5,
        1,
        Some("der.droop_resistance"),
        &["unknown key `droop_resistance`", "`droop`"],
    );
    assert_eq!(kind_of(&text), ErrorKind::Schema);
    fails(
        &format!("{DER1}[control]\nprimary = 1e-4\n"),
        6,
        1,
        Some("control.primary"),
        &["unknown key `primary`", "`primary_period`"],
    );
    fails(
        &format!("title = \"x\"\n{DER1}"),
        1,
        1,
        Some("title"),
        &["unknown key `title`"],
    );
    fails(
        &format!("{DER1}[[grid.line]]\nfrom = \"a\"\nto = \"b\"\nr = 1\n"),
        8,
        1,
        Some("grid.line.r"),
        &["unknown key `r`"],
    );
    fails(
        &format!("{DER1}[simulation]\nduration = 3\n"),
        5,
        2,
        Some("simulation"),
        &["unknown key `simulation`"],
    );
}

#[test]
fn wrong_type() {
    let text = "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = \"3 kW\"\n";
    fails(
        text,
        4,
        12,
        Some("der.capacity"),
        &["invalid type: string \"3 kW\", expected a number"],
    );
    assert_eq!(kind_of(text), ErrorKind::Schema);
    fails(
        "[[der]]\nid = 1.5\nposition = [0, 0]\ncapacity = 3\n",
        2,
        6,
        Some("der.id"),
        &["float `1.5`, expected an integer"],
    );
    fails(
        "[[der]]\nid = 1\nposition = [0, \"north\"]\ncapacity = 3\n",
        3,
        16,
        Some("der.position"),
        &["expected a number"],
    );
    // inside a [[der]] table `grid` is a key of the DER
    fails(
        &format!("{DER1}grid = 3\n"),
        5,
        1,
        Some("der.grid"),
        &["unknown key"],
    );
    fails(
        &format!("grid = 3\n{DER1}"),
        1,
        8,
        Some("grid"),
        &["expected a table"],
    );
    fails(
        &format!("{DER1}online = \"yes\"\n"),
        5,
        10,
        Some("der.online"),
        &["expected true or false"],
    );
    fails(
        "der = 5\n",
        1,
        7,
        Some("der"),
        &["integer `5`, expected an array"],
    );
    fails(
        &format!("{DER1}[[event]]\nat = 1\nkind = \"explode\"\n"),
        7,
        8,
        Some("event.kind"),
        &[
            "unknown variant `explode`",
            "`load`, `trip`, `join`, `jam`, `forge`, `replay`",
        ],
    );
    fails(
        &format!("{DER1}mode = \"VSC\"\n"),
        5,
        8,
        Some("der.mode"),
        &["unknown variant `VSC`", "`vsc`"],
    );
    fails(
        &format!("{DER1}[selection]\npolicy = \"fixed\"\n"),
        6,
        10,
        Some("selection.policy"),
        &["unknown variant `fixed`", "`dynamic`", "`static`"],
    );
}

#[test]
fn non_finite_numbers() {
    fails(
        &format!("{DER1}[grid]\nv_ref = inf\n"),
        6,
        9,
        Some("grid.v_ref"),
        &["must be a finite number, got inf"],
    );
    fails(
        "[[der]]\nid = 1\nposition = [nan, 0]\ncapacity = 3\n",
        3,
        12,
        Some("der.position"),
        &["finite", "[nan, 0]"],
    );
    fails(
        &format!("{DER1}[[event]]\nat = -inf\nkind = \"trip\"\nder = 1\n"),
        6,
        6,
        Some("event.at"),
        &["finite", "-inf"],
    );
}

#[test]
fn out_of_range_numbers() {
    fails(
        "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = -5\n",
        4,
        12,
        Some("der.capacity"),
        &["must be >= 0 W, got -5"],
    );
    assert_eq!(
        parse("[[der]]\nid = 1\nposition = [0, 0]\ncapacity = -5\n")
            .unwrap_err()
            .to_string(),
        "scenario.toml:4:12: der.capacity: must be >= 0 W, got -5"
    );
    let cases: &[(&str, &str, usize, &str, &str)] = &[
        (
            "[grid]\nv_ref = 0",
            "grid.v_ref",
            9,
            "must be > 0 V, got 0",
            "",
        ),
        (
            "[grid]\ncapacitance = -2.2e-3",
            "grid.capacitance",
            15,
            "> 0 F, got -2.2e-3",
            "",
        ),
        (
            "[selection]\np_abs = 1",
            "selection.p_abs",
            9,
            "must be in (0, 1)",
            "got 1",
        ),
        (
            "[selection]\np_abs = 0.0",
            "selection.p_abs",
            9,
            "in (0, 1)",
            "got 0.0",
        ),
        (
            "[wireless]\nloss = 1.0",
            "wireless.loss",
            8,
            "must be in [0, 1)",
            "got 1.0",
        ),
        (
            "[wireless]\nrange = 0",
            "wireless.range",
            9,
            "must be > 0 m",
            "",
        ),
        ("[demand]\nstd = 0", "demand.std", 7, "must be > 0 W", ""),
        (
            "[demand]\nmean = -1",
            "demand.mean",
            8,
            "must be >= 0 W",
            "",
        ),
        ("[generation]\nmin = -1", "generation.min", 7, ">= 0 W", ""),
        (
            "[control]\ndroop = 0",
            "control.droop",
            9,
            "must be > 0 Ω",
            "",
        ),
        (
            "[control]\nprimary_period = 0",
            "control.primary_period",
            18,
            "> 0 s",
            "",
        ),
        (
            "[control]\nki_v = -20",
            "control.ki_v",
            8,
            "must be >= 0, got -20",
            "",
        ),
        ("[powertalk]\nslot = 0", "powertalk.slot", 8, "> 0 s", ""),
        (
            "[powertalk]\namplitude = 0",
            "powertalk.amplitude",
            13,
            "> 0 V",
            "",
        ),
        (
            "[powertalk]\nguard = -1e-3",
            "powertalk.guard",
            9,
            ">= 0 s, got -1e-3",
            "",
        ),
        (
            "[powertalk]\ntarget_pc = 1",
            "powertalk.target_pc",
            13,
            "in (0, 1)",
            "",
        ),
        (
            "[powertalk]\nnoise = -0.01",
            "powertalk.noise",
            9,
            ">= 0 V",
            "",
        ),
        (
            "[powertalk]\ndiscovery = 0",
            "powertalk.discovery",
            13,
            "> 0 s",
            "",
        ),
        (
            "[powertalk]\nbits = 0",
            "powertalk.bits",
            8,
            "integer in 1 ..= 64",
            "got 0",
        ),
        (
            "[run]\nduration = 0",
            "run.duration",
            12,
            "must be > 0 s",
            "",
        ),
    ];
    for &(section, key, column, a, b) in cases {
        let text = format!("{DER1}{section}\n");
        let needles: Vec<&str> = [a, b].into_iter().filter(|s| !s.is_empty()).collect();
        fails(&text, 6, column, Some(key), &needles);
    }
    fails(
        &format!("{DER1}droop = -1\n"),
        5,
        9,
        Some("der.droop"),
        &["must be > 0 Ω"],
    );
    fails(
        &format!("{DER1}[[load]]\npower = 0\n"),
        6,
        9,
        Some("load.power"),
        &["must be > 0 W, got 0"],
    );
    fails(
        &format!("[[grid.bus]]\nid = \"a\"\ncapacitance = 0\n{DER1}"),
        3,
        15,
        Some("grid.bus.capacitance"),
        &["> 0 F"],
    );
    fails(
        "seed = -3\n[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 3\n",
        1,
        8,
        Some("seed"),
        &["must be >= 0", "got -3"],
    );
}

#[test]
fn generation_max_below_min() {
    fails(
        &format!("{DER1}[generation]\nmin = 3000\nmax = 2000\n"),
        7,
        7,
        Some("generation.max"),
        &["generation.max = 2000 W must be >= generation.min = 3000 W"],
    );
    // the default max (4000) is below this min: point at min
    fails(
        &format!("{DER1}[generation]\nmin = 5000\n"),
        6,
        7,
        Some("generation.min"),
        &["generation.max = 4000 W"],
    );
}

#[test]
fn no_der() {
    let e = parse("name = \"empty\"\n[grid]\nv_ref = 380\n").unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Invalid);
    assert_eq!(e.line(), None);
    assert_eq!(e.key(), Some("der"));
    assert_eq!(
        e.to_string(),
        "scenario.toml: der: no [[der]] entry; a scenario needs at least one DER \
         (id, position and capacity)"
    );
    assert!(parse("").is_err());
}

#[test]
fn der_missing_keys_point_at_the_table() {
    fails(
        "name = \"x\"\n[[der]]\nposition = [0, 0]\ncapacity = 1\n",
        2,
        1,
        Some("der.id"),
        &["missing", "id"],
    );
    fails(
        "[[der]]\nid = 4\nposition = [0, 0]\n",
        1,
        1,
        Some("der.capacity"),
        &["missing", "der 4", "capacity", "W"],
    );
    fails(
        "[[der]]\nid = 4\ncapacity = 1\n",
        1,
        1,
        Some("der.position"),
        &["missing", "[x, y]"],
    );
    // an inline table in an array points at the inline table
    fails(
        "der = [{ id = 1, position = [0, 0] }]\n",
        1,
        8,
        Some("der.capacity"),
        &["missing"],
    );
}

#[test]
fn der_bad_id_or_position() {
    fails(
        "[[der]]\nid = 0\nposition = [0, 0]\ncapacity = 1\n",
        2,
        6,
        Some("der.id"),
        &["positive integer", "got 0"],
    );
    fails(
        "[[der]]\nid = 4294967296\nposition = [0, 0]\ncapacity = 1\n",
        2,
        6,
        Some("der.id"),
        &["positive integer"],
    );
    fails(
        "[[der]]\nid = 1\nposition = [0, 0, 0]\ncapacity = 1\n",
        3,
        12,
        Some("der.position"),
        &["[x, y]", "got 3 numbers"],
    );
    fails(
        "[[der]]\nid = 1\nposition = [0]\ncapacity = 1\n",
        3,
        12,
        Some("der.position"),
        &["got 1 number"],
    );
}

#[test]
fn duplicate_der_id() {
    let text = format!("{DER1}\n[[der]]\nid = 1\nposition = [5, 5]\ncapacity = 1\n");
    fails(
        &text,
        7,
        6,
        Some("der.id"),
        &["der id 1 appears twice (first at line 2)"],
    );
}

#[test]
fn duplicate_bus_id() {
    fails(
        &format!("[[grid.bus]]\nid = \"a\"\n[[grid.bus]]\nid = \"a\"\n{DER1}"),
        4,
        6,
        Some("grid.bus.id"),
        &["bus id \"a\" appears twice (first at line 2)"],
    );
    fails(
        &format!("[[grid.bus]]\nid = \"\"\n{DER1}"),
        2,
        6,
        Some("grid.bus.id"),
        &["must not be empty"],
    );
    fails(
        &format!("[[grid.bus]]\ncapacitance = 1e-3\n{DER1}"),
        1,
        1,
        Some("grid.bus.id"),
        &["missing"],
    );
}

const TWO_BUSES: &str = "[[grid.bus]]\nid = \"a\"\n[[grid.bus]]\nid = \"b\"\n";

/// Ids name CSV columns (`v_<bus>`) and cells (`load_steps.csv`): a comma, quote or line
/// break in one is refused with the key, not written into a CSV whose rows no longer match
/// its header.
#[test]
fn ids_that_would_break_a_csv() {
    for (id, c) in [("a,b", "','"), ("a\\\"b", "'\"'"), ("a\\nb", "'\\n'")] {
        fails(
            &format!("[[grid.bus]]\nid = \"{id}\"\n{DER1}"),
            2,
            6,
            Some("grid.bus.id"),
            &[&format!("contains {c}"), "no comma, quote or line break"],
        );
    }
    fails(
        &format!("{DER1}[[load]]\nid = \"pcc,2\"\npower = 1000.0\n"),
        DER1.lines().count() + 2,
        6,
        Some("load.id"),
        &["contains ','"],
    );
}

#[test]
fn line_to_unknown_bus() {
    fails(
        &format!("{TWO_BUSES}[[grid.line]]\nfrom = \"a\"\nto = \"c\"\nresistance = 1\n"),
        7,
        6,
        Some("grid.line.to"),
        &["unknown bus \"c\" (buses: \"a\", \"b\")"],
    );
    // without [[grid.bus]] there is only "bus"
    fails(
        &format!("{DER1}[[grid.line]]\nfrom = \"x\"\nto = \"bus\"\nresistance = 1\n"),
        6,
        8,
        Some("grid.line.from"),
        &["unknown bus \"x\"", "single bus \"bus\""],
    );
    fails(
        &format!("{TWO_BUSES}[[grid.line]]\nfrom = \"a\"\nresistance = 1\n"),
        5,
        1,
        Some("grid.line.to"),
        &["missing"],
    );
}

#[test]
fn line_from_equals_to() {
    fails(
        &format!("{TWO_BUSES}[[grid.line]]\nfrom = \"a\"\nto = \"a\"\nresistance = 1\n"),
        7,
        6,
        Some("grid.line.to"),
        &["two different buses", "\"a\""],
    );
}

#[test]
fn line_resistance_required_and_positive() {
    fails(
        &format!("{TWO_BUSES}[[grid.line]]\nfrom = \"a\"\nto = \"b\"\n"),
        5,
        1,
        Some("grid.line.resistance"),
        &["missing", "Ω"],
    );
    fails(
        &format!("{TWO_BUSES}[[grid.line]]\nfrom = \"a\"\nto = \"b\"\nresistance = 0\n"),
        8,
        14,
        Some("grid.line.resistance"),
        &["must be > 0 Ω, got 0"],
    );
    fails(
        &format!(
            "{TWO_BUSES}[[grid.line]]\nfrom = \"a\"\nto = \"b\"\nresistance = 1\n\
             inductance = -1e-6\n"
        ),
        9,
        14,
        Some("grid.line.inductance"),
        &["must be >= 0 H"],
    );
}

#[test]
fn floating_bus() {
    let text = format!(
        "[[grid.bus]]\nid = \"a\"\n[[grid.bus]]\nid = \"b\"\n[[grid.bus]]\nid = \"island\"\n\
         [[grid.line]]\nfrom = \"b\"\nto = \"a\"\nresistance = 1\n\
         {DER1}bus = \"a\"\n"
    );
    fails(
        &text,
        6,
        6,
        Some("grid.bus"),
        &["bus \"island\" has no path to any source"],
    );
    // two buses joined to each other but not to a DER
    let text = format!(
        "{TWO_BUSES}[[grid.bus]]\nid = \"c\"\n\
         [[grid.line]]\nfrom = \"b\"\nto = \"c\"\nresistance = 1\n\
         {DER1}bus = \"a\"\n"
    );
    fails(
        &text,
        4,
        6,
        Some("grid.bus"),
        &["\"b\" has no path to any source"],
    );
}

#[test]
fn der_or_load_on_unknown_bus() {
    fails(
        &format!("{TWO_BUSES}{DER1}bus = \"z\"\n"),
        9,
        7,
        Some("der.bus"),
        &["unknown bus \"z\"", "\"a\", \"b\""],
    );
    fails(
        &format!("{DER1}bus = \"main\"\n"),
        5,
        7,
        Some("der.bus"),
        &["unknown bus \"main\"", "single bus \"bus\""],
    );
    fails(
        &format!(
            "{TWO_BUSES}[[grid.line]]\nfrom = \"a\"\nto = \"b\"\nresistance = 1\n\
             {DER1}bus = \"a\"\n[[load]]\nbus = \"q\"\npower = 1\n"
        ),
        15,
        7,
        Some("load.bus"),
        &["unknown bus \"q\""],
    );
}

#[test]
fn bus_missing_on_multi_bus_grid() {
    let lines = "[[grid.line]]\nfrom = \"a\"\nto = \"b\"\nresistance = 1\n";
    fails(
        &format!("{TWO_BUSES}{lines}{DER1}"),
        9,
        1,
        Some("der.bus"),
        &["missing", "2 buses", "every [[der]] must name its bus"],
    );
    fails(
        &format!("{TWO_BUSES}{lines}{DER1}bus = \"a\"\n[[load]]\npower = 5\n"),
        14,
        1,
        Some("load.bus"),
        &["missing", "every [[load]]"],
    );
}

#[test]
fn duplicate_load_id() {
    fails(
        &format!("{DER1}[[load]]\nid = \"x\"\npower = 1\n[[load]]\nid = \"x\"\npower = 2\n"),
        9,
        6,
        Some("load.id"),
        &["load id \"x\" appears twice (first at line 6)"],
    );
    // an explicit id colliding with a later default one
    fails(
        &format!("{DER1}[[load]]\nid = \"load2\"\npower = 1\n[[load]]\npower = 2\n"),
        8,
        1,
        Some("load.id"),
        &["\"load2\" appears twice", "default id"],
    );
    fails(
        &format!("{DER1}[[load]]\nid = \"x\"\n"),
        5,
        1,
        Some("load.power"),
        &["missing", "\"x\""],
    );
}

const EV: &str = "[[load]]\nid = \"pcc\"\npower = 1000\n[[event]]\n"; // lines 5-8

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
        crate::attack::delay::Delay {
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
/// T^tc − T^d; the error names the tertiary period and says what the channel is made of.
#[test]
fn the_resilient_channel_must_fit_a_tertiary_period() {
    fails(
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
    fails(
        &text,
        108,
        19,
        Some("control.tertiary_period"),
        &[
            "of 9 DERs lasts 9.685 s",
            "announcements in 9 slots, a repair of 0.815 s, a cut-off report of 0.471 s",
            "than control.tertiary_period − powertalk.discovery = 8.000 s",
        ],
    );
    // The paper protocol is dimensioned each period and is not checked here.
    text = text.replace("noise = 0.01 ", "noise = 0.01\nprotocol = \"paper\" ");
    ok(&text);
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

#[test]
fn snippet_shows_the_line() {
    let e = parse("[[der]]\nid = 1\nposition = [0, 0]\ncapacity = -5\n").unwrap_err();
    assert_eq!(
        e.snippet().unwrap(),
        "   4 | capacity = -5\n     |            ^"
    );
}

#[test]
fn columns_count_characters_not_bytes() {
    // "é" is two bytes; the error column is in characters
    fails("name = \"é\" ; x\n", 1, 12, None, &["expected"]);
}

// ---------------------------------------------------------------------------------------------
// Never panic

/// Deterministic xorshift, enough to mutate text.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const SNIPPETS: &[&str] = &[
    "",
    "\n",
    "[",
    "]",
    "[[",
    "]]",
    "=",
    "\"",
    "'",
    ",",
    "#",
    "-",
    "0",
    "-1",
    "1e999",
    "nan",
    "inf",
    "1.5",
    "true",
    "{",
    "}",
    "[[der]]\n",
    "[grid]\n",
    "id = 1\n",
    "bus = \"x\"\n",
    "kind = \"join\"\n",
    "der = 1\n",
    "é",
    "\u{0}",
    "static = [1]\n",
    "policy = \"static\"\n",
];

#[test]
fn mutated_inputs_never_panic() {
    let base: Vec<char> = CASE_STUDY.chars().collect();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut valid = 0;
    for _ in 0..3000 {
        let mut text = base.clone();
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(text.len() + 1);
            match rng.below(4) {
                0 => {
                    let len = rng.below(40).min(text.len() - at.min(text.len()));
                    text.drain(at..at + len);
                }
                1 => {
                    let s = SNIPPETS[rng.below(SNIPPETS.len())];
                    for (k, c) in s.chars().enumerate() {
                        text.insert(at + k, c);
                    }
                }
                2 if at < text.len() => {
                    text[at] = "0123456789.-e[]=\"\n ".chars().nth(rng.below(19)).unwrap();
                }
                _ => {
                    // duplicate a line
                    let s: String = text.iter().collect();
                    let lines: Vec<&str> = s.lines().collect();
                    let l = lines[rng.below(lines.len())];
                    let mut t: String = s.clone();
                    t.push('\n');
                    t.push_str(l);
                    text = t.chars().collect();
                }
            }
        }
        let text: String = text.into_iter().collect();
        match Scenario::from_toml_str(&text, "m.toml") {
            Ok(_) => valid += 1,
            Err(e) => {
                let shown = e.to_string();
                assert!(shown.starts_with("m.toml"), "{shown}");
                let _ = e.snippet();
            }
        }
    }
    // most single mutations break something, but some survive (comments, whitespace)
    assert!(valid > 0);
}

mod prop {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

        #[test]
        fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
            let _ = Scenario::from_toml_str(&text, "p.toml").map_err(|e| e.to_string());
        }

        #[test]
        fn arbitrary_der_numbers_never_panic(
            id in any::<i64>(), x in any::<f64>(), y in any::<f64>(), cap in any::<f64>(),
            droop in any::<f64>(), period in any::<f64>(),
        ) {
            let text = format!(
                "[[der]]\nid = {id}\nposition = [{x:?}, {y:?}]\ncapacity = {cap:?}\n\
                 droop = {droop:?}\n[control]\nprimary_period = {period:?}\n"
            );
            let _ = Scenario::from_toml_str(&text, "p.toml").map_err(|e| e.to_string());
        }
    }
}

/// A power-talk symbol the bus can carry: a^pt at most 5 % of v_ref, τ shorter than T^pt.
/// (An amplitude of 1e308 V ran into infinite currents; a guard of 1e300 s into channels of
/// 1e302 s.)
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
        crate::attack::jammer::Schedule::Duty {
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

/// A symbol check that fails on a default value names the power-talk key and points at the
/// `[powertalk]` table, or without one at the value it is compared with (these errors had
/// no line).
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

/// Under the dynamic policy more than 255 DERs are refused before any `[[der]]` is read:
/// 10 000 DERs took seconds to be refused (by the channel's length). The first DER here is
/// invalid, and the limit is reported, not that.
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

/// Line numbers in messages stay right in a file of many entries (they come from a line
/// table, no longer from counting the newlines before each entry).
#[test]
fn lines_are_right_in_a_long_file() {
    let loads: String = (1..=5000)
        .map(|k| format!("[[load]]\nid = \"l{k}\"\npower = 10\n"))
        .collect();
    let text = format!("{DER1}{loads}[[load]]\nid = \"l4321\"\npower = 10\n");
    let first = DER1.lines().count() + 3 * 4320 + 2;
    let dup = DER1.lines().count() + 3 * 5000 + 2;
    fails(
        &text,
        dup,
        6,
        Some("load.id"),
        &[&format!(
            "load id \"l4321\" appears twice (first at line {first})"
        )],
    );
}

/// A channel too long for the default periods named control.tertiary_period but no line
/// (found by fuzz_scenario_mutated: fourteen-ders.toml without its tertiary_period and
/// discovery); it now points at [control], else [powertalk], else the last [[der]].
#[test]
fn a_channel_too_long_for_default_periods_names_a_line() {
    let ders: String = (1..=14)
        .map(|id| format!("[[der]]\nid = {id}\nposition = [{id}, 0]\ncapacity = 1000\n"))
        .collect();
    let needle = "more than control.tertiary_period − powertalk.discovery = 10.000 s";
    fails(&ders, 53, 1, Some("control.tertiary_period"), &[needle]);
    fails(
        &format!("{ders}[powertalk]\nnoise = 0.01\n"),
        57,
        1,
        Some("control.tertiary_period"),
        &[needle],
    );
    fails(
        &format!("{ders}[powertalk]\nnoise = 0.01\n[control]\nsecondary = true\n"),
        59,
        1,
        Some("control.tertiary_period"),
        &[needle],
    );
}

/// `[[der]] rating`: the capacity by default, `[generation] max` when capacities are drawn;
/// never below either.
#[test]
fn der_ratings() {
    let s = parse(DER1).unwrap();
    assert_eq!(s.ders[0].rating, 3000.0);
    let s = parse(&format!("{DER1}rating = 5000\n")).unwrap();
    assert_eq!(s.ders[0].rating, 5000.0);
    let drawn = "[generation]\nmin = 1000\nmax = 4000\n";
    let s = parse(&format!("{DER1}{drawn}")).unwrap();
    assert_eq!(s.ders[0].rating, 4000.0);
    fails(
        &format!("{DER1}rating = 2000\n"),
        5,
        10,
        Some("der.rating"),
        &["der 1 has rating 2000 W below its capacity = 3000 W"],
    );
    fails(
        &format!("{DER1}rating = 3500\n{drawn}"),
        5,
        10,
        Some("der.rating"),
        &["below generation.max = 4000 W"],
    );
    fails(
        &format!("{DER1}rating = -1\n"),
        5,
        10,
        Some("der.rating"),
        &["> 0"],
    );
    let s = parse(&format!(
        "{DER1}[security]\nclaims = false\nexclude_flagged = false\n"
    ))
    .unwrap();
    assert!(!s.security.claims && !s.security.exclude_flagged);
    assert!(Security::default().claims && Security::default().exclude_flagged);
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
        Some(crate::attack::insider::Claimed::Factor(3.0))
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
        Some(crate::attack::insider::Claimed::Watts(0.0))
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
