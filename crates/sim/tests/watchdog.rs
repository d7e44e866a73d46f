//! The CSC watchdog in the loop: it takes over only when no voltage source is left, never on
//! the steady offset of a droop-only grid, and never against a fixed `mode = "csc"`.

mod common;
use common::{MESHED, edit, simulate_every};
use sdmg_sim::scenario::Scenario;
use sdmg_sim::summary::Summary;

/// The meshed fixture with droops of 1.8 Ω and 1.4 Ω on its VSCs, so that droop alone leaves
/// every bus 4.4 % below v_ref, 5.4 % after the load step; DER 3 fixed to CSC, DER 4 a CSC
/// only because the static set leaves it out.
fn low_mesh() -> String {
    let text = edit(MESHED, "droop = 0.4", "droop = 1.8");
    let text = edit(&text, "droop = 0.3", "droop = 1.4");
    edit(
        &text,
        "capacity = 2500\nbus = \"b\"\n",
        "capacity = 2500\nbus = \"b\"\nmode = \"csc\"\n",
    )
}

fn simulate(text: &str) -> (Summary, String) {
    simulate_every(
        &Scenario::from_toml_str(text, "low-mesh.toml").unwrap(),
        1e-4,
    )
}

/// The rows of the time series as (time, bus voltages, modes by DER id 1..).
fn rows(csv: &str) -> Vec<(f64, Vec<f64>, Vec<String>)> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let buses = header.iter().filter(|c| c.starts_with("v_")).count();
    let modes = header.iter().position(|c| c.starts_with("mode_")).unwrap();
    lines
        .map(|r| {
            let c: Vec<&str> = r.split(',').collect();
            let v = c[1..=buses].iter().map(|x| x.parse().unwrap()).collect();
            let m = c[modes..].iter().map(|x| x.to_string()).collect();
            (c[0].parse().unwrap(), v, m)
        })
        .collect()
}

#[test]
fn a_droop_only_grid_below_the_band_keeps_its_cscs() {
    let (summary, csv) = simulate(&low_mesh());
    let rows = rows(&csv);
    assert_eq!(rows.len(), 30_001);
    for (t, v, modes) in &rows {
        // The scenario is what it claims: every bus 4–6 % low, outside the watchdog's band.
        for x in v {
            let low = 1.0 - x / 380.0;
            assert!(low > 0.04 && low < 0.06, "t = {t}: bus at {x} V");
        }
        assert_eq!(modes, &["vsc", "vsc", "csc", "csc"], "t = {t}");
    }
    let fin = &summary.final_state;
    assert_eq!(fin.der_mode.get("3").map(String::as_str), Some("csc"));
    assert_eq!(fin.der_mode.get("4").map(String::as_str), Some("csc"));
    // The load step at 0.5 s did move the buses (from 4.4 % to 5.4 % low).
    let at = |time: f64| &rows[(time / 1e-4).round() as usize].1;
    assert!(
        at(0.4)[3] - at(1.0)[3] > 3.0,
        "{:?} vs {:?}",
        at(0.4),
        at(1.0)
    );
}

#[test]
fn a_fixed_csc_stays_csc_when_every_vsc_trips() {
    let text = low_mesh()
        + "\n[[event]]\nat = 1.5\nkind = \"trip\"\nder = 1\n\
           \n[[event]]\nat = 1.5\nkind = \"trip\"\nder = 2\n";
    let (summary, csv) = simulate(&text);
    let rows = rows(&csv);
    // DER 4 takes over the bus; DER 3, fixed to CSC, never does.
    let takeover = rows
        .iter()
        .find(|r| r.2[3] == "vsc")
        .expect("DER 4 takes over");
    assert!(
        takeover.0 > 1.5 && takeover.0 <= 1.5 + 0.01,
        "at {} s",
        takeover.0
    );
    for (t, _, modes) in &rows {
        assert_eq!(modes[2], "csc", "t = {t}");
    }
    let fin = &summary.final_state;
    assert_eq!(fin.der_mode.get("3").map(String::as_str), Some("csc"));
    assert_eq!(fin.der_mode.get("4").map(String::as_str), Some("vsc"));
}
