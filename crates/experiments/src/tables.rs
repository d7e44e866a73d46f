//! The experiments' tables as typed [`Table`]s: what the CLI writes as `NAME.csv` (or
//! `NAME.parquet`) beside `result.json`, and what the Python package turns into DataFrames.
//!
//! Each experiment's output has a `tables` method returning `(NAME, table)` pairs in the
//! order the files are listed in docs/experiments.md. Every table starts as the empty table
//! of its schema (`tables.toml`, [`crate::schema::table_schema`]: its columns' names,
//! types, units and meanings), so the rows here fill in what the schema declares. Sets of
//! DER ids are strings (`{1, 2, 4}`, [`id_set`]); a value a row does not have (a period a
//! run did not reach, a J^sc of a period without one) is missing (`None`).

use super::campaign::measure::{PeriodMeasure, PolicyRun};
use super::campaign::result::CampaignOutput;
use super::realizations::RealizationsOutput;
use super::schema::empty_table;
use super::security::SecurityMatrix;
use super::security::matrix::ATTACKS;
use super::security::result::{SecurityOutput, Spread, reached};
use super::stats::Cdf;
use super::topologies::TopologiesOutput;
use sdmg_sim::table::{Cell, Table, id_set};

/// A list of named tables, in file order.
pub type Tables = Vec<(&'static str, Table)>;

impl RealizationsOutput {
    /// `histogram` (`set,count,frequency`: Fig. 9a), `cdf` (`x,dynamic,static`: Fig. 9b,
    /// P(J^cq < x)) and `samples` (`realization,vsc,j_cq_dynamic,j_cq_static`).
    pub fn tables(&self) -> Tables {
        let n = self.result.realizations as f64;
        let mut histogram = empty_table("realizations", "histogram", 0);
        for c in &self.histogram {
            histogram.row(vec![
                id_set(&c.set).into(),
                c.count.into(),
                (c.count as f64 / n).into(),
            ]);
        }
        let mut samples = empty_table("realizations", "samples", 0);
        for s in &self.samples {
            let d = &s.selected;
            samples.row(sample_row(
                [d.index.into()],
                &d.vsc,
                d.j_dynamic,
                s.j_static,
            ));
        }
        vec![
            ("histogram", histogram),
            ("cdf", cdf("realizations", &self.cdf)),
            ("samples", samples),
        ]
    }
}

/// A row of a `samples` table: the draw's `lead` cells, then `vsc,j_cq_dynamic,j_cq_static`
/// (the DVSSS set and `J^cq` of it and of the static set).
fn sample_row<const N: usize>(
    lead: [Cell; N],
    vsc: &[u32],
    j_dynamic: f64,
    j_static: f64,
) -> Vec<Cell> {
    let mut row = Vec::from(lead);
    row.extend([id_set(vsc).into(), j_dynamic.into(), j_static.into()]);
    row
}

/// `x,dynamic,static`: the empirical CDF of both policies on a grid, the `cdf` table of
/// `experiment`.
fn cdf(experiment: &str, c: &Cdf) -> Table {
    let mut t = empty_table(experiment, "cdf", 0);
    for (k, &x) in c.x.iter().enumerate() {
        t.row(vec![
            x.into(),
            c.dynamic[k].into(),
            c.static_policy[k].into(),
        ]);
    }
    t
}

impl TopologiesOutput {
    /// `boxplots` (per graph and policy: its static set, P(J^cq < p_abs) and the boxplot of
    /// J^cq, Fig. 10), `outliers` (`graph,policy,j_cq`), `layouts` (`graph,der,x,y` [m]) and
    /// `samples` (`graph,realization,p_d,vsc,j_cq_dynamic,j_cq_static`).
    pub fn tables(&self) -> Tables {
        let r = &self.result;
        let mut boxes = empty_table("topologies", "boxplots", 0);
        let mut outliers = empty_table("topologies", "outliers", 0);
        let mut layouts = empty_table("topologies", "layouts", 0);
        for (g, o) in r.per_graph.iter().zip(&self.outliers) {
            for (policy, p, extreme) in [
                ("static", &g.static_policy, &o.static_policy),
                ("dynamic", &g.dynamic, &o.dynamic),
            ] {
                let b = p.j_cq.expect("per-graph results carry a boxplot");
                let mut row: Vec<Cell> = vec![
                    g.graph.into(),
                    g.subgraphs.into(),
                    policy.into(),
                    id_set(&g.static_set).into(),
                    p.p_below_p_abs.into(),
                ];
                row.extend(
                    [
                        b.min,
                        b.whisker_low,
                        b.q1,
                        b.median,
                        b.q3,
                        b.whisker_high,
                        b.max,
                        b.mean,
                    ]
                    .map(Cell::from),
                );
                row.push(b.outliers.into());
                boxes.row(row);
                for &v in extreme {
                    outliers.row(vec![g.graph.into(), policy.into(), v.into()]);
                }
            }
            for (id, xy) in &g.positions.0 {
                // The keys are the DERs' ids as written by `graph_result` (numbers).
                layouts.row(vec![
                    g.graph.into(),
                    id.parse::<u64>().ok().into(),
                    xy[0].into(),
                    xy[1].into(),
                ]);
            }
        }
        let mut samples = empty_table("topologies", "samples", 0);
        for s in &self.rows {
            let lead = [s.graph.into(), s.realization.into(), s.p_d.into()];
            samples.row(sample_row(lead, &s.vsc, s.j_dynamic, s.j_static));
        }
        vec![
            ("boxplots", boxes),
            ("outliers", outliers),
            ("layouts", layouts),
            ("samples", samples),
        ]
    }
}

/// The `{policy}_` cells of one policy's period in `periods` (all missing for a period the
/// run did not reach).
fn policy_cells(p: Option<&PeriodMeasure>) -> Vec<Cell> {
    match p {
        None => vec![
            Cell::Str(None),
            Cell::F64(None),
            Cell::F64(None),
            Cell::F64(None),
            Cell::F64(None),
            Cell::F64(None),
            Cell::Bool(None),
            Cell::Bool(None),
        ],
        Some(p) => vec![
            id_set(&p.vsc).into(),
            p.j_cq.into(),
            p.j_sc.into(),
            p.v_band[0].into(),
            p.v_band[1].into(),
            p.load.into(),
            p.carriable.into(),
            p.all_vsc.into(),
        ],
    }
}

fn period(run: &PolicyRun, k: u64) -> Option<&PeriodMeasure> {
    run.periods.iter().find(|p| p.index == k)
}

/// Largest J^sc of a run's periods [A] (missing without any).
fn max_j_sc(run: &PolicyRun) -> Option<f64> {
    run.periods.iter().filter_map(|p| p.j_sc).reduce(f64::max)
}

impl CampaignOutput {
    /// `periods` (run × period: `run,period,agreed,collisions,missing,headroom`, then the
    /// policy columns of DVSSS and of the static set, missing for a period a run did not
    /// reach), `runs` (each run's variant and a few of its results), `load_steps`
    /// (`run,at,load,power`), `cdf` (`x,dynamic,static`, P(J^sc < x)) and `agreement`
    /// (`period,runs,agreed,fraction`).
    pub fn tables(&self) -> Tables {
        let mut periods = empty_table("campaign", "periods", self.result.periods_per_run);
        for r in &self.runs {
            for k in 0..self.result.periods_per_run {
                let d = period(&r.dynamic, k);
                let mut row: Vec<Cell> = vec![
                    r.index.into(),
                    (k + 1).into(),
                    d.and_then(|p| p.agreed).into(),
                    d.and_then(|p| p.collisions).into(),
                    d.and_then(|p| p.missing.as_deref()).map(id_set).into(),
                    d.and_then(|p| p.headroom).into(),
                ];
                row.extend(policy_cells(d));
                row.extend(policy_cells(period(&r.static_policy, k)));
                periods.row(row);
            }
        }

        let mut runs = empty_table("campaign", "runs", 0);
        for (v, r) in self.variants.iter().zip(&self.runs) {
            let trip = v.trip.as_ref();
            let agreed = r
                .dynamic
                .periods
                .iter()
                .filter(|p| p.agreed == Some(true))
                .count();
            runs.row(vec![
                v.index.into(),
                v.seed.into(),
                v.loss.into(),
                v.jammer.center[0].into(),
                v.jammer.center[1].into(),
                v.jammer.radius.into(),
                v.jammer.start.into(),
                v.load_steps.len().into(),
                trip.map(|t| t.der).into(),
                trip.map(|t| t.at).into(),
                trip.and_then(|t| t.rejoin).into(),
                agreed.into(),
                max_j_sc(&r.dynamic).into(),
                max_j_sc(&r.static_policy).into(),
                r.dynamic.error.clone().into(),
                r.static_policy.error.clone().into(),
            ]);
        }

        let mut steps = empty_table("campaign", "load_steps", 0);
        for v in &self.variants {
            for s in &v.load_steps {
                steps.row(vec![
                    v.index.into(),
                    s.at.into(),
                    s.load.as_str().into(),
                    s.power.into(),
                ]);
            }
        }

        let mut agreement = empty_table("campaign", "agreement", 0);
        for p in &self.result.agreement.by_period {
            agreement.row(vec![
                p.period.into(),
                p.share.of.into(),
                p.share.count.into(),
                p.share.fraction.into(),
            ]);
        }
        vec![
            ("periods", periods),
            ("runs", runs),
            ("load_steps", steps),
            ("cdf", cdf("campaign", &self.cdf)),
            ("agreement", agreement),
        ]
    }
}

impl SecurityOutput {
    /// `security` (per cell: its runs, aim, deviations [V], J^sc per period (mean and max
    /// [A]), refusals by kind, flags and worst run), `runs` (one row per cell run, in index
    /// order: its draw, V at the run's end and whether the target was in it, and its
    /// figures) and `aim` (`attack,defence,reached,runs,fraction` for the cells of the
    /// attacks: the plot). `m` is the matrix this is the output of (its draws).
    pub fn tables(&self, m: &SecurityMatrix) -> Tables {
        let r = &self.result;
        let mean = |s: &Option<Spread>| Cell::from(s.map(|s| s.mean));
        let max = |s: &Option<Spread>| Cell::from(s.map(|s| s.max));
        let mut cells = empty_table("security", "security", r.periods_per_run);
        for c in &r.cells {
            let mut row: Vec<Cell> = vec![
                c.attack.as_str().into(),
                c.defence.as_str().into(),
                r.runs.into(),
                c.failed_runs.len().into(),
                c.aim.map(|a| a.count).into(),
                c.aim.map(|a| a.of).into(),
                c.aim.and_then(|a| a.fraction).into(),
                c.voltage_moved.count.into(),
                c.sharing_broken.count.into(),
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
                x.injected.into(),
                x.bad_tag.into(),
                x.replayed.into(),
                x.malformed.into(),
                x.unknown_sender.into(),
                c.flagged_runs.into(),
                c.flagged_periods.into(),
                c.target_flagged.into(),
                c.flagged
                    .iter()
                    .map(|f| format!("{}:{}", f.der, f.runs))
                    .collect::<Vec<_>>()
                    .join(" ")
                    .into(),
                c.worst_run.into(),
            ]);
            cells.row(row);
        }

        let mut aim = empty_table("security", "aim", 0);
        for c in &r.cells {
            if let Some(a) = c.aim {
                aim.row(vec![
                    c.attack.as_str().into(),
                    c.defence.as_str().into(),
                    a.count.into(),
                    a.of.into(),
                    a.fraction.into(),
                ]);
            }
        }

        let v_ref = r.v_ref;
        let mut runs = empty_table("security", "runs", 0);
        for run in &self.runs {
            let d = m.draw(run.run);
            let f = &run.figures;
            let reached = ATTACKS
                .iter()
                .find(|a| a.name == run.attack)
                .and_then(|a| reached(a.aim, f, v_ref));
            let last = f.periods.last();
            runs.row(vec![
                run.attack.as_str().into(),
                run.defence.as_str().into(),
                run.run.into(),
                d.seed.into(),
                d.target.into(),
                d.start.into(),
                last.map(|p| id_set(&p.vsc)).into(),
                last.map(|p| p.vsc.contains(&d.target)).into(),
                reached.into(),
                f.max_deviation(v_ref).into(),
                f.end_deviation.into(),
                f.max_j_sc().into(),
                f.rejected.injected.into(),
                f.rejected.total().into(),
                id_set(&f.flagged()).into(),
                f.error.clone().into(),
            ]);
        }
        vec![("security", cells), ("runs", runs), ("aim", aim)]
    }
}
