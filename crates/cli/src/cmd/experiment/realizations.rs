//! `sdmg experiment realizations` (Fig. 9) and its output directory:
//! `result.json`, `histogram.{csv,png,svg}` (9a), `cdf.{csv,png,svg}` (9b), `samples.csv`.

use crate::error::{CliError, Result};
use crate::plot::bars::BarChart;
use crate::plot::lines::{LinePlot, Marker};
use crate::plot::{self, style};
use crate::table::Table;
use crate::table::compact_set;
use sdmg_experiments::realizations::RealizationsOutput;
use std::path::Path;

/// What `wrote DIR: ` lists.
pub const FILES: &str = "result.json, histogram.{csv,png,svg}, cdf.{csv,png,svg}, samples.csv";

/// `histogram.{png,svg}` (Fig. 9a) and `cdf.{png,svg}` (Fig. 9b).
pub fn plots(out: &RealizationsOutput, dir: &Path) -> Result<()> {
    plot::save(&histogram_plot(out), dir, "histogram").map_err(CliError::run)?;
    plot::save(&cdf_plot(out), dir, "cdf").map_err(CliError::run)?;
    Ok(())
}

/// The most sets one histogram plot shows; `histogram.csv` has them all.
const MAX_BARS: usize = 40;

fn histogram_plot(out: &RealizationsOutput) -> BarChart {
    let r = &out.result;
    let n = r.realizations as f64;
    let shown = &out.histogram[..out.histogram.len().min(MAX_BARS)];
    let more = out.histogram.len() - shown.len();
    let suffix = if more > 0 {
        format!(" (top {MAX_BARS} of {} sets)", out.histogram.len())
    } else {
        String::new()
    };
    BarChart {
        title: format!(
            "DVSSS sets selected in {} realizations of P_M, '{}'{suffix}",
            r.realizations, r.scenario
        ),
        value_label: "relative frequency".into(),
        category_label: "voltage-source set V (DER ids)".into(),
        bars: shown
            .iter()
            .map(|c| (compact_set(&c.set), c.count as f64 / n))
            .collect(),
        bar_text: shown
            .iter()
            .map(|c| format!("{:.1} %", 100.0 * c.count as f64 / n))
            .collect(),
        color: style::DYNAMIC,
    }
}

fn cdf_plot(out: &RealizationsOutput) -> LinePlot {
    let r = &out.result;
    let static_set = r.static_policy.set.as_deref().unwrap_or(&[]);
    LinePlot::cdf(
        format!(
            "P(J^cq < x) over {} realizations of P_M, '{}'",
            r.realizations, r.scenario
        ),
        ("x (target J^cq, probability, log scale)", "J^cq"),
        &out.cdf,
        format!("static V = {}", compact_set(static_set)),
        Marker {
            x: r.p_abs,
            label: format!("p_abs = {}", r.p_abs),
        },
    )
}

pub fn describe(out: &RealizationsOutput) -> String {
    let r = &out.result;
    let static_set = r.static_policy.set.as_deref().unwrap_or(&[]);
    let mut s = format!(
        "Realizations on '{}': {} draws of P_M ~ U[{}, {}] W, seed {}, p_abs = {}\n",
        r.scenario, r.realizations, r.generation.min, r.generation.max, r.seed, r.p_abs
    );
    s.push_str(&format!(
        "P(J^cq < p_abs): DVSSS {}, static V = {} {}; the static set was strictly better in {} draws\n",
        r.dynamic.p_below_p_abs,
        compact_set(static_set),
        r.static_policy.p_below_p_abs,
        r.static_better
    ));
    s.push_str(&format!(
        "{} distinct DVSSS sets; the most frequent:\n",
        r.distinct_sets
    ));
    let mut t = Table::new(["V", "draws", "share"]);
    for c in out.histogram.iter().take(10) {
        t.row([
            compact_set(&c.set),
            c.count.to_string(),
            format!("{:.1} %", 100.0 * c.count as f64 / r.realizations as f64),
        ]);
    }
    s.push_str(&t.render());
    s
}
