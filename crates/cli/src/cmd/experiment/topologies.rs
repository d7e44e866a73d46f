//! `sdmg experiment topologies` (Fig. 10) and its output directory: `result.json`,
//! `boxplots.{csv,png,svg}`, `outliers.csv`, `layouts.csv`, `samples.csv`.

use super::sweep::RealizationsArg;
use crate::error::{CliError, Result};
use crate::plot::boxplot::{BoxData, BoxPlot, Panel};
use crate::plot::{self, style};
use crate::table::Table;
use crate::table::compact_set;
use sdmg_experiments::stats::BoxStats;
use sdmg_experiments::topologies::TopologiesOutput;
use sdmg_experiments::{DemandOut, GenerationOut, MAX_INDEX};
use std::path::Path;

#[derive(clap::Args, Debug)]
pub struct Sizes {
    /// G, wireless layouts: graph 1 is the scenario's, the others random in its area
    #[arg(long, value_name = "G", default_value_t = 20,
          value_parser = clap::value_parser!(u64).range(1..=MAX_INDEX))]
    pub graphs: u64,
    #[command(flatten)]
    pub n: RealizationsArg,
}

/// What `wrote DIR: ` lists.
pub const FILES: &str =
    "result.json, boxplots.{csv,png,svg}, outliers.csv, layouts.csv, samples.csv";

/// `boxplots.{png,svg}` (Fig. 10).
pub fn plots(out: &TopologiesOutput, dir: &Path) -> Result<()> {
    plot::save(&boxplot(out), dir, "boxplots").map_err(CliError::run)?;
    Ok(())
}

fn boxplot(out: &TopologiesOutput) -> BoxPlot {
    let r = &out.result;
    let data = |b: &BoxStats, outliers: &[f64]| BoxData {
        q1: b.q1,
        median: b.median,
        q3: b.q3,
        whisker_low: b.whisker_low,
        whisker_high: b.whisker_high,
        outliers: outliers.to_vec(),
    };
    let stats = |static_policy: bool| {
        r.per_graph.iter().zip(&out.outliers).map(move |(g, o)| {
            if static_policy {
                (g.static_policy.j_cq.expect("per graph"), &o.static_policy)
            } else {
                (g.dynamic.j_cq.expect("per graph"), &o.dynamic)
            }
        })
    };
    let shown = stats(true)
        .chain(stats(false))
        .flat_map(|(b, o)| [b.whisker_low, b.q1].into_iter().chain(o.iter().copied()));
    let (lo, hi) = plot::log_span(shown, -12, 0);
    BoxPlot {
        title: format!(
            "J^cq on {} wireless layouts × {} realizations of P_M and P_d, '{}'",
            r.graphs, r.realizations, r.scenario
        ),
        x_label: "wireless graph (ω = number of subgraphs above each box)".into(),
        y_label: "J^cq (probability, log scale)".into(),
        annotations: r
            .per_graph
            .iter()
            .map(|g| format!("ω={}", g.subgraphs))
            .collect(),
        y_range: (lo, hi),
        reference: Some((r.p_abs, format!("p_abs = {}", r.p_abs))),
        panels: vec![
            Panel {
                title: "(a) static V: each graph's most frequent DVSSS set".into(),
                color: style::STATIC,
                boxes: stats(true).map(|(b, o)| data(&b, o)).collect(),
            },
            Panel {
                title: "(b) DVSSS".into(),
                color: style::DYNAMIC,
                boxes: stats(false).map(|(b, o)| data(&b, o)).collect(),
            },
        ],
    }
}

pub fn describe(out: &TopologiesOutput) -> String {
    let r = &out.result;
    let (GenerationOut { min, max }, DemandOut { mean, std }) = (r.generation, r.demand);
    let mut s = format!(
        "Topologies on '{}': {} layouts × {} draws of P_M ~ U[{min}, {max}] W and P_d ~ \
         N({mean}, {std}²) W, seed {}\n",
        r.scenario, r.graphs, r.realizations, r.seed
    );
    let mut t = Table::new([
        "graph",
        "ω",
        "static V",
        "P(J<p_abs) static",
        "DVSSS",
        "median J static",
        "DVSSS",
    ]);
    let median = |p: &sdmg_experiments::topologies::PolicyResult| {
        p.j_cq.map_or("-".into(), |b| format!("{:.2e}", b.median))
    };
    for g in &r.per_graph {
        t.row([
            g.graph.to_string(),
            g.subgraphs.to_string(),
            compact_set(&g.static_set),
            format!("{:.3}", g.static_policy.p_below_p_abs),
            format!("{:.3}", g.dynamic.p_below_p_abs),
            median(&g.static_policy),
            median(&g.dynamic),
        ]);
    }
    s.push_str(&t.render());
    s.push_str(&format!(
        "all graphs: P(J^cq < p_abs = {}) static {:.3}, DVSSS {:.3}; static strictly better in {} draws\n",
        r.p_abs, r.overall.static_policy.p_below_p_abs, r.overall.dynamic.p_below_p_abs, r.overall.static_better
    ));
    s
}
