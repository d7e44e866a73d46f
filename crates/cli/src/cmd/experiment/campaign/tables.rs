//! The campaign's CSV tables: one row per run × period with both policies, one row per run
//! with its drawn variant, the drawn load steps, and the data of the two plots.

use crate::cmd::experiment::files::{Csv, num, set_label};
use sdmg_sim::experiment::campaign::measure::{PeriodMeasure, PolicyRun};
use sdmg_sim::experiment::campaign::result::CampaignOutput;

fn opt_num(x: Option<f64>) -> String {
    x.map_or(String::new(), num)
}

fn opt_bool(x: Option<bool>) -> String {
    x.map_or(String::new(), |b| b.to_string())
}

/// The columns of one policy's period, prefixed `dynamic_` or `static_`.
const POLICY_COLUMNS: [&str; 8] = [
    "vsc",
    "j_cq",
    "j_sc",
    "v_min",
    "v_max",
    "load",
    "carriable",
    "all_vsc",
];

fn policy_cells(p: Option<&PeriodMeasure>) -> Vec<String> {
    match p {
        None => vec![String::new(); POLICY_COLUMNS.len()],
        Some(p) => vec![
            set_label(&p.vsc),
            num(p.j_cq),
            opt_num(p.j_sc),
            num(p.v_band[0]),
            num(p.v_band[1]),
            opt_num(p.load),
            p.carriable.to_string(),
            p.all_vsc.to_string(),
        ],
    }
}

fn period(run: &PolicyRun, k: u64) -> Option<&PeriodMeasure> {
    run.periods.iter().find(|p| p.index == k)
}

/// `periods.csv`: `run,period,agreed,collisions,missing,headroom`, then the policy columns of DVSSS
/// and of the static set; cells of a period a run did not reach are empty.
pub fn periods(out: &CampaignOutput) -> Csv {
    let mut header = vec![
        "run".to_string(),
        "period".into(),
        "agreed".into(),
        "collisions".into(),
        "missing".into(),
        "headroom".into(),
    ];
    for policy in ["dynamic", "static"] {
        header.extend(POLICY_COLUMNS.iter().map(|c| format!("{policy}_{c}")));
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut csv = Csv::new(&header);
    for r in &out.runs {
        for k in 0..out.result.periods_per_run {
            let d = period(&r.dynamic, k);
            let mut row = vec![
                r.index.to_string(),
                (k + 1).to_string(),
                opt_bool(d.and_then(|p| p.agreed)),
                d.and_then(|p| p.collisions)
                    .map_or(String::new(), |c| c.to_string()),
                d.and_then(|p| p.missing.as_deref())
                    .map_or(String::new(), set_label),
                opt_num(d.and_then(|p| p.headroom)),
            ];
            row.extend(policy_cells(d));
            row.extend(policy_cells(period(&r.static_policy, k)));
            csv.row(row);
        }
    }
    csv
}

/// Largest J^sc of a run's periods [A] (empty without any).
fn max_j_sc(run: &PolicyRun) -> String {
    opt_num(run.periods.iter().filter_map(|p| p.j_sc).reduce(f64::max))
}

/// `runs.csv`: each run's variant and a few of its results.
pub fn runs(out: &CampaignOutput) -> Csv {
    let mut csv = Csv::new(&[
        "run",
        "seed",
        "loss",
        "jam_x",
        "jam_y",
        "jam_radius",
        "jam_start",
        "load_steps",
        "trip_der",
        "trip_at",
        "rejoin_at",
        "agreed_periods",
        "dynamic_max_j_sc",
        "static_max_j_sc",
        "dynamic_error",
        "static_error",
    ]);
    for (v, r) in out.variants.iter().zip(&out.runs) {
        let trip = v.trip.as_ref();
        csv.row([
            v.index.to_string(),
            v.seed.to_string(),
            num(v.loss),
            num(v.jammer.center[0]),
            num(v.jammer.center[1]),
            num(v.jammer.radius),
            num(v.jammer.start),
            v.load_steps.len().to_string(),
            trip.map_or(String::new(), |t| t.der.to_string()),
            opt_num(trip.map(|t| t.at)),
            opt_num(trip.and_then(|t| t.rejoin)),
            r.dynamic
                .periods
                .iter()
                .filter(|p| p.agreed == Some(true))
                .count()
                .to_string(),
            max_j_sc(&r.dynamic),
            max_j_sc(&r.static_policy),
            r.dynamic.error.clone().unwrap_or_default(),
            r.static_policy.error.clone().unwrap_or_default(),
        ]);
    }
    csv
}

/// `load_steps.csv`: `run,at,load,power`, every drawn load step.
pub fn load_steps(out: &CampaignOutput) -> Csv {
    let mut csv = Csv::new(&["run", "at", "load", "power"]);
    for v in &out.variants {
        for s in &v.load_steps {
            csv.row([v.index.to_string(), num(s.at), s.load.clone(), num(s.power)]);
        }
    }
    csv
}

/// `cdf.csv`: `x,dynamic,static`, the empirical P(J^sc < x) of both policies.
pub fn cdf(out: &CampaignOutput) -> Csv {
    let mut csv = Csv::new(&["x", "dynamic", "static"]);
    for (k, &x) in out.cdf.x.iter().enumerate() {
        csv.row([
            num(x),
            num(out.cdf.dynamic[k]),
            num(out.cdf.static_policy[k]),
        ]);
    }
    csv
}

/// `agreement.csv`: `period,runs,agreed,fraction`.
pub fn agreement(out: &CampaignOutput) -> Csv {
    let mut csv = Csv::new(&["period", "runs", "agreed", "fraction"]);
    for p in &out.result.agreement.by_period {
        csv.row([
            p.period.to_string(),
            p.share.of.to_string(),
            p.share.count.to_string(),
            opt_num(p.share.fraction),
        ]);
    }
    csv
}
