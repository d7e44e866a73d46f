//! The campaign's plots: the CDF of J^sc of both policies, and the agreement by period.

use crate::plot::lines::{LinePlot, Marker, Series};
use crate::plot::style;
use crate::table::compact_set;
use plotters::prelude::SeriesLabelPosition;
use sdmg_experiments::campaign::result::CampaignOutput;

/// P(J^sc < x) of DVSSS and of the static set, on a log x axis.
pub fn cdf(out: &CampaignOutput) -> LinePlot {
    let r = &out.result;
    LinePlot::cdf(
        format!(
            "P(J^sc < x) over {} runs × {} periods, '{}'",
            r.runs, r.periods_per_run, r.scenario
        ),
        ("x (current-sharing error J^sc [A], log scale)", "J^sc"),
        &out.cdf,
        format!("static V = {}", compact_set(&r.static_set)),
        Marker {
            x: r.thresholds.j_sc,
            label: format!("J^sc = {} A", r.thresholds.j_sc),
        },
    )
}

/// The fraction of the runs whose DERs agreed, by tertiary period.
pub fn agreement(out: &CampaignOutput) -> LinePlot {
    let r = &out.result;
    let points = r
        .agreement
        .by_period
        .iter()
        .filter_map(|p| p.share.fraction.map(|f| (p.period as f64, f)))
        .collect();
    LinePlot {
        title: format!(
            "DVSSS: runs whose DERs agreed on one view, by period ({} runs, '{}')",
            r.runs, r.scenario
        ),
        x_label: "tertiary period (1: the first)".into(),
        y_label: "fraction of runs agreed".into(),
        x_range: 0.5..r.periods_per_run as f64 + 0.5,
        y_range: 0.0..1.02,
        log_x: false,
        series: vec![Series {
            label: "DVSSS, all DERs agreed".into(),
            color: style::DYNAMIC,
            points,
        }],
        markers: Vec::new(),
        dots: true,
        integer_x: true,
        legend: SeriesLabelPosition::LowerRight,
    }
}
