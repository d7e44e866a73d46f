//! The VSC-set selection problem as a scenario poses it: the DERs present, their capacities,
//! their requested modes, the unit-disk wireless graph and the demand statistics.

use crate::scenario::{Mode, Scenario};
use crate::wireless::unit_disk_links;
use sdmg_agent::selection::{
    Demand, Fixed, Problem, Selection, SelectionError, select, select_exhaustive, select_robust,
};
use serde::{Deserialize, Serialize};

/// The selection problem over the DERs of `scenario` for which `present[u]` holds, with
/// capacities `capacity[u]` [W] (both indexed like `scenario.ders`).
/// Returns the problem and, for each of its DERs, the index into `scenario.ders`.
pub fn problem(scenario: &Scenario, capacity: &[f64], present: &[bool]) -> (Problem, Vec<usize>) {
    let members: Vec<usize> = (0..scenario.ders.len()).filter(|&u| present[u]).collect();
    let positions: Vec<[f64; 2]> = members.iter().map(|&u| scenario.ders[u].position).collect();
    let problem = Problem {
        ids: members.iter().map(|&u| scenario.ders[u].id).collect(),
        capacity: members.iter().map(|&u| capacity[u]).collect(),
        fixed: members
            .iter()
            .map(|&u| match scenario.ders[u].mode {
                Mode::Auto => Fixed::Auto,
                Mode::Vsc => Fixed::Vsc,
                Mode::Csc => Fixed::Csc,
            })
            .collect(),
        links: unit_disk_links(&positions, scenario.wireless.range),
        demand: Demand {
            mean: scenario.demand.mean,
            std: scenario.demand.std,
        },
        p_abs: scenario.selection.p_abs,
    };
    (problem, members)
}

/// The problem with the scenario's listed capacities and its initially online DERs.
pub fn nominal_problem(scenario: &Scenario) -> (Problem, Vec<usize>) {
    let capacity: Vec<f64> = scenario.ders.iter().map(|d| d.capacity).collect();
    let present: Vec<bool> = scenario.ders.iter().map(|d| d.online).collect();
    problem(scenario, &capacity, &present)
}

/// The voltage-source set of a scenario as `sdmg select --json` prints it (and the Python
/// package returns it). Fields in alphabetical order: the JSON's key order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelectOutput {
    /// Whether `J^cq(V) < p_abs`.
    pub feasible: bool,
    /// `J^cq(V)`.
    pub j_cq: f64,
    /// `J_lb`, a proven lower bound on `J^cq` of the rule's set; `j_cq` when `optimal`.
    pub j_cq_bound: f64,
    /// The wireless links as sorted `[a, b]` id pairs, a < b.
    pub links: Vec<[u32; 2]>,
    /// Whether `V` is proven to be the rule's set (always up to 64 DERs; beyond, `false`
    /// when the search stopped at its node budget).
    pub optimal: bool,
    /// The set of DVSSS's robust rule (`[selection] robust`), `None` when the scenario does
    /// not use it.
    pub robust: Option<RobustOutput>,
    /// `k_lb`: no connected set of fewer DERs reaches `J^cq < p_abs` (proven).
    pub size_bound: usize,
    /// `V`, the selected DER ids, ascending.
    pub vsc: Vec<u32>,
}

/// The robust rule's set in [`SelectOutput::robust`], with the same fields as the plain
/// set's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobustOutput {
    pub feasible: bool,
    pub j_cq: f64,
    pub j_cq_bound: f64,
    pub optimal: bool,
    pub size_bound: usize,
    pub vsc: Vec<u32>,
}

impl From<Selection> for RobustOutput {
    fn from(s: Selection) -> Self {
        RobustOutput {
            feasible: s.feasible,
            j_cq: s.j_cq,
            j_cq_bound: s.j_cq_bound,
            optimal: s.optimal,
            size_bound: s.size_bound,
            vsc: s.vsc,
        }
    }
}

/// Runs the selection of the scenario's nominal problem ([`nominal_problem`]): the fast exact
/// search, or the paper's exhaustive Alg. 1 when `exhaustive`. The problem comes back too.
pub fn select_nominal(
    scenario: &Scenario,
    exhaustive: bool,
) -> Result<(Problem, Selection), SelectionError> {
    let (problem, _) = nominal_problem(scenario);
    let chosen = if exhaustive {
        select_exhaustive(&problem)
    } else {
        select(&problem)
    }?;
    Ok((problem, chosen))
}

impl SelectOutput {
    /// The output for `chosen` on `scenario`'s nominal `problem`.
    pub fn new(scenario: &Scenario, problem: &Problem, chosen: &Selection) -> SelectOutput {
        SelectOutput {
            feasible: chosen.feasible,
            j_cq: chosen.j_cq,
            j_cq_bound: chosen.j_cq_bound,
            links: link_ids(problem),
            optimal: chosen.optimal,
            robust: robust_alternative(scenario, problem).map(RobustOutput::from),
            size_bound: chosen.size_bound,
            vsc: chosen.vsc.clone(),
        }
    }
}

/// Wireless links as sorted `[a, b]` id pairs with a < b.
pub fn link_ids(problem: &Problem) -> Vec<[u32; 2]> {
    let mut links: Vec<[u32; 2]> = problem
        .links
        .iter()
        .map(|&(a, b)| {
            let (x, y) = (problem.ids[a], problem.ids[b]);
            [x.min(y), x.max(y)]
        })
        .collect();
    links.sort_unstable();
    links.dedup();
    links
}

/// The set of the robust rule when the scenario's DVSSS uses it (`[selection] robust`).
pub fn robust_alternative(scenario: &Scenario, problem: &Problem) -> Option<Selection> {
    scenario
        .selection
        .robust
        .then(|| select_robust(problem).ok())
        .flatten()
}
