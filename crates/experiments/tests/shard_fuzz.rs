//! Fuzz targets of the shard files that `sdmg experiment merge` reads: random bytes, and the
//! shards of a small realizations or topologies sweep with JSON values replaced or removed.
//! Through the merge's whole path (parse, same experiment, cover, set-up, records, finish),
//! never a panic, and every error names a shard file. Cases per target:
//! `sdmg_agent::fuzz::cases()` (`SDMG_FUZZ_CASES`, default 256).

mod common;
use common::{realizations_header, topologies_header};
use proptest::prelude::*;
use sdmg_experiments::realizations::Realizations;
use sdmg_experiments::shard::{self, Shard, ShardFile};
use sdmg_experiments::topologies::Topologies;
use sdmg_experiments::{Experiment, Header, Kind, compute};
use serde_json::{Value, json};
use std::sync::OnceLock;

/// The shard files (name, JSON) of a realizations sweep (6 draws in 2 shards) and of a
/// topologies sweep (2 graphs × 3 draws in 2 shards).
fn bases() -> &'static [Vec<(String, Value)>] {
    fn texts<E: Experiment>(exp: &E, prefix: &str) -> Vec<(String, Value)> {
        (1..=2)
            .map(|k| {
                let s = Shard { k, n: 2 };
                let records = compute(exp, s.range(exp.len()), &|_| {}).unwrap();
                let file = ShardFile::new(exp.header().clone(), s, exp.len(), records);
                (
                    format!("{prefix}-{}", s.file_name()),
                    serde_json::to_value(&file).unwrap(),
                )
            })
            .collect()
    }
    static BASES: OnceLock<Vec<Vec<(String, Value)>>> = OnceLock::new();
    BASES.get_or_init(|| {
        let r = Realizations::new(realizations_header(3, 6), "c.toml").unwrap();
        let t = Topologies::new(topologies_header(3, 2, 3), "c.toml").unwrap();
        vec![texts(&r, "r"), texts(&t, "t")]
    })
}

/// Merges shard texts as `sdmg experiment merge` does; the error's message.
fn merge_texts(texts: &[(String, String)]) -> Result<(), String> {
    let mut shards = Vec::new();
    for (name, text) in texts {
        shards.push(shard::parse(name, text).map_err(|e| e.to_string())?);
    }
    let header: Header = shard::same_experiment(&shards)
        .map_err(|e| e.to_string())?
        .clone();
    shard::check_cover(&mut shards, shard::total(&header)).map_err(|e| e.to_string())?;
    let origin = format!("{} (its scenario)", shards[0].name);
    fn finish<E: Experiment>(e: &E, shards: Vec<shard::Loaded>) -> Result<(), String> {
        let records = shard::merge(e, shards).map_err(|e| e.to_string())?;
        e.finish(&records).map(|_| ()).map_err(|e| e.to_string())
    }
    match header.experiment {
        Kind::Realizations => finish(
            &Realizations::new(header, &origin).map_err(|e| e.to_string())?,
            shards,
        ),
        Kind::Topologies => finish(
            &Topologies::new(header, &origin).map_err(|e| e.to_string())?,
            shards,
        ),
        // Campaign shards take simulations to make; their records' checks are tested on
        // hand-made records (campaign::tests::reduce).
        Kind::Campaign => Ok(()),
        // Reducing needs no simulation: tampered records go through the whole merge.
        Kind::Security => finish(
            &sdmg_experiments::security::SecurityMatrix::new(header, &origin)
                .map_err(|e| e.to_string())?,
            shards,
        ),
    }
}

/// Replacement values: out of range, of the wrong type, or huge.
fn value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(json!(null)),
        Just(json!(-1)),
        Just(json!(0)),
        Just(json!(1)),
        Just(json!(4294967296u64)),
        Just(json!(u64::MAX)),
        Just(json!(-1e308)),
        Just(json!(1e308)),
        Just(json!(0.5)),
        Just(json!(-0.0)),
        Just(json!("x")),
        Just(json!("")),
        Just(json!("topologies")),
        Just(json!("campaign")),
        Just(json!(true)),
        Just(json!([])),
        Just(json!([1, 99])),
        Just(json!([2, 1])),
        Just(json!({})),
        any::<i64>().prop_map(|x| json!(x)),
        any::<f64>()
            .prop_filter("JSON numbers are finite", |x| x.is_finite())
            .prop_map(|x| json!(x)),
        "\\PC{0,40}".prop_map(|s| json!(s)),
    ]
}

/// Every path to a value inside `v`, as JSON pointers.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                let p = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum Edit {
    /// Replace the value at pointer (index mod count) of shard (index mod 2).
    Replace(usize, usize, Value),
    /// Remove it from its object or array.
    Remove(usize, usize),
    /// Drop a shard, or pass it twice.
    Drop(usize),
    Twice(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        8 => (any::<usize>(), any::<usize>(), value()).prop_map(|(s, p, v)| Edit::Replace(s, p, v)),
        3 => (any::<usize>(), any::<usize>()).prop_map(|(s, p)| Edit::Remove(s, p)),
        1 => any::<usize>().prop_map(Edit::Drop),
        1 => any::<usize>().prop_map(Edit::Twice),
    ]
}

fn apply(shards: &mut Vec<(String, Value)>, e: &Edit) {
    if shards.is_empty() {
        return;
    }
    let n = shards.len();
    match e {
        Edit::Replace(s, p, _) | Edit::Remove(s, p) => {
            let v = &mut shards[s % n].1;
            let mut all = Vec::new();
            pointers(v, String::new(), &mut all);
            let Some(ptr) = all.get(p % all.len().max(1)).cloned() else {
                return;
            };
            if let Edit::Replace(.., new) = e {
                *v.pointer_mut(&ptr).expect("a pointer of v") = new.clone();
                return;
            }
            let (parent, last) = ptr.rsplit_once('/').expect("a pointer has a /");
            // The empty pointer is the whole document.
            match v.pointer_mut(parent) {
                Some(Value::Object(o)) => {
                    o.remove(&last.replace("~1", "/").replace("~0", "~"));
                }
                Some(Value::Array(a)) => {
                    a.remove(last.parse::<usize>().expect("an index"));
                }
                _ => {}
            }
        }
        Edit::Drop(s) => {
            shards.remove(s % n);
        }
        Edit::Twice(s) => {
            let copy = shards[s % n].clone();
            shards.push(copy);
        }
    }
}

/// An error names one of the shard files given.
fn names_a_shard(e: &str, names: &[String]) -> bool {
    names.iter().any(|n| e.contains(n.as_str()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(sdmg_agent::fuzz::cases()))]

    #[test]
    fn fuzz_shard_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let names = ["b.json".to_string()];
        if let Err(e) = merge_texts(&[(names[0].clone(), text)]) {
            prop_assert!(names_a_shard(&e, &names), "{}", e);
        }
    }

    #[test]
    fn fuzz_shard_edited(
        base in any::<proptest::sample::Index>(),
        edits in proptest::collection::vec(edit(), 1..4),
    ) {
        let mut shards = base.get(bases()).clone();
        for e in &edits {
            apply(&mut shards, e);
        }
        let names: Vec<String> = shards.iter().map(|(n, _)| n.clone()).collect();
        let texts: Vec<(String, String)> =
            shards.into_iter().map(|(n, v)| (n, v.to_string())).collect();
        if let Err(e) = merge_texts(&texts) {
            prop_assert!(
                names_a_shard(&e, &names) || (names.is_empty() && e.contains("no shard files")),
                "an error that names no shard: {}",
                e
            );
        }
    }
}
