//! The look shared by every plot: the embedded font, text sizes, colours.
//!
//! Text is drawn with DejaVu Sans, compiled into the binary (`assets/fonts/`, licence
//! beside it) and registered with plotters under the generic family `sans-serif`, so PNGs
//! render their text on a machine without any font package, and SVG viewers fall back to
//! their own sans-serif.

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
