//! Seeded random streams: one seed drives every random quantity of a run, through independent
//! per-purpose sub-streams, so adding draws to one purpose never shifts another.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// What a random stream is for; each purpose (and index within it) gets its own stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Capacity draws P_{u,M} of one tertiary period (index: the period).
    Generation = 1,
    /// Wireless packet losses (index: 0 for the DERs' packets, 1 for injected ones).
    PacketLoss = 2,
    /// Measurement noise of one DER (index: the DER's position in the scenario).
    Noise = 3,
    /// CSMA back-off counters (index: the tertiary period).
    Backoff = 4,
    /// Anything drawn by an experiment (index: the realization).
    Experiment = 5,
    /// The random wireless layout of one graph of the topologies experiment, and the seed of
    /// its realizations (index: the graph, counted from 1).
    Layout = 6,
    /// The drawn variant of one run of the fault campaign: its run seed, jammer, packet
    /// loss, load steps and trip (index: the run).
    Campaign = 7,
    /// The draw of one run of the security matrix: its run seed, target and attack start
    /// (index: the run).
    Security = 9,
    /// The random symbols of a bus-side interference (index: the event's position in the
    /// scenario).
    Interference = 8,
}

/// The stream for `purpose` and `index` under `seed`.
pub fn stream(seed: u64, purpose: Purpose, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // The 64-bit stream id of ChaCha separates purposes; the index moves the word position
    // far enough that streams of one purpose never overlap in practice (2^36 words each).
    rng.set_stream(purpose as u64);
    rng.set_word_pos(u128::from(index) << 36);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn same_inputs_same_stream() {
        let a: Vec<u64> = stream(7, Purpose::Generation, 3)
            .random_iter()
            .take(8)
            .collect();
        let b: Vec<u64> = stream(7, Purpose::Generation, 3)
            .random_iter()
            .take(8)
            .collect();
        assert_eq!(a, b);
    }

    #[test]
    fn purposes_indices_and_seeds_differ() {
        let first = |s, p, i| stream(s, p, i).random::<u64>();
        let base = first(7, Purpose::Generation, 3);
        assert_ne!(base, first(7, Purpose::PacketLoss, 3));
        assert_ne!(base, first(7, Purpose::Campaign, 3));
        assert_ne!(base, first(7, Purpose::Generation, 4));
        assert_ne!(base, first(8, Purpose::Generation, 3));
    }
}
