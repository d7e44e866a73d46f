//! Headers and scenarios shared by the experiments' tests.
#![allow(dead_code)]

use sdmg_experiments::campaign::Campaign;
use sdmg_experiments::{CampaignParams, Header, Kind};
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
