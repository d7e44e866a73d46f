//! How many cases the property-based fuzz tests of every sdmg crate run (docs/security.md,
//! "Robustness of the decoders (fuzzing)").
//!
//! The count comes from the environment variable [`CASES_VAR`] (`SDMG_FUZZ_CASES`), so that
//! CI runs a short pass ([`DEFAULT_CASES`] per target) and a long run is one command:
//! `SDMG_FUZZ_CASES=1000000 cargo test --release fuzz_`.

/// The environment variable that sets the number of cases per fuzz target.
pub const CASES_VAR: &str = "SDMG_FUZZ_CASES";

/// Cases per fuzz target when [`CASES_VAR`] is not set: small, for CI's budget.
pub const DEFAULT_CASES: u32 = 256;

/// The number of cases per fuzz target: [`CASES_VAR`] when set to a whole number >= 1,
/// else [`DEFAULT_CASES`].
///
/// # Panics
/// When the variable is set but is not a whole number in `1 ..= u32::MAX`: a long run asked
/// for must not silently run the short one.
pub fn cases() -> u32 {
    match std::env::var(CASES_VAR) {
        Err(std::env::VarError::NotPresent) => DEFAULT_CASES,
        Ok(s) => match s.trim().parse::<u32>() {
            Ok(n) if n >= 1 => n,
            _ => panic!(
                "{CASES_VAR}={s:?} is not a whole number of cases in 1 ..= {}",
                u32::MAX
            ),
        },
        Err(e) => panic!("{CASES_VAR} is not readable: {e}"),
    }
}
