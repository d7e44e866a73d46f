//! The topologies experiment on DER positions at the edge of the finite numbers.

use sdmg_experiments::topologies::Topologies;
use sdmg_experiments::{ExperimentError, Header, Kind};

/// DER positions near ±1.7e308 m are finite but their span is not: the experiment is
/// refused, naming the key, before the layout draw could overflow.
#[test]
fn topologies_refuse_positions_whose_span_overflows() {
    let der =
        |id: u32, x: &str| format!("[[der]]\nid = {id}\nposition = [{x}, 0.0]\ncapacity = 1000\n");
    let text = format!("{}{}[generation]\n", der(1, "-1.7e308"), der(2, "1.7e308"));
    let header = Header::new(Kind::Topologies, text, 1, 2, Some(2));
    let e = Topologies::new(header, "far.toml").unwrap_err();
    let shown = e.to_string();
    assert!(matches!(e, ExperimentError::Area { .. }), "{shown}");
    assert!(
        shown.starts_with(
            "far.toml: der.position: the DERs' x coordinates span [-1.7e308, 1.7e308] m"
        ),
        "{shown}"
    );
    // The widest span that is finite still draws (and every drawn position is inside).
    let text = format!("{}{}[generation]\n", der(1, "-8e307"), der(2, "8e307"));
    let t = Topologies::new(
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
