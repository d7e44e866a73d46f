//! `sdmg schema`: the JSON Schema of the scenario format, for TOML editors (docs/scenario.md,
//! "Editor support"); generated from the library's types, so it always matches this `sdmg`.

use crate::error::{CliError, Result};
use std::fs;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Write the schema to FILE instead of stdout (e.g. scenario.schema.json)
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

pub fn run(args: &Args) -> Result<()> {
    let text = text()?;
    match &args.out {
        None => {
            print!("{text}");
            Ok(())
        }
        Some(path) => fs::write(path, &text)
            .map_err(|e| CliError::run(format!("cannot write {}: {e}", path.display()))),
    }
}

/// The schema as pretty JSON with a final newline: the bytes of `docs/scenario.schema.json`.
fn text() -> Result<String> {
    let mut text =
        serde_json::to_string_pretty(&sdmg_sim::scenario::json_schema()).map_err(CliError::run)?;
    text.push('\n');
    Ok(text)
}
