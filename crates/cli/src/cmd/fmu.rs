//! `sdmg fmu`: the FMI 2.0 co-simulation FMU of a scenario's cyber layer.

use super::load_runnable;
use crate::error::{CliError, Result};
use sdmg_fmu::package::{self, library_file_name};
use sdmg_sim::scenario::{CASE_STUDY, Scenario};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML); the embedded case study without it
    scenario: Option<PathBuf>,
    /// The .fmu to write (replaced whole if it exists)
    #[arg(long, default_value = "grid-control.fmu")]
    out: PathBuf,
    /// The FMU's binary (libsdmg_fmu.so); by default the one beside this executable, built
    /// by `cargo build --release`
    #[arg(long)]
    library: Option<PathBuf>,
}

pub fn run(args: &Args) -> Result<()> {
    let (text, scenario) = match &args.scenario {
        Some(path) => {
            let scenario = load_runnable(path)?;
            let text = std::fs::read_to_string(path)
                .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
            (text, scenario)
        }
        None => (CASE_STUDY.to_string(), Scenario::case_study()),
    };
    let library = match &args.library {
        Some(path) => path.clone(),
        None => beside_executable()?,
    };
    let contents = package::write(&args.out, &text, &scenario, &library).map_err(|e| match e {
        package::PackageError::Scenario(m) => CliError::input(format!(
            "{}: {m}",
            args.scenario
                .as_deref()
                .map_or("the case study".into(), |p| p.display().to_string())
        )),
        e => CliError::run(e),
    })?;
    println!(
        "wrote {}: FMI 2.0 co-simulation, {} DERs, step T^pc = {} s, binary {}",
        args.out.display(),
        scenario.ders.len(),
        scenario.control.primary_period,
        contents.binary_path
    );
    println!(
        "inputs per DER: der<id>.v [V], der<id>.i [A]; outputs: der<id>.i_cmd [A], der<id>.v_star [V], der<id>.mode, der<id>.capacity [W]; docs/fmu.md"
    );
    Ok(())
}

/// The FMU's binary next to the running `sdmg` (cargo puts both in target/<profile>/).
fn beside_executable() -> Result<PathBuf> {
    let exe = std::env::current_exe().map_err(CliError::run)?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let name = library_file_name();
    // A test binary runs from target/<profile>/deps.
    for candidate in [dir.join(&name), dir.join("..").join(&name)] {
        if candidate.is_file() {
            return Ok(candidate);
        }
    }
    Err(CliError::run(format!(
        "the FMU's binary {name} is not beside {}: build it with `cargo build --release -p \
         sdmg-fmu`, or give --library PATH",
        exe.display()
    )))
}
