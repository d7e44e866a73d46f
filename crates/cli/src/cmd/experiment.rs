//! `sdmg experiment`: the paper's Monte-Carlo experiments on the voltage-source-set
//! selection, its attack runs, the fault campaign and the attack × defence matrix, written to
//! a directory as
//! `result.json`, CSV tables and PNG/SVG plots.
//!
//! The computation, from the scenario to the output, is `sdmg_experiments`' pipeline; here
//! are the flags, the progress bar and the writers of the output files.

pub mod attack;
mod campaign;
pub mod files;
mod merge;
mod realizations;
mod security;
mod sweep;
mod topologies;

use crate::error::Result;
use sdmg_experiments::Request;
use sweep::Args as SweepCommand;

pub use files::write_text;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand, Debug)]
enum Command {
    /// Fig. 9: DVSSS over N draws of the capacities P_M on the scenario's wireless graph,
    /// against the static set: histogram of the selected sets, P(J^cq < x)
    Realizations(SweepCommand<sweep::RealizationsArg>),
    /// Fig. 10: G wireless layouts (1: the scenario's, others random in its area), N draws
    /// of P_M and P_d on each: boxplots of J^cq for the most frequent set and for DVSSS
    Topologies(SweepCommand<topologies::Sizes>),
    /// Figs. 7–8, Table III: the static set without and with the jammer, DVSSS with it:
    /// PCC voltage and DER currents over time, J^cq and J^sc per period
    Attack(attack::Args),
    /// The fault campaign: N random variants of the scenario (jammer, packet loss, load
    /// steps, trips), each simulated with DVSSS and with the static set: agreement, J^sc,
    /// bus-voltage band per period
    Campaign(SweepCommand<campaign::Sizes>),
    /// The attack × defence matrix: every attack (none, jam, forge-v, forge-i, replay,
    /// insider-v) against every defence (none, auth, auth+resilient, all), N runs per cell:
    /// bus-voltage deviation, J^sc per period, aim reached, packets refused, DERs flagged
    Security(SweepCommand<security::Sizes>),
    /// Combine the shard files of one `--shard K/N` sweep into the result of a single run
    Merge(merge::Args),
}

pub fn run(args: &Args) -> Result<()> {
    match &args.command {
        Command::Realizations(a) => {
            let realizations = a.sizes.realizations;
            sweep::run(Request::Realizations { realizations }, &a.sweep)
        }
        Command::Topologies(a) => {
            let (graphs, realizations) = (a.sizes.graphs, a.sizes.n.realizations);
            let request = Request::Topologies {
                graphs,
                realizations,
            };
            sweep::run(request, &a.sweep)
        }
        Command::Attack(a) => attack::run(a),
        Command::Campaign(a) => {
            let request = Request::Campaign {
                runs: a.sizes.runs,
                duration: a.sizes.duration,
                trips: !a.sizes.no_trips,
            };
            match a.sizes.export_run {
                Some(k) => campaign::export_run(&request, a.sizes.runs, &a.sweep, k),
                None => sweep::run(request, &a.sweep),
            }
        }
        Command::Security(a) => sweep::run(Request::Security { runs: a.sizes.runs }, &a.sweep),
        Command::Merge(a) => merge::run(a),
    }
}
