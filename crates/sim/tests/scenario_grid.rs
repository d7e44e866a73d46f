//! Tests of the scenario format's grid: buses, lines and loads, their ids and references, each
//! checking the file name, line, column and key of the message.

#[path = "common/scenario.rs"]
mod scenario_common;
use scenario_common::{DER1, fails};

const TWO_BUSES: &str = "[[grid.bus]]\nid = \"a\"\n[[grid.bus]]\nid = \"b\"\n";

/// Ids name CSV columns (`v_<bus>`) and cells (`load_steps.csv`): a comma, quote or line
/// break in one is refused with the key, not written into a CSV whose rows would not match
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
    let cases = [
        (
            format!(
                "[[grid.bus]]\nid = \"a\"\n[[grid.bus]]\nid = \"b\"\n[[grid.bus]]\nid = \"island\"\n\
                 [[grid.line]]\nfrom = \"b\"\nto = \"a\"\nresistance = 1\n\
                 {DER1}bus = \"a\"\n"
            ),
            6,
            "bus \"island\" has no path to any source",
        ),
        // two buses joined to each other but not to a DER
        (
            format!(
                "{TWO_BUSES}[[grid.bus]]\nid = \"c\"\n\
                 [[grid.line]]\nfrom = \"b\"\nto = \"c\"\nresistance = 1\n\
                 {DER1}bus = \"a\"\n"
            ),
            4,
            "\"b\" has no path to any source",
        ),
    ];
    for (text, line, needle) in cases {
        fails(&text, line, 6, Some("grid.bus"), &[needle]);
    }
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
