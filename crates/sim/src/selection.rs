//! The VSC-set selection problem as a scenario poses it: the DERs present, their capacities,
//! their requested modes, the unit-disk wireless graph and the demand statistics.

use crate::scenario::{Mode, Scenario};
use crate::wireless::unit_disk_links;
use sdmg_agent::selection::{Demand, Fixed, Problem};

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
