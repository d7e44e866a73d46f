//! Plots as PNG and SVG, with plotters; one module per kind of plot.
//!
//! A plot is a value that knows how to draw itself on any plotters backend ([`Figure`]);
//! [`save`] renders it twice, `STEM.png` (bitmap, text rasterized with the embedded font)
//! and `STEM.svg` (vector, text as `<text>` elements). The data plotted is written beside
//! each plot as CSV by the caller.
//!
//! - [`bars`]: labelled horizontal bars (frequencies of the selected sets);
//! - [`lines`]: curves over a linear or logarithmic x axis (empirical CDFs);
//! - [`boxplot`]: boxplots per category in stacked panels;
//! - [`timeseries`]: signals over time with shaded windows and event lines (attack runs);
//! - [`style`]: font, sizes and colours shared by all.

pub mod bars;
pub mod boxplot;
pub mod lines;
pub mod style;
pub mod timeseries;

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// What drawing on a backend `DB` may fail with.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A plot that can draw itself on any backend.
pub trait Figure {
    /// Width and height [px].
    fn size(&self) -> (u32, u32);

    /// Draws on `root`, which is blank and `size()` large.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Renders `figure` to `dir/stem.png` and `dir/stem.svg`; returns both paths.
pub fn save(figure: &impl Figure, dir: &Path, stem: &str) -> Result<[PathBuf; 2], String> {
    style::register()?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let fail =
        |path: &Path, e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    {
        let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
        render(figure, &root).map_err(|e| fail(&png, &e))?;
    }
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        render(figure, &root).map_err(|e| fail(&svg, &e))?;
    }
    Ok([png, svg])
}

fn render<DB: DrawingBackend>(
    figure: &impl Figure,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    figure.draw(root)?;
    // Writes the file (the bitmap backend encodes the PNG here).
    root.present()
}

/// The decades `10^lo ..= 10^hi` that hold every positive value of `values`, with `lo`
/// at least `floor` (smaller values are drawn at the axis' edge).
pub fn log_span(values: impl IntoIterator<Item = f64>, floor: i32, hi: i32) -> (f64, f64) {
    let lo = values
        .into_iter()
        .filter(|&v| v > 0.0)
        .map(|v| v.log10().floor() as i32)
        .min()
        .unwrap_or(floor)
        .clamp(floor, hi - 1);
    (10f64.powi(lo), 10f64.powi(hi))
}

/// `10^k` as a tick label: `1`, `0.1`, `0.01`, then `1e-3`, … (only decades are labelled on
/// log axes; other ticks get no text).
pub fn decade_label(v: f64) -> String {
    let k = v.log10();
    if (k - k.round()).abs() > 1e-6 {
        return String::new();
    }
    match k.round() as i32 {
        0 => "1".into(),
        -1 => "0.1".into(),
        -2 => "0.01".into(),
        k => format!("1e{k}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_spans_and_decade_labels() {
        assert_eq!(log_span([0.003, 0.5, 0.0], -12, 0), (1e-3, 1.0));
        assert_eq!(log_span([1e-300], -12, 0), (1e-12, 1.0));
        assert_eq!(log_span([], -12, 0), (1e-12, 1.0));
        assert_eq!(log_span([0.7], -12, 0), (0.1, 1.0));
        assert_eq!(decade_label(1.0), "1");
        assert_eq!(decade_label(0.01), "0.01");
        assert_eq!(decade_label(1e-7), "1e-7");
        assert_eq!(decade_label(2e-7), "");
    }
}
