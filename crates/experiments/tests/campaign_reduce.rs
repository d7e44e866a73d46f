//! The measures of a period and the reduction, on hand-made periods and records.

mod common;
use common::{SHORT, campaign};
use sdmg_experiments::campaign::RunRecord;
use sdmg_experiments::campaign::measure::{PeriodMeasure, PolicyRun, all_vsc, carriable};
use sdmg_experiments::campaign::result::Share;
use sdmg_experiments::{Experiment, ExperimentError};
use sdmg_sim::summary::{OrderedMap, Period};

/// A period with capacities 3000, 2000, 1000 W for DERs 1, 2, 3 (4 has none).
fn period(vsc: &[u32], online: Option<&[u32]>, load: f64) -> Period {
    let capacity = OrderedMap(vec![
        ("1".into(), 3000.0),
        ("2".into(), 2000.0),
        ("3".into(), 1000.0),
    ]);
    let mut p = Period::starting(0, 0.0, vsc.to_vec(), 0.0, 0.01, capacity, [379.0, 381.0]);
    p.j_sc = Some(0.0);
    p.load = Some(load);
    p.online = online.map(<[u32]>::to_vec);
    p
}

#[test]
fn carriable_means_the_vscs_neither_overload_nor_absorb() {
    let all: Option<&[u32]> = Some(&[1, 2, 3]);
    // V = {1}: Σ_O P = 6000 W, the CSCs 2 and 3 inject 3000 W.
    for (load, ok) in [
        (5000.0, true),
        (6000.0, true),
        (6000.5, false),
        (3000.0, true),
        (2999.5, false),
    ] {
        assert_eq!(carriable(&period(&[1], all, load)), ok, "L = {load}");
    }
    assert!(!carriable(&period(&[], all, 5000.0)), "no VSC");
    assert!(
        !carriable(&period(&[4], Some(&[1, 2]), 4000.0)),
        "V ∩ O = ∅"
    );
    // DER 3 is offline: its capacity counts neither way (Σ_O = 5000 W, CSC 2000 W).
    assert!(carriable(&period(&[1, 3], Some(&[1, 2]), 5000.0)));
    assert!(!carriable(&period(&[1, 3], Some(&[1, 2]), 5500.0)));
    assert!(!carriable(&period(&[1], None, 5000.0)), "unfinished");
}

#[test]
fn all_vsc_means_every_online_der() {
    assert!(all_vsc(&period(&[1, 2, 3], Some(&[1, 2]), 1.0)));
    assert!(!all_vsc(&period(&[1], Some(&[1, 2]), 1.0)));
    assert!(!all_vsc(&period(&[1], Some(&[]), 1.0)));
    assert!(!all_vsc(&period(&[1], None, 1.0)));
}

/// A measured period: index, J^sc, agreed, carriable.
fn pm(index: u64, j_sc: Option<f64>, agreed: Option<bool>, carriable: bool) -> PeriodMeasure {
    PeriodMeasure {
        index,
        vsc: vec![1],
        j_cq: 0.0,
        j_sc,
        v_band: [379.0, 381.0],
        load: j_sc.map(|_| 14440.0),
        carriable,
        all_vsc: false,
        agreed,
        collisions: agreed.map(|_| 0),
        missing: agreed.map(|_| Vec::new()),
        headroom: None,
        flagged: Vec::new(),
        excluded: Vec::new(),
    }
}

fn fine(periods: Vec<PeriodMeasure>) -> PolicyRun {
    PolicyRun {
        periods,
        error: None,
    }
}

fn records() -> Vec<RunRecord> {
    let mut r0 = pm(0, Some(0.5), Some(false), true);
    r0.collisions = Some(2);
    r0.missing = Some(vec![3]);
    r0.v_band = [370.0, 385.0];
    // Less spare capacity than one symbol's 494 W: no headroom.
    r0.headroom = Some(100.0);
    let mut r1 = pm(0, Some(0.01), Some(true), true);
    r1.collisions = Some(1);
    r1.missing = Some(vec![3, 5]);
    r1.headroom = Some(2000.0);
    let mut r1_undecided = pm(1, Some(0.3), None, false);
    r1_undecided.all_vsc = true;
    let mut stopped = pm(0, None, Some(false), false);
    stopped.v_band = [0.0, 3800.0];
    vec![
        RunRecord {
            index: 0,
            dynamic: fine(vec![r0, pm(1, Some(0.05), Some(true), true)]),
            static_policy: fine(vec![
                pm(0, Some(0.2), None, true),
                pm(1, Some(0.01), None, true),
            ]),
        },
        RunRecord {
            index: 1,
            dynamic: fine(vec![r1, r1_undecided]),
            static_policy: fine(vec![
                pm(0, Some(0.02), None, true),
                pm(1, Some(0.1), None, true),
            ]),
        },
        RunRecord {
            index: 2,
            dynamic: PolicyRun {
                periods: vec![stopped],
                error: Some("numerical blow-up".into()),
            },
            static_policy: fine(vec![
                pm(0, Some(0.0), None, true),
                pm(1, Some(0.0), None, true),
            ]),
        },
    ]
}

fn share(count: u64, of: u64) -> Share {
    Share {
        of,
        count,
        fraction: Some(count as f64 / of as f64),
    }
}

#[test]
fn the_reduction_counts_what_the_records_say() {
    let c = campaign(SHORT, 1, 3, 2);
    let out = c.finish(&records()).unwrap();
    let r = &out.result;
    assert_eq!((r.runs, r.periods_per_run, r.duration), (3, 2, 20.0));
    assert_eq!(r.static_set, [1, 2, 4, 5]);

    let a = &r.agreement;
    assert_eq!(a.periods, share(2, 5));
    assert_eq!(a.undecided, 1);
    assert_eq!(
        a.after_failure,
        share(1, 1),
        "run 0: period 2 agrees after 1 failed"
    );
    assert_eq!(a.runs, share(0, 3));
    let by: Vec<(u64, Share)> = a.by_period.iter().map(|p| (p.period, p.share)).collect();
    assert_eq!(by, [(1, share(1, 3)), (2, share(1, 2))]);
    // v_ref·a^pt/r_u = 380 V · 0.5 V / 0.385 Ω; run 0's first period had no headroom, the
    // undecided period (no channel, no headroom known) counts in.
    assert!((r.thresholds.symbol_power - 380.0 * 0.5 / 0.385).abs() < 1e-9);
    assert_eq!(a.with_headroom, share(2, 4));
    assert_eq!((a.no_headroom, a.all_vsc_with_headroom), (1, 1));

    let d = &r.dynamic;
    assert_eq!(d.failed_runs, [2]);
    assert_eq!(d.periods, 4);
    assert_eq!(d.carriable_j_sc_ok, share(2, 3));
    assert_eq!((d.not_carriable, d.all_vsc), (1, 1));
    assert_eq!(d.v_band, Some([0.0, 3800.0]));
    let j = d.j_sc.unwrap();
    assert_eq!((j.min, j.max), (0.01, 0.5));
    let s = &r.static_policy;
    assert!(s.failed_runs.is_empty());
    assert_eq!(s.periods, 6);
    assert_eq!(s.carriable_j_sc_ok, share(4, 6), "0.1 A is not below 0.1 A");
    assert_eq!(s.v_band, Some([379.0, 381.0]));

    let cmp = &r.comparison;
    assert_eq!(cmp.dynamic_worse, share(2, 4));
    assert_eq!(cmp.static_worse, share(0, 4));
    let g = cmp.largest_gap.unwrap();
    assert_eq!((g.run, g.period, g.gap), (0, 1, 0.5 - 0.2));
    assert_eq!((g.dynamic, g.static_policy), (0.5, 0.2));

    assert_eq!(
        (r.collisions.total, r.collisions.periods, r.collisions.max),
        (3, 2, 2)
    );
    assert_eq!((r.missing.periods, r.missing.der_periods), (2, 3));
    assert_eq!(
        r.missing.by_der,
        OrderedMap(vec![("3".into(), 2), ("5".into(), 1)])
    );

    // The CDF of J^sc from 1e-3 (0.01 is clamped down) to 1 A, reaching 1 at the top.
    assert_eq!(out.cdf.x.len(), 3 * 50 + 1);
    assert_eq!((out.cdf.x[0], out.cdf.x[150]), (1e-3, 1.0));
    assert_eq!(out.cdf.dynamic[150], 1.0);
    assert_eq!(out.cdf.static_policy[100], 4.0 / 6.0, "P(J^sc < 0.1 A)");
    let variants: Vec<u64> = out.variants.iter().map(|v| v.index).collect();
    assert_eq!(variants, [0, 1, 2]);
    assert_eq!(out.variants[1], c.variant(1));
}

#[test]
fn the_reduction_needs_every_run_once_in_order() {
    let c = campaign(SHORT, 1, 3, 2);
    let mut r = records();
    r.swap(0, 1);
    let e = c.finish(&r).unwrap_err();
    assert!(matches!(e, ExperimentError::Incomplete { .. }), "{e}");
    assert!(c.finish(&records()[..2]).is_err());
}

/// What `merge` checks of a campaign record read from a shard file: the hand-made records
/// pass, and each edit a tampered shard could carry is named.
#[test]
fn records_from_shards_are_checked() {
    let c = campaign(SHORT, 1, 3, 2);
    for r in records() {
        assert_eq!(c.check(&r), Ok(()), "run {}", r.index);
    }
    let refused = |edit: &dyn Fn(&mut PeriodMeasure), needle: &str| {
        let mut r = records().remove(0);
        edit(&mut r.dynamic.periods[1]);
        let e = c.check(&r).unwrap_err();
        assert!(e.contains(needle), "{e}");
        assert!(e.starts_with("its dynamic run's period 1 "), "{e}");
    };
    refused(&|p| p.vsc = vec![1, 42], "has DER 42, which is not one of");
    refused(&|p| p.vsc = vec![2, 1], "lists DER 1 after DER 2");
    refused(&|p| p.j_cq = -1.0, "`j_cq` = -1e0 is not a probability");
    refused(&|p| p.j_cq = 1e308, "`j_cq` = 1e308 is not a probability");
    refused(
        &|p| p.j_sc = Some(-0.5),
        "`j_sc` = -5e-1 is not a number >= 0",
    );
    refused(
        &|p| p.load = Some(-1.0),
        "`load` = -1e0 is not a number >= 0",
    );
    refused(&|p| p.v_band = [381.0, 379.0], "is not a [min, max] band");
    refused(
        &|p| p.collisions = Some(10),
        "`collisions` = 10, more than the 9 DERs",
    );
    refused(&|p| p.missing = Some(vec![0]), "`missing` has DER 0");
    refused(&|p| p.index = 7, "is numbered 7");
    let mut long = records().remove(0);
    long.static_policy.periods.push(pm(2, None, None, false));
    let e = c.check(&long).unwrap_err();
    assert!(
        e.contains("its static run has 3 periods, more than the campaign's 2"),
        "{e}"
    );
}
