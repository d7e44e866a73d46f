//! The co-simulation loop on the paper's case study (9 DERs on one bus, T^pc = 1e-4 s).
//! Whole-process figures, with file output, are in docs/performance.md.

use sdmg_sim::scenario::{Policy, Scenario};
use sdmg_sim::{Options, run};

fn main() {
    divan::main();
}

/// Ten simulated seconds (100 000 primary periods), the time series formatted at 1 ms and
/// discarded.
#[divan::bench(args = ["static", "dynamic"], sample_count = 20)]
fn case_study_10s(bencher: divan::Bencher, policy: &str) {
    let mut s = Scenario::case_study();
    s.run.duration = 10.0;
    s.selection.policy = match policy {
        "static" => Policy::Static,
        _ => Policy::Dynamic,
    };
    bencher.bench(|| run(&s, &Options::default(), std::io::sink(), &mut |_, _| {}).unwrap());
}
