//! Labelled horizontal bars, largest at the top: the relative frequencies of the selected
//! voltage-source sets (Fig. 9a). Horizontal, so that set labels such as `{1, 2, 4, 5}` read
//! without rotation however many there are.

use super::{DrawResult, Figure, style};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A bar chart.
pub struct BarChart {
    pub title: String,
    /// The value axis' description, with its unit.
    pub value_label: String,
    /// The category axis' description.
    pub category_label: String,
    /// `(label, value)`, drawn top to bottom.
    pub bars: Vec<(String, f64)>,
    /// Printed at the end of each bar (e.g. the share in %).
    pub bar_text: Vec<String>,
    pub color: RGBColor,
}

/// Height of one bar's row [px].
const ROW: u32 = 30;

impl Figure for BarChart {
    fn size(&self) -> (u32, u32) {
        (1200, (220 + ROW * self.bars.len() as u32).max(500))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let n = self.bars.len();
        let top = self.bars.iter().map(|b| b.1).fold(0.0, f64::max);
        // Room on the right for the text at the end of the longest bar.
        let x_max = if top > 0.0 { top * 1.15 } else { 1.0 };
        let widest = self
            .bars
            .iter()
            .map(|b| b.0.chars().count())
            .max()
            .unwrap_or(1);
        // Row k from the bottom (y = k) is bar n − 1 − k from the top.
        let mut chart = style::chart(root, &self.title, 56 + 8 * widest as u32)
            .build_cartesian_2d(0.0..x_max, -0.5..n as f64 - 0.5)?;
        let label_of = |v: &f64| {
            let k = v.round();
            if (v - k).abs() < 1e-9 && k >= 0.0 && (k as usize) < n {
                self.bars[n - 1 - k as usize].0.clone()
            } else {
                String::new()
            }
        };
        style::mesh(&mut chart)
            .disable_y_mesh()
            .x_desc(&self.value_label)
            .y_desc(&self.category_label)
            .y_labels(n)
            .y_label_formatter(&label_of)
            .x_labels(8)
            .x_label_formatter(&|v| format!("{}", (v * 1e6).round() / 1e6))
            .draw()?;
        let color = self.color;
        let half = 0.38;
        chart.draw_series(self.bars.iter().enumerate().map(|(k, b)| {
            let y = (n - 1 - k) as f64;
            Rectangle::new([(0.0, y - half), (b.1, y + half)], color.filled())
        }))?;
        chart.draw_series(self.bars.iter().enumerate().map(|(k, b)| {
            let at = (b.1 + x_max * 0.005, (n - 1 - k) as f64);
            Text::new(
                self.bar_text[k].clone(),
                at,
                style::tick().pos(Pos::new(HPos::Left, VPos::Center)),
            )
        }))?;
        Ok(())
    }
}
