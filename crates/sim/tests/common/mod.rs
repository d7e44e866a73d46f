//! Scenarios shared by the simulation tests. The scenario parser's tests also include, by
//! path, `common/scenario.rs` (parsing with the schema check, the checks of an error) and
//! `common/mutation.rs` (the fuzz mutations of valid scenarios).
#![allow(dead_code)]

/// Four buses in a mesh (two of the five lines purely resistive), droop control only: VSCs 1
/// (bus a) and 2 (bus c) as the static set, DERs 3 (b) and 4 (d) current sources, loads on b
/// and d, and a load step on d at 0.5 s. Three seconds, one tertiary period.
pub const MESHED: &str = r#"
name = "meshed droop"
[grid]
v_ref = 380.0
[[grid.bus]]
id = "a"
capacitance = 2e-3
[[grid.bus]]
id = "b"
capacitance = 1e-3
[[grid.bus]]
id = "c"
capacitance = 1.5e-3
[[grid.bus]]
id = "d"
capacitance = 0.5e-3
[[grid.line]]
from = "a"
to = "b"
resistance = 0.08
inductance = 2e-5
[[grid.line]]
from = "b"
to = "c"
resistance = 0.12
[[grid.line]]
from = "c"
to = "d"
resistance = 0.05
inductance = 1e-5
[[grid.line]]
from = "d"
to = "a"
resistance = 0.1
inductance = 3e-5
[[grid.line]]
from = "a"
to = "c"
resistance = 0.2

[[der]]
id = 1
position = [0, 0]
capacity = 12000
bus = "a"
droop = 0.4
[[der]]
id = 2
position = [100, 0]
capacity = 9000
bus = "c"
droop = 0.3
[[der]]
id = 3
position = [0, 100]
capacity = 2500
bus = "b"
[[der]]
id = 4
position = [100, 100]
capacity = 1800
bus = "d"

[[load]]
id = "lb"
bus = "b"
power = 6000
[[load]]
id = "ld"
bus = "d"
power = 7000

[selection]
policy = "static"
static = [1, 2]

[control]
secondary = false
tertiary_period = 3.0

[run]
duration = 3.0

[[event]]
at = 0.5
kind = "load"
load = "ld"
power = 9000
"#;

/// Three DERs of 6 kW on the default single bus with a 9 kW load, droop and secondary control,
/// the static set {1}: DER 1 trips at 2 s and leaves the bus without a voltage source. One
/// tertiary period of 4 s.
pub const SOLE_VSC: &str = r#"
[[der]]
id = 1
position = [0, 0]
capacity = 6000
[[der]]
id = 2
position = [100, 0]
capacity = 6000
[[der]]
id = 3
position = [200, 0]
capacity = 6000
[[load]]
power = 9000
[selection]
policy = "static"
static = [1]
[control]
tertiary_period = 4.0
[run]
duration = 4.0
[[event]]
at = 2.0
kind = "trip"
der = 1
"#;

/// `text` with its one occurrence of `from` replaced by `to`.
#[track_caller]
pub fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "`{from}` once in the fixture"
    );
    text.replacen(from, to, 1)
}
