//! The experiments' tables as typed [`Table`]s: what the CLI writes as `NAME.csv` (or
//! `NAME.parquet`) beside `result.json`, and what the Python package turns into DataFrames.
//!
//! Each experiment's output has a `tables` method returning `(NAME, table)` pairs in the
//! order the files are listed in docs/experiments.md. Sets of DER ids are strings
//! (`{1, 2, 4}`, [`id_set`]); a value a row does not have (a period a run did not reach, a
//! J^sc of a period without one) is missing (`None`).

use super::campaign::measure::{PeriodMeasure, PolicyRun};
use super::campaign::result::CampaignOutput;
use super::realizations::RealizationsOutput;
use super::security::SecurityMatrix;
use super::security::matrix::ATTACKS;
use super::security::result::{SecurityOutput, Spread, reached};
use super::topologies::TopologiesOutput;
use sdmg_sim::table::{Cell, Table, Type, id_set};

/// A list of named tables, in file order.
pub type Tables = Vec<(&'static str, Table)>;

impl RealizationsOutput {
    /// `histogram` (`set,count,frequency`: Fig. 9a), `cdf` (`x,dynamic,static`: Fig. 9b,
    /// P(J^cq < x)) and `samples` (`realization,vsc,j_cq_dynamic,j_cq_static`).
    pub fn tables(&self) -> Tables {
        let n = self.result.realizations as f64;
        let mut histogram = Table::new([
            ("set", Type::Str),
            ("count", Type::U64),
            ("frequency", Type::F64),
        ]);
        for c in &self.histogram {
            histogram.row(vec![
                id_set(&c.set).into(),
                c.count.into(),
                (c.count as f64 / n).into(),
            ]);
        }
        let mut samples = Table::new([
            ("realization", Type::U64),
            ("vsc", Type::Str),
            ("j_cq_dynamic", Type::F64),
            ("j_cq_static", Type::F64),
        ]);
        for s in &self.samples {
            samples.row(vec![
                s.index.into(),
                id_set(&s.vsc).into(),
                s.j_dynamic.into(),
                s.j_static.into(),
            ]);
        }
        vec![
            ("histogram", histogram),
            (
                "cdf",
                cdf(&self.cdf.x, &self.cdf.dynamic, &self.cdf.static_policy),
            ),
            ("samples", samples),
        ]
    }
}

/// `x,dynamic,static`: an empirical CDF of both policies on a grid.
fn cdf(x: &[f64], dynamic: &[f64], static_policy: &[f64]) -> Table {
    let mut t = Table::new([
        ("x", Type::F64),
        ("dynamic", Type::F64),
        ("static", Type::F64),
    ]);
    for (k, &x) in x.iter().enumerate() {
        t.row(vec![x.into(), dynamic[k].into(), static_policy[k].into()]);
    }
    t
}

impl TopologiesOutput {
    /// `boxplots` (per graph and policy: its static set, P(J^cq < p_abs) and the boxplot of
    /// J^cq, Fig. 10), `outliers` (`graph,policy,j_cq`), `layouts` (`graph,der,x,y` [m]) and
    /// `samples` (`graph,realization,p_d,vsc,j_cq_dynamic,j_cq_static`).
    pub fn tables(&self) -> Tables {
        let r = &self.result;
        let mut boxes = Table::new([
            ("graph", Type::U64),
            ("subgraphs", Type::U64),
            ("policy", Type::Str),
            ("static_set", Type::Str),
            ("p_below_p_abs", Type::F64),
            ("min", Type::F64),
            ("whisker_low", Type::F64),
            ("q1", Type::F64),
            ("median", Type::F64),
            ("q3", Type::F64),
            ("whisker_high", Type::F64),
            ("max", Type::F64),
            ("mean", Type::F64),
            ("outliers", Type::U64),
        ]);
        let mut outliers = Table::new([
            ("graph", Type::U64),
            ("policy", Type::Str),
            ("j_cq", Type::F64),
        ]);
        let mut layouts = Table::new([
            ("graph", Type::U64),
            ("der", Type::U64),
            ("x", Type::F64),
            ("y", Type::F64),
        ]);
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
        let mut samples = Table::new([
            ("graph", Type::U64),
            ("realization", Type::U64),
            ("p_d", Type::F64),
            ("vsc", Type::Str),
            ("j_cq_dynamic", Type::F64),
            ("j_cq_static", Type::F64),
        ]);
        for s in &self.rows {
            samples.row(vec![
                s.graph.into(),
                s.realization.into(),
                s.p_d.into(),
                id_set(&s.vsc).into(),
                s.j_dynamic.into(),
                s.j_static.into(),
            ]);
        }
        vec![
            ("boxplots", boxes),
            ("outliers", outliers),
            ("layouts", layouts),
            ("samples", samples),
        ]
    }
}

/// The columns of one policy's period in `periods`, prefixed `dynamic_` or `static_`.
const POLICY_COLUMNS: [(&str, Type); 8] = [
    ("vsc", Type::Str),
    ("j_cq", Type::F64),
    ("j_sc", Type::F64),
    ("v_min", Type::F64),
    ("v_max", Type::F64),
    ("load", Type::F64),
    ("carriable", Type::Bool),
    ("all_vsc", Type::Bool),
];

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
        let mut schema = vec![
            ("run".to_string(), Type::U64),
            ("period".into(), Type::U64),
            ("agreed".into(), Type::Bool),
            ("collisions".into(), Type::U64),
            ("missing".into(), Type::Str),
            ("headroom".into(), Type::F64),
        ];
        for policy in ["dynamic", "static"] {
            schema.extend(
                POLICY_COLUMNS
                    .iter()
                    .map(|(c, ty)| (format!("{policy}_{c}"), *ty)),
            );
        }
        let mut periods = Table::new(schema);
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

        let mut runs = Table::new([
            ("run", Type::U64),
            ("seed", Type::U64),
            ("loss", Type::F64),
            ("jam_x", Type::F64),
            ("jam_y", Type::F64),
            ("jam_radius", Type::F64),
            ("jam_start", Type::F64),
            ("load_steps", Type::U64),
            ("trip_der", Type::U64),
            ("trip_at", Type::F64),
            ("rejoin_at", Type::F64),
            ("agreed_periods", Type::U64),
            ("dynamic_max_j_sc", Type::F64),
            ("static_max_j_sc", Type::F64),
            ("dynamic_error", Type::Str),
            ("static_error", Type::Str),
        ]);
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

        let mut steps = Table::new([
            ("run", Type::U64),
            ("at", Type::F64),
            ("load", Type::Str),
            ("power", Type::F64),
        ]);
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

        let mut agreement = Table::new([
            ("period", Type::U64),
            ("runs", Type::U64),
            ("agreed", Type::U64),
            ("fraction", Type::F64),
        ]);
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
            (
                "cdf",
                cdf(&self.cdf.x, &self.cdf.dynamic, &self.cdf.static_policy),
            ),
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
        let mut schema: Vec<(String, Type)> = [
            ("attack", Type::Str),
            ("defence", Type::Str),
            ("runs", Type::U64),
            ("failed_runs", Type::U64),
            ("aim_reached", Type::U64),
            ("aim_runs", Type::U64),
            ("aim_fraction", Type::F64),
            ("voltage_moved", Type::U64),
            ("sharing_broken", Type::U64),
            ("max_deviation_mean", Type::F64),
            ("max_deviation_max", Type::F64),
            ("end_deviation_mean", Type::F64),
            ("end_deviation_max", Type::F64),
        ]
        .iter()
        .map(|(n, t)| (n.to_string(), *t))
        .collect();
        for k in 1..=r.periods_per_run {
            schema.push((format!("j_sc_mean_{k}"), Type::F64));
            schema.push((format!("j_sc_max_{k}"), Type::F64));
        }
        schema.extend(
            [
                ("injected", Type::U64),
                ("bad_tag", Type::U64),
                ("replayed", Type::U64),
                ("malformed", Type::U64),
                ("unknown_sender", Type::U64),
                ("flagged_runs", Type::U64),
                ("flagged_periods", Type::U64),
                ("target_flagged", Type::U64),
                ("flagged", Type::Str),
                ("worst_run", Type::U64),
            ]
            .iter()
            .map(|(n, t)| (n.to_string(), *t)),
        );
        let mean = |s: &Option<Spread>| Cell::from(s.map(|s| s.mean));
        let max = |s: &Option<Spread>| Cell::from(s.map(|s| s.max));
        let mut cells = Table::new(schema);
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

        let mut aim = Table::new([
            ("attack", Type::Str),
            ("defence", Type::Str),
            ("reached", Type::U64),
            ("runs", Type::U64),
            ("fraction", Type::F64),
        ]);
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
        let mut runs = Table::new([
            ("attack", Type::Str),
            ("defence", Type::Str),
            ("run", Type::U64),
            ("seed", Type::U64),
            ("target", Type::U64),
            ("start", Type::F64),
            ("final_v", Type::Str),
            ("target_vsc_at_end", Type::Bool),
            ("aim_reached", Type::Bool),
            ("max_deviation", Type::F64),
            ("end_deviation", Type::F64),
            ("max_j_sc", Type::F64),
            ("injected", Type::U64),
            ("refused", Type::U64),
            ("flagged", Type::Str),
            ("error", Type::Str),
        ]);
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
