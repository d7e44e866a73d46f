//! `sdmg select`: the voltage-source set of a scenario.

use super::{print_json, warned};
use crate::error::{CliError, Result};
use crate::table::{Table, compact_set};
use sdmg_agent::selection::{Fixed, Problem, Selection};
use sdmg_sim::scenario::{Scenario, Validated};
use sdmg_sim::selection::{SelectOutput, link_ids, robust_alternative, select_nominal};
use sdmg_sim::wireless::components;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML); `sdmg example` prints one to start from
    scenario: PathBuf,
    /// Use the paper's exhaustive Alg. 1 instead of the fast exact search (same answer, slower)
    #[arg(long)]
    exhaustive: bool,
    /// Print one JSON object (keys: vsc, j_cq, feasible, optimal, size_bound, j_cq_bound,
    /// links, and robust: the set of DVSSS's robust rule, or null when the scenario does not
    /// use it) instead of the table
    #[arg(long)]
    json: bool,
}

pub fn run(args: &Args) -> Result<()> {
    // Selection runs no power-talk channel: one that would not fit is only a warning.
    let mut validated = Validated::from_path(&args.scenario)?;
    validated.warn_channel();
    let scenario = warned(validated);
    let (problem, chosen) = select_nominal(&scenario, args.exhaustive)
        .map_err(|e| CliError::input(format!("{}: {e}", args.scenario.display())))?;
    if args.json {
        print_json(&SelectOutput::new(&scenario, &problem, &chosen))
    } else {
        print!("{}", describe(&scenario, &problem, &chosen));
        Ok(())
    }
}

/// The wireless subgraphs as id sets, in order of their smallest id.
pub fn subgraphs(problem: &Problem) -> Vec<Vec<u32>> {
    components(problem.ids.len(), &problem.links)
        .into_iter()
        .map(|c| c.into_iter().map(|i| problem.ids[i]).collect())
        .collect()
}

pub fn describe(scenario: &Scenario, problem: &Problem, s: &Selection) -> String {
    let groups = subgraphs(problem);
    let mut out = format!(
        "Scenario '{}': {} DERs, {} wireless links (range ρ = {} m), subgraphs {}\n",
        scenario.name,
        problem.ids.len(),
        link_ids(problem).len(),
        scenario.wireless.range,
        groups
            .iter()
            .map(|g| compact_set(g))
            .collect::<Vec<_>>()
            .join(" ")
    );
    out.push_str(&format!(
        "Demand P_d ~ N(μ = {} W, σ = {} W), p_abs = {}\n\n",
        problem.demand.mean, problem.demand.std, problem.p_abs
    ));
    let mut t = Table::new(["DER", "P_M [W]", "requested", "subgraph", "selected"]);
    for (i, id) in problem.ids.iter().enumerate() {
        let group = groups
            .iter()
            .position(|g| g.contains(id))
            .map_or(0, |g| g + 1);
        let requested = match problem.fixed[i] {
            Fixed::Auto => "auto",
            Fixed::Vsc => "vsc",
            Fixed::Csc => "csc",
        };
        let mode = if s.vsc.contains(id) { "VSC" } else { "CSC" };
        t.row([
            id.to_string(),
            format!("{:.1}", problem.capacity[i]),
            requested.to_string(),
            group.to_string(),
            mode.to_string(),
        ]);
    }
    out.push_str(&t.render());
    let verdict = if s.feasible {
        format!("J^cq < p_abs = {}", problem.p_abs)
    } else {
        format!(
            "no connected set reaches J^cq < p_abs = {}; this is the lowest J^cq",
            problem.p_abs
        )
    };
    out.push_str(&format!(
        "\nVSC set V = {}   J^cq = {:.3e}   ({verdict})\n",
        compact_set(&s.vsc),
        s.j_cq
    ));
    if let Some(r) = robust_alternative(scenario, problem).filter(|r| r != s) {
        out.push_str(&format!(
            "DVSSS's robust rule ([selection] robust) takes V = {}   J^cq = {:.3e} instead: \
             the set above splits when one of its members leaves\n",
            compact_set(&r.vsc),
            r.j_cq
        ));
    }
    out
}
