//! Fuzz targets of the scenario parser: random bytes, random text, and valid scenarios (the
//! case study and every `examples/*.toml`) with values, keys and lines mutated. Whatever the
//! input, parsing never panics and gives a scenario or a [`ScenarioError`] that names the
//! file; a validation error ([`ErrorKind::Invalid`]) names the line and the key too. Cases per
//! target: `sdmg_agent::fuzz::cases()` (`SDMG_FUZZ_CASES`, default 256).

#[path = "common/mutation.rs"]
mod mutation;
use mutation::mutated;
use proptest::prelude::*;
use sdmg_sim::scenario::{CASE_STUDY, ErrorKind, Scenario, ScenarioError};

/// The properties of any outcome of parsing `input` named `origin`.
fn check(
    origin: &str,
    input: &str,
    outcome: Result<Scenario, ScenarioError>,
) -> Result<(), TestCaseError> {
    let Err(e) = outcome else {
        return Ok(());
    };
    let shown = e.to_string();
    prop_assert!(
        shown.starts_with(origin),
        "`{shown}` does not name {origin}"
    );
    prop_assert_eq!(e.origin(), origin);
    prop_assert!(!shown.contains('\n'), "not one line: {}", shown);
    // Only what the whole file lacks, a `[[der]]`, has no line to point at.
    let whole_file = e.message().starts_with("no [[der]] entry");
    if e.kind() == ErrorKind::Invalid && !whole_file {
        prop_assert!(
            e.line().is_some() && e.key().is_some(),
            "a validation error without its line or key: `{}`\n--- input:\n{}",
            shown,
            input
        );
        prop_assert!(e.snippet().is_some());
    }
    prop_assert!(
        e.key().is_some() || e.kind() != ErrorKind::Invalid,
        "no key: {}",
        shown
    );
    Ok(())
}

fn config() -> ProptestConfig {
    ProptestConfig::with_cases(sdmg_agent::fuzz::cases())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn fuzz_scenario_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let shown = String::from_utf8_lossy(&bytes).into_owned();
        let outcome = Scenario::from_bytes(bytes, "bytes.toml");
        check("bytes.toml", &shown, outcome)?;
    }

    #[test]
    fn fuzz_scenario_text(text in "\\PC{0,300}") {
        check("text.toml", &text, Scenario::from_toml_str(&text, "text.toml"))?;
    }

    #[test]
    fn fuzz_scenario_mutated((name, mutated) in mutated(5)) {
        check(name, &mutated, Scenario::from_toml_str(&mutated, name))?;
    }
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
