//! Tests of the campaign: the variant draws, the checks, the measures and the reduction, and a
//! tiny campaign simulated end to end.

mod draws;
mod reduce;
mod runs;

use super::Campaign;
use crate::{CampaignParams, Header};

/// The case study shortened to two 10 s tertiary periods (`tests/fixtures`, shared with the
/// cli tests).
pub(super) const SHORT: &str = include_str!("../../../sim/tests/fixtures/short-campaign.toml");

/// A campaign of `runs` variants of `text` over `periods` periods, with trips.
fn campaign(text: &str, seed: u64, runs: u64, periods: u64) -> Campaign {
    let params = CampaignParams {
        periods,
        trips: true,
    };
    Campaign::new(Header::campaign(text.into(), seed, runs, params), "c.toml").unwrap()
}
