//! `sdmg experiment realizations` (Fig. 9) and its output directory:
//! `result.json`, `histogram.{csv,png,svg}` (9a), `cdf.{csv,png,svg}` (9b), `samples.csv`.

use super::files::{self, set_label};
use super::sweep::{self, RealizationsArg, SweepArgs};
use crate::error::Result;
use crate::plot::bars::BarChart;
use crate::plot::lines::{LinePlot, Marker, Series};
use crate::plot::{self, style};
use crate::table::Table;
use plotters::prelude::SeriesLabelPosition;
use sdmg_experiments::realizations::{Realizations, RealizationsOutput};
use sdmg_experiments::{Experiment, Header, Kind};
use std::path::Path;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    n: RealizationsArg,
    #[command(flatten)]
    sweep: SweepArgs,
}

pub fn run(args: &Args) -> Result<()> {
    let a = &args.sweep;
    let src = sweep::source(a.scenario.as_deref())?;
    let seed = a.seed.unwrap_or(src.scenario.seed);
    let header = Header::new(
        Kind::Realizations,
        src.text,
        seed,
        args.n.realizations,
        None,
    );
    let experiment = Realizations::new(header, &src.origin).map_err(sweep::experiment_error)?;
    let how = files::TableFormat::of(a.format, experiment.header());
    sweep::execute(&experiment, a, |out| write(out, &a.out, a.json, &how))
}

/// Writes every output file of a whole run (or a merge) to `dir`, then reports on stdout.
pub fn write(
    out: &RealizationsOutput,
    dir: &Path,
    json: bool,
    how: &files::TableFormat,
) -> Result<()> {
    let result_json = files::json_text(&out.result)?;
    files::write_text(&dir.join("result.json"), &result_json)?;

    files::write_tables(dir, &out.tables(), how)?;

    plot::save(&histogram_plot(out), dir, "histogram").map_err(crate::error::CliError::run)?;
    plot::save(&cdf_plot(out), dir, "cdf").map_err(crate::error::CliError::run)?;

    if json {
        print!("{result_json}");
    } else {
        print!("{}", describe(out));
        println!(
            "wrote {}: result.json, histogram.{{csv,png,svg}}, cdf.{{csv,png,svg}}, samples.csv",
            dir.display()
        );
    }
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
            .map(|c| (set_label(&c.set), c.count as f64 / n))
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
    let x = &out.cdf.x;
    let curve = |y: &[f64]| x.iter().copied().zip(y.iter().copied()).collect();
    let static_set = r.static_policy.set.as_deref().unwrap_or(&[]);
    LinePlot {
        title: format!(
            "P(J^cq < x) over {} realizations of P_M, '{}'",
            r.realizations, r.scenario
        ),
        x_label: "x (target J^cq, probability, log scale)".into(),
        y_label: "P(J^cq < x)".into(),
        x_range: x[0]..x[x.len() - 1],
        y_range: 0.0..1.02,
        log_x: true,
        series: vec![
            Series {
                label: "DVSSS".into(),
                color: style::DYNAMIC,
                points: curve(&out.cdf.dynamic),
            },
            Series {
                label: format!("static V = {}", set_label(static_set)),
                color: style::STATIC,
                points: curve(&out.cdf.static_policy),
            },
        ],
        markers: vec![Marker {
            x: r.p_abs,
            label: format!("p_abs = {}", r.p_abs),
        }],
        dots: false,
        integer_x: false,
        legend: SeriesLabelPosition::UpperLeft,
    }
}

fn describe(out: &RealizationsOutput) -> String {
    let r = &out.result;
    let static_set = r.static_policy.set.as_deref().unwrap_or(&[]);
    let mut s = format!(
        "Realizations on '{}': {} draws of P_M ~ U[{}, {}] W, seed {}, p_abs = {}\n",
        r.scenario, r.realizations, r.generation.min, r.generation.max, r.seed, r.p_abs
    );
    s.push_str(&format!(
        "P(J^cq < p_abs): DVSSS {}, static V = {} {}; the static set was strictly better in {} draws\n",
        r.dynamic.p_below_p_abs,
        set_label(static_set),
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
            set_label(&c.set),
            c.count.to_string(),
            format!("{:.1} %", 100.0 * c.count as f64 / r.realizations as f64),
        ]);
    }
    s.push_str(&t.render());
    s
}
