//! Selection of the voltage source controllers (VSCs): the set `V` of DERs that regulate
//! the bus voltage, the others running as current source controllers (CSCs).
//!
//! The paper (Sec. "Selection of Voltage Source Controllers", Alg. 1) asks for the
//! *connected* set `V` of lowest cardinality with `J^cq(V) < p_abs`, and, when there is
//! none, for the connected set with the lowest `J^cq`. `J^cq` (Sec. "Metrics") is the
//! probability that the CSC DERs produce more than the demand, so that the VSC DERs must
//! absorb power: `J^cq = Prob{P_d < sum_{u not in V} P_{u,M}} = 1 - Q(x)`.
//!
//! The paper leaves ties open; here the rule is total, so every agent that runs it on the
//! same information picks the same set:
//! - among the feasible sets (connected, `J^cq < p_abs`): smallest cardinality, then
//!   lowest `J^cq`, then the lexicographically smallest sorted id list;
//! - if none is feasible: lowest `J^cq`, then smallest cardinality, then lexicographic.
//!
//! "Connected" means the subgraph of the wireless graph induced by `V` is connected: the
//! consensus of the secondary control runs over links between VSC DERs only.
//!
//! [`select_exhaustive`] is Alg. 1 as a reference (every subset); [`select`] is an exact
//! branch and bound over connected sets that returns the same [`Selection`], bit for bit,
//! up to 64 DERs; beyond, up to [`MAX_DERS`], it stops at a work budget ([`NODE_BUDGET`])
//! and then says so ([`Selection::optimal`]) with the bounds it proved.

mod bits;
mod exhaustive;
mod graph;
mod quality;
mod robust;
mod search;

#[cfg(test)]
mod certified;
#[cfg(test)]
mod proptests;

pub use quality::{j_cq, phi};
pub use robust::{ROBUST_BUDGET, select_robust};
pub use search::NODE_BUDGET;

use bits::{Bits, Wide};
use graph::Graph;

/// The most DERs a problem may have: the sets are 256-bit bitsets (power talk's ids are 8
/// bits). Up to 64 DERs the searches use one machine word.
pub const MAX_DERS: usize = 256;

/// The most candidate DERs (not fixed to CSC) that [`select_exhaustive`] accepts: it
/// visits `2^U` subsets.
pub const MAX_EXHAUSTIVE_CANDIDATES: usize = 24;

/// Demand statistics `P_d ~ N(mu, sigma^2)` [W].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Demand {
    /// `mu`, mean demand [W]; finite.
    pub mean: f64,
    /// `sigma`, standard deviation of the demand [W]; finite, > 0.
    pub std: f64,
}

/// A fixed operating mode requested for a DER, or none (the selection decides).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Fixed {
    /// The selection decides.
    #[default]
    Auto,
    /// Always a VSC: always in `V`.
    Vsc,
    /// Always a CSC: never in `V`, and no relay for the connectivity of `V` either.
    Csc,
}

/// What one agent knows: the DERs, their capacities, the wireless graph.
#[derive(Clone, Debug)]
pub struct Problem {
    /// DER ids, strictly ascending.
    pub ids: Vec<u32>,
    /// `P_{u,M}`, capacity of each DER [W], same order as `ids`; finite, >= 0.
    pub capacity: Vec<f64>,
    /// Requested modes, same order as `ids`.
    pub fixed: Vec<Fixed>,
    /// Undirected wireless links as index pairs into `ids` (any order, duplicates
    /// tolerated, no self loops).
    pub links: Vec<(usize, usize)>,
    /// `P_d ~ N(mu, sigma^2)` [W].
    pub demand: Demand,
    /// `p_abs`, the highest allowed `J^cq`, in (0, 1).
    pub p_abs: f64,
}

/// The selected VSC set, and what the search proved about the rule's set `V*` (the one of
/// the total order above).
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    /// Ids of the DERs in `V`, ascending.
    pub vsc: Vec<u32>,
    /// `J^cq(V)`, as computed by [`j_cq`].
    pub j_cq: f64,
    /// Whether `J^cq(V) < p_abs`; if not, `V` is the connected set with the lowest `J^cq`
    /// found.
    pub feasible: bool,
    /// Whether `V = V*` is proven. Always so up to 64 DERs; beyond, `false` when the search
    /// stopped at [`NODE_BUDGET`]: `V` is then the best set it found, a connected one,
    /// feasible whenever it found a feasible one.
    pub optimal: bool,
    /// `k_lb`, a proven bound on cardinality: no connected set of fewer than `k_lb` DERs
    /// has `J^cq < p_abs`. When `V` is optimal and feasible, `k_lb` is the least cardinality
    /// of a feasible set (`|V|` under [`select`]; [`select_robust`] may take a larger set);
    /// optimal and infeasible, `|V|`. When not optimal, `|V| - k_lb` bounds how many DERs
    /// too many `V` may have.
    pub size_bound: usize,
    /// `J_lb`, a proven lower bound on `J^cq(V*)`; `J^cq(V)` when optimal. When `V` is
    /// feasible and `|V| = size_bound`, `J^cq(V) - J_lb` bounds its distance from `V*`.
    pub j_cq_bound: f64,
}

/// Why a [`Problem`] has no selection.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum SelectionError {
    /// No DERs at all.
    #[error("the selection problem has no DERs")]
    Empty,
    /// A per-DER vector does not have one entry per id.
    #[error("`{field}` has {found} entries, but there are {expected} DER ids")]
    LengthMismatch {
        /// Name of the offending field.
        field: &'static str,
        /// Number of ids.
        expected: usize,
        /// Number of entries of the field.
        found: usize,
    },
    /// Ids repeat or are out of order.
    #[error("DER ids must be strictly ascending, but DER {next} comes after DER {prev}")]
    IdsNotAscending {
        /// The id before.
        prev: u32,
        /// The id after, <= `prev`.
        next: u32,
    },
    /// A capacity is negative, infinite or NaN.
    #[error("DER {id} has capacity P_M = {value} W; it must be finite and >= 0")]
    BadCapacity {
        /// The DER.
        id: u32,
        /// Its capacity [W].
        value: f64,
    },
    /// The demand statistics are unusable.
    #[error(
        "demand N(mu = {mean} W, sigma = {std} W) is invalid: mu must be finite, sigma finite and > 0"
    )]
    BadDemand {
        /// `mu` [W].
        mean: f64,
        /// `sigma` [W].
        std: f64,
    },
    /// `p_abs` is outside (0, 1).
    #[error("p_abs = {0} must lie strictly between 0 and 1")]
    BadPAbs(f64),
    /// More DERs than the bitsets hold ([`MAX_DERS`]).
    #[error("{count} DERs exceed the limit of {max} DERs of the VSC selection")]
    TooManyDers {
        /// Number of DERs.
        count: usize,
        /// [`MAX_DERS`].
        max: usize,
    },
    /// A link names an index past the last DER.
    #[error("wireless link ({a}, {b}) refers to DER index {index}, but there are only {len} DERs")]
    LinkOutOfRange {
        /// First end.
        a: usize,
        /// Second end.
        b: usize,
        /// The offending end.
        index: usize,
        /// Number of DERs.
        len: usize,
    },
    /// A link joins a DER to itself.
    #[error("wireless link from DER {id} to itself")]
    SelfLoop {
        /// The DER.
        id: u32,
    },
    /// No DER may become a VSC.
    #[error("every DER is fixed to csc, so there is no voltage source controller to select")]
    AllCsc,
    /// Two DERs fixed to VSC cannot be in one connected `V`.
    #[error(
        "DERs {first} and {other} are fixed to vsc, but no wireless path through DERs not fixed to csc joins them"
    )]
    FixedVscDisconnected {
        /// The lowest id fixed to VSC.
        first: u32,
        /// A DER fixed to VSC out of reach of `first`.
        other: u32,
    },
    /// The exhaustive reference search would take too long.
    #[error(
        "{count} DERs not fixed to csc exceed the limit of {max} of the exhaustive VSC selection"
    )]
    TooManyForExhaustive {
        /// Number of candidate DERs.
        count: usize,
        /// [`MAX_EXHAUSTIVE_CANDIDATES`].
        max: usize,
    },
}

/// Selects `V` by the exact branch and bound over connected sets; same result as
/// [`select_exhaustive`], much faster.
///
/// Exact up to 64 DERs, so exponential in the worst case: microseconds at the paper's
/// sizes (`U <= 16`), but up to seconds for, e.g., mid-size sets on a 64-DER lattice. Many
/// tied sets (equal capacities) cost nothing when the capacities sum exactly in `f64`
/// (whole watts, say); equal capacities such as 1234.567 W on a dense graph are enumerated
/// tie by tie. Beyond 64 DERs it visits at most [`NODE_BUDGET`] search nodes (tens of
/// milliseconds at 255 DERs), starting from a greedy set, and reports in
/// [`Selection::optimal`], [`Selection::size_bound`] and [`Selection::j_cq_bound`] what it
/// proved; the same problem gives the same result on every machine.
pub fn select(problem: &Problem) -> Result<Selection, SelectionError> {
    by_width(problem, plain::<u64>, plain::<Wide>)
}

fn plain<S: Bits>(graph: &Graph<S>) -> Selection {
    graph.selection(search::search(graph))
}

/// Selects `V` as the paper's Alg. 1 does: every subset of the candidates is checked for
/// connectivity and `J^cq`. A reference for [`select`]; at most
/// [`MAX_EXHAUSTIVE_CANDIDATES`] DERs not fixed to CSC.
pub fn select_exhaustive(problem: &Problem) -> Result<Selection, SelectionError> {
    by_width(problem, every_subset::<u64>, every_subset::<Wide>)?
}

fn every_subset<S: Bits>(graph: &Graph<S>) -> Result<Selection, SelectionError> {
    let count = graph.cand.count() as usize;
    if count > MAX_EXHAUSTIVE_CANDIDATES {
        return Err(SelectionError::TooManyForExhaustive {
            count,
            max: MAX_EXHAUSTIVE_CANDIDATES,
        });
    }
    Ok(graph.selection(exhaustive::search(graph)))
}

/// Validates `problem` and runs `narrow` on its graph in `u64` sets when it has at most 64
/// DERs, else `wide`.
fn by_width<T>(
    problem: &Problem,
    narrow: fn(&Graph<u64>) -> T,
    wide: fn(&Graph<Wide>) -> T,
) -> Result<T, SelectionError> {
    if problem.ids.len() <= u64::WIDTH {
        Ok(narrow(&Graph::new(problem)?))
    } else {
        Ok(wide(&Graph::new(problem)?))
    }
}

/// The outcome of a search, as a bitset over DER indices.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Found<S> {
    /// `V` as a bitset.
    set: S,
    /// `J^cq(V)`.
    j: f64,
    /// `J^cq(V) < p_abs`.
    feasible: bool,
    /// [`Selection::optimal`].
    optimal: bool,
    /// [`Selection::size_bound`].
    size_bound: u32,
    /// [`Selection::j_cq_bound`].
    j_bound: f64,
}

impl<S: Bits> Found<S> {
    /// `set`, proven to be the rule's.
    fn proven(set: S, j: f64, feasible: bool) -> Self {
        Found {
            set,
            j,
            feasible,
            optimal: true,
            size_bound: set.count(),
            j_bound: j,
        }
    }
}
