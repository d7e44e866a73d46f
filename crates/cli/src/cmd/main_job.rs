//! The main job (`sdmg` without a subcommand): the paper's case study end to end.

use super::{experiment, ptch, report, select, simulate};
use crate::error::{CliError, Result};
use crate::table::compact_set;
use sdmg_agent::powertalk::dimensioning::{PtchParams, dimension};
use sdmg_sim::scenario::{CASE_STUDY, Policy, Protocol, Scenario};
use sdmg_sim::selection::select_nominal;
use sdmg_sim::{Options, run as simulate_run};
use std::path::Path;

/// Where the main job writes the attack experiment and the report, in the current directory.
pub const OUT: &str = "sdmg-out";

pub fn run() -> Result<()> {
    let scenario = Scenario::from_toml_str(CASE_STUDY, "<embedded case study>")
        .map_err(|e| CliError::run(format!("the embedded case study is invalid: {e}")))?;
    println!("sdmg — software-defined DC microgrid control, on the paper's case study");
    println!("(`sdmg example` prints the scenario; `sdmg --help` lists the commands)\n");

    let (problem, chosen) = select_nominal(&scenario, false)
        .map_err(|e| CliError::input(format!("<embedded case study>: {e}")))?;
    print!("{}", select::describe(&scenario, &problem, &chosen));

    println!();
    if scenario.powertalk.protocol == Protocol::Resilient {
        // The channel the simulation below runs; the paper's for comparison.
        println!("The power-talk channel of the simulation (resilient protocol, the default):");
        print!(
            "{}",
            ptch::describe_resilient(&ptch::resilient_of(&scenario)?)
        );
        println!("\nThe paper protocol's, for comparison (`[powertalk] protocol = \"paper\"`):");
    }
    let own = ptch::params_of(&scenario);
    let d = dimension(&own).map_err(CliError::run)?;
    print!("{}", ptch::describe(&own, &d));
    println!();
    let mesh = PtchParams {
        edges: own.ders * own.ders.saturating_sub(1) / 2,
        ..own
    };
    let d = dimension(&mesh).map_err(CliError::run)?;
    println!("As dimensioned in the paper, for a full mesh:");
    print!("{}", ptch::describe(&mesh, &d));

    // The paper's Table III: the static set and DVSSS under the jammer that isolates DER 2.
    let mut fixed = scenario.clone();
    fixed.selection.policy = Policy::Static;
    let set = fixed.selection.fixed_set().unwrap_or(&[]).to_vec();
    println!(
        "\nSimulation: {} s, DER 2 jammed from 5 s, a load step mid-period; static V = {} \
         against DVSSS over power talk",
        scenario.run.duration,
        compact_set(&set)
    );
    let run = |s: &Scenario| {
        simulate_run(s, &Options::default(), std::io::sink(), &mut |_, _| {}).map_err(CliError::run)
    };
    let (stat, dynamic) = (run(&fixed)?, run(&scenario)?);
    print!("{}", simulate::comparison_table(&stat, &dynamic));
    println!(
        "(J^sc [A] at the end of each period: the jammed VSC cannot share under the static set; \
         DVSSS moves the set away from it)"
    );

    // The attack experiment (Figs. 7–8) and the HTML report, as files.
    let out = Path::new(OUT);
    let attack_dir = out.join("attack");
    experiment::attack::execute(
        &scenario,
        "<embedded case study>",
        &attack_dir,
        5e-3,
        &experiment::files::TableFormat::default(),
    )?;
    let html = report::write(out)?;
    println!(
        "\nwrote the attack experiment to {} (table.csv, result.json, plots per run) and the \
         report to {}",
        attack_dir.display(),
        html.display()
    );
    Ok(())
}
