//! The control-quality metric `J^cq` and a lower bound on it for the branch and bound.

use core::f64::consts::SQRT_2;

use super::{Demand, Problem};

/// `Phi(x) = 1 - Q(x)`, the standard normal CDF.
///
/// Through `erfc`, not `1 - Q` or `erf`: in the lower tail (`J^cq` of 1e-12 and below,
/// where the selection still compares values) `1 + erf` would cancel to 0.
pub fn phi(x: f64) -> f64 {
    0.5 * libm::erfc(-x / SQRT_2)
}

/// `J^cq(V) = Phi((sum_{u not in V} P_{u,M} - mu) / sigma)`, with `in_vsc(i)` telling
/// whether DER index `i` is in `V`.
///
/// This is the one canonical evaluation: the CSC capacities are summed in ascending index
/// order, so every search gets bit-identical values for the same set. It does not validate
/// `problem` (see [`super::select`]).
pub fn j_cq(problem: &Problem, in_vsc: impl Fn(usize) -> bool) -> f64 {
    let mut csc = 0.0;
    for (i, &p) in problem.capacity.iter().enumerate() {
        if !in_vsc(i) {
            csc += p;
        }
    }
    phi((csc - problem.demand.mean) / problem.demand.std)
}

/// Relative safety margin of [`JBound`]. Rounding in the sums (at most 64 terms), in `x`
/// and in `erfc` stays below 1e-13 relative; 1e-9 leaves plenty of room and costs no
/// pruning power worth speaking of.
const MARGIN: f64 = 1e-9;

/// Below this, `erfc` may return subnormals whose relative error is large, so
/// [`JBound::lower`] gives up and returns 0.
const TINY: f64 = 1e-290;

/// From here on `phi` returns exactly 1.0: libm's `erfc(y)` is exactly 2.0 for `y <= -6`
/// (`2 - erfc(6)` rounds to 2), and `-9 / sqrt(2) < -6`. Checked by a test.
pub(super) const X_SATURATED: f64 = 9.0;

/// Turns an upper bound on the VSC capacity `sum_{u in V} P_{u,M}` into a lower bound on
/// the `J^cq` that [`j_cq`] computes for any such `V`.
#[derive(Clone, Copy, Debug)]
pub(super) struct JBound {
    /// `sum_u P_{u,M}` [W].
    total: f64,
    /// `mu` [W].
    mean: f64,
    /// `sigma` [W].
    std: f64,
    /// Margin on `x`, covering the rounding of every sum and quotient involved.
    margin: f64,
}

impl JBound {
    pub(super) fn new(capacity: &[f64], demand: Demand) -> Self {
        let total: f64 = capacity.iter().sum();
        JBound {
            total,
            mean: demand.mean,
            std: demand.std,
            margin: MARGIN * (1.0 + (demand.mean.abs() + total) / demand.std),
        }
    }

    /// A value `<=` the `J^cq` of every set whose VSC capacity is at most `cap_ub` [W]
    /// (up to rounding in `cap_ub` itself, which the margin covers). NaN only for absurd
    /// magnitudes (sums overflowing to infinity); the callers prune on `>=`/`>`, which a
    /// NaN fails, so nothing is pruned then.
    pub(super) fn lower(&self, cap_ub: f64) -> f64 {
        // With real arithmetic, sum_{u not in V} P_{u,M} >= total - cap_ub; the margin,
        // relative to |x| and to the magnitudes that went into it, absorbs every rounding.
        let x = (self.total - cap_ub - self.mean) / self.std;
        let x = x - self.margin - MARGIN * x.abs();
        if x >= X_SATURATED {
            return 1.0;
        }
        let p = phi(x);
        if p < TINY { 0.0 } else { p * (1.0 - MARGIN) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_is_exactly_one_from_the_saturation_point() {
        // JBound relies on this to prune ties at J^cq = 1.
        let mut x = X_SATURATED;
        while x < 60.0 {
            assert_eq!(phi(x), 1.0, "phi({x})");
            x += 1.0 / 64.0;
        }
        for x in [1e3, 1e300, f64::MAX, f64::INFINITY] {
            assert_eq!(phi(x), 1.0);
        }
        assert_eq!(phi(f64::NEG_INFINITY), 0.0);
    }
}
