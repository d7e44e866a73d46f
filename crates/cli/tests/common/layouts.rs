//! Scenario layouts drawn from a seed, the way a new user would try sdmg on grids of their own:
//! the same seed always gives the same files (the experiments' own draws, `sdmg_sim::rng`).

use sdmg_experiments::draw::{self, Area};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::Generation;

/// Layout `index` of the family of `seed`: 3 to 13 DERs (ids from 1) on one bus under the
/// default policy (DVSSS) and periods, at positions drawn in a 300 m square, of capacities
/// drawn in 1–4 kW, and one load of 3 kW per DER.
pub fn layout(seed: u64, index: u64) -> String {
    let mut rng = stream(seed, Purpose::Experiment, index);
    let square = Area {
        x: [0.0, 300.0],
        y: [0.0, 300.0],
    };
    let (word, _) = draw::layout(&mut rng, 0, square);
    let ders = 3 + (word % 11) as usize;
    let (_, positions) = draw::layout(&mut rng, ders, square);
    let generation = Generation {
        min: 1000.0,
        max: 4000.0,
    };
    let capacities = draw::capacities(&mut rng, ders, generation);
    let mut text = format!("name = \"layout {index}\"\n\n");
    for (i, ([x, y], capacity)) in positions.iter().zip(capacities).enumerate() {
        text.push_str(&format!(
            "[[der]]\nid = {}\nposition = [{x}, {y}]\ncapacity = {capacity}\n\n",
            i + 1
        ));
    }
    text.push_str(&format!("[[load]]\npower = {}\n", 3000 * ders));
    text
}

/// The family of 40 layouts of 3–13 DERs (seed 23): what `sdmg select` must answer on, with
/// a warning where the power-talk channel would not fit the default tertiary period.
pub fn family() -> Vec<String> {
    (0..40).map(|i| layout(23, i)).collect()
}
