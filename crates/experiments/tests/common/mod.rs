//! Headers and scenarios shared by the experiments' tests.
#![allow(dead_code)]

use sdmg_experiments::campaign::Campaign;
use sdmg_experiments::shard::{self, MergeError, Shard, ShardFile};
use sdmg_experiments::{CampaignParams, Experiment, Header, Kind, compute, run};
use sdmg_sim::scenario::CASE_STUDY;

/// The case study shortened to two 10 s tertiary periods (`crates/sim/tests/fixtures`, shared
/// with the sim and cli tests).
pub const SHORT: &str = include_str!("../../../sim/tests/fixtures/short-campaign.toml");

/// The realizations experiment on the case study with `n` draws and `seed`.
pub fn realizations_header(seed: u64, n: u64) -> Header {
    Header::new(Kind::Realizations, CASE_STUDY.to_string(), seed, n, None)
}

/// The topologies experiment on the case study.
pub fn topologies_header(seed: u64, graphs: u64, n: u64) -> Header {
    Header::new(
        Kind::Topologies,
        CASE_STUDY.to_string(),
        seed,
        n,
        Some(graphs),
    )
}

/// A campaign of `runs` variants of `text` over `periods` periods, with trips.
pub fn campaign(text: &str, seed: u64, runs: u64, periods: u64) -> Campaign {
    let params = CampaignParams {
        periods,
        trips: true,
    };
    Campaign::new(Header::campaign(text.into(), seed, runs, params), "c.toml").unwrap()
}

/// The shard files of `K/N` for K = 1..=N, as (file name, JSON text).
pub fn shard_texts<E: Experiment>(exp: &E, n: u64) -> Vec<(String, String)> {
    (1..=n)
        .map(|k| {
            let s = Shard { k, n };
            let records = compute(exp, s.range(exp.len()), &|_| {}).unwrap();
            let file = ShardFile::new(exp.header().clone(), s, exp.len(), records);
            (s.file_name(), serde_json::to_string_pretty(&file).unwrap())
        })
        .collect()
}

/// The output of the shard files `texts` of `exp`, parsed and merged (after checking that
/// they are of `exp`'s header).
pub fn merged<E: Experiment>(exp: &E, texts: &[(String, String)]) -> Result<E::Output, MergeError> {
    let loaded: Vec<_> = texts
        .iter()
        .map(|(name, text)| shard::parse(name, text))
        .collect::<Result<_, _>>()?;
    assert_eq!(shard::same_experiment(&loaded)?, exp.header());
    let records = shard::merge(exp, loaded)?;
    Ok(exp.finish(&records).unwrap())
}

/// The whole of `exp` run in a pool of `threads` threads (its output must not depend on it).
pub fn run_in_pool<E: Experiment + Sync>(threads: usize, exp: &E) -> E::Output
where
    E::Output: Send,
{
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run(exp, &|_| {}).unwrap())
}
