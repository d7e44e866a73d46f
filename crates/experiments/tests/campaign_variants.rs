//! Single runs of the fault campaign whose variant meets a failure class of DVSSS:
//! the variant is drawn as the campaign draws it, then simulated and checked on its own.

use sdmg_experiments::campaign::Campaign;
use sdmg_experiments::{CampaignParams, Header};
use sdmg_sim::scenario::Policy;
use sdmg_sim::{Options, run};

/// Run 156 of the 14-DER campaign (`sdmg experiment campaign --runs 200 --scenario
/// examples/fourteen-ders.toml`, seed 1), period 3: a load step at 82.31 s, in the repair's request
/// slot, is sensed busy by eight DERs and idle by six. The six decide at 82.45 s, the eight
/// run one more repair round and the report and decide at 83.53 s, on the same view. Two of
/// the six are VSCs of the agreed set {2, 3, 7, 8, 12, 13}; they hear no other VSC for
/// T^cut while the eight are still in the channel; a VSC that has heard no other since its
/// role began waits `Dvsss::channel_lag` longer, so the set stays whole.
#[test]
fn a_vsc_that_leaves_the_channel_first_waits_for_the_others() {
    let text = include_str!("../../../examples/fourteen-ders.toml").to_string();
    let params = CampaignParams {
        periods: 3,
        trips: true,
    };
    let c = Campaign::new(Header::campaign(text, 1, 200, params), "fourteen-ders").unwrap();
    let v = c.variant(156);
    let s = v.scenario(c.scenario(), Policy::Dynamic, c.duration());
    let load_steps: Vec<f64> = s
        .events
        .iter()
        .filter(|e| matches!(e.kind, sdmg_sim::scenario::EventKind::Load { .. }))
        .map(|e| e.at)
        .collect();
    assert!(load_steps.iter().any(|&t| (82.3..82.31).contains(&t)));
    let summary = run(&s, &Options::default(), std::io::sink(), &mut |_, _| {}).unwrap();
    let p = &summary.periods[2];
    assert_eq!(p.agreed, Some(true));
    assert_eq!(p.decision.as_ref().unwrap().vsc, [2, 3, 7, 8, 12, 13]);
    assert!(p.stepped_down.is_empty(), "{:?}", p.stepped_down);
    assert_eq!(p.vsc, [2, 3, 7, 8, 12, 13]);
    assert!(p.j_sc.unwrap() < 0.1, "J^sc = {:?}", p.j_sc);
}
