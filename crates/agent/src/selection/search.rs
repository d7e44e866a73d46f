//! The fast exact selection: branch and bound over the connected sets of each cardinality.
//!
//! For `k = 1, 2, ..` every connected set of exactly `k` candidates is reached exactly
//! once: a root (without forced DERs, each candidate `r` in index order, with the lower
//! indices barred; with forced DERs, the lowest forced one, nothing barred) grows by
//! include/exclude branching on the frontier of the growing set `S`. The first `k` with a
//! feasible set ends the search; if there is none, the same machinery looks for the lowest
//! `J^cq`. A cardinality whose `k` largest capacities cannot reach the goal is skipped
//! without visiting a root.
//!
//! A branch is pruned only when it provably holds no set that is feasible (if sought) and
//! at least as good as the incumbent under the total order of [`super`]: either a capacity
//! bound puts every `J^cq` in it above the incumbent's, or every `J^cq` in it is at least
//! the incumbent's and the incumbent wins all ties (on cardinality or on the id list).
//!
//! Beyond 64 DERs the search counts its nodes and stops at [`NODE_BUDGET`]: every agent
//! visits the same nodes in the same order, so it stops at the same place with the same set.
//! It starts there from a greedy feasible set ([`greedy`]), grows each set from its largest
//! member, and gives the passes half the budget; if they find no feasible set in it, the
//! rest looks for sets smaller than the greedy one ([`Search::descend`]). When it stops it
//! reports what it proved: the passes it completed (no smaller set is feasible) and the
//! capacity bound of the branches it left unexplored (a lower bound on the optimum's
//! `J^cq`).

use super::Found;
use super::bits::{Bits, members};
use super::graph::Graph;
use super::quality::JBound;

/// The most search nodes [`super::select`] visits on a problem of more than 64 DERs before
/// it stops with the best set found and its bounds (tens of milliseconds at 255 DERs, see
/// docs/performance.md). Up to 64 DERs the search is not bounded.
pub const NODE_BUDGET: u64 = 8_000;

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
struct Best<S> {
    set: S,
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
struct Root<S> {
    r: usize,
    /// The component of `r` in `G[cand]`, without the indices below a non-forced `r`.
    comp: S,
}

struct Search<'g, 'p, S: Bits> {
    graph: &'g Graph<'p, S>,
    cap: &'p [f64],
    bound: JBound,
    /// Some grain `g` (a power of two) if every sum of capacities is an exact multiple of
    /// it in `f64` (e.g. integer watts): then equal VSC capacity means bit-equal `J^cq`,
    /// and less capacity means at least `g` less, which makes ties provable.
    grain: Option<f64>,
    /// Candidate indices by capacity, largest first (ties: lower index first).
    by_cap: S::Table<u8>,
    n_cand: usize,
    /// `top[m - 1]`, the sum of the `m` largest candidate capacities [W], `m = 1 ..=
    /// n_cand`.
    top: S::Table<f64>,
    goal: Goal,
    /// Cardinality of the sets of this pass.
    k: u32,
    best: Option<Best<S>>,
    /// Nodes visited so far.
    nodes: u64,
    /// The node count at which the search stops branching.
    budget: u64,
    /// The largest VSC capacity bound of a branch left unexplored at the budget [W]; 0 if
    /// none was.
    open_cap: f64,
    /// Whether a pass ends at its first feasible set (to shrink a known one, not to prove).
    first_only: bool,
}

impl<S: Bits> Best<S> {
    fn found(&self, feasible: bool) -> Found<S> {
        Found::proven(self.set, self.j, feasible)
    }
}

pub(super) fn search<S: Bits>(graph: &Graph<S>) -> Found<S> {
    let budget = (graph.problem.ids.len() > u64::WIDTH).then_some(NODE_BUDGET);
    search_within(graph, budget)
}

/// [`search`] stopping after `budget` nodes, or exact if none.
pub(super) fn search_within<S: Bits>(graph: &Graph<S>, budget: Option<u64>) -> Found<S> {
    let mut s = Search::new(graph, budget.map_or(u64::MAX, |b| b / 2));
    // Under a budget, sets grow from their largest member: the first sets of a pass are
    // then the promising ones. Either way each set has exactly one root.
    let (roots, n_roots) = roots(graph, budget.is_some().then(|| s.order()));
    let roots = &roots.as_ref()[..n_roots];
    let k_min = graph.forced.count().max(1);
    let k_max = roots.iter().map(|r| r.comp.count()).max().unwrap_or(0);
    let greedy = if s.budget == u64::MAX {
        None
    } else {
        greedy(&s, roots)
    };

    for k in k_min..=k_max {
        if s.bound.lower(s.top(k)) >= s.p_abs() {
            // Not even the k largest capacities together reach p_abs.
            continue;
        }
        s.k = k;
        if let Some(g) = greedy.filter(|g| g.card == k) {
            s.offer(g.set, g.cap);
        }
        s.pass(k, roots);
        if let Some(b) = s.best {
            return s.stopped_at(b.found(true), k);
        }
        if s.stopped() {
            // Out of (half the) budget before a feasible set of k: the greedy set, if any,
            // made smaller with the rest; a feasible optimum has at most its cardinality,
            // else it lies in some component.
            let found = match greedy {
                Some(g) => {
                    let b = s.descend(g, k, roots, budget.unwrap_or(u64::MAX));
                    s.open_cap = s.open_cap.max(s.top(b.card));
                    return s.unproven(b.found(true), k);
                }
                None => {
                    s.goal = Goal::Lowest;
                    let cap = s.seed_components(roots);
                    s.open_cap = s.open_cap.max(cap);
                    s.best
                        .expect("a valid problem has a connected set")
                        .found(false)
                }
            };
            return s.stopped_at(found, k);
        }
    }

    // Nothing feasible. The lowest J^cq is normally that of a whole component (capacities
    // are >= 0): seeding with those lets the passes prune all but near-ties, which only
    // zero or negligible capacities (or a saturated Phi) produce.
    s.goal = Goal::Lowest;
    s.seed_components(roots);
    // Whether every set of k has J^cq above the incumbent's: nothing to look at then.
    let hopeless = |s: &Search<S>, k: u32| s.best.is_some_and(|b| s.bound.lower(s.top(k)) > b.j);
    for k in k_min..=k_max {
        if hopeless(&s, k) {
            continue;
        }
        s.pass(k, roots);
        if s.stopped() {
            // The passes not begun hold sets of up to the largest of their k.
            if let Some(last) = (k + 1..=k_max).rev().find(|&k| !hopeless(&s, k)) {
                s.open_cap = s.open_cap.max(s.top(last));
            }
            break;
        }
    }
    // Seeded above: there is a candidate, and Graph::new checked the forced ones.
    let b = s.best.expect("a valid problem has a connected set");
    let size_bound = b.card;
    s.stopped_at(b.found(false), size_bound)
}

/// How many of the largest candidates [`greedy`] starts from.
const GREEDY_STARTS: usize = 16;

/// A greedy feasible set (beyond 64 DERs, to start the search from): from each of the
/// [`GREEDY_STARTS`] largest candidates (with forced DERs, the first forced one), the
/// frontier DER of largest capacity joins (forced DERs first) until the set holds every
/// forced DER and `J^cq < p_abs`; then members whose loss keeps it connected and feasible
/// leave, smallest first. The best of these by the rule (cardinality, `J^cq`, ids), or
/// none.
fn greedy<S: Bits>(s: &Search<S>, roots: &[Root<S>]) -> Option<Best<S>> {
    let graph = s.graph;
    let starts: &mut dyn Iterator<Item = usize> = if graph.forced.is_empty() {
        &mut s.order().iter().map(|&i| i as usize).take(GREEDY_STARTS)
    } else {
        &mut roots.iter().map(|root| root.r)
    };
    let mut best: Option<Best<S>> = None;
    for r in starts {
        let within = graph.component(S::bit(r), graph.cand);
        let Some((set, cap)) = s.grow_greedily(r, within) else {
            continue;
        };
        let (set, cap) = s.shrink(set, cap);
        let (card, j) = (set.count(), graph.j(set));
        if j >= s.p_abs() {
            continue;
        }
        let better = best.is_none_or(|b| {
            card < b.card || (card == b.card && (j < b.j || (j == b.j && lex_less(set, b.set))))
        });
        if better {
            best = Some(Best {
                set,
                j,
                card,
                cap,
                j_below: f64::INFINITY,
            });
        }
    }
    best
}

/// Without forced DERs every candidate is a root, barring the indices below it, so each
/// set is grown from its lowest member only. With forced DERs, every set contains the
/// lowest forced one, the only root.
///
/// With `rank` (the candidates by capacity, largest first) a set grows from its member of
/// lowest rank instead, barring the ranks below.
fn roots<S: Bits>(graph: &Graph<S>, rank: Option<&[u8]>) -> (S::Table<Root<S>>, usize) {
    let mut roots = S::table(Root {
        r: 0,
        comp: S::EMPTY,
    });
    let slots = roots.as_mut();
    let mut n = 0;
    if !graph.forced.is_empty() {
        let r = graph.forced.first();
        slots[0] = Root {
            r,
            comp: graph.component(S::bit(r), graph.cand),
        };
        n = 1;
    } else if let Some(rank) = rank {
        let mut barred = S::EMPTY;
        for &r in rank {
            let r = r as usize;
            slots[n] = Root {
                r,
                comp: graph.component(S::bit(r), graph.cand & !barred),
            };
            barred = barred | S::bit(r);
            n += 1;
        }
    } else {
        for r in members(graph.cand) {
            slots[n] = Root {
                r,
                comp: graph.component(S::bit(r), graph.cand & !S::below(r)),
            };
            n += 1;
        }
    }
    (roots, n)
}

impl<'g, 'p, S: Bits> Search<'g, 'p, S> {
    fn new(graph: &'g Graph<'p, S>, budget: u64) -> Self {
        let cap = &graph.problem.capacity[..];
        let mut by_cap = S::table(0u8);
        let order = by_cap.as_mut();
        let mut n_cand = 0;
        for i in members(graph.cand) {
            // Indices are below S::WIDTH <= 256.
            order[n_cand] = i as u8;
            n_cand += 1;
        }
        order[..n_cand]
            .sort_by(|&a, &b| cap[b as usize].total_cmp(&cap[a as usize]).then(a.cmp(&b)));
        let mut top = S::table(0.0);
        let mut sum = 0.0;
        for (t, &i) in top.as_mut().iter_mut().zip(&order[..n_cand]) {
            sum += cap[i as usize];
            *t = sum;
        }
        Search {
            graph,
            cap,
            bound: JBound::new(cap, graph.problem.demand),
            grain: exact_grain(cap),
            by_cap,
            n_cand,
            top,
            goal: Goal::Feasible,
            k: 0,
            best: None,
            nodes: 0,
            budget,
            open_cap: 0.0,
            first_only: false,
        }
    }

    /// `sum` of the `m` largest candidate capacities [W], `1 <= m <= n_cand`.
    fn top(&self, m: u32) -> f64 {
        self.top.as_ref()[m as usize - 1]
    }

    fn order(&self) -> &[u8] {
        &self.by_cap.as_ref()[..self.n_cand]
    }

    /// Whether the node budget is spent.
    fn stopped(&self) -> bool {
        self.nodes > self.budget
    }

    /// `found`, marked with what a search that stopped at the budget in pass `k` proved: no
    /// set of fewer than `k` is feasible, and every set left unexplored holds at most
    /// `open_cap` of VSC capacity.
    fn stopped_at(&self, found: Found<S>, k: u32) -> Found<S> {
        if self.stopped() {
            self.unproven(found, k)
        } else {
            found
        }
    }

    /// `found`, not proven optimal: no set of fewer than `k` is feasible, and the optimum
    /// holds at most `open_cap` of VSC capacity.
    fn unproven(&self, mut found: Found<S>, k: u32) -> Found<S> {
        found.optimal = false;
        found.size_bound = k;
        found.j_bound = found.j_bound.min(self.bound.lower(self.open_cap));
        found
    }

    /// Looks for feasible sets smaller than `known` (of cardinality down to `k + 1`), one
    /// cardinality after the other, until `budget` nodes are spent or a cardinality has
    /// none: the smallest found.
    fn descend(&mut self, known: Best<S>, k: u32, roots: &[Root<S>], budget: u64) -> Best<S> {
        let mut smallest = known;
        self.budget = budget;
        self.first_only = true;
        for k in (k + 1..known.card).rev() {
            self.best = None;
            self.pass(k, roots);
            match self.best {
                Some(b) => smallest = b,
                None => break,
            }
        }
        self.best = Some(smallest);
        smallest
    }

    /// Offers each whole component of `G[cand]` (with the forced DERs, the forced root's);
    /// returns the largest capacity of one [W].
    fn seed_components(&mut self, roots: &[Root<S>]) -> f64 {
        let mut seen = S::EMPTY;
        let mut largest = 0.0f64;
        for root in roots {
            // Without forced DERs, the first root of a component has all of it.
            if !seen.has(root.r) {
                seen = seen | root.comp;
                self.k = root.comp.count();
                let cap = members(root.comp).map(|i| self.cap[i]).sum();
                largest = largest.max(cap);
                self.offer(root.comp, cap);
            }
        }
        largest
    }

    /// Offers every connected set of `k` candidates that the bounds do not rule out.
    fn pass(&mut self, k: u32, roots: &[Root<S>]) {
        self.k = k;
        for root in roots {
            if root.comp.count() >= k {
                let frontier = self.graph.adjacent(root.r) & root.comp;
                self.grow(
                    S::bit(root.r),
                    self.cap[root.r],
                    frontier,
                    S::EMPTY,
                    root.comp,
                );
            }
        }
    }

    /// Branches on the sets of `k` that contain `set`, avoid `excluded` and lie in `comp`.
    ///
    /// `cap_set` is `set`'s capacity [W]; `frontier` holds the vertices of
    /// `comp - set - excluded` adjacent to `set`.
    fn grow(&mut self, set: S, cap_set: f64, frontier: S, excluded: S, comp: S) {
        if self.first_only && self.best.is_some() {
            return;
        }
        self.nodes += 1;
        let size = set.count();
        if size == self.k {
            if (self.graph.forced & !set).is_empty() {
                self.offer(set, cap_set);
            }
            return;
        }
        let need = self.k - size;
        let missing = self.graph.forced & !set;
        if frontier.is_empty() || missing.count() > need {
            return;
        }
        let allowed = comp & !set & !excluded;
        // Only vertices within `need` hops of `set` through allowed ones can join.
        let mut reach = frontier;
        let mut layer = frontier;
        for _ in 1..need {
            layer = self.graph.neighbours(layer) & allowed & !reach;
            if layer.is_empty() {
                break;
            }
            reach = reach | layer;
        }
        if !(missing & !reach).is_empty() {
            return;
        }
        let cap_ub = cap_set + self.largest(reach, need);
        if self.prune(cap_ub, set, set | reach) {
            return;
        }
        if self.stopped() {
            self.open_cap = self.open_cap.max(cap_ub);
            return;
        }

        // Forced DERs first (they are never excluded), then the largest capacity: good
        // sets early make a strong incumbent.
        let forced_in = frontier & self.graph.forced;
        let v = if forced_in.is_empty() {
            self.pick(frontier)
        } else {
            forced_in.first()
        };
        let bit = S::bit(v);
        let grown = (frontier | (self.graph.adjacent(v) & allowed)) & !bit;
        self.grow(set | bit, cap_set + self.cap[v], grown, excluded, comp);
        if forced_in.is_empty() {
            self.grow(set, cap_set, frontier & !bit, excluded | bit, comp);
        }
    }

    /// From `{r}`, adds the frontier DER in `within` of largest capacity (a forced one
    /// first) until the set holds every forced DER and `J^cq < p_abs`: the set and its
    /// capacity [W], or none if `within` runs out first.
    fn grow_greedily(&self, r: usize, within: S) -> Option<(S, f64)> {
        let graph = self.graph;
        let mut set = S::bit(r);
        let mut cap = self.cap[r];
        let mut frontier = graph.adjacent(r) & within;
        loop {
            let complete = (graph.forced & !set).is_empty();
            if complete && self.bound.lower(cap) < self.p_abs() && graph.j(set) < self.p_abs() {
                return Some((set, cap));
            }
            if frontier.is_empty() {
                return None;
            }
            let forced_in = frontier & graph.forced;
            let v = if forced_in.is_empty() {
                self.pick(frontier)
            } else {
                forced_in.first()
            };
            set = set | S::bit(v);
            cap += self.cap[v];
            frontier = (frontier | (graph.adjacent(v) & within)) & !set;
        }
    }

    /// `set` (feasible, connected) without the members, smallest capacity first, whose
    /// loss leaves it connected and feasible; and its capacity [W].
    fn shrink(&self, mut set: S, mut cap: f64) -> (S, f64) {
        let graph = self.graph;
        for &i in self.order().iter().rev() {
            let i = i as usize;
            if !set.has(i) || graph.forced.has(i) {
                continue;
            }
            let rest = set & !S::bit(i);
            let cap_rest = cap - self.cap[i];
            if !rest.is_empty()
                && self.bound.lower(cap_rest) < self.p_abs()
                && graph.is_connected(rest)
                && graph.j(rest) < self.p_abs()
            {
                set = rest;
                cap = cap_rest;
            }
        }
        (set, cap)
    }

    /// The member of the non-empty `set` of largest capacity (ties: the lowest index), the
    /// first of `by_cap` in `set`.
    fn pick(&self, set: S) -> usize {
        let cap = self.cap;
        members(set)
            .reduce(|a, b| {
                if cap[b].total_cmp(&cap[a]).is_gt() {
                    b
                } else {
                    a
                }
            })
            .unwrap_or(0)
    }

    /// Sum of the `m` largest capacities in `set` [W].
    fn largest(&self, set: S, m: u32) -> f64 {
        let mut left = m;
        let mut sum = 0.0;
        for &i in self.order() {
            if left == 0 {
                break;
            }
            if set.has(i as usize) {
                sum += self.cap[i as usize];
                left -= 1;
            }
        }
        sum
    }

    /// Whether no set of this pass that contains `set`, lies in `possible` and has VSC
    /// capacity `<= cap_ub` [W] can be feasible (if sought) and beat the incumbent.
    fn prune(&self, cap_ub: f64, set: S, possible: S) -> bool {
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
    fn offer(&mut self, set: S, cap: f64) {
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
fn lex_less<S: Bits>(a: S, b: S) -> bool {
    !(a & (a ^ b).lowest()).is_empty()
}

/// Whether `best` comes before, on the id list, every set of its cardinality that contains
/// `set` and lies in `possible`: some member `e` of `best` is out of reach, and below `e`
/// every index is decided (in `set`, or out of reach) the way `best` has it.
fn lex_first<S: Bits>(best: S, set: S, possible: S) -> bool {
    let gone = best & !possible;
    if gone.is_empty() {
        return false;
    }
    let under = S::below(gone.first());
    (possible & !set & under).is_empty() && ((set ^ best) & under).is_empty()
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
        assert!(!lex_first(0b101u64, 0b001, 0b1011));
        // Within {0, 3} only: {0, 3} comes after {0, 2}.
        assert!(lex_first(0b101, 0b001, 0b1001));
        // best = {1, 2}; sets within {2, 3, 4}: all after.
        assert!(lex_first(0b110, 0b000, 0b11100));
        // Nothing of best out of reach: no.
        assert!(!lex_first(0b110, 0b010, 0b1110));
    }
}
