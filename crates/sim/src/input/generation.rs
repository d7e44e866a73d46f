//! Capacities P_{u,M} per tertiary period: the scenario's values, or draws from
//! `[generation]` (uniform in [min, max], one stream per period from the run's seed).

use crate::rng::{Purpose, stream};
use crate::scenario::Scenario;
use rand::Rng;

/// P_{u,M} [W] of every DER (scenario order) in tertiary period `period`.
pub fn capacities(scenario: &Scenario, period: u64) -> Vec<f64> {
    match scenario.generation {
        None => scenario.ders.iter().map(|d| d.capacity).collect(),
        Some(g) => {
            let mut rng = stream(scenario.seed, Purpose::Generation, period);
            scenario
                .ders
                .iter()
                .map(|_| rng.random_range(g.min..=g.max))
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_reproducible_and_in_range() {
        let s = Scenario::case_study();
        let a = capacities(&s, 2);
        assert_eq!(a, capacities(&s, 2));
        assert_ne!(a, capacities(&s, 3));
        assert!(a.iter().all(|&p| (1000.0..=4000.0).contains(&p)));
    }

    #[test]
    fn without_generation_the_listed_capacities() {
        let mut s = Scenario::case_study();
        s.generation = None;
        assert_eq!(capacities(&s, 5)[1], 3200.0);
    }
}
