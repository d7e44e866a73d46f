//! The paper's metrics: J^sc, the secondary control's deviation from ideal proportional
//! sharing, and the sharing coefficients α_u it is measured against.

/// α_u = P_{u,M}/Σ_{v∈V} P_{v,M} for the members of V, in the order given (eq. alpha, summed
/// over V; see docs/model.md). Equal shares when the whole set has zero capacity.
pub fn alphas(vsc_capacity: &[f64]) -> Vec<f64> {
    let total: f64 = vsc_capacity.iter().sum();
    if total > 0.0 {
        vsc_capacity.iter().map(|p| p / total).collect()
    } else {
        vec![1.0 / vsc_capacity.len().max(1) as f64; vsc_capacity.len()]
    }
}

/// i*_v [A]: the VSC currents of the ideal case, every voltage at v_ref and the current the
/// VSCs must supply, `(Σ_k P_k − Σ_{u∈CSC} P_{u,M})/v_ref`, shared in proportion to α_v.
/// Loads draw `P_k` at v_ref by construction; line losses are neglected (exact on one bus).
pub fn ideal_currents(alpha: &[f64], load_power: f64, csc_power: f64, v_ref: f64) -> Vec<f64> {
    let total = (load_power - csc_power) / v_ref;
    alpha.iter().map(|a| a * total).collect()
}

/// J^sc = Σ_{v∈V} |i_v − i*_v| [A].
pub fn j_sc(actual: &[f64], ideal: &[f64]) -> f64 {
    actual.iter().zip(ideal).map(|(a, b)| (a - b).abs()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_shares() {
        let a = alphas(&[1000.0, 3000.0]);
        assert_eq!(a, [0.25, 0.75]);
        let i = ideal_currents(&a, 14440.0, 6840.0, 380.0);
        assert!((i[0] - 5.0).abs() < 1e-12 && (i[1] - 15.0).abs() < 1e-12);
        assert!((j_sc(&[6.0, 14.0], &i) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn zero_capacity_sets_share_equally() {
        assert_eq!(alphas(&[0.0, 0.0]), [0.5, 0.5]);
    }
}
