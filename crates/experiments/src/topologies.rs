//! Fig. 10 of the paper: DVSSS against a static set on G wireless layouts, with N draws of
//! the capacities `P_M` and the demand `P_d` on each.
//!
//! - Graph 1 is the scenario's layout; graph `g >= 2` places every DER uniformly in the
//!   bounding box of the scenario's positions ([`draw::layout`] from
//!   `stream(seed, Purpose::Layout, g)`). Range ρ, modes and electrical parameters stay.
//! - Graph `g`'s realizations draw from the seed `s_g`, the first word of that stream:
//!   realization `r` takes `P_{u,M}` for every DER, then `P_d = μ + σ·z`, from
//!   `stream(s_g, Purpose::Experiment, r)`.
//! - The drawn `P_d` is the realization's known mean demand: `J^cq` is evaluated, and the
//!   selection made, with `P_d ~ N(drawn P_d, σ²)`, i.e. `J^cq(V) = Φ((Σ_{u∉V} P_{u,M} − P_d)/σ)`.
//!   The remaining uncertainty σ is unchanged, so both policies face the same demand.
//! - The static set of a graph is its most frequent DVSSS set (ties: the lexicographically
//!   smallest id list), evaluated on every realization of the graph.
//!
//! Indices are flattened: index `i` is graph `g = ⌊i / N⌋ + 1`, realization `r = i mod N`.

use super::draw::{self, Area};
use super::header::size;
use super::stats::{BoxStats, box_stats, set_histogram};
use super::sweep::check_complete;
use super::{DemandOut, DrawBase, Experiment, ExperimentError, GenerationOut, Header, Kind};
use rayon::prelude::*;
use schemars::JsonSchema;
use sdmg_agent::selection::{Problem, j_cq};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::Scenario;
use sdmg_sim::summary::OrderedMap;
use sdmg_sim::wireless::{components, unit_disk_links};
use serde::{Deserialize, Serialize};

/// The most records (G·N) one topologies experiment holds: they are kept in memory, ~100
/// bytes each.
pub const MAX_RECORDS: u64 = 1 << 32;

/// One wireless layout.
#[derive(Clone, Debug)]
pub struct Layout {
    /// g, counted from 1.
    pub graph: u64,
    /// s_g, the seed of the layout's realizations.
    pub seed: u64,
    /// Every DER's position [m], scenario order.
    pub positions: Vec<[f64; 2]>,
    /// The problem of the online DERs on this layout (capacities and mean demand replaced at
    /// every draw).
    pub problem: Problem,
}

/// The experiment, validated, with its layouts.
#[derive(Debug)]
pub struct Topologies {
    header: Header,
    origin: String,
    /// The scenario and the problem of its online DERs on its own layout.
    base: DrawBase,
    area: Area,
    layouts: Vec<Layout>,
}

/// What index `index` gives: the DVSSS set of one realization on one layout.
pub type Sample = crate::Selected;

/// One policy on one graph (or over all graphs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolicyResult {
    /// Draws with `J^cq < p_abs`.
    pub below_p_abs: u64,
    /// Their fraction.
    pub p_below_p_abs: f64,
    /// The boxplot of `J^cq` (per graph only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub j_cq: Option<BoxStats>,
}

/// One graph of `result.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GraphResult {
    /// g, counted from 1 (1: the scenario's layout).
    pub graph: u64,
    /// ω, the number of wireless subgraphs (connected components) of the online DERs.
    pub subgraphs: usize,
    /// The subgraphs' id sets, in order of their smallest id.
    pub components: Vec<Vec<u32>>,
    /// Number of wireless links.
    pub links: usize,
    /// DER id → position [m] (every DER of the scenario).
    pub positions: OrderedMap<[f64; 2]>,
    /// The static set: the most frequent DVSSS set.
    pub static_set: Vec<u32>,
    /// How many draws selected it.
    pub static_set_count: u64,
    /// Number of distinct DVSSS sets.
    pub distinct_sets: usize,
    /// DVSSS.
    pub dynamic: PolicyResult,
    /// The static set.
    #[serde(rename = "static")]
    pub static_policy: PolicyResult,
    /// Draws in which the static set had a strictly lower `J^cq` than DVSSS.
    pub static_better: u64,
}

/// Both policies over all graphs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Overall {
    /// DVSSS.
    pub dynamic: PolicyResult,
    /// The graphs' static sets.
    #[serde(rename = "static")]
    pub static_policy: PolicyResult,
    /// Draws in which the static set was strictly better.
    pub static_better: u64,
}

/// `result.json` of the topologies experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TopologiesResult {
    /// `"topologies"`.
    pub experiment: Kind,
    /// The scenario's name.
    pub scenario: String,
    pub seed: u64,
    /// G.
    pub graphs: u64,
    /// N per graph.
    pub realizations: u64,
    /// p_abs.
    pub p_abs: f64,
    /// μ and σ [W]; every realization draws its `P_d ~ N(μ, σ²)` and keeps σ.
    pub demand: DemandOut,
    /// `[p_min, p_max]` [W].
    pub generation: GenerationOut,
    /// ρ [m].
    pub range: f64,
    /// The area of the random layouts [m].
    pub area: Area,
    /// The online DERs, the problem's.
    pub ders: Vec<u32>,
    /// One entry per graph.
    pub per_graph: Vec<GraphResult>,
    /// All graphs together.
    pub overall: Overall,
}

/// One realization of one graph, for `samples.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// g.
    pub graph: u64,
    /// r.
    pub realization: u64,
    /// The drawn demand [W].
    pub p_d: f64,
    /// The DVSSS set.
    pub vsc: Vec<u32>,
    /// `J^cq` of DVSSS.
    pub j_dynamic: f64,
    /// `J^cq` of the graph's static set.
    pub j_static: f64,
}

/// The outliers of one graph's two boxplots, ascending.
#[derive(Clone, Debug, PartialEq)]
pub struct Outliers {
    /// DVSSS.
    pub dynamic: Vec<f64>,
    /// The static set.
    pub static_policy: Vec<f64>,
}

/// Everything the topologies experiment reports.
#[derive(Clone, Debug, PartialEq)]
pub struct TopologiesOutput {
    /// `result.json`.
    pub result: TopologiesResult,
    /// Per graph.
    pub outliers: Vec<Outliers>,
    /// Every realization, in index order.
    pub rows: Vec<Row>,
}

impl Topologies {
    /// Validates the header (scenario with `[generation]`, `1 <= G, N <= 2^32`) and draws
    /// the layouts.
    pub fn new(header: Header, origin: &str) -> Result<Topologies, ExperimentError> {
        let base = DrawBase::new(&header, origin, Kind::Topologies)?;
        let (scenario, members) = (&base.scenario, &base.members);
        let graphs = size("--graphs", header.graphs.unwrap_or(0))?;
        if graphs.saturating_mul(header.realizations) > MAX_RECORDS {
            return Err(ExperimentError::BadSize {
                what: "--graphs × --realizations",
                value: graphs.saturating_mul(header.realizations),
                max: MAX_RECORDS,
            });
        }
        let own = scenario.positions();
        let area = Area::around(&own);
        // The layouts draw x and y uniformly between the extremes, which needs their
        // difference: positions near ±1.7e308 m are finite, their span is not.
        for (axis, [lo, hi]) in [("x", area.x), ("y", area.y)] {
            if !(hi - lo).is_finite() {
                return Err(ExperimentError::Area {
                    origin: origin.to_string(),
                    detail: format!(
                        "der.position: the DERs' {axis} coordinates span [{lo:e}, {hi:e}] m, \
                         whose width is not a finite number: the random layouts are drawn in \
                         the bounding box of the positions"
                    ),
                });
            }
        }
        let layouts = (1..=graphs)
            .map(|g| {
                let mut rng = stream(header.seed, Purpose::Layout, g);
                let (seed, drawn) = draw::layout(&mut rng, own.len(), area);
                let positions = if g == 1 { own.clone() } else { drawn };
                let member_positions: Vec<[f64; 2]> =
                    members.iter().map(|&u| positions[u]).collect();
                let problem = Problem {
                    links: unit_disk_links(&member_positions, scenario.wireless.range),
                    ..base.problem.clone()
                };
                Layout {
                    graph: g,
                    seed,
                    positions,
                    problem,
                }
            })
            .collect();
        Ok(Topologies {
            header,
            origin: origin.to_string(),
            base,
            area,
            layouts,
        })
    }

    /// The layouts, graph 1 first.
    pub fn layouts(&self) -> &[Layout] {
        &self.layouts
    }

    /// The validated scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.base.scenario
    }

    /// The problem of flattened index `i` and its graph (0-based) and realization.
    pub fn problem(&self, i: u64) -> (Problem, usize, u64) {
        let n = self.header.realizations;
        let (g, r) = ((i / n) as usize, i % n);
        let layout = &self.layouts[g];
        let mut rng = stream(layout.seed, Purpose::Experiment, r);
        let capacity = self.base.capacities(&mut rng);
        let demand = &layout.problem.demand;
        let p_d = demand.mean + demand.std * draw::standard_normal(&mut rng);
        let mut p = layout.problem.clone();
        p.capacity = capacity;
        p.demand.mean = p_d;
        (p, g, r)
    }

    fn graph_result(&self, g: usize, samples: &[Sample], j_static: &[f64]) -> GraphResult {
        let layout = &self.layouts[g];
        let p = &layout.problem;
        let p_abs = p.p_abs;
        let histogram = set_histogram(samples.iter().map(|s| s.vsc.as_slice()));
        let dynamic: Vec<f64> = samples.iter().map(|s| s.j_dynamic).collect();
        let policy = |sample: &[f64]| PolicyResult {
            j_cq: Some(box_stats(sample).0),
            ..below(sample, p_abs)
        };
        let comps = components(p.ids.len(), &p.links);
        GraphResult {
            graph: layout.graph,
            subgraphs: comps.len(),
            components: comps
                .into_iter()
                .map(|c| c.into_iter().map(|i| p.ids[i]).collect())
                .collect(),
            links: p.links.len(),
            positions: OrderedMap(
                self.base
                    .scenario
                    .ders
                    .iter()
                    .zip(&layout.positions)
                    .map(|(d, &xy)| (d.id.to_string(), xy))
                    .collect(),
            ),
            static_set: histogram[0].set.clone(),
            static_set_count: histogram[0].count,
            distinct_sets: histogram.len(),
            dynamic: policy(&dynamic),
            static_policy: policy(j_static),
            static_better: samples
                .iter()
                .zip(j_static)
                .filter(|&(s, &j)| j < s.j_dynamic)
                .count() as u64,
        }
    }
}

/// `below_p_abs` and its fraction, without a boxplot.
fn below(sample: &[f64], p_abs: f64) -> PolicyResult {
    let below = sample.iter().filter(|&&j| j < p_abs).count() as u64;
    PolicyResult {
        below_p_abs: below,
        p_below_p_abs: below as f64 / sample.len() as f64,
        j_cq: None,
    }
}

impl Experiment for Topologies {
    type Record = Sample;
    type Output = TopologiesOutput;

    fn header(&self) -> &Header {
        &self.header
    }

    fn len(&self) -> u64 {
        // At most MAX_RECORDS (checked in `new`).
        self.header.realizations * self.layouts.len() as u64
    }

    fn record(&self, i: u64) -> Result<Sample, ExperimentError> {
        let (p, g, r) = self.problem(i);
        Sample::select(&p, i, &self.origin, || {
            format!("graph {}, realization {r}", g + 1)
        })
    }

    fn index_of(record: &Sample) -> u64 {
        record.index
    }

    fn check(&self, record: &Sample) -> Result<(), String> {
        record.check(&self.problem(record.index).0)
    }

    fn finish(&self, records: &[Sample]) -> Result<TopologiesOutput, ExperimentError> {
        check_complete::<Self>(records, self.len())?;
        let n = self.header.realizations as usize;
        let statics: Vec<Vec<u32>> = records
            .chunks(n)
            .map(|graph| {
                set_histogram(graph.iter().map(|s| s.vsc.as_slice()))[0]
                    .set
                    .clone()
            })
            .collect();
        // The static set is known only now; its J^cq needs each realization's draws again.
        let redrawn: Vec<(f64, f64)> = (0..records.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|i| {
                let (p, g, _) = self.problem(i as u64);
                let set = &statics[g];
                (p.demand.mean, j_cq(&p, |k| set.contains(&p.ids[k])))
            })
            .collect();
        let j_static: Vec<f64> = redrawn.iter().map(|&(_, j)| j).collect();
        let mut per_graph = Vec::with_capacity(self.layouts.len());
        let mut outliers = Vec::with_capacity(self.layouts.len());
        for (g, (samples, fixed)) in records.chunks(n).zip(j_static.chunks(n)).enumerate() {
            per_graph.push(self.graph_result(g, samples, fixed));
            let dynamic: Vec<f64> = samples.iter().map(|s| s.j_dynamic).collect();
            outliers.push(Outliers {
                dynamic: box_stats(&dynamic).1,
                static_policy: box_stats(fixed).1,
            });
        }
        let p_abs = self.base.scenario.selection.p_abs;
        let all_dynamic: Vec<f64> = records.iter().map(|s| s.j_dynamic).collect();
        let overall = Overall {
            dynamic: below(&all_dynamic, p_abs),
            static_policy: below(&j_static, p_abs),
            static_better: per_graph.iter().map(|g| g.static_better).sum(),
        };
        let rows = records
            .iter()
            .zip(&redrawn)
            .map(|(s, &(p_d, j_static))| Row {
                graph: s.index / n as u64 + 1,
                realization: s.index % n as u64,
                p_d,
                vsc: s.vsc.clone(),
                j_dynamic: s.j_dynamic,
                j_static,
            })
            .collect();
        let result = TopologiesResult {
            experiment: Kind::Topologies,
            scenario: self.base.scenario.name.clone(),
            seed: self.header.seed,
            graphs: self.layouts.len() as u64,
            realizations: self.header.realizations,
            p_abs,
            demand: DemandOut {
                mean: self.base.scenario.demand.mean,
                std: self.base.scenario.demand.std,
            },
            generation: GenerationOut {
                min: self.base.generation.min,
                max: self.base.generation.max,
            },
            range: self.base.scenario.wireless.range,
            area: self.area,
            ders: self.layouts[0].problem.ids.clone(),
            per_graph,
            overall,
        };
        Ok(TopologiesOutput {
            result,
            outliers,
            rows,
        })
    }
}
