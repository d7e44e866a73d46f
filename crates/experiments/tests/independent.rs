//! The experiments' numbers against a second code path: the draws re-derived from their
//! documented definition, the paper's exhaustive Alg. 1 instead of the branch and bound,
//! our own graph, Φ, counting, mode and quartiles.

mod common;
use common::{realizations_header, topologies_header};
use rand::{Rng, RngCore};
use sdmg_agent::selection::{Demand, Fixed, Problem, select_exhaustive};
use sdmg_experiments::realizations::Realizations;
use sdmg_experiments::topologies::Topologies;
use sdmg_experiments::{ExperimentError, Header, Kind, run};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::{CASE_STUDY, Scenario};
use std::collections::HashMap;

/// The case study: 9 DERs, all online and `auto`, ρ = 175 m, μ = 14440 W, σ = 1200 W.
const IDS: [u32; 9] = [1, 2, 3, 4, 5, 6, 7, 8, 9];
const RHO: f64 = 175.0;
const MU: f64 = 14_440.0;
const SIGMA: f64 = 1_200.0;
const P_ABS: f64 = 0.01;

fn positions() -> Vec<[f64; 2]> {
    Scenario::case_study().positions()
}

/// Our own unit-disk graph: every pair within ρ.
fn links(pos: &[[f64; 2]]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let (dx, dy) = (pos[i][0] - pos[j][0], pos[i][1] - pos[j][1]);
            if dx * dx + dy * dy <= RHO * RHO {
                out.push((i, j));
            }
        }
    }
    out
}

/// Our own count of connected components, by depth-first search.
fn subgraph_count(n: usize, links: &[(usize, usize)]) -> usize {
    let mut seen = vec![false; n];
    let mut count = 0;
    for start in 0..n {
        if seen[start] {
            continue;
        }
        count += 1;
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(u) = stack.pop() {
            for &(a, b) in links {
                let v = if a == u {
                    b
                } else if b == u {
                    a
                } else {
                    continue;
                };
                if !seen[v] {
                    seen[v] = true;
                    stack.push(v);
                }
            }
        }
    }
    count
}

/// Our own `Φ`, through libm's `erfc` directly.
fn phi(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// `J^cq` of `set` from scratch: the CSC capacities summed in index order.
fn j_of(caps: &[f64], set: &[u32], mean: f64) -> f64 {
    let mut csc = 0.0;
    for (i, &c) in caps.iter().enumerate() {
        if !set.contains(&IDS[i]) {
            csc += c;
        }
    }
    phi((csc - mean) / SIGMA)
}

/// The capacities of a stream, as documented: one `random_range(1000..=4000)` per DER.
fn caps(rng: &mut impl Rng) -> Vec<f64> {
    IDS.iter()
        .map(|_| rng.random_range(1000.0..=4000.0))
        .collect()
}

/// Alg. 1 itself on the drawn problem.
fn exhaustive(caps: &[f64], links: &[(usize, usize)], mean: f64) -> (Vec<u32>, f64) {
    let p = Problem {
        ids: IDS.to_vec(),
        capacity: caps.to_vec(),
        fixed: vec![Fixed::Auto; IDS.len()],
        links: links.to_vec(),
        demand: Demand { mean, std: SIGMA },
        p_abs: P_ABS,
    };
    let s = select_exhaustive(&p).expect("the case study has a selection");
    (s.vsc, s.j_cq)
}

fn key(set: &[u32]) -> String {
    set.iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// Our own type-7 quantile, written with the 1-based position `1 + (n − 1)p`.
fn quantile(values: &[f64], p: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let pos = 1.0 + (v.len() as f64 - 1.0) * p;
    let k = pos.floor() as usize;
    if k >= v.len() {
        return v[v.len() - 1];
    }
    v[k - 1] + (pos - k as f64) * (v[k] - v[k - 1])
}

fn fraction_below(values: &[f64], x: f64) -> f64 {
    values.iter().filter(|&&v| v < x).count() as f64 / values.len() as f64
}

#[test]
fn realizations_match_exhaustive_alg1_and_own_counting() {
    let (seed, n) = (7, 120);
    let exp = Realizations::new(realizations_header(seed, n), "case_study.toml").unwrap();
    let out = run(&exp, &|_| {}).unwrap();
    let json = serde_json::to_value(&out.result).unwrap();

    let pos = positions();
    let graph = links(&pos);
    let static_set = [1, 2, 4, 5];
    let mut sets: HashMap<String, u64> = HashMap::new();
    let (mut dyn_below, mut stat_below, mut static_better) = (0u64, 0u64, 0u64);
    let mut dynamic = Vec::new();
    let mut fixed = Vec::new();
    for r in 0..n {
        let caps = caps(&mut stream(seed, Purpose::Experiment, r));
        let (set, j) = exhaustive(&caps, &graph, MU);
        let j_static = j_of(&caps, &static_set, MU);
        assert_eq!(j, j_of(&caps, &set, MU), "J^cq of realization {r}");
        *sets.entry(key(&set)).or_default() += 1;
        dyn_below += u64::from(j < P_ABS);
        stat_below += u64::from(j_static < P_ABS);
        static_better += u64::from(j_static < j);
        dynamic.push(j);
        fixed.push(j_static);
    }

    assert_eq!(json["realizations"], n);
    assert_eq!(json["seed"], seed);
    assert_eq!(json["p_abs"], P_ABS);
    assert_eq!(json["dynamic"]["below_p_abs"], dyn_below);
    assert_eq!(
        json["dynamic"]["p_below_p_abs"],
        dyn_below as f64 / n as f64
    );
    assert_eq!(
        json["static"]["p_below_p_abs"],
        stat_below as f64 / n as f64
    );
    assert_eq!(json["static"]["set"], serde_json::json!([1, 2, 4, 5]));
    assert_eq!(json["static_better"], static_better);
    let got: HashMap<String, u64> = json["sets"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_u64().unwrap()))
        .collect();
    assert_eq!(got, sets);
    assert_eq!(json["distinct_sets"], sets.len());
    assert_eq!(
        json["subgraphs"],
        serde_json::json!([[1, 2, 4, 5, 7], [3, 6, 8], [9]])
    );
    for (stats, sample) in [
        (&json["dynamic"]["j_cq"], &dynamic),
        (&json["static"]["j_cq"], &fixed),
    ] {
        assert_eq!(stats["median"], quantile(sample, 0.5));
        assert_eq!(stats["q1"], quantile(sample, 0.25));
        assert_eq!(stats["q3"], quantile(sample, 0.75));
    }

    // The histogram: most frequent first, then lexicographic; the counts add up to N.
    let mut want: Vec<(Vec<u32>, u64)> = sets
        .iter()
        .map(|(k, &c)| (k.split(',').map(|i| i.parse().unwrap()).collect(), c))
        .collect();
    want.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let got: Vec<(Vec<u32>, u64)> = out
        .histogram
        .iter()
        .map(|c| (c.set.clone(), c.count))
        .collect();
    assert_eq!(got, want);
    // The JSON object keeps that order too.
    let text = serde_json::to_string(&out.result).unwrap();
    let at = |k: &str| text.find(&format!("\"{k}\":")).unwrap();
    for w in want.windows(2) {
        assert!(at(&key(&w[0].0)) < at(&key(&w[1].0)));
    }

    // The CDF at each grid point, and the grid itself: 50 points per decade up to 1.
    assert_eq!(*out.cdf.x.last().unwrap(), 1.0);
    for (k, &x) in out.cdf.x.iter().enumerate() {
        assert_eq!(out.cdf.dynamic[k], fraction_below(&dynamic, x));
        assert_eq!(out.cdf.static_policy[k], fraction_below(&fixed, x));
    }
    let smallest = dynamic.iter().chain(&fixed).copied().fold(1.0, f64::min);
    assert!(out.cdf.x[0] <= smallest.max(1e-12));
    assert!(out.cdf.x[0] > smallest.max(1e-12) / 10.0);
}

#[test]
fn topologies_match_exhaustive_alg1_and_own_statistics() {
    let (seed, graphs, n) = (11, 4, 60);
    let exp = Topologies::new(topologies_header(seed, graphs, n), "case_study.toml").unwrap();
    let out = run(&exp, &|_| {}).unwrap();
    let json = serde_json::to_value(&out.result).unwrap();
    assert_eq!(
        json["area"],
        serde_json::json!({"x": [-150.0, 650.0], "y": [0.0, 400.0]})
    );

    let mut total_better = 0;
    for g in 1..=graphs {
        let mut rng = stream(seed, Purpose::Layout, g);
        let graph_seed = rng.next_u64();
        let pos: Vec<[f64; 2]> = if g == 1 {
            positions()
        } else {
            IDS.iter()
                .map(|_| {
                    let x = rng.random_range(-150.0..=650.0);
                    let y = rng.random_range(0.0..=400.0);
                    [x, y]
                })
                .collect()
        };
        let graph = links(&pos);
        let mut draws = Vec::new();
        let mut sets: HashMap<Vec<u32>, u64> = HashMap::new();
        for r in 0..n {
            let mut rng = stream(graph_seed, Purpose::Experiment, r);
            let caps = caps(&mut rng);
            let u1 = 1.0 - rng.random::<f64>();
            let u2 = rng.random::<f64>();
            let z = libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * std::f64::consts::PI * u2);
            let p_d = MU + SIGMA * z;
            let (set, j) = exhaustive(&caps, &graph, p_d);
            *sets.entry(set.clone()).or_default() += 1;
            draws.push((caps, p_d, j));
        }
        // The mode; ties to the lexicographically smallest list.
        let top = *sets.values().max().unwrap();
        let mode = sets
            .iter()
            .filter(|&(_, &c)| c == top)
            .map(|(s, _)| s.clone())
            .min()
            .unwrap();
        let dynamic: Vec<f64> = draws.iter().map(|d| d.2).collect();
        let fixed: Vec<f64> = draws.iter().map(|d| j_of(&d.0, &mode, d.1)).collect();
        let better = fixed.iter().zip(&dynamic).filter(|(s, d)| s < d).count();
        total_better += better;

        let j = &json["per_graph"][(g - 1) as usize];
        assert_eq!(j["graph"], g);
        assert_eq!(
            j["subgraphs"],
            subgraph_count(IDS.len(), &graph),
            "graph {g}"
        );
        assert_eq!(j["links"], graph.len());
        assert_eq!(j["static_set"], serde_json::json!(mode), "graph {g}");
        assert_eq!(j["static_set_count"], top);
        assert_eq!(j["distinct_sets"], sets.len());
        assert_eq!(j["static_better"], better);
        assert_eq!(j["positions"]["3"], serde_json::json!(pos[2]));
        for (name, sample) in [("dynamic", &dynamic), ("static", &fixed)] {
            let p = &j[name];
            assert_eq!(p["p_below_p_abs"], fraction_below(sample, P_ABS), "{name}");
            let b = &p["j_cq"];
            let (q1, q3) = (quantile(sample, 0.25), quantile(sample, 0.75));
            assert_eq!(b["q1"], q1, "graph {g} {name}");
            assert_eq!(b["median"], quantile(sample, 0.5));
            assert_eq!(b["q3"], q3);
            let (lo, hi) = (q1 - 1.5 * (q3 - q1), q3 + 1.5 * (q3 - q1));
            let outliers = sample.iter().filter(|&&v| v < lo || v > hi).count();
            assert_eq!(b["outliers"], outliers);
            let inside = sample.iter().copied().filter(|&v| v >= lo && v <= hi);
            assert_eq!(b["whisker_high"], inside.clone().fold(f64::MIN, f64::max));
            assert_eq!(b["whisker_low"], inside.fold(f64::MAX, f64::min));
        }
        // The graph's rows carry the redrawn demand.
        let row = &out.rows[((g - 1) * n + 5) as usize];
        assert_eq!((row.graph, row.realization, row.p_d), (g, 5, draws[5].1));
    }
    assert_eq!(json["overall"]["static_better"], total_better);
    // Graph 1 is the scenario's layout: the subgraphs {1, 2, 4, 5, 7}, {3, 6, 8}, {9}.
    assert_eq!(
        json["per_graph"][0]["components"],
        serde_json::json!([[1, 2, 4, 5, 7], [3, 6, 8], [9]])
    );
}

#[test]
fn scenarios_the_experiments_cannot_use() {
    let without = |section: &str| {
        let mut text = String::new();
        let mut skip = false;
        for line in CASE_STUDY.lines() {
            if line.starts_with('[') {
                skip = line.trim() == section;
            }
            if !skip {
                text.push_str(line);
                text.push('\n');
            }
        }
        text
    };
    let header = |kind, text: String| Header::new(kind, text, 1, 10, Some(2));
    let e = Realizations::new(
        header(Kind::Realizations, without("[generation]")),
        "g.toml",
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::NoGeneration { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("g.toml: the scenario has no [generation]"),
        "{e}"
    );
    let e =
        Topologies::new(header(Kind::Topologies, without("[generation]")), "g.toml").unwrap_err();
    assert!(e.to_string().contains("topologies experiment draws"), "{e}");

    let no_static = CASE_STUDY.replace("static = [1, 2, 4, 5]", "");
    let e = Realizations::new(header(Kind::Realizations, no_static), "s.toml").unwrap_err();
    assert!(matches!(e, ExperimentError::NoStaticSet { .. }), "{e}");
    assert!(e.to_string().contains("static = [1, 2, 4, 5]"), "{e}");

    let e = Realizations::new(realizations_header(1, 0), "c.toml").unwrap_err();
    assert!(
        e.to_string()
            .contains("--realizations must be between 1 and"),
        "{e}"
    );
    let e = Topologies::new(topologies_header(1, 0, 5), "c.toml").unwrap_err();
    assert!(
        e.to_string().contains("--graphs must be between 1 and"),
        "{e}"
    );
    let e = Realizations::new(
        Header::new(Kind::Realizations, "seed = -1".into(), 1, 5, None),
        "bad.toml",
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::Scenario(_)), "{e}");

    // A DER fixed to vsc that a random layout cuts off from another one.
    let fixed = CASE_STUDY
        .replace("id = 1\nposition", "id = 1\nmode = \"vsc\"\nposition")
        .replace("id = 9\nposition", "id = 9\nmode = \"vsc\"\nposition")
        // Validation refuses a static set that leaves out a DER fixed to vsc.
        .replace("static = [1, 2, 4, 5]", "static = [1, 2, 4, 5, 9]");
    let e = Topologies::new(topologies_header(1, 1, 1), "f.toml").map(|_| ());
    assert!(e.is_ok());
    let exp = Topologies::new(
        Header::new(Kind::Topologies, fixed, 1, 3, Some(1)),
        "f.toml",
    )
    .unwrap();
    let e = run(&exp, &|_| {}).unwrap_err();
    let text = e.to_string();
    assert!(
        text.starts_with("f.toml: graph 1, realization 0: DERs 1 and 9 are fixed to vsc"),
        "{text}"
    );
}
