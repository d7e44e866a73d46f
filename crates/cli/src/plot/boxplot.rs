//! Boxplots per category in vertically stacked panels sharing a log y axis: `J^cq` per
//! wireless graph for the static set and for DVSSS (Fig. 10a, 10b).
//!
//! A box spans Q1..Q3 with a line at the median; whiskers reach the given whisker values;
//! outliers are circles. Values at or below the axis' floor are drawn on the floor.

use super::{DrawResult, Figure, decade_label, style};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One box.
pub struct BoxData {
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub whisker_low: f64,
    pub whisker_high: f64,
    pub outliers: Vec<f64>,
}

/// One panel: a box per category.
pub struct Panel {
    pub title: String,
    pub color: RGBColor,
    pub boxes: Vec<BoxData>,
}

/// Stacked panels over the same categories `1..=n`.
pub struct BoxPlot {
    pub title: String,
    /// The category axis' description.
    pub x_label: String,
    /// The value axis' description, with its unit.
    pub y_label: String,
    /// Printed above each category in every panel (e.g. `ω=3`).
    pub annotations: Vec<String>,
    /// `[lo, hi]` of the values on the log y axis (> 0); the axis reaches a little higher, to
    /// make room for the annotations.
    pub y_range: (f64, f64),
    /// A dashed horizontal reference line and its legend text.
    pub reference: Option<(f64, String)>,
    pub panels: Vec<Panel>,
}

impl Figure for BoxPlot {
    fn size(&self) -> (u32, u32) {
        (1400, 140 + 460 * self.panels.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        // A top margin: the title's glyphs reach above its anchor.
        let root = root
            .margin(10, 0, 0, 0)
            .titled(&self.title, style::title())?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (panel, area) in self.panels.iter().zip(&areas) {
            self.draw_panel(panel, area)?;
        }
        Ok(())
    }
}

impl BoxPlot {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &Panel,
        area: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let n = panel.boxes.len();
        let (lo, hi) = self.y_range;
        let clamp = |v: f64| v.clamp(lo, hi);
        // Headroom above `hi` (0.6 decade) for the annotations, clear of the data.
        let top = hi * 4.0;
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, style::axis_label())
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(88)
            .build_cartesian_2d(0.5..n as f64 + 0.5, (lo..top).log_scale())?;
        style::mesh(&mut chart)
            .disable_x_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_labels(n + 1)
            .x_label_formatter(&|v| {
                let k = v.round();
                if (v - k).abs() < 1e-9 && k >= 1.0 {
                    format!("{k}")
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| decade_label(*v))
            .draw()?;

        if let Some((y, label)) = &self.reference {
            let dashed = style::REFERENCE.stroke_width(2);
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.5, *y), (n as f64 + 0.5, *y)],
                    10,
                    6,
                    dashed,
                ))?
                .label(label)
                .legend(style::swatch(dashed));
        }
        let color = panel.color;
        let half = 0.3;
        for (k, b) in panel.boxes.iter().enumerate() {
            let x = (k + 1) as f64;
            let (q1, med, q3) = (clamp(b.q1), clamp(b.median), clamp(b.q3));
            chart.draw_series([Rectangle::new(
                [(x - half, q1), (x + half, q3)],
                color.mix(0.25).filled(),
            )])?;
            chart.draw_series([Rectangle::new(
                [(x - half, q1), (x + half, q3)],
                color.stroke_width(2),
            )])?;
            let line = |pts: Vec<(f64, f64)>, w| PathElement::new(pts, color.stroke_width(w));
            chart.draw_series([
                line(vec![(x - half, med), (x + half, med)], 3),
                line(vec![(x, q3), (x, clamp(b.whisker_high))], 2),
                line(vec![(x, q1), (x, clamp(b.whisker_low))], 2),
                line(
                    vec![
                        (x - half / 2.0, clamp(b.whisker_high)),
                        (x + half / 2.0, clamp(b.whisker_high)),
                    ],
                    2,
                ),
                line(
                    vec![
                        (x - half / 2.0, clamp(b.whisker_low)),
                        (x + half / 2.0, clamp(b.whisker_low)),
                    ],
                    2,
                ),
            ])?;
            chart.draw_series(
                b.outliers
                    .iter()
                    .map(|&v| Circle::new((x, clamp(v)), 3, color.stroke_width(1))),
            )?;
        }
        chart.draw_series(self.annotations.iter().enumerate().map(|(k, text)| {
            Text::new(
                text.clone(),
                ((k + 1) as f64, top),
                style::tick().pos(Pos::new(HPos::Center, VPos::Top)),
            )
        }))?;
        if self.reference.is_some() {
            style::legend(&mut chart, SeriesLabelPosition::LowerRight).draw()?;
        }
        Ok(())
    }
}
