//! `sdmg`: software-defined control of DC microgrids under cyber attack.

mod cmd;
mod error;
mod plot;
mod table;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Software-defined control of DC microgrids under cyber attack.
///
/// Without a subcommand, runs the main job on the embedded case study of the paper
/// (Danzi et al., "Software-Defined Microgrid Control for Resilience Against Cyber Attacks").
#[derive(Parser, Debug)]
#[command(name = "sdmg", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the embedded case-study scenario (TOML): copy it and edit it.
    Example,
    /// The paper's experiments (Figs. 7–10), the fault campaign and the attack × defence
    /// matrix: result.json, CSVs, PNG/SVG plots.
    Experiment(cmd::experiment::Args),
    /// Write an FMI 2.0 co-simulation FMU of a scenario's cyber layer (agents, wireless, DVSSS).
    Fmu(cmd::fmu::Args),
    /// Dimension the power-talk channel (resilient or paper protocol): timing, fit, miss probability.
    Ptch(cmd::ptch::Args),
    /// Write DIR/report.html: the tables and figures of every experiment in DIR, self-contained.
    Report(cmd::report::Args),
    /// Print the JSON Schema of the scenario format, for TOML editors (taplo, Even Better TOML).
    Schema(cmd::schema::Args),
    /// Select the voltage-source set of a scenario (Alg. 1 with J^cq).
    Select(cmd::select::Args),
    /// Simulate a scenario in time; writes timeseries.csv and summary.json to --out.
    Simulate(cmd::simulate::Args),
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    let result = match cli.command {
        None => cmd::main_job::run(),
        Some(Command::Example) => cmd::example::run(),
        Some(Command::Experiment(args)) => cmd::experiment::run(&args),
        Some(Command::Fmu(args)) => cmd::fmu::run(&args),
        Some(Command::Ptch(args)) => cmd::ptch::run(&args),
        Some(Command::Report(args)) => cmd::report::run(&args),
        Some(Command::Schema(args)) => cmd::schema::run(&args),
        Some(Command::Select(args)) => cmd::select::run(&args),
        Some(Command::Simulate(args)) => cmd::simulate::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sdmg: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// A reader that closes the pipe early (`sdmg … | head`) ends the process quietly, as it
/// does any Unix filter, instead of a panic on the next print: Rust ignores SIGPIPE by
/// default. Files written before are complete; one being written then is cut where it was.
#[cfg(unix)]
fn restore_sigpipe() {
    // SAFETY: called first thing in `main`, before any thread exists; SIG_DFL is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn restore_sigpipe() {}
