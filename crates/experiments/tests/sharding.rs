//! Sharded and merged sweeps give the bytes of one run; thread counts change nothing.

mod common;
use common::{merged, realizations_header, run_in_pool, shard_texts, topologies_header};
use sdmg_experiments::realizations::Realizations;
use sdmg_experiments::shard::{self, Shard};
use sdmg_experiments::topologies::Topologies;
use sdmg_experiments::{Experiment, compute, run};
use serde::Serialize;

fn bytes(v: &impl Serialize) -> String {
    serde_json::to_string_pretty(v).unwrap()
}

/// `e`'s `n` shards merge into `one`, its single run, down to the bytes of its `result`.
fn assert_shards_merge<E: Experiment, R: Serialize>(
    e: &E,
    one: &E::Output,
    result: fn(&E::Output) -> &R,
    name: &str,
    n: u64,
) where
    E::Output: PartialEq + std::fmt::Debug,
{
    let m = merged(e, &shard_texts(e, n)).unwrap();
    assert_eq!(bytes(result(&m)), bytes(result(one)), "{name}, N = {n}");
    assert_eq!(&m, one, "{name}, N = {n}");
}

#[test]
fn shards_merge_into_the_bytes_of_one_run() {
    let r = Realizations::new(realizations_header(3, 100), "c.toml").unwrap();
    let t = Topologies::new(topologies_header(3, 3, 40), "c.toml").unwrap();
    let one_r = run(&r, &|_| {}).unwrap();
    let one_t = run(&t, &|_| {}).unwrap();
    for n in 1..=3 {
        assert_shards_merge(&r, &one_r, |o| &o.result, "realizations", n);
        assert_shards_merge(&t, &one_t, |o| &o.result, "topologies", n);
    }
    // Shards of different slicings merge too when they tile the range; order does not matter.
    let mut mixed = shard_texts(&r, 2)[..1].to_vec(); // 0..50
    let quarters = shard_texts(&r, 4); // 0..25, 25..50, 50..75, 75..100
    mixed.push(quarters[3].clone());
    mixed.push(quarters[2].clone());
    assert_eq!(merged(&r, &mixed).unwrap(), one_r);
}

#[test]
fn more_slices_than_indices_leave_empty_shards() {
    let r = Realizations::new(realizations_header(3, 2), "c.toml").unwrap();
    let texts = shard_texts(&r, 5);
    let sizes: Vec<u64> = (1..=5)
        .map(|k| Shard { k, n: 5 }.range(2))
        .map(|x| x.end - x.start)
        .collect();
    assert_eq!(sizes, [0, 0, 1, 0, 1]);
    assert_eq!(merged(&r, &texts).unwrap(), run(&r, &|_| {}).unwrap());
}

#[test]
fn one_and_two_threads_agree() {
    let r = Realizations::new(realizations_header(5, 300), "c.toml").unwrap();
    let t = Topologies::new(topologies_header(5, 3, 100), "c.toml").unwrap();
    let (r1, t1) = (run_in_pool(1, &r), run_in_pool(1, &t));
    let (r2, t2) = (run_in_pool(2, &r), run_in_pool(2, &t));
    assert_eq!(bytes(&r1.result), bytes(&r2.result));
    assert_eq!(bytes(&t1.result), bytes(&t2.result));
    assert_eq!((r1, t1), (r2, t2));
}

#[test]
fn progress_counts_every_record() {
    use std::sync::atomic::{AtomicU64, Ordering};
    let t = Topologies::new(topologies_header(5, 2, 30), "c.toml").unwrap();
    let done = AtomicU64::new(0);
    let s = Shard { k: 2, n: 3 };
    compute(&t, s.range(t.len()), &|k| {
        done.fetch_add(k, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(done.into_inner(), 20);
}

#[test]
fn merge_errors_name_the_problem() {
    let r = Realizations::new(realizations_header(3, 30), "c.toml").unwrap();
    let texts = shard_texts(&r, 3);
    let err = |texts: &[(String, String)]| merged(&r, texts).unwrap_err().to_string();

    let e = err(&[texts[0].clone(), texts[2].clone()]);
    assert!(
        e.contains(
            "no shard of shard-1-of-3.json, shard-3-of-3.json covers indices 10..20 of 0..30"
        ),
        "{e}"
    );
    let e = err(&texts[..2]);
    assert!(e.contains("covers indices 20..30"), "{e}");
    let e = err(&[
        texts[0].clone(),
        texts[0].clone(),
        texts[1].clone(),
        texts[2].clone(),
    ]);
    assert!(e.contains("overlap"), "{e}");
    assert!(e.contains("shard-1-of-3.json (indices 0..10)"), "{e}");

    let other = Realizations::new(realizations_header(4, 30), "c.toml").unwrap();
    let mut mixed = texts.clone();
    mixed[1] = shard_texts(&other, 3)[1].clone();
    let loaded: Vec<_> = mixed
        .iter()
        .map(|(n, t)| shard::parse(n, t).unwrap())
        .collect();
    let e = shard::same_experiment(&loaded).unwrap_err().to_string();
    assert!(e.contains("seed 4 rather than 3"), "{e}");
    let topo = Topologies::new(topologies_header(3, 1, 30), "c.toml").unwrap();
    let loaded = vec![
        shard::parse("a.json", &texts[0].1).unwrap(),
        shard::parse("b.json", &shard_texts(&topo, 3)[1].1).unwrap(),
    ];
    let e = shard::same_experiment(&loaded).unwrap_err().to_string();
    assert!(
        e.contains(
            "b.json does not belong to the same experiment as a.json: it is a topologies shard"
        ),
        "{e}"
    );

    let e = shard::parse("x.json", "{\"format\": \"other\"}")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("x.json: not an sdmg experiment shard file"),
        "{e}"
    );
    let e = shard::parse("y.json", "[1, 2").unwrap_err().to_string();
    assert!(e.contains("invalid JSON"), "{e}");
    let tampered = texts[1].1.replacen("\"index\": 10", "\"index\": 11", 1);
    let e = err(&[
        texts[0].clone(),
        ("t.json".into(), tampered),
        texts[2].clone(),
    ]);
    assert!(
        e.contains("t.json: not an sdmg experiment shard file: record 0 is for index 11"),
        "{e}"
    );
}

#[test]
fn shard_specs() {
    assert_eq!("2/3".parse::<Shard>(), Ok(Shard { k: 2, n: 3 }));
    for bad in ["0/2", "3/2", "1/0", "x/2", "2", "1/2/3", "-1/2"] {
        let e = bad.parse::<Shard>().unwrap_err();
        assert!(e.contains("K/N") || e.contains("1 <= K <= N"), "{bad}: {e}");
    }
    assert!(
        "3/2"
            .parse::<Shard>()
            .unwrap_err()
            .contains("K = 3 is not one of the 2 slices")
    );
    assert_eq!(Shard { k: 3, n: 3 }.range(10), 6..10);
    assert_eq!(Shard { k: 1, n: 1 }.file_name(), "shard-1-of-1.json");
}

/// A shard of the realizations experiment (seed 3, 30 draws, slice 1/1) as JSON, its records
/// edited by `edit`, merged: the error, which must name the shard file.
fn tampered_realizations(edit: impl Fn(&mut serde_json::Value)) -> String {
    let r = Realizations::new(realizations_header(3, 30), "c.toml").unwrap();
    let (_, text) = shard_texts(&r, 1).remove(0);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut v);
    let e = merged(&r, &[("t.json".into(), v.to_string())])
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("t.json: not an sdmg experiment shard file: "),
        "{e}"
    );
    e
}

/// `merge` refuses shards whose records are edited: each record is checked against the
/// scenario and recomputed where that is cheap.
#[test]
fn tampered_records_are_refused() {
    // The untouched shard merges.
    let r = Realizations::new(realizations_header(3, 30), "c.toml").unwrap();
    assert!(merged(&r, &shard_texts(&r, 1)).is_ok());

    let e = tampered_realizations(|v| v["records"][4]["vsc"] = serde_json::json!([1, 99]));
    assert!(
        e.contains("record 4 (index 4): its DVSSS set `vsc` has DER 99, which is not one of"),
        "{e}"
    );
    let e = tampered_realizations(|v| v["records"][0]["vsc"] = serde_json::json!([]));
    assert!(e.contains("its DVSSS set `vsc` is empty"), "{e}");
    let e = tampered_realizations(|v| v["records"][0]["vsc"] = serde_json::json!([2, 1]));
    assert!(e.contains("lists DER 1 after DER 2"), "{e}");
    for bad in [-0.5, 1e308] {
        let e = tampered_realizations(|v| v["records"][7]["j_dynamic"] = bad.into());
        assert!(
            e.contains("record 7 (index 7): its `j_dynamic` = ")
                && e.contains("is not a probability in [0, 1]"),
            "{e}"
        );
    }
    // A J^cq in range but not the one of the set: recomputed from the index's draws.
    let e = tampered_realizations(|v| {
        let j = v["records"][2]["j_static"].as_f64().unwrap();
        v["records"][2]["j_static"] = f64::from_bits(j.to_bits() + 1).into();
    });
    assert!(
        e.contains("its `j_static` = ") && e.contains("but the draws of this index give"),
        "{e}"
    );
    // The topologies experiment checks its records the same way.
    let t = Topologies::new(topologies_header(3, 2, 10), "c.toml").unwrap();
    let (_, text) = shard_texts(&t, 1).remove(0);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["records"][0]["vsc"] = serde_json::json!([77]);
    let e = merged(&t, &[("topo.json".into(), v.to_string())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("topo.json: ") && e.contains("has DER 77"), "{e}");
}

/// A header claiming 2^32 realizations does not make `merge` allocate that many records:
/// sizes are checked against the records the shards hold first.
#[test]
fn claimed_sizes_are_bounded_by_the_records_present() {
    let r = Realizations::new(realizations_header(3, 3), "c.toml").unwrap();
    let (_, text) = shard_texts(&r, 1).remove(0);
    let huge = text
        .replace("\"realizations\": 3", "\"realizations\": 4294967296")
        .replace("\"end\": 3", "\"end\": 4294967296");
    let e = shard::parse("huge.json", &huge).unwrap_err().to_string();
    assert!(
        e.contains("huge.json: not an sdmg experiment shard file: it has 3 records for the 4294967296 indices 0..4294967296"),
        "{e}"
    );
    // A slice that is honest about its records leaves the rest of 0..2^32 uncovered: refused
    // by the cover check, before any experiment of that size is set up.
    let first = huge
        .replace("\"n\": 1", "\"n\": 1431655765")
        .replace("\"end\": 4294967296", "\"end\": 3");
    let mut loaded = vec![shard::parse("first.json", &first).unwrap()];
    let total = shard::total(&loaded[0].header);
    assert_eq!(total, 1 << 32);
    let e = shard::check_cover(&mut loaded, total)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no shard of first.json covers indices 3..4294967296 of 0..4294967296"),
        "{e}"
    );
}
