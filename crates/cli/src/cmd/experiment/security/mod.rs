//! `sdmg experiment security`: the attack × defence matrix on the scenario, N runs per cell,
//! reduced to `result.json`, `security.csv` (one row per cell), `runs.csv` (one row per cell
//! run), `aim.{csv,png,svg}` (how often
//! each attack reached its aim, per defence), and per attack the time series of its worst run
//! without a defence and with the strongest one, re-simulated with recording:
//! `worst/ATTACK/DEFENCE/{summary.json,voltage.*,currents.*}`.

mod plots;

use super::files::TableFormat;
use crate::error::{CliError, Result};
use crate::plot;
use crate::table::{Table, compact_set};
use sdmg_experiments::MAX_INDEX;
use sdmg_experiments::pipeline::SecurityRun;
use sdmg_experiments::security::SecurityMatrix;
use sdmg_experiments::security::result::{SecurityOutput, Share, Spread};
use std::path::Path;

#[derive(clap::Args, Debug)]
pub struct Sizes {
    /// N, runs per cell: each draws the run seed, the target DER (among the static set) and
    /// the attack's start; 10 take about 30 s on the case study on 2 cores
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = clap::value_parser!(u64).range(1..=MAX_INDEX))]
    pub runs: u64,
}

/// What `wrote DIR: ` lists.
pub fn files() -> String {
    format!(
        "result.json, security.csv, runs.csv, aim.{{csv,png,svg}}, and per attack \
         worst/ATTACK/{{none,{}}}/ with summary.json, voltage.{{csv,png,svg}}, \
         currents.{{csv,png,svg}}",
        SecurityMatrix::strongest()
    )
}

/// `aim.{png,svg}`, and the worst runs' files ([`plots::worst_runs`]).
pub fn plots(run: &SecurityRun, dir: &Path, how: &TableFormat) -> Result<()> {
    plot::save(&plots::aim(&run.output), dir, "aim").map_err(CliError::run)?;
    plots::worst_runs(&run.worst, dir, how)
}

/// `count/of`, or `-` without an aim.
pub(super) fn fraction(f: Option<&Share>) -> String {
    f.map_or("-".into(), |f| format!("{}/{}", f.count, f.of))
}

/// `mean / max` of a spread with `digits` decimals, or `-`.
pub(super) fn spread(s: Option<&Spread>, digits: usize) -> String {
    s.map_or("-".into(), |s| {
        format!("{:.digits$} / {:.digits$}", s.mean, s.max)
    })
}

pub fn describe(out: &SecurityOutput) -> String {
    let r = &out.result;
    let mut s = format!(
        "Security matrix on '{}': {} attacks × {} defences, {} runs per cell of {} s ({} \
         policy), seed {}; targets drawn from V = {}\n",
        r.scenario,
        r.attacks.len(),
        r.defences.len(),
        r.runs,
        r.duration,
        r.policy,
        r.seed,
        compact_set(&r.static_set)
    );
    s.push_str(&format!(
        "  aim: a voltage attack's, a bus more than {:.2} V from v_ref at the run's end; a \
         sharing attack's, J^sc > {} A at the end of some period; |Δv| over {}..{} s\n",
        r.thresholds.voltage, r.thresholds.j_sc, r.window[0], r.window[1]
    ));
    let mut t = Table::new([
        "attack",
        "defence",
        "aim",
        "v moved",
        "J^sc > 1 A",
        "max |Δv| [V]",
        "end |Δv| [V]",
        "max J^sc [A]",
        "rejected",
        "flagged runs",
        "target flagged",
    ]);
    for c in &r.cells {
        let max_j = c.j_sc.iter().filter_map(|p| p.j_sc).fold(None, |m, s| {
            Some(m.map_or(s, |m: Spread| Spread {
                runs: m.runs,
                mean: m.mean.max(s.mean),
                max: m.max.max(s.max),
            }))
        });
        t.row([
            c.attack.clone(),
            c.defence.clone(),
            fraction(c.aim.as_ref()),
            fraction(Some(&c.voltage_moved)),
            fraction(Some(&c.sharing_broken)),
            spread(c.max_deviation.as_ref(), 2),
            spread(c.end_deviation.as_ref(), 2),
            max_j.map_or("-".into(), |s| format!("{:.3}", s.max)),
            format!("{}/{}", c.rejected.total(), c.rejected.injected),
            c.flagged_runs.to_string(),
            c.target_flagged.map_or("-".into(), |n| n.to_string()),
        ]);
    }
    s.push_str(&t.render());
    s.push_str(
        "  (aim, v moved, J^sc > 1 A: runs, of those that finished; |Δv|: mean / max over the \
         runs; rejected: refused / injected datagrams)\n",
    );
    let alarms: Vec<String> = r
        .false_alarms
        .iter()
        .map(|f| format!("{} {}", f.defence, fraction(Some(&f.periods))))
        .collect();
    s.push_str(&format!(
        "  false alarms (attack-free periods with a DER flagged): {}\n",
        alarms.join(", ")
    ));
    let failed: usize = r.cells.iter().map(|c| c.failed_runs.len()).sum();
    if failed > 0 {
        s.push_str(&format!(
            "  {failed} simulations stopped early (numerical blow-up); see result.json\n"
        ));
    }
    s
}
