//! Mutations of valid scenarios for the parser's fuzz and schema tests: the case study and
//! every `examples/*.toml` as bases, and values, keys, lines and characters to put in them.
#![allow(dead_code)]

use proptest::prelude::*;
use sdmg_sim::scenario::{CASE_STUDY, Scenario};
use std::sync::OnceLock;

/// The valid scenarios the mutations start from: the case study and `examples/*.toml`.
pub fn bases() -> &'static [(String, String)] {
    static BASES: OnceLock<Vec<(String, String)>> = OnceLock::new();
    BASES.get_or_init(|| {
        let mut bases = vec![("case_study.toml".to_owned(), CASE_STUDY.to_owned())];
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        let mut paths: Vec<_> = std::fs::read_dir(&dir)
            .expect("examples/ is readable")
            .map(|e| e.expect("examples/ entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        paths.sort();
        assert!(!paths.is_empty(), "no examples/*.toml");
        for p in paths {
            let text = std::fs::read_to_string(&p).expect("example is readable");
            let name = format!("examples/{}", p.file_name().unwrap().to_string_lossy());
            if let Err(e) = Scenario::from_toml_str(&text, &name) {
                panic!("{name} does not validate: {e}");
            }
            bases.push((name, text));
        }
        bases
    })
}

/// Values that sit on or beyond the edges of the checks.
const VALUES: &[&str] = &[
    "0",
    "-0.0",
    "1",
    "-1",
    "0.5",
    "1e-9",
    "1e-300",
    "5e-324",
    "1e308",
    "-1e308",
    "1.7e308",
    "nan",
    "inf",
    "-inf",
    "255",
    "256",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "1e12",
    "0.0028",
    "\"x\"",
    "\"\"",
    "\"static\"",
    "\"paper\"",
    "\"csc\"",
    "\"vsc\"",
    "true",
    "false",
    "[]",
    "[1]",
    "[1, 2, 4, 5]",
    "[1e308, -1e308]",
    "[-1.7e308, 1.7e308]",
    "[0, 0, 0]",
    "{}",
];

/// Keys of every section, and some that exist nowhere.
const KEYS: &[&str] = &[
    "name",
    "seed",
    "v_ref",
    "capacitance",
    "id",
    "position",
    "capacity",
    "bus",
    "droop",
    "mode",
    "online",
    "power",
    "mean",
    "std",
    "min",
    "max",
    "p_abs",
    "policy",
    "static",
    "range",
    "loss",
    "secondary",
    "primary_period",
    "secondary_period",
    "tertiary_period",
    "kp_primary",
    "current_filter",
    "slot",
    "bits",
    "symbol",
    "amplitude",
    "guard",
    "target_pc",
    "discovery",
    "noise",
    "protocol",
    "recovery_rounds",
    "recovery_window",
    "duration",
    "at",
    "kind",
    "load",
    "center",
    "radius",
    "until",
    "der",
    "from",
    "to",
    "resistance",
    "inductance",
    "bogus",
    "",
];

/// Whole lines to insert.
const LINES: &[&str] = &[
    "[[der]]",
    "[grid]",
    "[[grid.bus]]",
    "[[grid.line]]",
    "[[load]]",
    "[demand]",
    "[generation]",
    "[selection]",
    "[wireless]",
    "[control]",
    "[powertalk]",
    "[run]",
    "[[event]]",
    "id = 1",
    "id = 300",
    "bus = \"b\"",
    "kind = \"join\"",
    "kind = \"trip\"",
    "kind = \"jam\"",
    "der = 1",
    "policy = \"static\"",
    "static = [1]",
    "online = false",
    "mode = \"vsc\"",
    "mode = \"csc\"",
    "protocol = \"paper\"",
    "[",
    "]]",
    "\"",
    "x = ",
    "= 1",
    "#",
    "é = 1",
    "\u{0}",
];

#[derive(Clone, Debug)]
pub enum Mutation {
    /// Replace the value of the `key = value` line at (index mod lines).
    Value(usize, &'static str),
    /// Replace the key of that line.
    Key(usize, &'static str),
    Delete(usize),
    /// Copy a line to another place.
    Duplicate(usize, usize),
    Swap(usize, usize),
    Insert(usize, &'static str),
    /// Replace one character (index mod chars) by another.
    Char(usize, char),
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    let any_of = |pool: &'static [&'static str]| proptest::sample::select(pool);
    prop_oneof![
        6 => (any::<usize>(), any_of(VALUES)).prop_map(|(i, v)| Mutation::Value(i, v)),
        2 => (any::<usize>(), any_of(KEYS)).prop_map(|(i, k)| Mutation::Key(i, k)),
        2 => any::<usize>().prop_map(Mutation::Delete),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::Duplicate(i, j)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::Swap(i, j)),
        1 => (any::<usize>(), any_of(LINES)).prop_map(|(i, l)| Mutation::Insert(i, l)),
        1 => (any::<usize>(), any::<char>()).prop_map(|(i, c)| Mutation::Char(i, c)),
    ]
}

/// A base ([`bases`]) by name with 1 to `most - 1` mutations applied.
pub fn mutated(most: usize) -> impl Strategy<Value = (&'static str, String)> {
    (
        any::<proptest::sample::Index>(),
        proptest::collection::vec(mutation(), 1..most),
    )
        .prop_map(|(base, mutations)| {
            let (name, text) = base.get(bases());
            (name.as_str(), mutate(text, &mutations))
        })
}

/// `text` with the mutations applied in order.
pub fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for m in mutations {
        let n = lines.len().max(1);
        match *m {
            Mutation::Value(i, v) | Mutation::Key(i, v) => {
                // the i-th `key = value` line, counted cyclically
                let assignments: Vec<usize> = (0..lines.len())
                    .filter(|&k| lines[k].contains('='))
                    .collect();
                if assignments.is_empty() {
                    continue;
                }
                let k = assignments[i % assignments.len()];
                let (key, value) = lines[k].split_once('=').expect("has =");
                lines[k] = match m {
                    Mutation::Value(..) => format!("{key}= {v}"),
                    _ => format!("{v} ={value}"),
                };
            }
            Mutation::Delete(i) if !lines.is_empty() => {
                lines.remove(i % n);
            }
            Mutation::Duplicate(i, j) if !lines.is_empty() => {
                let l = lines[i % n].clone();
                lines.insert(j % (n + 1), l);
            }
            Mutation::Swap(i, j) if !lines.is_empty() => lines.swap(i % n, j % n),
            Mutation::Insert(i, l) => lines.insert(i % (n + 1), l.to_owned()),
            Mutation::Char(i, c) => {
                let mut chars: Vec<char> = lines.join("\n").chars().collect();
                if !chars.is_empty() {
                    let k = i % chars.len();
                    chars[k] = c;
                }
                lines = chars
                    .into_iter()
                    .collect::<String>()
                    .lines()
                    .map(str::to_owned)
                    .collect();
            }
            _ => {}
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out
}
