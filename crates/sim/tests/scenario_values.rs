//! Tests of the scenario format's bad values, one test per class: numbers out of their range,
//! the DERs' keys, ids and ratings, duplicate ids, each checking the file name, line, column
//! and key of the message; and the warnings of valid scenarios.

#[path = "common/scenario.rs"]
mod scenario_common;
use scenario_common::{DER1, FILE, fails, ok, parse};
use sdmg_sim::scenario::{CASE_STUDY, ErrorKind, Scenario, Security, Validated};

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

/// Under `[generation]` a listed capacity that no draw can give is a warning (file, line,
/// key): a run draws every period's capacity, so only `sdmg select` would see an edit of it.
#[test]
fn a_capacity_outside_the_drawn_range_is_a_warning() {
    let warned = |text: &str| Validated::from_toml_str(text, FILE).unwrap().warnings;
    let drawn = "[generation]\nmin = 1000\nmax = 4000\n";
    let second = "[[der]]\nid = 2\nposition = [9, 0]\ncapacity = 500.0\n";
    let text = format!("{DER1}{second}{drawn}");
    let w = warned(&text);
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!((w[0].origin.as_str(), w[0].line), (FILE, 8));
    assert_eq!(w[0].key, "der.capacity");
    assert_eq!(
        w[0].to_string(),
        "scenario.toml:8: der.capacity: DER 2: capacity = 500.0 W lies outside [generation]'s \
         [1000, 4000] W; every period's capacity is drawn (the first at t = 0), so a run never \
         uses it: it sets only `sdmg select`'s capacities"
    );
    // The scenario is the one `Scenario::from_toml_str` gives, warnings or not.
    assert_eq!(
        Validated::from_toml_str(&text, FILE).unwrap().scenario,
        ok(&text)
    );
    // Above the range too, each DER once, in file order.
    let both = warned(&format!(
        "{}{second}{drawn}",
        DER1.replace("3000", "4000.5")
    ));
    assert_eq!(both.iter().map(|w| w.line).collect::<Vec<_>>(), [4, 8]);
    // Within [min, max] (bounds included), or without [generation], no warning.
    assert!(warned(&format!("{DER1}{drawn}")).is_empty());
    assert!(warned(&format!("{}{drawn}", DER1.replace("3000", "4000"))).is_empty());
    assert!(warned(&format!("{DER1}{second}")).is_empty());
    assert!(warned(CASE_STUDY).is_empty());
    let fourteen = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/fourteen-ders.toml"
    );
    let example = Validated::from_path(std::path::Path::new(fourteen)).unwrap();
    assert!(example.warnings.is_empty());
    assert_eq!(
        Scenario::from_path(std::path::Path::new(fourteen)),
        Ok(example.scenario)
    );
}
