//! Test networks shared by the integration tests and the benchmark.
#![allow(dead_code)]

use sdmg_grid::{Network, NetworkBuilder};

/// The network of the tables: C_b [F] of each bus, the lines (from, to, R [Ω], L [H]), the
/// loads (bus, R [Ω]) and each terminal's bus.
pub fn network(
    buses: &[f64],
    lines: &[(usize, usize, f64, f64)],
    loads: &[(usize, f64)],
    terminals: &[usize],
) -> Network {
    let mut nb = NetworkBuilder::new();
    for &c in buses {
        nb.add_bus(c);
    }
    for &(from, to, r, l) in lines {
        nb.add_line(from, to, r, l);
    }
    for &(bus, r) in loads {
        nb.add_load(bus, r);
    }
    for &bus in terminals {
        nb.add_terminal(bus);
    }
    nb.build().unwrap()
}

/// The paper's case study: one bus (C_DC = 2.2 mF), one load, 9 converter terminals.
pub fn single_bus_9_terminals() -> Network {
    let mut nb = NetworkBuilder::new();
    let bus = nb.add_bus(2.2e-3);
    // 14.44 kW at 380 V.
    nb.add_load(bus, 380.0 * 380.0 / 14_440.0);
    for _ in 0..9 {
        nb.add_terminal(bus);
    }
    nb.build().unwrap()
}

/// A tiny deterministic generator (splitmix64) for parameters.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A meshed network of `n` buses: a ring plus chords `i → i + 7` every third bus; every
/// other line has an inductance; loads on every third bus, terminals on every second.
/// `zero_cap_every`: every such bus (if > 0) has zero capacitance (a resistive junction).
pub fn meshed(n: usize, zero_cap_every: usize, seed: u64) -> Network {
    let mut rng = Rng::new(seed);
    let mut nb = NetworkBuilder::new();
    for b in 0..n {
        let c = if zero_cap_every > 0 && b % zero_cap_every == zero_cap_every - 1 {
            0.0
        } else {
            rng.uniform(0.5e-3, 3e-3)
        };
        nb.add_bus(c);
    }
    let mut line = 0usize;
    let mut add = |nb: &mut NetworkBuilder, rng: &mut Rng, f: usize, t: usize| {
        let r = rng.uniform(0.02, 0.2);
        let l = if line % 2 == 0 {
            rng.uniform(20e-6, 200e-6)
        } else {
            0.0
        };
        line += 1;
        nb.add_line(f, t, r, l);
    };
    if n > 1 {
        for b in 0..n {
            let t = (b + 1) % n;
            if n == 2 && b == 1 {
                break;
            }
            add(&mut nb, &mut rng, b, t);
        }
        if n > 8 {
            for b in (0..n).step_by(3) {
                add(&mut nb, &mut rng, b, (b + 7) % n);
            }
        }
    }
    for b in (0..n).step_by(3) {
        let r = rng.uniform(10.0, 40.0);
        nb.add_load(b, r);
    }
    for b in (0..n).step_by(2) {
        nb.add_terminal(b);
    }
    nb.build().unwrap()
}

/// Injections (one per terminal) that put the meshed network near 380 V.
pub fn injections_for(net: &Network, scale: f64) -> Vec<f64> {
    let total_g: f64 = net.loads().iter().map(|l| 1.0 / l.resistance).sum();
    let per = 380.0 * total_g / net.n_terminals() as f64;
    (0..net.n_terminals())
        .map(|j| per * scale * (1.0 + 0.1 * ((j % 5) as f64 - 2.0)))
        .collect()
}

/// Asserts that each error of `errors`, measured at step sizes halved in turn, is the one
/// before it divided by a ratio in `ratios` (about 4 for a second-order method).
pub fn assert_halving_divides(errors: &[f64], ratios: std::ops::Range<f64>) {
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            ratios.contains(&ratio),
            "halving h divided the error by {ratio}"
        );
    }
}

/// Asserts that every bus voltage is within `rel`·|v_dc| of its DC operating point.
pub fn assert_at_dc(voltages: &[f64], dc: &[f64], rel: f64) {
    assert_eq!(voltages.len(), dc.len());
    for (b, (&v, &v_dc)) in voltages.iter().zip(dc).enumerate() {
        assert!(
            (v - v_dc).abs() < rel * v_dc.abs(),
            "bus {b}: {v} against {v_dc}"
        );
    }
}
