//! The look shared by every plot: the embedded font, text sizes, colours.
//!
//! Text is drawn with DejaVu Sans, compiled into the binary (`assets/fonts/`, licence
//! beside it) and registered with plotters under the generic family `sans-serif`, so PNGs
//! render their text on a machine without any font package, and SVG viewers fall back to
//! their own sans-serif.

use plotters::chart::{MeshStyle, SeriesLabelStyle};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::sync::OnceLock;

/// The family every text style names; also what SVG files ask their viewer for.
pub const FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37 (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font, once per process; drawing text before this fails with
/// "font unavailable".
pub fn register() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS)
            .map_err(|_| "the embedded DejaVu Sans font does not parse".to_string())
    })
    .clone()
}

/// Figure title.
pub fn title() -> TextStyle<'static> {
    (FAMILY, 26).into_font().color(&BLACK)
}

/// Axis descriptions.
pub fn axis_label() -> TextStyle<'static> {
    (FAMILY, 20).into_font().color(&BLACK)
}

/// Tick labels, legends and annotations.
pub fn tick() -> TextStyle<'static> {
    (FAMILY, 16).into_font().color(&BLACK)
}

/// DVSSS (Okabe–Ito blue: distinguishable for colour-blind readers, and in grey).
pub const DYNAMIC: RGBColor = RGBColor(0, 114, 178);
/// The static set (Okabe–Ito vermillion).
pub const STATIC: RGBColor = RGBColor(213, 94, 0);
/// Reference lines such as `p_abs`.
pub const REFERENCE: RGBColor = RGBColor(90, 90, 90);
/// Grid lines.
pub const GRID: RGBColor = RGBColor(225, 225, 225);

/// A chart on `root` under `title`, with the margins of a single-panel figure and
/// `y_label_area` [px] left of the axis for the tick labels and the axis description.
pub fn chart<'a, 'b, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    y_label_area: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(title, self::title())
        .margin(24)
        .x_label_area_size(64)
        .y_label_area_size(y_label_area);
    builder
}

/// The mesh of `chart` in the shared text sizes and grid colour; the caller adds the axis
/// descriptions and tick formats.
pub fn mesh<'a, 'b, X, Y, DB>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
    DB: DrawingBackend,
{
    let mut mesh = chart.configure_mesh();
    mesh.axis_desc_style(axis_label())
        .label_style(tick())
        .light_line_style(GRID.mix(0.5))
        .bold_line_style(GRID);
    mesh
}

/// The legend box of `chart` at `at`: tick-sized text on a nearly opaque white, framed.
pub fn legend<'a, 'b, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &'b mut ChartContext<'a, DB, CT>,
    at: SeriesLabelPosition,
) -> SeriesLabelStyle<'a, 'b, DB, CT> {
    let mut legend = chart.configure_series_labels();
    legend
        .position(at)
        .label_font(tick())
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK);
    legend
}

/// A line's entry in the legend: 28 px of `stroke`.
pub fn swatch(stroke: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], stroke)
}
