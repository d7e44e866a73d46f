//! The variants: pure, in their ranges, in the documented order; and what a campaign refuses.

mod common;
use common::{SHORT, campaign};
use rand::{Rng, RngCore};
use sdmg_experiments::campaign::Campaign;
use sdmg_experiments::campaign::setup::periods;
use sdmg_experiments::campaign::variant::{Space, Variant};
use sdmg_experiments::{CampaignParams, ExperimentError, Header};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::{CASE_STUDY, EventKind, Policy, Scenario};

fn case_study_space(trips: bool) -> Space {
    Space::new(&Scenario::case_study(), 3, trips)
}

#[test]
fn variants_are_pure_and_within_their_ranges() {
    let space = case_study_space(true);
    let n = 400;
    let variants: Vec<Variant> = (0..n).map(|i| space.draw(1, i)).collect();
    // A function of (scenario, seed, i): drawn again, or by another campaign, the same.
    let c = campaign(CASE_STUDY, 1, 5, 3);
    for i in [0, 3, 4] {
        assert_eq!(c.variant(i), variants[i as usize]);
        assert_eq!(space.draw(1, i), variants[i as usize]);
        assert_ne!(space.draw(2, i), variants[i as usize], "the seed matters");
    }
    assert_ne!(variants[0], variants[1]);

    // The case study: DERs in x ∈ [−150, 650], y ∈ [0, 400], ρ = 175 m, D = 60 s, P = 3, one
    // load of 14 440 W.
    assert_eq!(space.area.x, [-325.0, 825.0]);
    assert_eq!(space.area.y, [-175.0, 575.0]);
    let (mut trips, mut rejoins) = (0, 0);
    for v in &variants {
        assert!(v.seed < 1 << 63, "{}", v.seed);
        assert!((0.0..=0.5).contains(&v.loss), "{}", v.loss);
        let j = &v.jammer;
        assert!((-325.0..=825.0).contains(&j.center[0]), "{j:?}");
        assert!((-175.0..=575.0).contains(&j.center[1]), "{j:?}");
        assert!((35.0..=140.0).contains(&j.radius), "{j:?}");
        assert!((0.0..=30.0).contains(&j.start), "{j:?}");
        assert!(
            (3..=9).contains(&v.load_steps.len()),
            "{}",
            v.load_steps.len()
        );
        assert!(v.load_steps.windows(2).all(|w| w[0].at <= w[1].at));
        for s in &v.load_steps {
            assert!((0.0..60.0).contains(&s.at), "{s:?}");
            assert_eq!(s.load, "pcc");
            assert!((10_830.0..=18_050.0).contains(&s.power), "{s:?}");
        }
        if let Some(t) = &v.trip {
            trips += 1;
            assert!((1..=9).contains(&t.der), "{t:?}");
            assert!((0.0..60.0).contains(&t.at), "{t:?}");
            if let Some(r) = t.rejoin {
                rejoins += 1;
                assert!(r >= t.at && r < 60.0, "{t:?}");
            }
        }
    }
    // P(trip) = 0.3 and P(rejoin | trip) = 0.5: 120 ± 9 trips expected of 400, 60 ± 6 rejoins.
    assert!((90..=150).contains(&trips), "{trips} trips");
    assert!(
        rejoins * 10 >= trips * 3 && rejoins * 10 <= trips * 7,
        "{rejoins}/{trips}"
    );
    let mut ders: Vec<u32> = variants
        .iter()
        .filter_map(|v| v.trip.as_ref().map(|t| t.der))
        .collect();
    ders.sort_unstable();
    ders.dedup();
    assert_eq!(ders, (1..=9).collect::<Vec<u32>>(), "every DER may trip");
}

#[test]
fn draws_follow_the_documented_order() {
    let space = case_study_space(true);
    for i in [0, 17, 1234] {
        let v = space.draw(5, i);
        let mut rng = stream(5, Purpose::Campaign, i);
        assert_eq!(v.seed, rng.next_u64() >> 1);
        assert_eq!(v.loss, rng.random_range(0.0..=0.5));
        assert_eq!(v.jammer.center[0], rng.random_range(-325.0..=825.0));
        assert_eq!(v.jammer.center[1], rng.random_range(-175.0..=575.0));
        assert_eq!(v.jammer.radius, rng.random_range(0.2 * 175.0..=0.8 * 175.0));
        assert_eq!(v.jammer.start, rng.random_range(0.0..=30.0));
        let k: u64 = rng.random_range(3..=9);
        let mut steps: Vec<(f64, f64)> = (0..k)
            .map(|_| {
                let at = rng.random_range(0.0..60.0);
                assert_eq!(rng.random_range(0..1usize), 0, "the only load");
                (at, rng.random_range(0.75 * 14_440.0..=1.25 * 14_440.0))
            })
            .collect();
        steps.sort_by(|a, b| a.0.total_cmp(&b.0));
        let got: Vec<(f64, f64)> = v.load_steps.iter().map(|s| (s.at, s.power)).collect();
        assert_eq!(got, steps);
        let trip = if rng.random::<f64>() < 0.3 {
            let der = rng.random_range(0..9usize) as u32 + 1;
            let at = rng.random_range(0.0..60.0);
            let rejoin = (rng.random::<f64>() < 0.5).then(|| rng.random_range(at..60.0));
            Some((der, at, rejoin))
        } else {
            None
        };
        assert_eq!(v.trip.as_ref().map(|t| (t.der, t.at, t.rejoin)), trip);
    }
}

#[test]
fn without_trips_only_the_trip_goes() {
    let (with, without) = (case_study_space(true), case_study_space(false));
    let mut tripped = 0;
    for i in 0..50 {
        let (a, b) = (with.draw(3, i), without.draw(3, i));
        assert!(b.trip.is_none());
        tripped += usize::from(a.trip.is_some());
        assert_eq!(Variant { trip: None, ..a }, b);
    }
    assert!(tripped > 0);
}

#[test]
fn trips_never_take_the_last_source_nor_a_der_with_its_own_events() {
    let text = include_str!("fixtures/trippable.toml");
    let s = Scenario::from_toml_str(text, "t.toml").unwrap();
    // 3 and 4 have events of their own; of 1 and 2 only 1 can be a voltage source, so only
    // the CSC DER 2 may trip.
    assert_eq!(Space::new(&s, 3, true).trippable(), [2]);
    assert_eq!(
        case_study_space(true).trippable(),
        (1..=9).collect::<Vec<_>>()
    );
}

#[test]
fn a_variant_becomes_a_scenario() {
    let base = Scenario::case_study();
    let space = case_study_space(true);
    let v = (0..)
        .map(|i| space.draw(1, i))
        .find(|v| v.trip.as_ref().is_some_and(|t| t.rejoin.is_some()))
        .unwrap();
    let t = v.trip.clone().unwrap();
    for policy in [Policy::Dynamic, Policy::Static] {
        let s = v.scenario(&base, policy, 60.0);
        assert_eq!(
            (s.seed, s.wireless.loss, s.run.duration, s.selection.policy),
            (v.seed, v.loss, 60.0, policy)
        );
        let jams: Vec<_> = s.events.iter().filter(|e| e.kind.is_jam()).collect();
        assert_eq!(jams.len(), 1, "the scenario's jammer is replaced");
        assert_eq!(jams[0].at, v.jammer.start);
        assert_eq!(
            jams[0].kind,
            EventKind::jam(v.jammer.center, v.jammer.radius, None)
        );
        let loads = s.load_steps(0);
        // The case study's three steps, then the drawn ones.
        assert_eq!(loads.len(), 3 + v.load_steps.len());
        assert_eq!(
            loads[..3],
            [(10.0, 17300.0), (30.0, 12500.0), (50.0, 15500.0)]
        );
        let der = base.der_index(t.der).unwrap();
        let trips: Vec<(f64, bool)> = s
            .events
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::Trip { der: d } if d == der => Some((e.at, true)),
                EventKind::Join { der: d } if d == der => Some((e.at, false)),
                _ => None,
            })
            .collect();
        assert_eq!(trips, [(t.at, true), (t.rejoin.unwrap(), false)]);
    }
}

#[test]
fn the_duration_is_a_positive_whole_number_of_tertiary_periods() {
    let s = Scenario::case_study();
    assert_eq!(periods(&s, "c.toml", None).unwrap(), 3);
    assert_eq!(periods(&s, "c.toml", Some(40.0)).unwrap(), 2);
    assert_eq!(periods(&s, "c.toml", Some(20.0 * 7.0)).unwrap(), 7);
    let e = periods(&s, "c.toml", Some(50.0)).unwrap_err().to_string();
    assert!(
        e.contains("--duration must be a positive whole number"),
        "{e}"
    );
    assert!(e.contains("50 s = 2.5 × T^tc"), "{e}");
    for bad in [0.0, -20.0, 5.0, f64::NAN, f64::INFINITY] {
        let e = periods(&s, "c.toml", Some(bad)).unwrap_err();
        assert!(matches!(e, ExperimentError::Duration { .. }), "{bad}: {e}");
    }
    let odd =
        Scenario::from_toml_str(&SHORT.replace("duration = 20.0", "duration = 25.0"), "o").unwrap();
    let e = periods(&odd, "odd.toml", None).unwrap_err().to_string();
    assert!(e.starts_with("odd.toml: run.duration"), "{e}");
    assert!(e.contains("--duration"), "{e}");
}

#[test]
fn the_static_set_is_required_and_must_be_able_to_run() {
    let params = CampaignParams {
        periods: 1,
        trips: true,
    };
    let new = |text: String| Campaign::new(Header::campaign(text, 1, 2, params), "x.toml");
    let e = new(SHORT.replace("static = [1, 2, 4, 5]", "")).unwrap_err();
    assert!(matches!(e, ExperimentError::NoStaticSet { .. }), "{e}");
    let e = e.to_string();
    assert!(
        e.contains("x.toml: the scenario has no static set, but the campaign experiment"),
        "{e}"
    );
    assert!(e.contains("under [selection]"), "{e}");
    let csc = SHORT.replace(
        "id = 4\nposition = [0.0, 150.0]\ncapacity = 2900.0\n",
        "id = 4\nposition = [0.0, 150.0]\ncapacity = 2900.0\nmode = \"csc\"\n",
    );
    assert_ne!(csc, SHORT);
    // Validation refuses it first, with the line.
    let e = new(csc).unwrap_err().to_string();
    assert!(
        e.contains("x.toml:63:17: selection.static: der 4 has mode = \"csc\" (line 25)"),
        "{e}"
    );
    let e = Campaign::new(Header::campaign(SHORT.into(), 1, 0, params), "x").unwrap_err();
    assert!(e.to_string().contains("--runs"), "{e}");
    let mut header = Header::campaign(SHORT.into(), 1, 2, params);
    header.campaign = None;
    assert!(matches!(
        Campaign::new(header, "x").unwrap_err(),
        ExperimentError::Header { .. }
    ));
}
