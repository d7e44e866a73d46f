//! The per-period record of `summary.json`: the bus-voltage band, the load and online DERs at
//! the period's end, the VSC set at the period's end beside the one decided, watchdog takeovers,
//! and the DERs missing from the decoded rosters.

mod common;
use common::{SOLE_VSC, edit, simulate_every};
use sdmg_sim::scenario::{Policy, Scenario};
use sdmg_sim::summary::Summary;
use sdmg_sim::{Options, run};

/// The run's summary and its time series, one row per primary step.
fn simulate(s: &Scenario) -> (Summary, String) {
    simulate_every(s, s.control.primary_period)
}

/// (time, voltage of the first bus) of every row.
fn voltages(csv: &str) -> Vec<(f64, f64)> {
    csv.lines()
        .skip(1)
        .map(|r| {
            let mut c = r.split(',');
            let t = c.next().unwrap().parse().unwrap();
            (t, c.next().unwrap().parse().unwrap())
        })
        .collect()
}

#[test]
fn band_load_and_online_at_the_end_of_each_period() {
    let text = sdmg_sim::scenario::CASE_STUDY
        .replace("duration = 60.0", "duration = 40.0")
        .replace(
            "# Other kinds",
            "[[event]]\nat = 25.0\nkind = \"trip\"\nder = 9\n# Other",
        );
    let mut s = Scenario::from_toml_str(&text, "case.toml").unwrap();
    s.selection.policy = Policy::Static;
    let (summary, csv) = simulate(&s);
    let v = voltages(&csv);
    assert_eq!(summary.periods.len(), 2);
    for p in &summary.periods {
        let end = p.start + s.control.tertiary_period;
        // Every recorded sample of the period (its end included) lies in the band, and the
        // band's edges are samples.
        let inside: Vec<f64> = v
            .iter()
            .filter(|(t, _)| *t >= p.start - 1e-9 && *t <= end + 1e-9)
            .map(|&(_, x)| x)
            .collect();
        let lo = inside.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = inside.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(p.v_band, [lo, hi], "period {}", p.index);
        assert!(lo < hi, "the load steps move the bus: {:?}", p.v_band);
    }
    // The load steps at 10 s and 30 s; DER 9 trips at 25 s.
    assert_eq!(summary.periods[0].load, Some(17300.0));
    assert_eq!(summary.periods[1].load, Some(12500.0));
    assert_eq!(
        summary.periods[0].online.as_deref(),
        Some(&[1, 2, 3, 4, 5, 6, 7, 8, 9][..])
    );
    assert_eq!(
        summary.periods[1].online.as_deref(),
        Some(&[1, 2, 3, 4, 5, 6, 7, 8][..])
    );
    // The static policy has no power-talk channel, hence no rosters.
    assert!(summary.periods.iter().all(|p| p.missing.is_none()));
}

/// Re-derived from the views of the case study (whose third channel has, with the default
/// resilient protocol, two collided DERs that nobody decodes).
#[test]
fn missing_ders_are_those_absent_from_some_decoded_roster() {
    let (summary, _) = simulate(&Scenario::case_study());
    for p in &summary.periods {
        let (Some(views), Some(missing)) = (&p.views, &p.missing) else {
            panic!("period {}: a dynamic period has views and missing", p.index);
        };
        let expected: Vec<u32> = views
            .0
            .iter()
            .map(|(id, _)| id.parse::<u32>().unwrap())
            .filter(|id| {
                views
                    .0
                    .iter()
                    .any(|(_, v)| v.roster.get(&id.to_string()).is_none())
            })
            .collect();
        assert_eq!(missing, &expected, "period {}", p.index);
        if p.agreed == Some(true) {
            // One roster shared by all: a DER is missing from it or from none.
            let first = &views.0[0].1.roster;
            assert!(
                missing
                    .iter()
                    .all(|id| first.get(&id.to_string()).is_none())
            );
        }
    }
}

/// `vsc` is the set in VSC mode at the period's end: the static set's sole VSC trips at 2 s,
/// DERs 2 and 3 take the bus over by the watchdog, and the period ends with them as VSCs.
#[test]
fn vsc_is_the_set_at_the_end_of_the_period_takeovers_included() {
    let text = edit(SOLE_VSC, "duration = 4.0", "duration = 8.0");
    let (summary, _) = simulate(&Scenario::from_toml_str(&text, "sole.toml").unwrap());
    assert_eq!(summary.periods.len(), 2);
    let first = &summary.periods[0];
    assert_eq!(first.online.as_deref(), Some(&[2, 3][..]));
    assert_eq!(first.vsc, [2, 3]);
    assert_eq!(first.takeovers, [2, 3]);
    // The decision is still the assigned set, with its J^cq over the three DERs at 0 s.
    let decision = first.decision.as_ref().expect("a static period's decision");
    assert_eq!(decision.vsc, [1]);
    assert!(decision.j_cq > 1e-6, "J^cq = {}", decision.j_cq);
    // With no CSC left the two VSCs absorb power only if P_d < 0: J^cq ≈ 0 at the end.
    assert!(first.j_cq < 1e-12, "J^cq = {}", first.j_cq);
    assert!(first.feasible);
    // Period 2: the static set is offline, the previous roles stand; nobody takes over again.
    let second = &summary.periods[1];
    assert_eq!(second.vsc, [2, 3]);
    assert_eq!(
        second.decision.as_ref().map(|d| &d.vsc[..]),
        Some(&[2, 3][..])
    );
    assert!(second.takeovers.is_empty());
    let json = serde_json::to_value(second).unwrap();
    assert!(
        json.get("takeovers").is_none(),
        "skipped when empty: {json}"
    );
    assert!(serde_json::to_value(first).unwrap()["takeovers"] == serde_json::json!([2, 3]));
}

/// A load step on a period's boundary belongs to the next period: with T^tc = 30 s the case
/// study's step from 17.3 to 12.5 kW at 30.0 s falls on the first period's end. J^sc compares
/// the currents averaged over the last secondary period with the load they carried then;
/// the 12.5 kW switched in at that very step would give 12.6 A (the 4.8 kW difference over
/// v_ref) for a period that shares to within 0.01 A.
#[test]
fn a_load_step_on_the_boundary_counts_in_the_next_period() {
    let text = edit(
        &edit(
            sdmg_sim::scenario::CASE_STUDY,
            "tertiary_period = 20.0",
            "tertiary_period = 30.0",
        ),
        "duration = 60.0",
        "duration = 90.0",
    );
    let s = Scenario::from_toml_str(&text, "case_study.toml").unwrap();
    assert_eq!(s.control.tertiary_period, 30.0);
    let mut csv = Vec::new();
    let summary = run(&s, &Options { record_every: 0.1 }, &mut csv, &mut |_, _| {}).unwrap();
    let first = &summary.periods[0];
    assert_eq!(first.load, Some(17_300.0));
    assert!(first.j_sc.unwrap() < 0.1, "J^sc {:?}", first.j_sc);
    assert_eq!(summary.periods[1].load, Some(15_500.0));
}
