//! The matrix's CSV tables: one row per cell, one per cell run, and the data of the aim plot.

use crate::cmd::experiment::files::{Csv, num, set_label};
use sdmg_sim::experiment::security::SecurityMatrix;
use sdmg_sim::experiment::security::matrix::ATTACKS;
use sdmg_sim::experiment::security::result::{SecurityOutput, Spread, reached};

fn opt_num(x: Option<f64>) -> String {
    x.map_or(String::new(), num)
}

fn mean(s: &Option<Spread>) -> String {
    opt_num(s.map(|s| s.mean))
}

fn max(s: &Option<Spread>) -> String {
    opt_num(s.map(|s| s.max))
}

/// `security.csv`: per cell its runs, aim, deviations [V], J^sc per period (mean and max
/// [A]), refusals by kind, flags and worst run; empty cells for what it has not.
pub fn cells(out: &SecurityOutput) -> Csv {
    let r = &out.result;
    let mut header: Vec<String> = [
        "attack",
        "defence",
        "runs",
        "failed_runs",
        "aim_reached",
        "aim_runs",
        "aim_fraction",
        "voltage_moved",
        "sharing_broken",
        "max_deviation_mean",
        "max_deviation_max",
        "end_deviation_mean",
        "end_deviation_max",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in 1..=r.periods_per_run {
        header.push(format!("j_sc_mean_{k}"));
        header.push(format!("j_sc_max_{k}"));
    }
    header.extend(
        [
            "injected",
            "bad_tag",
            "replayed",
            "malformed",
            "unknown_sender",
            "flagged_runs",
            "flagged_periods",
            "target_flagged",
            "flagged",
            "worst_run",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut csv = Csv::new(&header);
    for c in &r.cells {
        let mut row = vec![
            c.attack.clone(),
            c.defence.clone(),
            r.runs.to_string(),
            c.failed_runs.len().to_string(),
            c.aim.map_or(String::new(), |a| a.count.to_string()),
            c.aim.map_or(String::new(), |a| a.of.to_string()),
            opt_num(c.aim.and_then(|a| a.fraction)),
            c.voltage_moved.count.to_string(),
            c.sharing_broken.count.to_string(),
            mean(&c.max_deviation),
            max(&c.max_deviation),
            mean(&c.end_deviation),
            max(&c.end_deviation),
        ];
        for p in &c.j_sc {
            row.push(mean(&p.j_sc));
            row.push(max(&p.j_sc));
        }
        let x = &c.rejected;
        row.extend([
            x.injected.to_string(),
            x.bad_tag.to_string(),
            x.replayed.to_string(),
            x.malformed.to_string(),
            x.unknown_sender.to_string(),
            c.flagged_runs.to_string(),
            c.flagged_periods.to_string(),
            c.target_flagged.map_or(String::new(), |n| n.to_string()),
            c.flagged
                .iter()
                .map(|f| format!("{}:{}", f.der, f.runs))
                .collect::<Vec<_>>()
                .join(" "),
            c.worst_run.map_or(String::new(), |w| w.to_string()),
        ]);
        csv.row(row);
    }
    csv
}

/// `aim.csv`: `attack,defence,reached,runs,fraction` for the cells of the attacks (the plot).
pub fn aim(out: &SecurityOutput) -> Csv {
    let mut csv = Csv::new(&["attack", "defence", "reached", "runs", "fraction"]);
    for c in &out.result.cells {
        if let Some(a) = c.aim {
            csv.row([
                c.attack.clone(),
                c.defence.clone(),
                a.count.to_string(),
                a.of.to_string(),
                opt_num(a.fraction),
            ]);
        }
    }
    csv
}

/// `runs.csv`: one row per cell run, in index order: its draw, V at the run's end and
/// whether the target was in it, and its figures.
pub fn runs(m: &SecurityMatrix, out: &SecurityOutput) -> Csv {
    let v_ref = out.result.v_ref;
    let mut csv = Csv::new(&[
        "attack",
        "defence",
        "run",
        "seed",
        "target",
        "start",
        "final_v",
        "target_vsc_at_end",
        "aim_reached",
        "max_deviation",
        "end_deviation",
        "max_j_sc",
        "injected",
        "refused",
        "flagged",
        "error",
    ]);
    for r in &out.runs {
        let d = m.draw(r.run);
        let f = &r.figures;
        let aim = ATTACKS
            .iter()
            .find(|a| a.name == r.attack)
            .and_then(|a| reached(a.aim, f, v_ref));
        csv.row([
            r.attack.clone(),
            r.defence.clone(),
            r.run.to_string(),
            d.seed.to_string(),
            d.target.to_string(),
            num(d.start),
            f.periods
                .last()
                .map_or(String::new(), |p| set_label(&p.vsc)),
            f.periods
                .last()
                .map_or(String::new(), |p| p.vsc.contains(&d.target).to_string()),
            aim.map_or(String::new(), |x| x.to_string()),
            opt_num(f.max_deviation(v_ref)),
            opt_num(f.end_deviation),
            opt_num(f.max_j_sc()),
            f.rejected.injected.to_string(),
            f.rejected.total().to_string(),
            set_label(&f.flagged()),
            f.error.clone().unwrap_or_default(),
        ]);
    }
    csv
}
