//! A validated [`Problem`] as bitsets: the wireless graph `G`, the candidates, the forced
//! VSCs. Shared by both searches, so they validate, and fail, identically.

use super::quality::j_cq;
use super::{Fixed, Found, MAX_DERS, Problem, Selection, SelectionError};

/// Bit `i` stands for DER index `i`.
pub(super) type Set = u64;

/// The set `{0, .., n - 1}`.
pub(super) fn below(n: usize) -> Set {
    if n >= 64 { !0 } else { (1 << n) - 1 }
}

/// Indices of the members of `set`, ascending.
pub(super) fn members(mut set: Set) -> impl Iterator<Item = usize> {
    core::iter::from_fn(move || {
        (set != 0).then(|| {
            let i = set.trailing_zeros() as usize;
            set &= set - 1;
            i
        })
    })
}

#[derive(Debug)]
pub(super) struct Graph<'a> {
    pub problem: &'a Problem,
    /// `N_u`, the wireless neighbours of each DER.
    pub adj: [Set; MAX_DERS],
    /// DERs that may be in `V` (not fixed to CSC).
    pub cand: Set,
    /// DERs that must be in `V` (fixed to VSC).
    pub forced: Set,
}

impl<'a> Graph<'a> {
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

        let mut adj = [0; MAX_DERS];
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
            adj[a] |= 1 << b;
            adj[b] |= 1 << a;
        }

        let mut cand = 0;
        let mut forced = 0;
        for (i, &f) in problem.fixed.iter().enumerate() {
            match f {
                Fixed::Auto => cand |= 1 << i,
                Fixed::Vsc => {
                    cand |= 1 << i;
                    forced |= 1 << i;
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
        if cand == 0 {
            return Err(SelectionError::AllCsc);
        }
        if forced != 0 {
            // V must contain every forced DER and be connected through candidates only.
            let first = forced & forced.wrapping_neg();
            let reach = graph.component(first, cand);
            if let Some(other) = members(forced & !reach).next() {
                return Err(SelectionError::FixedVscDisconnected {
                    first: problem.ids[first.trailing_zeros() as usize],
                    other: problem.ids[other],
                });
            }
        }
        Ok(graph)
    }

    /// The DERs adjacent to some member of `set` (members included if adjacent).
    pub fn neighbours(&self, set: Set) -> Set {
        members(set).fold(0, |acc, i| acc | self.adj[i])
    }

    /// The DERs reachable from `start` (a subset of `within`) inside `G[within]`.
    pub fn component(&self, start: Set, within: Set) -> Set {
        let mut reach = start;
        let mut fresh = start;
        while fresh != 0 {
            fresh = self.neighbours(fresh) & within & !reach;
            reach |= fresh;
        }
        reach
    }

    /// Whether `G[set]`, the subgraph induced by a non-empty `set`, is connected.
    pub fn is_connected(&self, set: Set) -> bool {
        self.component(set & set.wrapping_neg(), set) == set
    }

    /// `J^cq` of `set`, through the canonical [`j_cq`].
    pub fn j(&self, set: Set) -> f64 {
        j_cq(self.problem, |i| set >> i & 1 == 1)
    }

    pub fn selection(&self, found: Found) -> Selection {
        Selection {
            vsc: members(found.set).map(|i| self.problem.ids[i]).collect(),
            j_cq: found.j,
            feasible: found.feasible,
        }
    }
}
