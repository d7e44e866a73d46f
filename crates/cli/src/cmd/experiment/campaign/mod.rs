//! `sdmg experiment campaign`: N random fault variants of the scenario, each simulated with
//! DVSSS and with the static set, reduced to `result.json`, `periods.csv` (run × period, both
//! policies), `runs.csv` and `load_steps.csv` (the drawn variants), and two plots with their
//! data: `cdf.{csv,png,svg}` (P(J^sc < x)) and `agreement.{csv,png,svg}` (by period).

mod plots;

use super::files;
use super::sweep::{self, SweepArgs};
use crate::error::{CliError, Result};
use crate::plot;
use crate::table::compact_set;
use sdmg_experiments::campaign::Campaign;
use sdmg_experiments::campaign::result::{CampaignOutput, Share};
use sdmg_experiments::{MAX_INDEX, Request};
use sdmg_sim::scenario::Policy;
use std::path::Path;

#[derive(clap::Args, Debug)]
pub struct Sizes {
    /// N, runs: variants of the scenario, each simulated with DVSSS and with the static set
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=MAX_INDEX))]
    pub runs: u64,
    /// Simulated time of every run [s], a whole number of tertiary periods [default: the
    /// scenario's [run] duration]
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Draw no DER trips (the other draws stay the same)
    #[arg(long)]
    pub no_trips: bool,
    /// Simulate nothing: write the two scenarios of run K (from 0) to DIR as
    /// run-K-dynamic.toml and run-K-static.toml, to simulate and plot that run on its own
    #[arg(long, value_name = "K")]
    pub export_run: Option<u64>,
}

/// `--export-run K`: run `k`'s scenario under each policy of the campaign `request` (of
/// `runs` runs), written to `dir`.
pub fn export_run(request: &Request, runs: u64, args: &SweepArgs, k: u64) -> Result<()> {
    let source = sweep::source(args.scenario.as_deref())?;
    if k >= runs {
        return Err(CliError::input(format!(
            "--export-run {k}: the campaign has runs 0..{} (--runs {runs})",
            runs - 1
        )));
    }
    let origin = source.origin.clone();
    let header = request
        .header(source, args.seed)
        .map_err(sweep::experiment_error)?;
    let campaign = Campaign::new(header, &origin).map_err(sweep::experiment_error)?;
    files::create_dir(&args.out)?;
    for (policy, name) in [(Policy::Dynamic, "dynamic"), (Policy::Static, "static")] {
        let path = args.out.join(format!("run-{k}-{name}.toml"));
        files::write_text(&path, &campaign.run_scenario(k, policy).to_toml())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// What `wrote DIR: ` lists.
pub const FILES: &str = "result.json, periods.csv, runs.csv, load_steps.csv, cdf.{csv,png,svg}, \
                         agreement.{csv,png,svg}";

/// `cdf.{png,svg}` and `agreement.{png,svg}`.
pub fn plots(out: &CampaignOutput, dir: &Path) -> Result<()> {
    plot::save(&plots::cdf(out), dir, "cdf").map_err(CliError::run)?;
    plot::save(&plots::agreement(out), dir, "agreement").map_err(CliError::run)?;
    Ok(())
}

/// `count/of (x %)`, or `count/0` when nothing was counted.
fn share(s: &Share) -> String {
    match s.fraction {
        Some(f) => format!("{}/{} ({:.1} %)", s.count, s.of, 100.0 * f),
        None => format!("{}/0", s.count),
    }
}

pub fn describe(out: &CampaignOutput) -> String {
    let r = &out.result;
    let mut s = format!(
        "Campaign on '{}': {} runs of {} s ({} tertiary periods), seed {}, trips {}; static V = {}\n",
        r.scenario,
        r.runs,
        r.duration,
        r.periods_per_run,
        r.seed,
        if r.trips { "on" } else { "off" },
        compact_set(&r.static_set)
    );
    let a = &r.agreement;
    s.push_str(&format!(
        "  DVSSS agreed in {} of the periods; right after a failed one in {}; {} undecided\n",
        share(&a.periods),
        share(&a.after_failure),
        a.undecided
    ));
    s.push_str(&format!(
        "  with headroom (>= {:.0} W spare during the channel): agreed in {}, every DER a VSC in {}; \
         no headroom in {} periods\n",
        r.thresholds.symbol_power,
        share(&a.with_headroom),
        a.all_vsc_with_headroom,
        a.no_headroom
    ));
    s.push_str(&format!(
        "  J^sc < {} A in carriable periods: DVSSS {}, static {}\n",
        r.thresholds.j_sc,
        share(&r.dynamic.carriable_j_sc_ok),
        share(&r.static_policy.carriable_j_sc_ok)
    ));
    s.push_str(&format!(
        "  DVSSS worse than static by > {} A in {}",
        r.thresholds.gap,
        share(&r.comparison.dynamic_worse)
    ));
    match r.comparison.largest_gap {
        Some(g) => s.push_str(&format!(
            "; largest gap {:.3} A (run {}, period {})\n",
            g.gap, g.run, g.period
        )),
        None => s.push('\n'),
    }
    s.push_str(&format!(
        "  every DER a VSC: DVSSS {} periods, static {}; collisions {} in {} periods; \
         missing DERs in {} periods; DERs flagged as implausible in {} periods, excluded \
         in {}\n",
        r.dynamic.all_vsc,
        r.static_policy.all_vsc,
        r.collisions.total,
        r.collisions.periods,
        r.missing.periods,
        r.flagged_periods,
        r.excluded_periods
    ));
    let band = |b: Option<[f64; 2]>| b.map_or("-".into(), |[lo, hi]| format!("{lo:.2}..{hi:.2} V"));
    s.push_str(&format!(
        "  bus voltage: DVSSS {}, static {}\n",
        band(r.dynamic.v_band),
        band(r.static_policy.v_band)
    ));
    let failed = r.dynamic.failed_runs.len() + r.static_policy.failed_runs.len();
    if failed > 0 {
        s.push_str(&format!(
            "  {} simulations stopped early (numerical blow-up): dynamic runs {:?}, static runs {:?}\n",
            failed, r.dynamic.failed_runs, r.static_policy.failed_runs
        ));
    }
    s
}
