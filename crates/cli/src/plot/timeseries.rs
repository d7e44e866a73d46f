//! Signals over time with shaded intervals and labelled vertical lines: the attack
//! experiment's PCC voltage and DER currents (Figs. 7–8), with the power-talk channels
//! shaded and the changes of the voltage-source set marked.

use super::lines::Series;
use super::{DrawResult, Figure, style};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;

/// A labelled vertical line.
#[derive(Clone, Debug)]
pub struct Event {
    /// [s]
    pub x: f64,
    pub label: String,
    /// Drawn solid and dark (a set change) rather than dotted and light (a period start).
    pub strong: bool,
}

/// A time plot.
pub struct TimePlot {
    pub title: String,
    /// y axis description, with its unit.
    pub y_label: String,
    pub x_range: Range<f64>,
    pub y_range: Range<f64>,
    pub series: Vec<Series>,
    /// Shaded intervals `[start, end)` [s], named "PTCh" in the legend.
    pub windows: Vec<(f64, f64)>,
    pub events: Vec<Event>,
}

/// Colours of successive series (Okabe–Ito, then black and grey).
pub const PALETTE: [RGBColor; 9] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
    RGBColor(128, 128, 128),
];

const SHADE: RGBColor = RGBColor(255, 236, 170);

impl Figure for TimePlot {
    fn size(&self) -> (u32, u32) {
        (1400, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let mut chart = style::chart(root, &self.title, 88)
            .build_cartesian_2d(self.x_range.clone(), self.y_range.clone())?;
        style::mesh(&mut chart)
            .x_desc("time t [s]")
            .y_desc(&self.y_label)
            .x_label_formatter(&|v| format!("{}", (v * 1e6).round() / 1e6))
            .y_label_formatter(&|v| format!("{}", (v * 1e6).round() / 1e6))
            .draw()?;
        let (y0, y1) = (self.y_range.start, self.y_range.end);
        if !self.windows.is_empty() {
            chart
                .draw_series(
                    self.windows
                        .iter()
                        .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], SHADE.filled())),
                )?
                .label("PTCh (power-talk channel)")
                .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 28, y + 6)], SHADE.filled()));
        }
        for s in &self.series {
            s.draw(&mut chart, 2)?;
        }
        let span = y1 - y0;
        for (k, e) in self.events.iter().enumerate() {
            let line = vec![(e.x, y0), (e.x, y1)];
            if e.strong {
                chart.draw_series(DashedLineSeries::new(
                    line,
                    10,
                    6,
                    style::REFERENCE.stroke_width(2),
                ))?;
            } else {
                chart.draw_series(DashedLineSeries::new(
                    line,
                    3,
                    5,
                    style::REFERENCE.mix(0.6).stroke_width(1),
                ))?;
            }
            // Staggered so that labels of close events do not overlap.
            let y = y1 - span * (0.03 + 0.05 * (k % 2) as f64);
            chart.draw_series(std::iter::once(Text::new(
                e.label.clone(),
                (e.x + (self.x_range.end - self.x_range.start) * 0.004, y),
                style::tick(),
            )))?;
        }
        style::legend(&mut chart, SeriesLabelPosition::LowerRight)
            .margin(12)
            .draw()?;
        Ok(())
    }
}

/// `lo..hi` padded by 5 % of the spread of `values` (at least `min_span` wide).
pub fn padded_range(values: impl IntoIterator<Item = f64>, min_span: f64) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return 0.0..1.0;
    }
    let mid = 0.5 * (lo + hi);
    let half = (0.5 * (hi - lo)).max(0.5 * min_span) * 1.1;
    mid - half..mid + half
}
