//! A validated [`Problem`] as bitsets: the wireless graph `G`, the candidates, the forced
//! VSCs. Shared by both searches, so they validate, and fail, identically.

use super::bits::{Bits, members};
use super::quality::j_cq;
use super::{Fixed, Found, MAX_DERS, Problem, Selection, SelectionError};

pub(super) struct Graph<'a, S: Bits> {
    pub problem: &'a Problem,
    /// `N_u`, the wireless neighbours of each DER.
    pub adj: S::Table<S>,
    /// DERs that may be in `V` (not fixed to CSC).
    pub cand: S,
    /// DERs that must be in `V` (fixed to VSC).
    pub forced: S,
}

impl<'a, S: Bits> Graph<'a, S> {
    pub fn new(problem: &'a Problem) -> Result<Self, SelectionError> {
        let n = problem.ids.len();
        if n == 0 {
            return Err(SelectionError::Empty);
        }
        for (field, found) in [
            ("capacity", problem.capacity.len()),
            ("fixed", problem.fixed.len()),
        ] {
            if found != n {
                return Err(SelectionError::LengthMismatch {
                    field,
                    expected: n,
                    found,
                });
            }
        }
        if let Some(w) = problem.ids.windows(2).find(|w| w[0] >= w[1]) {
            return Err(SelectionError::IdsNotAscending {
                prev: w[0],
                next: w[1],
            });
        }
        for (&id, &value) in problem.ids.iter().zip(&problem.capacity) {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SelectionError::BadCapacity { id, value });
            }
        }
        let Problem { demand, p_abs, .. } = *problem;
        if !(demand.mean.is_finite() && demand.std.is_finite() && demand.std > 0.0) {
            return Err(SelectionError::BadDemand {
                mean: demand.mean,
                std: demand.std,
            });
        }
        if !(p_abs > 0.0 && p_abs < 1.0) {
            return Err(SelectionError::BadPAbs(p_abs));
        }
        if n > MAX_DERS {
            return Err(SelectionError::TooManyDers {
                count: n,
                max: MAX_DERS,
            });
        }

        debug_assert!(n <= S::WIDTH, "{n} DERs in sets of {}", S::WIDTH);
        let mut adj = S::table(S::EMPTY);
        let rows = adj.as_mut();
        for &(a, b) in &problem.links {
            if let Some(index) = [a, b].into_iter().find(|&i| i >= n) {
                return Err(SelectionError::LinkOutOfRange {
                    a,
                    b,
                    index,
                    len: n,
                });
            }
            if a == b {
                return Err(SelectionError::SelfLoop { id: problem.ids[a] });
            }
            rows[a] = rows[a] | S::bit(b);
            rows[b] = rows[b] | S::bit(a);
        }

        let mut cand = S::EMPTY;
        let mut forced = S::EMPTY;
        for (i, &f) in problem.fixed.iter().enumerate() {
            match f {
                Fixed::Auto => cand = cand | S::bit(i),
                Fixed::Vsc => {
                    cand = cand | S::bit(i);
                    forced = forced | S::bit(i);
                }
                Fixed::Csc => {}
            }
        }
        let graph = Graph {
            problem,
            adj,
            cand,
            forced,
        };
        if cand.is_empty() {
            return Err(SelectionError::AllCsc);
        }
        if !forced.is_empty() {
            // V must contain every forced DER and be connected through candidates only.
            let first = forced.lowest();
            let reach = graph.component(first, cand);
            if let Some(other) = members(forced & !reach).next() {
                return Err(SelectionError::FixedVscDisconnected {
                    first: problem.ids[first.first()],
                    other: problem.ids[other],
                });
            }
        }
        Ok(graph)
    }

    /// The DERs adjacent to some member of `set` (members included if adjacent).
    pub fn neighbours(&self, set: S) -> S {
        let adj = self.adj.as_ref();
        members(set).fold(S::EMPTY, |acc, i| acc | adj[i])
    }

    /// `N_i`.
    pub fn adjacent(&self, i: usize) -> S {
        self.adj.as_ref()[i]
    }

    /// The DERs reachable from `start` (a subset of `within`) inside `G[within]`.
    pub fn component(&self, start: S, within: S) -> S {
        let mut reach = start;
        let mut fresh = start;
        while !fresh.is_empty() {
            fresh = self.neighbours(fresh) & within & !reach;
            reach = reach | fresh;
        }
        reach
    }

    /// Whether `G[set]`, the subgraph induced by a non-empty `set`, is connected.
    pub fn is_connected(&self, set: S) -> bool {
        self.component(set.lowest(), set) == set
    }

    /// `J^cq` of `set`, through the canonical [`j_cq`].
    pub fn j(&self, set: S) -> f64 {
        j_cq(self.problem, |i| set.has(i))
    }

    pub fn selection(&self, found: Found<S>) -> Selection {
        Selection {
            vsc: members(found.set).map(|i| self.problem.ids[i]).collect(),
            j_cq: found.j,
            feasible: found.feasible,
            optimal: found.optimal,
            size_bound: found.size_bound as usize,
            j_cq_bound: found.j_bound,
        }
    }
}
