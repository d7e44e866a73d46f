//! Scenarios shared by the simulation tests. The scenario parser's tests also include, by
//! path, `common/scenario.rs` (parsing with the schema check, the checks of an error) and
//! `common/mutation.rs` (the fuzz mutations of valid scenarios).
#![allow(dead_code)]

use sdmg_sim::scenario::Scenario;
use sdmg_sim::summary::Summary;
use sdmg_sim::{Options, run};

/// The run's summary and its time series (CSV text), a row every `record_every` [s].
pub fn simulate_every(s: &Scenario, record_every: f64) -> (Summary, String) {
    let mut csv = Vec::new();
    let summary = run(s, &Options { record_every }, &mut csv, &mut |_, _| {}).unwrap();
    (summary, String::from_utf8(csv).unwrap())
}

/// J^sc [A] of every tertiary period.
pub fn j_sc(s: &Summary) -> Vec<f64> {
    s.periods.iter().map(|p| p.j_sc.unwrap()).collect()
}

/// Asserts that J^sc [A] of every period from the `from`-th (0-based) satisfies `holds`.
#[track_caller]
pub fn every_j_sc(s: &Summary, from: usize, holds: impl Fn(f64) -> bool) {
    let j = j_sc(s);
    assert!(j[from..].iter().all(|&x| holds(x)), "J^sc = {j:?} A");
}

/// Four buses in a mesh (two of the five lines purely resistive), droop control only: VSCs 1
/// (bus a) and 2 (bus c) as the static set, DERs 3 (b) and 4 (d) current sources, loads on b
/// and d, and a load step on d at 0.5 s. Three seconds, one tertiary period.
pub const MESHED: &str = include_str!("../fixtures/meshed.toml");

/// Three DERs of 6 kW on the default single bus with a 9 kW load, droop and secondary control,
/// the static set {1}: DER 1 trips at 2 s and leaves the bus without a voltage source. One
/// tertiary period of 4 s.
pub const SOLE_VSC: &str = include_str!("../fixtures/sole-vsc.toml");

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
