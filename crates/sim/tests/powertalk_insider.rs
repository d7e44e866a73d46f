//! An insider on power talk (`kind = "insider"` with `capacity_factor` or `claim_links`) on
//! the simulated case study: without `[security] claims` its lie changes the selection and
//! breaks the sharing; with it (the default) every period decides as without the attack. And
//! the reaction to a flag (`[security] exclude_flagged`, the default): an insider flagged by
//! the plausibility check is out of the voltage-source set from the next selection on.

use sdmg_sim::scenario::{CASE_STUDY, Scenario};
mod common;
use common::{every_j_sc, j_sc};
use sdmg_sim::summary::Summary;
use sdmg_sim::{Options, run};

fn simulate(text: &str) -> Summary {
    let s = Scenario::from_toml_str(text, "case_study.toml").unwrap();
    run(
        &s,
        &Options { record_every: 1e-2 },
        std::io::sink(),
        &mut |_, _| {},
    )
    .unwrap()
}

/// The case study without `[generation]`: the listed capacities are the ratings.
fn fixed_capacities() -> String {
    let section = "[generation]\nmin = 1000.0                  # p_min [W]\nmax = 4000.0                  # p_max [W]\n";
    assert!(CASE_STUDY.contains(section));
    CASE_STUDY.replace(section, "")
}

/// An insider from t = 0 on `der` with `lie` (TOML keys).
fn insider(der: u32, lie: &str) -> String {
    format!("[[event]]\nat = 0.0\nkind = \"insider\"\nder = {der}\n{lie}\n")
}

/// Each period's decided set.
fn decisions(s: &Summary) -> Vec<Vec<u32>> {
    s.periods
        .iter()
        .map(|p| p.decision.as_ref().expect("a decision").vsc.clone())
        .collect()
}

fn bus(s: &Summary) -> f64 {
    s.final_state.bus_voltage.get("bus").copied().unwrap()
}

/// DER 3 (2 kW) claims four times its capacity. Unchecked, every view believes the CSCs
/// would produce more than the demand and selects DER 3's own subgraph {3, 6, 8}, which
/// cannot share with the rest (J^sc 1.2 to 4.1 A). DER 1 claiming 12 kW keeps its set but
/// takes four times its share (J^sc up to 7.4 A). Checked, each claim is capped at the
/// rating (here the capacity) in every view: the attack-free sets and sharing.
#[test]
fn a_capacity_claim_above_the_rating_does_not_change_the_selection() {
    let text = fixed_capacities();
    let clean = simulate(&text);
    every_j_sc(&clean, 0, |j| j < 0.1);
    let off = format!("{text}\n[security]\nclaims = false\n");

    let attacked = simulate(&format!("{off}{}", insider(3, "capacity_factor = 4.0")));
    assert_eq!(decisions(&attacked), [[3, 6, 8]; 3]);
    every_j_sc(&attacked, 0, |j| j > 1.0);
    let defended = simulate(&format!("{text}{}", insider(3, "capacity_factor = 4.0")));
    assert_eq!(decisions(&defended), decisions(&clean));
    every_j_sc(&defended, 0, |j| j < 0.1);

    let greedy = simulate(&format!("{off}{}", insider(1, "capacity = 12000.0")));
    assert_eq!(decisions(&greedy), decisions(&clean));
    assert!(
        j_sc(&greedy).iter().any(|&j| j > 5.0),
        "{:?}",
        j_sc(&greedy)
    );
    let defended = simulate(&format!("{text}{}", insider(1, "capacity = 12000.0")));
    assert_eq!(decisions(&defended), decisions(&clean));
    every_j_sc(&defended, 0, |j| j < 0.1);
    for p in &defended.periods {
        for (id, view) in &p.views.as_ref().unwrap().0 {
            let claimed = view.roster.get("1").copied().unwrap();
            assert!(claimed <= 3000.0 * 1.0017, "DER {id}'s view: {claimed} W");
        }
    }
}

/// DER 1 claims a link to DER 8, 575 m away in the other subgraph. Unchecked, every view
/// has it: the sets of periods 1 and 3 take DER 8 in (it then hears no other VSC and steps
/// down, so J^sc stays low; with the plain rule period 2 would take {1, 4, 8}, J^sc 1.8 A, where
/// the robust rule prefers the triangle {1, 4, 7}). With the both-ends rule no view counts
/// the link (DER 8 does not claim it): the attack-free sets.
#[test]
fn a_one_sided_link_claim_does_not_change_the_selection() {
    let clean = simulate(CASE_STUDY);
    let lie = insider(1, "claim_links = [8]");
    let attacked = simulate(&format!("{CASE_STUDY}\n[security]\nclaims = false\n{lie}"));
    assert_eq!(
        decisions(&attacked),
        [vec![1, 4, 5, 7, 8], vec![1, 4, 7], vec![1, 4, 5, 7, 8]]
    );
    assert_ne!(decisions(&attacked), decisions(&clean));
    let defended = simulate(&format!("{CASE_STUDY}{lie}"));
    assert_eq!(decisions(&defended), decisions(&clean));
    for p in &defended.periods {
        for view in p.views.as_ref().unwrap().0.iter().map(|(_, v)| v) {
            assert!(!view.edges.contains(&[1, 8]));
        }
    }
    every_j_sc(&defended, 0, |j| j < 0.1);
}

/// The insider of `an_insider_is_flagged_and_its_bias_refused_by_the_plausibility_check`
/// (DER 1, +25 V on its gossip from 25 s, plausibility 5 %): flagged in period 2 by its VSC
/// neighbours 4 and 7, who claim no link to it in that period's channel (at 30 s). DER 1
/// still claims both: two DERs disown it, and every view takes it out of the candidates.
/// It is a CSC from that selection on (it gossips no more, so it is flagged no more), and the
/// bus and the sharing stay as without the attack. Without the insider nobody is excluded.
#[test]
fn a_flagged_insider_is_excluded_from_the_next_selection() {
    let security = "[security]\nplausibility = 0.05\n";
    let lie = "[[event]]\nat = 25.0\nkind = \"insider\"\nder = 1\nv_bias = 25.0\n";
    let s = simulate(&format!("{CASE_STUDY}\n{security}{lie}"));
    let flagged: Vec<&[u32]> = s.periods.iter().map(|p| &p.flagged[..]).collect();
    assert_eq!(flagged, [&[][..], &[1][..], &[][..]]);
    let excluded: Vec<&[u32]> = s.periods.iter().map(|p| &p.excluded[..]).collect();
    assert_eq!(excluded, [&[][..], &[1][..], &[1][..]]);
    assert_eq!(
        decisions(&s),
        [vec![1, 4, 5, 7], vec![4, 5, 7], vec![4, 5, 7]]
    );
    assert!(!s.periods[2].vsc.contains(&1));
    assert!((bus(&s) - 380.0).abs() < 0.1, "bus at {} V", bus(&s));
    every_j_sc(&s, 0, |j| j < 0.1);
    assert!(s.periods.iter().all(|p| p.agreed == Some(true)));

    // Switched off, the flags change no claim: DER 1 stays in the sets and is flagged again.
    let kept = simulate(&format!(
        "{CASE_STUDY}\n{security}exclude_flagged = false\n{lie}"
    ));
    assert!(kept.periods.iter().all(|p| p.excluded.is_empty()));
    assert!(decisions(&kept)[2].contains(&1));

    let honest = simulate(&format!("{CASE_STUDY}\n{security}"));
    assert!(honest.periods.iter().all(|p| p.excluded.is_empty()));
    assert_eq!(decisions(&honest), decisions(&simulate(CASE_STUDY)));
}
