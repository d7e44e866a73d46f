//! Alg. 1 of the paper, the reference: every subset, its connectivity, its `J^cq`.

use core::cmp::Ordering;

use super::Found;
use super::bits::{Bits, members};
use super::graph::Graph;

/// Every `V` with the forced DERs, any subset of the free candidates, connected, is
/// compared by an explicit key. Alg. 1 keeps a list ordered by cardinality and takes its
/// head; the keys below make its open ties (`p <= p_hat`, order within a cardinality)
/// explicit.
pub(super) fn search<S: Bits>(graph: &Graph<S>) -> Found<S> {
    let free: Vec<usize> = members(graph.cand & !graph.forced).collect();
    let p_abs = graph.problem.p_abs;
    let mut best_feasible: Option<(S, f64)> = None;
    let mut best_any: Option<(S, f64)> = None;
    for bits in 0..1u64 << free.len() {
        let set = free
            .iter()
            .enumerate()
            .filter(|&(k, _)| bits >> k & 1 == 1)
            .fold(graph.forced, |set, (_, &i)| set | S::bit(i));
        if set.is_empty() || !graph.is_connected(set) {
            continue;
        }
        let j = graph.j(set);
        if j < p_abs && best_feasible.is_none_or(|b| feasible_key(graph, (set, j), b).is_lt()) {
            best_feasible = Some((set, j));
        }
        if best_any.is_none_or(|b| fallback_key(graph, (set, j), b).is_lt()) {
            best_any = Some((set, j));
        }
    }
    match (best_feasible, best_any) {
        (Some((set, j)), _) => Found::proven(set, j, true),
        (None, Some((set, j))) => Found::proven(set, j, false),
        // Graph::new guarantees a candidate, and with forced DERs that they are connectable.
        (None, None) => unreachable!("a valid problem has a connected set"),
    }
}

/// Feasible sets: cardinality, then `J^cq`, then the sorted id list.
fn feasible_key<S: Bits>(graph: &Graph<S>, a: (S, f64), b: (S, f64)) -> Ordering {
    a.0.count()
        .cmp(&b.0.count())
        .then(a.1.total_cmp(&b.1))
        .then_with(|| ids(graph, a.0).cmp(ids(graph, b.0)))
}

/// No feasible set: `J^cq`, then cardinality, then the sorted id list.
fn fallback_key<S: Bits>(graph: &Graph<S>, a: (S, f64), b: (S, f64)) -> Ordering {
    a.1.total_cmp(&b.1)
        .then(a.0.count().cmp(&b.0.count()))
        .then_with(|| ids(graph, a.0).cmp(ids(graph, b.0)))
}

/// The ids of `set`, ascending (as the indices, since the ids are ascending).
fn ids<'a, S: Bits>(graph: &'a Graph<S>, set: S) -> impl Iterator<Item = u32> + 'a {
    members(set).map(|i| graph.problem.ids[i])
}
