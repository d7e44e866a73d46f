//! Tests of the experiments against independent computations, and of sharding and threads.

mod fuzz;
mod independent;
mod sharding;

use super::{Header, Kind};
use sdmg_sim::scenario::CASE_STUDY;

/// The realizations experiment on the case study with `n` draws and `seed`.
fn realizations_header(seed: u64, n: u64) -> Header {
    Header::new(Kind::Realizations, CASE_STUDY.to_string(), seed, n, None)
}

/// The topologies experiment on the case study.
fn topologies_header(seed: u64, graphs: u64, n: u64) -> Header {
    Header::new(
        Kind::Topologies,
        CASE_STUDY.to_string(),
        seed,
        n,
        Some(graphs),
    )
}

/// DER positions near ±1.7e308 m are finite but their span is not: `sdmg experiment
/// topologies` panicked in the layout draw; now the experiment is refused, naming the key.
#[test]
fn topologies_refuse_positions_whose_span_overflows() {
    let der =
        |id: u32, x: &str| format!("[[der]]\nid = {id}\nposition = [{x}, 0.0]\ncapacity = 1000\n");
    let text = format!("{}{}[generation]\n", der(1, "-1.7e308"), der(2, "1.7e308"));
    let header = Header::new(Kind::Topologies, text, 1, 2, Some(2));
    let e = super::topologies::Topologies::new(header, "far.toml").unwrap_err();
    let shown = e.to_string();
    assert!(matches!(e, super::ExperimentError::Area { .. }), "{shown}");
    assert!(
        shown.starts_with(
            "far.toml: der.position: the DERs' x coordinates span [-1.7e308, 1.7e308] m"
        ),
        "{shown}"
    );
    // The widest span that is finite still draws (and every drawn position is inside).
    let text = format!("{}{}[generation]\n", der(1, "-8e307"), der(2, "8e307"));
    let t = super::topologies::Topologies::new(
        Header::new(Kind::Topologies, text, 1, 2, Some(3)),
        "wide.toml",
    )
    .unwrap();
    for layout in t.layouts() {
        for p in &layout.positions {
            assert!((-8e307..=8e307).contains(&p[0]) && p[1] == 0.0, "{p:?}");
        }
    }
}
