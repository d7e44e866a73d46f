//! sdmg's robust rule, an extension of Alg. 1 for the resilient protocol (docs/model.md,
//! "Sets that survive the loss of a member"): when Alg. 1's set is feasible but would split
//! if one member tripped or were jammed, prefer the smallest feasible set, at least as large,
//! whose consensus graph stays connected without any one member, so that the rest of the set
//! keeps sharing among itself.
//!
//! The smallest feasible sets are often paths or trees over the wireless graph; one member
//! cut off after the decision then splits the rest into groups that regulate against each
//! other until the next period. A set *survives a loss* when it has fewer than three members
//! or `G[V ∖ {u}]` is connected for every member `u` (it is 2-vertex-connected).
//!
//! The search grows the connected candidate sets level by level from the cardinality of the
//! plain selection up; the first level with a feasible surviving set gives the one of lowest
//! `J^cq`, then lowest id list. When there is none, or the enumeration would visit more than
//! [`ROBUST_BUDGET`] sets, or the plain selection is not proven optimal (beyond 64 DERs, at
//! the search's node budget), the plain selection stands: the rule never leaves a problem
//! without the set Alg. 1 gives, and every agent, visiting the same sets in the same order,
//! reaches the same answer.

use super::bits::{Bits, Wide, members};
use super::graph::Graph;
use super::{Found, Problem, Selection, SelectionError, by_width, search};

/// The most connected sets the robust search visits before it keeps the plain selection.
pub const ROBUST_BUDGET: usize = 200_000;

/// [`super::select`], preferring sets that survive the loss of any one member.
pub fn select_robust(problem: &Problem) -> Result<Selection, SelectionError> {
    by_width(problem, robust::<u64>, robust::<Wide>)
}

fn robust<S: Bits>(graph: &Graph<S>) -> Selection {
    let plain = search::search(graph);
    if !plain.optimal || !plain.feasible || survives_a_loss(graph, plain.set) {
        return graph.selection(plain);
    }
    let found = surviving(graph, plain.set.count()).map_or(plain, |f| Found {
        // What the plain search proved about cardinality holds for every set.
        size_bound: plain.size_bound,
        ..f
    });
    graph.selection(found)
}

/// Whether `G[set]` stays connected without any one of its members.
pub(super) fn survives_a_loss<S: Bits>(graph: &Graph<S>, set: S) -> bool {
    set.count() < 3 || members(set).all(|i| graph.is_connected(set & !S::bit(i)))
}

/// The best feasible surviving set of the smallest cardinality `>= k` that has one.
fn surviving<S: Bits>(graph: &Graph<S>, k: u32) -> Option<Found<S>> {
    let p_abs = graph.problem.p_abs;
    // Each level sorted and without duplicates: the sets in ascending bitset order, the same
    // for every agent.
    let mut level: Vec<S> = members(graph.cand).map(S::bit).collect();
    let mut visited = level.len();
    let mut size = 1;
    loop {
        if size >= k {
            let best = level
                .iter()
                .filter(|&&s| (s & graph.forced) == graph.forced && survives_a_loss(graph, s))
                .map(|&s| (graph.j(s), s))
                .filter(|&(j, _)| j < p_abs)
                .min_by(|a, b| {
                    a.0.total_cmp(&b.0)
                        .then_with(|| members(a.1).cmp(members(b.1)))
                });
            if let Some((j, set)) = best {
                return Some(Found::proven(set, j, true));
            }
        }
        let mut next = Vec::new();
        for &s in &level {
            for v in members(graph.neighbours(s) & graph.cand & !s) {
                next.push(s | S::bit(v));
                visited += 1;
                if visited > ROBUST_BUDGET {
                    return None;
                }
            }
        }
        if next.is_empty() {
            return None;
        }
        next.sort_unstable();
        next.dedup();
        level = next;
        size += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::selection::{Demand, Fixed, select};

    /// Four DERs: a path 1–2–3 and DER 4 linked to 1 and 2. Three VSCs are needed; the
    /// plain rule takes the path {1, 2, 3} (lowest J^cq: the largest capacity), which splits
    /// when DER 2 leaves; the robust rule takes the triangle {1, 2, 4}.
    fn problem(capacity_3: f64) -> Problem {
        Problem {
            ids: vec![1, 2, 3, 4],
            capacity: vec![1000.0, 1000.0, capacity_3, 900.0],
            fixed: vec![Fixed::Auto; 4],
            links: vec![(0, 1), (1, 2), (0, 3), (1, 3)],
            demand: Demand {
                mean: 1500.0,
                std: 100.0,
            },
            p_abs: 0.01,
        }
    }

    #[test]
    fn a_set_with_a_cut_vertex_gives_way_to_one_that_survives_a_loss() {
        let p = problem(1100.0);
        assert_eq!(select(&p).unwrap().vsc, [1, 2, 3]);
        let robust = select_robust(&p).unwrap();
        assert_eq!(robust.vsc, [1, 2, 4]);
        assert!(robust.feasible && robust.j_cq < p.p_abs);
    }

    #[test]
    fn a_surviving_or_infeasible_plain_set_stands() {
        // Demand so high that one VSC suffices (the CSCs never exceed it): a single VSC
        // survives trivially.
        let mut p = problem(1100.0);
        p.demand.mean = 10_000.0;
        assert_eq!(select(&p).unwrap().vsc.len(), 1);
        assert_eq!(select_robust(&p), select(&p));
        // Demand below zero: even with every DER a VSC it is infeasible; the plain
        // lowest-J^cq set.
        p.demand.mean = -2000.0;
        let plain = select(&p).unwrap();
        assert!(!plain.feasible);
        assert_eq!(select_robust(&p).unwrap(), plain);
        // No surviving feasible set (DER 4 fixed to CSC): the plain set.
        let mut p = problem(1100.0);
        p.fixed[3] = Fixed::Csc;
        assert_eq!(select_robust(&p), select(&p));
    }
}
