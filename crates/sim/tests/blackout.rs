//! A run in which every DER trips says so: `blackouts` in the summary, while the time series
//! goes on to the end of the run.

mod common;
use common::MESHED;
use sdmg_sim::scenario::{CASE_STUDY, Scenario};
use sdmg_sim::summary::{Blackout, Summary};
use sdmg_sim::{Options, run};

/// Runs `text` with every DER tripping at `trips` (id, time [s]), then `more` events.
fn run_with(text: &str, trips: &[(u32, f64)], more: &str) -> (Summary, String) {
    let mut text = text.to_string();
    for (der, at) in trips {
        text.push_str(&format!(
            "\n[[event]]\nat = {at}\nkind = \"trip\"\nder = {der}\n"
        ));
    }
    text.push_str(more);
    let s = Scenario::from_toml_str(&text, "dark.toml").unwrap();
    let mut csv = Vec::new();
    let summary = run(&s, &Options::default(), &mut csv, &mut |_, _| {}).unwrap();
    (summary, String::from_utf8(csv).unwrap())
}

/// The meshed fixture (static set, droop only, 3 s): DERs 2–4 trip at 1 s, DER 1, the last,
/// at 1.2 s; then `more` events.
fn meshed_goes_dark(more: &str) -> (Summary, String) {
    run_with(MESHED, &[(2, 1.0), (3, 1.0), (4, 1.0), (1, 1.2)], more)
}

#[test]
fn a_run_without_any_der_reports_the_blackout() {
    // Static, and the dynamic case study (30 s) whose nine DERs trip after the first
    // selection, at 25 s.
    let (meshed, meshed_csv) = meshed_goes_dark("");
    let trips: Vec<(u32, f64)> = (1..=9).map(|id| (id, 25.0)).collect();
    let case = CASE_STUDY.replace("duration = 60.0", "duration = 30.0");
    let (dynamic, dynamic_csv) = run_with(&case, &trips, "");
    for (summary, csv, start, modes) in [
        (meshed, meshed_csv, 1.2, 4),
        (dynamic, dynamic_csv, 25.0, 9),
    ] {
        let name = &summary.scenario;
        assert_eq!(summary.blackouts, [Blackout { start, end: None }], "{name}");
        let json = serde_json::to_value(&summary).unwrap();
        assert_eq!(
            json["blackouts"],
            serde_json::json!([{ "start": start, "end": null }])
        );
        // The time series is complete, every DER off from then on, the buses discharged.
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        let end = summary.duration;
        assert_eq!(rows.len(), (end / 1e-3).round() as usize + 1, "{name}");
        let off = ",off".repeat(modes);
        for row in &rows[(start / 1e-3).round() as usize..] {
            assert!(row.ends_with(&off), "{name}: {row}");
        }
        for (bus, v) in &summary.final_state.bus_voltage.0 {
            assert!(v.abs() < 1.0, "{name}: bus {bus} at {v} V");
        }
    }
}

#[test]
fn a_join_ends_the_blackout_and_starts_the_bus() {
    let join = "\n[[event]]\nat = 2.0\nkind = \"join\"\nder = 1\n\
                \n[[event]]\nat = 2.0\nkind = \"join\"\nder = 2\n";
    let (summary, _) = meshed_goes_dark(join);
    assert_eq!(
        summary.blackouts,
        [Blackout {
            start: 1.2,
            end: Some(2.0)
        }]
    );
    // The joiners find a dead bus, take it over and hold it on droop, as without DERs 3, 4.
    let fin = &summary.final_state;
    assert_eq!(fin.der_mode.get("1").map(String::as_str), Some("vsc"));
    assert_eq!(fin.der_mode.get("2").map(String::as_str), Some("vsc"));
    for (bus, v) in &fin.bus_voltage.0 {
        assert!((v - 380.0).abs() < 0.05 * 380.0, "bus {bus} at {v} V");
    }
}

#[test]
fn no_blackout_no_field() {
    let s = Scenario::from_toml_str(MESHED, "meshed.toml").unwrap();
    let summary = run(&s, &Options::default(), std::io::sink(), &mut |_, _| {}).unwrap();
    assert!(summary.blackouts.is_empty());
    let json = serde_json::to_value(&summary).unwrap();
    assert!(json.get("blackouts").is_none(), "{json}");
}
