//! A tiny campaign simulated end to end: its records are the simulator's summaries, and
//! neither the thread count nor sharding changes them.

mod common;
use common::{SHORT, campaign, merged, run_in_pool, shard_texts};
use sdmg_experiments::Experiment;
use sdmg_experiments::campaign::RunRecord;
use sdmg_experiments::campaign::measure::PolicyRun;
use sdmg_experiments::shard::{self, Shard, ShardFile};
use sdmg_sim::scenario::Policy;
use sdmg_sim::{Options, run as simulate};

#[test]
fn records_are_the_summaries_of_the_variants() {
    let c = campaign(SHORT, 1, 2, 2);
    for i in 0..2 {
        let record = c.record(i).unwrap();
        assert_eq!(record.index, i);
        let v = c.variant(i);
        for (policy, got) in [
            (Policy::Dynamic, &record.dynamic),
            (Policy::Static, &record.static_policy),
        ] {
            // The simulator's own run of the variant, recording the time series at 1 ms.
            let s = v.scenario(c.scenario(), policy, 20.0);
            let summary =
                simulate(&s, &Options::default(), std::io::sink(), &mut |_, _| {}).unwrap();
            assert_eq!(got, &PolicyRun::of(&summary), "run {i}, {policy:?}");
            assert!(got.error.is_none());
            assert_eq!(got.periods.len(), 2);
            for p in &got.periods {
                assert!(p.j_sc.is_some_and(f64::is_finite));
                assert!(p.v_band[0] <= p.v_band[1]);
                assert!((300.0..460.0).contains(&p.v_band[0]), "{:?}", p.v_band);
                // Dynamic-only records.
                assert_eq!(p.collisions.is_some(), policy == Policy::Dynamic);
                assert_eq!(p.agreed.is_some(), p.missing.is_some());
                if policy == Policy::Static {
                    // The static set's online DERs.
                    assert!(!p.vsc.is_empty(), "{:?}", p.vsc);
                    assert!(
                        p.vsc.iter().all(|id| [1, 2, 4, 5].contains(id)),
                        "{:?}",
                        p.vsc
                    );
                }
            }
        }
    }
}

#[test]
fn threads_and_shards_change_nothing() {
    let c = campaign(SHORT, 7, 3, 2);
    let one = run_in_pool(1, &c);
    assert_eq!(run_in_pool(2, &c), one, "1 and 2 threads");
    assert_eq!(one.runs.len(), 3);
    let r = &one.result;
    let dynamic_periods: usize = one.runs.iter().map(|r| r.dynamic.periods.len()).sum();
    assert_eq!(r.agreement.periods.of, dynamic_periods as u64);
    assert_eq!(
        r.agreement
            .by_period
            .iter()
            .map(|p| p.share.count)
            .sum::<u64>(),
        r.agreement.periods.count
    );

    // Two shard files, parsed back and merged: the same records, to the bit.
    assert_eq!(merged(&c, &shard_texts(&c, 2)).unwrap(), one);
}

#[test]
fn shards_of_other_campaign_parameters_do_not_merge() {
    let a = campaign(SHORT, 7, 2, 2);
    let b = campaign(SHORT, 7, 2, 1);
    let file = |c: &sdmg_experiments::campaign::Campaign, k| {
        let s = Shard { k, n: 2 };
        // Empty slices (of 0 indices) with no records: only the headers differ.
        let f = ShardFile::<RunRecord>::new(c.header().clone(), s, 0, Vec::new());
        shard::parse(&s.file_name(), &serde_json::to_string(&f).unwrap()).unwrap()
    };
    let e = shard::same_experiment(&[file(&a, 1), file(&b, 2)]).unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("1 tertiary periods (--duration) with trips rather than 2"),
        "{e}"
    );
}
