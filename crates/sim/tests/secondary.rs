//! Secondary control in the loop: voltage restoration and proportional sharing after a load
//! step, with and without packet loss, on one bus and on a meshed grid; and the paper's case
//! study with the static set {1, 2, 4, 5}, with and without the jammer, in sdmg's consistent
//! form and in the paper's printed form (`[control] secondary_form`).

mod common;
use common::edit;
use sdmg_sim::scenario::{Policy, Scenario, SecondaryForm};
use sdmg_sim::summary::Summary;
use sdmg_sim::{Options, run};

const V_REF: f64 = 380.0;

/// Four VSCs of different capacity (16.3 kW) and two CSCs (4.5 kW) on the case study's bus;
/// a 20 % load step at 5 s (to 17.3 kW); the only tertiary period ends 2 s later.
fn one_bus(loss: f64) -> String {
    edit(
        include_str!("fixtures/one-bus-step.toml"),
        "loss = 0.0",
        &format!("loss = {loss:?}"),
    )
}

fn simulate(s: &Scenario) -> (Summary, Vec<Vec<f64>>) {
    let mut csv = Vec::new();
    let summary = run(s, &Options::default(), &mut csv, &mut |_, _| {}).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let rows = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map_while(|x| x.parse().ok()).collect())
        .collect();
    (summary, rows)
}

fn restores_and_shares(loss: f64) {
    let s = Scenario::from_toml_str(&one_bus(loss), "one-bus.toml").unwrap();
    let (summary, rows) = simulate(&s);
    // The step really disturbs the voltage by more than the tolerance...
    let dip = rows
        .iter()
        .filter(|r| r[0] > 5.0 && r[0] < 5.5)
        .map(|r| r[1])
        .fold(f64::INFINITY, f64::min);
    assert!(dip < V_REF * (1.0 - 1e-3), "dip to {dip} V");
    // ...and 2 s later the voltage is back and the currents are shared in proportion.
    let v = *summary.final_state.bus_voltage.get("bus").unwrap();
    assert!((v - V_REF).abs() < 1e-3 * V_REF, "loss {loss}: v = {v}");
    let j_sc = summary.periods[0].j_sc.unwrap();
    assert!(j_sc < 0.05, "loss {loss}: J^sc = {j_sc} A");
    // Proportional sharing checked directly too: i_u / P_{u,M} equal across the VSCs.
    let per_watt: Vec<f64> = [("1", 4000.0), ("2", 4800.0), ("4", 3100.0), ("5", 4400.0)]
        .iter()
        .map(|(id, p)| summary.final_state.der_current.get(id).unwrap() / p)
        .collect();
    let spread = per_watt.iter().cloned().fold(f64::MIN, f64::max)
        - per_watt.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        spread * 3000.0 < 0.02,
        "loss {loss}: per-watt currents {per_watt:?}"
    );
}

#[test]
fn restores_voltage_and_shares_after_a_load_step() {
    restores_and_shares(0.0);
}

#[test]
fn still_converges_with_half_the_packets_lost() {
    restores_and_shares(0.5);
}

#[test]
fn restores_the_mean_vsc_voltage_on_a_meshed_grid() {
    let text = include_str!("fixtures/meshed-step.toml");
    let s = Scenario::from_toml_str(text, "meshed.toml").unwrap();
    let (summary, _) = simulate(&s);
    let v = &summary.final_state.bus_voltage;
    let mean = (v.get("a").unwrap() + v.get("c").unwrap()) / 2.0;
    assert!(
        (mean - V_REF).abs() < 1e-3 * V_REF,
        "mean VSC voltage {mean}"
    );
    // The lines drop voltage towards the load bus b, so it sits below the VSC buses.
    assert!(*v.get("b").unwrap() < mean - 0.1);
    let i = &summary.final_state.der_current;
    let ratio = i.get("1").unwrap() / i.get("2").unwrap();
    assert!(
        (ratio - 1.5).abs() < 1e-3,
        "sharing 6 kW : 4 kW, got ratio {ratio}"
    );
}

/// The embedded case study with the static set {1, 2, 4, 5}, jammer kept or removed.
fn case_study(jammed: bool) -> Summary {
    case_study_in(jammed, SecondaryForm::Consistent)
}

fn case_study_in(jammed: bool, form: SecondaryForm) -> Summary {
    let mut s = Scenario::case_study();
    assert_eq!(s.control.secondary_form, SecondaryForm::Consistent);
    s.control.secondary_form = form;
    s.selection.policy = Policy::Static;
    assert_eq!(s.selection.fixed_set(), Some(&[1, 2, 4, 5][..]));
    if !jammed {
        s.events.retain(|e| !e.kind.is_jam());
    }
    simulate(&s).0
}

#[test]
fn case_study_without_the_jammer_shares_in_every_period() {
    let summary = case_study(false);
    assert_eq!(summary.periods.len(), 3);
    for p in &summary.periods {
        assert_eq!(p.vsc, [1, 2, 4, 5]);
        let j = p.j_sc.unwrap();
        assert!(j < 0.05, "period {}: J^sc = {j} A", p.index + 1);
    }
}

#[test]
fn case_study_with_the_jammer_breaks_sharing_after_each_load_step() {
    let summary = case_study(true);
    // The jammer isolates DER 2 from 5 s on; a load step comes in the middle of every period.
    // Not sharing: J^sc ≥ 0.1 A, the campaign's threshold (0.97, 1.89 and 0.18 A; the last
    // would be 0.90 A without the cascaded anti-windup, docs/model.md).
    for p in &summary.periods {
        let j = p.j_sc.unwrap();
        assert!(j >= 0.1, "period {}: J^sc = {j} A", p.index + 1);
    }
}

/// The paper's printed equations give a much larger J^sc under the jammer than the
/// consistent form (Table III(b) prints 9.28, 9.60 and 4.80 A; the consistent form gives
/// about 1 A). Measured: 24.1, 25.5 and 30.0 A against 0.97, 1.89 and 0.18 A. The printed
/// current error `ĩ_u − α_u·V·ī_u` fed to a PI that adds to v*_u is positive feedback: the
/// VSCs run onto their current limits, with or without the jammer (docs/model.md).
#[test]
fn case_study_in_the_papers_printed_form_has_a_much_larger_j_sc_under_the_jammer() {
    let consistent = case_study_in(true, SecondaryForm::Consistent);
    let paper = case_study_in(true, SecondaryForm::Paper);
    let unjammed = case_study_in(false, SecondaryForm::Paper);
    assert_eq!(paper.periods.len(), 3);
    for ((c, p), u) in consistent
        .periods
        .iter()
        .zip(&paper.periods)
        .zip(&unjammed.periods)
    {
        let (c_j, p_j, u_j) = (c.j_sc.unwrap(), p.j_sc.unwrap(), u.j_sc.unwrap());
        let n = p.index + 1;
        assert_eq!(p.vsc, [1, 2, 4, 5], "period {n}: no takeover");
        assert!(c_j < 2.0, "period {n}: consistent J^sc = {c_j} A");
        assert!(
            p_j > 10.0 && p_j > 5.0 * c_j,
            "period {n}: printed J^sc = {p_j} A, consistent {c_j} A"
        );
        // Not the jammer's doing: without it the printed form does not share either.
        assert!(u_j > 10.0, "period {n}: printed, no jammer: J^sc = {u_j} A");
    }
}
