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
//! branch and bound over connected sets that returns the same [`Selection`], bit for bit.

mod exhaustive;
mod graph;
mod quality;
mod robust;
mod search;

#[cfg(test)]
mod proptests;

pub use quality::{j_cq, phi};
pub use robust::{ROBUST_BUDGET, select_robust};

/// The most DERs a problem may have: the sets are `u64` bitsets.
pub const MAX_DERS: usize = 64;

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

/// The selected VSC set.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    /// Ids of the DERs in `V`, ascending.
    pub vsc: Vec<u32>,
    /// `J^cq(V)`, as computed by [`j_cq`].
    pub j_cq: f64,
    /// Whether `J^cq(V) < p_abs`; if not, `V` is the connected set with the lowest `J^cq`.
    pub feasible: bool,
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
    /// More DERs than the bitsets hold.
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
/// Exact, so exponential in the worst case: microseconds at the paper's sizes (`U <= 16`),
/// but up to seconds for, e.g., mid-size sets on a 64-DER lattice. Many tied sets (equal
/// capacities) cost nothing when the capacities sum exactly in `f64` (whole watts, say);
/// equal capacities such as 1234.567 W on a dense graph are enumerated tie by tie.
pub fn select(problem: &Problem) -> Result<Selection, SelectionError> {
    let graph = graph::Graph::new(problem)?;
    Ok(graph.selection(search::search(&graph)))
}

/// Selects `V` as the paper's Alg. 1 does: every subset of the candidates is checked for
/// connectivity and `J^cq`. A reference for [`select`]; at most
/// [`MAX_EXHAUSTIVE_CANDIDATES`] DERs not fixed to CSC.
pub fn select_exhaustive(problem: &Problem) -> Result<Selection, SelectionError> {
    let graph = graph::Graph::new(problem)?;
    let count = graph.cand.count_ones() as usize;
    if count > MAX_EXHAUSTIVE_CANDIDATES {
        return Err(SelectionError::TooManyForExhaustive {
            count,
            max: MAX_EXHAUSTIVE_CANDIDATES,
        });
    }
    Ok(graph.selection(exhaustive::search(&graph)))
}

/// The outcome of a search, as a bitset over DER indices.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Found {
    /// `V` as a bitset.
    set: u64,
    /// `J^cq(V)`.
    j: f64,
    /// `J^cq(V) < p_abs`.
    feasible: bool,
}
