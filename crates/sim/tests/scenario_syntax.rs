//! Tests of the scenario format's bad input, one test per class: the file, the TOML syntax,
//! unknown keys and wrong types, each checking the file name, line, column and key of the
//! message; and the position an error names.

#[path = "common/scenario.rs"]
mod scenario_common;
use scenario_common::{DER1, fails, kind_of, parse};
use sdmg_sim::scenario::{CASE_STUDY, ErrorKind, Scenario};
use std::path::Path;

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

/// Line numbers in messages stay right in a file of many entries (they come from a line
/// table, not from counting the newlines before each entry).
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
