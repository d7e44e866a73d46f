//! Curves `y(x)` over a linear or logarithmic x axis, with a legend and vertical reference
//! lines: the empirical CDFs of `J^cq` (Fig. 9b) and `J^sc`, the campaign's agreement by period.

use super::{DrawResult, Figure, decade_label, style};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use sdmg_experiments::stats::Cdf;
use std::ops::Range;

/// One curve.
pub struct Series {
    /// Legend text.
    pub label: String,
    pub color: RGBColor,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// Draws the curve `width` [px] wide on `chart`, named in its legend.
    pub fn draw<'a, DB: DrawingBackend + 'a, X: Ranged<ValueType = f64>>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
        width: u32,
    ) -> DrawResult<DB> {
        let line = LineSeries::new(self.points.iter().copied(), self.color.stroke_width(width));
        chart
            .draw_series(line)?
            .label(&self.label)
            .legend(style::swatch(self.color.stroke_width(3)));
        Ok(())
    }
}

/// A dashed vertical line at `x`, named in the legend.
pub struct Marker {
    pub x: f64,
    pub label: String,
}

/// A plot of curves.
pub struct LinePlot {
    pub title: String,
    /// x axis description, with its unit.
    pub x_label: String,
    /// y axis description, with its unit.
    pub y_label: String,
    pub x_range: Range<f64>,
    pub y_range: Range<f64>,
    /// Logarithmic x axis (`x_range` then must be positive); labelled at decades.
    pub log_x: bool,
    pub series: Vec<Series>,
    pub markers: Vec<Marker>,
    /// Also mark every point with a dot (for curves of few points).
    pub dots: bool,
    /// Label only the whole-number ticks of a linear x axis (x counts something).
    pub integer_x: bool,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
}

impl LinePlot {
    /// The empirical CDFs `P(J < x)` of a quality `J` (`symbol`, the x axis `x_label`) under
    /// DVSSS and under the static set (labelled `static_label`) on a log x axis, with the
    /// threshold `marker`.
    pub fn cdf(
        title: String,
        (x_label, symbol): (&str, &str),
        cdf: &Cdf,
        static_label: String,
        marker: Marker,
    ) -> LinePlot {
        let x = &cdf.x;
        let curve = |y: &[f64]| x.iter().copied().zip(y.iter().copied()).collect();
        LinePlot {
            title,
            x_label: x_label.into(),
            y_label: format!("P({symbol} < x)"),
            x_range: x[0]..x[x.len() - 1],
            y_range: 0.0..1.02,
            log_x: true,
            series: vec![
                Series {
                    label: "DVSSS".into(),
                    color: style::DYNAMIC,
                    points: curve(&cdf.dynamic),
                },
                Series {
                    label: static_label,
                    color: style::STATIC,
                    points: curve(&cdf.static_policy),
                },
            ],
            markers: vec![marker],
            dots: false,
            integer_x: false,
            legend: SeriesLabelPosition::UpperLeft,
        }
    }
}

impl Figure for LinePlot {
    fn size(&self) -> (u32, u32) {
        (1200, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let mut builder = style::chart(root, &self.title, 88);
        let y = self.y_range.clone();
        if self.log_x {
            let chart = builder.build_cartesian_2d(self.x_range.clone().log_scale(), y)?;
            self.draw_chart(chart, &|v| decade_label(*v))
        } else {
            let chart = builder.build_cartesian_2d(self.x_range.clone(), y)?;
            if self.integer_x {
                return self.draw_chart(chart, &|v| {
                    let whole = (v - v.round()).abs() < 1e-9;
                    if whole {
                        format!("{}", v.round())
                    } else {
                        String::new()
                    }
                });
            }
            // Rounded: ticks such as 0.6 come out of the mesh as 0.6000000000000001.
            self.draw_chart(chart, &|v| format!("{}", (v * 1e9).round() / 1e9))
        }
    }
}

impl LinePlot {
    fn draw_chart<'a, DB: DrawingBackend + 'a, X>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
        x_format: &dyn Fn(&f64) -> String,
    ) -> DrawResult<DB>
    where
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        style::mesh(&mut chart)
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(x_format)
            .y_label_formatter(&|v| format!("{v:.1}"))
            .draw()?;
        for s in &self.series {
            s.draw(&mut chart, 3)?;
            if self.dots {
                let dot = |&p| Circle::new(p, 6, s.color.filled());
                chart.draw_series(s.points.iter().map(dot))?;
            }
        }
        for m in &self.markers {
            let line = vec![(m.x, self.y_range.start), (m.x, self.y_range.end)];
            let dashed = style::REFERENCE.stroke_width(2);
            chart
                .draw_series(DashedLineSeries::new(line, 10, 6, dashed))?
                .label(&m.label)
                .legend(style::swatch(dashed));
        }
        style::legend(&mut chart, self.legend.clone())
            .margin(12)
            .draw()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_axes_render_to_svg_with_legend_and_marker() {
        let dir = tempfile::tempdir().unwrap();
        let plot = LinePlot {
            title: "bus voltage".into(),
            x_label: "time t [s]".into(),
            y_label: "v [V]".into(),
            x_range: 0.0..2.0,
            y_range: 370.0..390.0,
            log_x: false,
            series: vec![Series {
                label: "PCC".into(),
                color: style::DYNAMIC,
                points: vec![(0.0, 380.0), (1.0, 375.0), (2.0, 380.0)],
            }],
            markers: vec![Marker {
                x: 1.0,
                label: "set change".into(),
            }],
            dots: true,
            integer_x: false,
            legend: SeriesLabelPosition::LowerRight,
        };
        let [png, svg] = super::super::save(&plot, dir.path(), "v").unwrap();
        assert!(std::fs::metadata(png).unwrap().len() > 1000);
        let text = std::fs::read_to_string(svg).unwrap();
        for needle in [
            "bus voltage",
            "time t [s]",
            "PCC",
            "set change",
            "\n0.6\n",
            "\n380.0\n",
        ] {
            assert!(text.contains(needle), "{needle}");
        }
        assert!(
            !text.contains("00000000"),
            "tick labels without rounding noise"
        );
        assert_eq!(text.matches("<circle").count(), 3, "a dot on every point");
    }
}
