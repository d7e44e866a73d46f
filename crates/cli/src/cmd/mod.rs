//! One module per subcommand.

pub mod example;
pub mod experiment;
pub mod fmu;
pub mod main_job;
pub mod ptch;
pub mod report;
pub mod schema;
pub mod select;
pub mod simulate;

use crate::error::{CliError, Result};
use sdmg_sim::scenario::{Scenario, Validated};
use std::path::Path;

/// Reads and validates a scenario file for a command that runs no power-talk channel; every
/// failure is an input error (exit 2). Its warnings go to stderr, one `warning: file:line:
/// key: message` each.
pub fn load_scenario(path: &Path) -> Result<Scenario> {
    Ok(warned(Validated::from_path(path)?))
}

/// As [`load_scenario`], for a command that simulates: a DVSSS channel that does not fit the
/// tertiary period is an input error at the file's line (`sdmg_sim::fit`).
pub fn load_runnable(path: &Path) -> Result<Scenario> {
    let validated = Validated::from_path(path)?;
    validated.check_channel()?;
    Ok(warned(validated))
}

/// The scenario, once its warnings are on stderr.
pub fn warned(validated: Validated) -> Scenario {
    for w in &validated.warnings {
        eprintln!("warning: {w}");
    }
    validated.scenario
}

/// Serializes `value` as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize + ?Sized>(value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(CliError::run)?;
    println!("{text}");
    Ok(())
}

/// The interval between recorded rows [s]: `given` if it is at least one primary period `h`
/// (else an input error), or `default` (lengthened to `h`, with a note on stderr, when a step
/// is longer: a default is never an error).
pub fn record_interval(given: Option<f64>, default: f64, h: f64) -> Result<f64> {
    match given {
        Some(x) if x.is_finite() && x >= h => Ok(x),
        Some(x) => Err(CliError::input(format!(
            "--record-every must be a duration of at least one primary period ({h} s), got {x}"
        ))),
        None if default >= h => Ok(default),
        None => {
            eprintln!(
                "note: recording every primary period, {h} s (the default --record-every, \
                 {default} s, is shorter than a step)"
            );
            Ok(h)
        }
    }
}
