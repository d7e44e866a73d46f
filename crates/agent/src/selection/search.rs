//! The fast exact selection: branch and bound over the connected sets of each cardinality.
//!
//! For `k = 1, 2, ..` every connected set of exactly `k` candidates is reached exactly
//! once: a root (without forced DERs, each candidate `r` in index order, with the lower
//! indices barred; with forced DERs, the lowest forced one, nothing barred) grows by
//! include/exclude branching on the frontier of the growing set `S`. The first `k` with a
//! feasible set ends the search; if there is none, the same machinery looks for the lowest
//! `J^cq`.
//!
//! A branch is pruned only when it provably holds no set that is feasible (if sought) and
//! at least as good as the incumbent under the total order of [`super`]: either a capacity
//! bound puts every `J^cq` in it above the incumbent's, or every `J^cq` in it is at least
//! the incumbent's and the incumbent wins all ties (on cardinality or on the id list).

use super::Found;
use super::graph::{Graph, Set, below, members};
use super::quality::JBound;

/// What the current pass looks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Goal {
    /// `J^cq < p_abs`, then lowest `J^cq`, then ids (all sets have the pass's `k`).
    Feasible,
    /// Lowest `J^cq`, then cardinality, then ids, across passes.
    Lowest,
}

/// The best set so far.
#[derive(Clone, Copy, Debug)]
struct Best {
    set: Set,
    /// `J^cq(set)`.
    j: f64,
    /// `|set|`.
    card: u32,
    /// `sum_{u in set} P_{u,M}` [W].
    cap: f64,
    /// With exact sums, a lower bound on `J^cq` of the sets holding less capacity than
    /// `set` (at least one grain less); infinite if there are none.
    j_below: f64,
}

/// A root of the enumeration and the candidates its sets may use.
#[derive(Clone, Copy, Debug)]
struct Root {
    r: usize,
    /// The component of `r` in `G[cand]`, without the indices below a non-forced `r`.
    comp: Set,
}

struct Search<'g, 'p> {
    graph: &'g Graph<'p>,
    cap: &'p [f64],
    bound: JBound,
    /// Some grain `g` (a power of two) if every sum of capacities is an exact multiple of
    /// it in `f64` (e.g. integer watts): then equal VSC capacity means bit-equal `J^cq`,
    /// and less capacity means at least `g` less, which makes ties provable.
    grain: Option<f64>,
    /// Candidate indices by capacity, largest first (ties: lower index first).
    by_cap: [u8; 64],
    n_cand: usize,
    goal: Goal,
    /// Cardinality of the sets of this pass.
    k: u32,
    best: Option<Best>,
}

pub(super) fn search(graph: &Graph) -> Found {
    let mut s = Search::new(graph);
    let (roots, n_roots) = roots(graph);
    let roots = &roots[..n_roots];
    let k_min = graph.forced.count_ones().max(1);
    let k_max = roots.iter().map(|r| r.comp.count_ones()).max().unwrap_or(0);

    for k in k_min..=k_max {
        s.pass(k, roots);
        if let Some(b) = s.best {
            return Found {
                set: b.set,
                j: b.j,
                feasible: true,
            };
        }
    }

    // Nothing feasible. The lowest J^cq is normally that of a whole component (capacities
    // are >= 0): seeding with those lets the passes prune all but near-ties, which only
    // zero or negligible capacities (or a saturated Phi) produce.
    s.goal = Goal::Lowest;
    let mut seen = 0;
    for root in roots {
        // Without forced DERs, the first root of a component has all of it.
        if seen >> root.r & 1 == 0 {
            seen |= root.comp;
            s.k = root.comp.count_ones();
            let cap = members(root.comp).map(|i| s.cap[i]).sum();
            s.offer(root.comp, cap);
        }
    }
    for k in k_min..=k_max {
        s.pass(k, roots);
    }
    // Seeded above: there is a candidate, and Graph::new checked the forced ones.
    let b = s.best.expect("a valid problem has a connected set");
    Found {
        set: b.set,
        j: b.j,
        feasible: false,
    }
}

/// Without forced DERs every candidate is a root, barring the indices below it, so each
/// set is grown from its lowest member only. With forced DERs, every set contains the
/// lowest forced one, the only root.
fn roots(graph: &Graph) -> ([Root; 64], usize) {
    let mut roots = [Root { r: 0, comp: 0 }; 64];
    let mut n = 0;
    if graph.forced != 0 {
        let r = graph.forced.trailing_zeros() as usize;
        roots[0] = Root {
            r,
            comp: graph.component(1 << r, graph.cand),
        };
        n = 1;
    } else {
        for r in members(graph.cand) {
            roots[n] = Root {
                r,
                comp: graph.component(1 << r, graph.cand & !below(r)),
            };
            n += 1;
        }
    }
    (roots, n)
}

impl<'g, 'p> Search<'g, 'p> {
    fn new(graph: &'g Graph<'p>) -> Self {
        let cap = &graph.problem.capacity[..];
        let mut by_cap = [0u8; 64];
        let mut n_cand = 0;
        for i in members(graph.cand) {
            by_cap[n_cand] = i as u8;
            n_cand += 1;
        }
        by_cap[..n_cand]
            .sort_by(|&a, &b| cap[b as usize].total_cmp(&cap[a as usize]).then(a.cmp(&b)));
        Search {
            graph,
            cap,
            bound: JBound::new(cap, graph.problem.demand),
            grain: exact_grain(cap),
            by_cap,
            n_cand,
            goal: Goal::Feasible,
            k: 0,
            best: None,
        }
    }

    /// Offers every connected set of `k` candidates that the bounds do not rule out.
    fn pass(&mut self, k: u32, roots: &[Root]) {
        self.k = k;
        for root in roots {
            if root.comp.count_ones() >= k {
                let frontier = self.graph.adj[root.r] & root.comp;
                self.grow(1 << root.r, self.cap[root.r], frontier, 0, root.comp);
            }
        }
    }

    /// Branches on the sets of `k` that contain `set`, avoid `excluded` and lie in `comp`.
    ///
    /// `cap_set` is `set`'s capacity [W]; `frontier` holds the vertices of
    /// `comp - set - excluded` adjacent to `set`.
    fn grow(&mut self, set: Set, cap_set: f64, frontier: Set, excluded: Set, comp: Set) {
        let size = set.count_ones();
        if size == self.k {
            if self.graph.forced & !set == 0 {
                self.offer(set, cap_set);
            }
            return;
        }
        let need = self.k - size;
        let missing = self.graph.forced & !set;
        if frontier == 0 || missing.count_ones() > need {
            return;
        }
        let allowed = comp & !set & !excluded;
        // Only vertices within `need` hops of `set` through allowed ones can join.
        let mut reach = frontier;
        let mut layer = frontier;
        for _ in 1..need {
            layer = self.graph.neighbours(layer) & allowed & !reach;
            if layer == 0 {
                break;
            }
            reach |= layer;
        }
        if missing & !reach != 0 {
            return;
        }
        let cap_ub = cap_set + self.largest(reach, need);
        if self.prune(cap_ub, set, set | reach) {
            return;
        }

        // Forced DERs first (they are never excluded), then the largest capacity: good
        // sets early make a strong incumbent.
        let forced_in = frontier & self.graph.forced;
        let v = if forced_in != 0 {
            forced_in.trailing_zeros() as usize
        } else {
            self.by_cap[..self.n_cand]
                .iter()
                .map(|&i| i as usize)
                .find(|&i| frontier >> i & 1 == 1)
                .unwrap_or(frontier.trailing_zeros() as usize)
        };
        let bit: Set = 1 << v;
        let grown = (frontier | (self.graph.adj[v] & allowed)) & !bit;
        self.grow(set | bit, cap_set + self.cap[v], grown, excluded, comp);
        if forced_in == 0 {
            self.grow(set, cap_set, frontier & !bit, excluded | bit, comp);
        }
    }

    /// Sum of the `m` largest capacities in `set` [W].
    fn largest(&self, set: Set, m: u32) -> f64 {
        let mut left = m;
        let mut sum = 0.0;
        for &i in &self.by_cap[..self.n_cand] {
            if left == 0 {
                break;
            }
            if set >> i & 1 == 1 {
                sum += self.cap[i as usize];
                left -= 1;
            }
        }
        sum
    }

    /// Whether no set of this pass that contains `set`, lies in `possible` and has VSC
    /// capacity `<= cap_ub` [W] can be feasible (if sought) and beat the incumbent.
    fn prune(&self, cap_ub: f64, set: Set, possible: Set) -> bool {
        let j_lb = self.bound.lower(cap_ub);
        if self.goal == Goal::Feasible && j_lb >= self.p_abs() {
            return true;
        }
        let Some(b) = self.best else {
            return false;
        };
        if j_lb > b.j {
            return true;
        }
        let wins_ties = b.card < self.k || (b.card == self.k && lex_first(b.set, set, possible));
        // J^cq >= b.j throughout: by the bound, or, with exact sums, because the same
        // capacity gives the same J^cq and any less capacity is a grain less.
        let no_lower_j =
            j_lb >= b.j || (self.grain.is_some() && cap_ub <= b.cap && b.j_below >= b.j);
        wins_ties && no_lower_j
    }

    fn p_abs(&self) -> f64 {
        self.graph.problem.p_abs
    }

    /// Compares a complete set of cardinality `self.k` and capacity `cap` [W] with the
    /// incumbent.
    fn offer(&mut self, set: Set, cap: f64) {
        let j = self.graph.j(set);
        // Never NaN for a validated problem, so `>=` is `!(<)`.
        if self.goal == Goal::Feasible && j >= self.p_abs() {
            return;
        }
        let better = match self.best {
            None => true,
            Some(b) => {
                j < b.j
                    || (j == b.j && (self.k < b.card || (self.k == b.card && lex_less(set, b.set))))
            }
        };
        if better {
            let j_below = match self.grain {
                Some(g) if cap >= g => self.bound.lower(cap - g),
                _ => f64::INFINITY,
            };
            self.best = Some(Best {
                set,
                j,
                card: self.k,
                cap,
                j_below,
            });
        }
    }
}

/// Whether the sorted index list of `a` is lexicographically before that of `b`, for sets
/// of equal cardinality: the lowest index in which they differ belongs to `a`.
fn lex_less(a: Set, b: Set) -> bool {
    let d = a ^ b;
    a & d & d.wrapping_neg() != 0
}

/// Whether `best` comes before, on the id list, every set of its cardinality that contains
/// `set` and lies in `possible`: some member `e` of `best` is out of reach, and below `e`
/// every index is decided (in `set`, or out of reach) the way `best` has it.
fn lex_first(best: Set, set: Set, possible: Set) -> bool {
    let gone = best & !possible;
    if gone == 0 {
        return false;
    }
    let under = (gone & gone.wrapping_neg()) - 1;
    possible & !set & under == 0 && (set ^ best) & under == 0
}

/// The largest power of two dividing every capacity [W], if all sums of capacities are
/// then exact in `f64` (below `2^53` grains); `None` for capacities such as 0.1 W.
pub(super) fn exact_grain(capacity: &[f64]) -> Option<f64> {
    let Some(e) = capacity
        .iter()
        .filter(|&&c| c > 0.0)
        .map(|&c| lowest_bit_exponent(c))
        .min()
    else {
        // All zero: every sum is exactly 0.
        return Some(1.0);
    };
    let total: f64 = capacity.iter().sum();
    // 2^52 rather than 2^53 grains: `total` itself may be rounded.
    (total < libm::scalbn(1.0, e + 52)).then(|| libm::scalbn(1.0, e))
}

/// `e` such that `2^e` is the lowest set bit of the finite `c > 0`.
fn lowest_bit_exponent(c: f64) -> i32 {
    let bits = c.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let mantissa = bits & ((1 << 52) - 1);
    if biased == 0 {
        // Subnormal: c = mantissa * 2^-1074.
        -1074 + mantissa.trailing_zeros() as i32
    } else {
        biased - 1075 + (mantissa | 1 << 52).trailing_zeros() as i32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_grain_of_typical_capacities() {
        assert_eq!(exact_grain(&[3000.0, 3200.0]), Some(8.0));
        assert_eq!(exact_grain(&[0.5, 2.0, 0.0]), Some(0.5));
        assert_eq!(exact_grain(&[0.0, 0.0]), Some(1.0));
        assert_eq!(exact_grain(&[1.0, 2f64.powi(60)]), None);
        // 0.1 + 0.2 rounds.
        assert_eq!(exact_grain(&[0.1, 0.2]), None);
        assert_eq!(exact_grain(&[5e-324]), Some(5e-324));
    }

    #[test]
    fn lex_first_needs_a_decided_prefix() {
        // best = {0, 2}; sets containing {0} within {0, 1, 3}: {0, 1}, {0, 3}. {0, 1}
        // comes first, so no.
        assert!(!lex_first(0b101, 0b001, 0b1011));
        // Within {0, 3} only: {0, 3} comes after {0, 2}.
        assert!(lex_first(0b101, 0b001, 0b1001));
        // best = {1, 2}; sets within {2, 3, 4}: all after.
        assert!(lex_first(0b110, 0b000, 0b11100));
        // Nothing of best out of reach: no.
        assert!(!lex_first(0b110, 0b010, 0b1110));
    }
}
