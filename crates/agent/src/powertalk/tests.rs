//! Statistical and end-to-end tests of the power-talk blocks on synthetic bus waveforms, on
//! the shared fixtures of [`crate::testing`] (binomial tolerances, fixed seeds).

mod collisions;
mod end_to_end;
mod fuzz;
mod mac_stats;
mod phy_ber;
mod resilient_mc;

use crate::testing::{Bus, Normal, TPC, assert_binomial, rng};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
