//! What a campaign checks before it runs: the duration, and the static set its static runs use.

use crate::ExperimentError;
use sdmg_sim::scenario::{Mode, Scenario};

/// Relative tolerance of the whole-number check of the duration (as for the control periods).
const TOLERANCE: f64 = 1e-9;
/// The most tertiary periods a run may have.
pub const MAX_PERIODS: u64 = 1 << 32;

/// The number of tertiary periods of `duration` [s], by default the scenario's `[run]
/// duration`: it must be a positive whole number of `T^tc`.
pub fn periods(
    scenario: &Scenario,
    origin: &str,
    duration: Option<f64>,
) -> Result<u64, ExperimentError> {
    let t = scenario.control.tertiary_period;
    let (d, what) = match duration {
        Some(d) => (d, "--duration".to_string()),
        None => (
            scenario.run.duration,
            format!("{origin}: run.duration (pass --duration to override it)"),
        ),
    };
    let ratio = d / t;
    let n = ratio.round();
    if d.is_finite() && n >= 1.0 && n <= MAX_PERIODS as f64 && (ratio - n).abs() <= TOLERANCE * n {
        return Ok(n as u64);
    }
    let shown = (ratio * 1e6).round() / 1e6;
    Err(ExperimentError::Duration {
        what,
        message: format!(
            "got {d} s = {shown} × T^tc (control.tertiary_period T^tc = {t} s); e.g. {} s",
            t * n.clamp(1.0, 3.0)
        ),
    })
}

/// The scenario's static set, checked as `policy = "static"` would check it: no DER with
/// `mode = "csc"` in it, every DER with `mode = "vsc"` in it, one of its DERs online at t = 0.
pub fn static_set(scenario: &Scenario, origin: &str) -> Result<Vec<u32>, ExperimentError> {
    let set = crate::listed_static_set(scenario, origin, "campaign")?;
    let bad = |message: String| ExperimentError::StaticSet {
        origin: origin.to_string(),
        message: format!("{message}, so the campaign's static runs cannot use it"),
    };
    for d in &scenario.ders {
        let listed = set.contains(&d.id);
        if listed && d.mode == Mode::Csc {
            return Err(bad(format!(
                "der {} has mode = \"csc\" and cannot be in the static voltage source set",
                d.id
            )));
        }
        if !listed && d.mode == Mode::Vsc {
            return Err(bad(format!(
                "der {} has mode = \"vsc\" but is not in the static voltage source set",
                d.id
            )));
        }
    }
    if !scenario
        .ders
        .iter()
        .any(|d| d.online && set.contains(&d.id))
    {
        return Err(bad(
            "no DER of the static set is online at t = 0, so nothing holds the bus voltage"
                .to_string(),
        ));
    }
    Ok(set)
}
