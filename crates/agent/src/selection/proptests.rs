//! `select` against `select_exhaustive` on random geometric graphs; the raw material is
//! shared with [`super::certified`].

use proptest::prelude::*;

use super::quality::JBound;
use super::*;

/// Random-ish raw material for one [`Problem`] of `n` DERs.
#[derive(Clone, Debug)]
pub(super) struct Raw {
    /// Positions in a 1 km square [m].
    pub(super) pos: Vec<(f64, f64)>,
    /// `rho`, wireless range [m].
    rho: f64,
    /// Capacity source per DER: 0 => zero, 1..=6 => from `pool` (ties), else `free`.
    pick: Vec<u8>,
    /// A few round capacities [W], shared to make ties.
    pool: [f64; 3],
    /// Arbitrary capacities [W], to exercise rounding in the sums.
    free: Vec<f64>,
    fixed: Vec<Fixed>,
    /// Id gaps.
    gap: Vec<u32>,
    /// `mu` as a fraction of the total capacity.
    mean_frac: f64,
    /// `log10(sigma / total capacity)`.
    log_std: f64,
    /// `-log10(p_abs)`.
    neg_log_p: f64,
    /// Whether to list links reversed and twice.
    messy_links: bool,
    /// Whether to round `free` to whole watts, so that all sums are exact (the search
    /// proves ties then) rather than rounded.
    integral: bool,
}

pub(super) fn raw() -> impl Strategy<Value = Raw> {
    // Mostly larger problems, where the searches have room to differ.
    let n = prop_oneof![1 => 1usize..=7, 3 => 8usize..=14];
    n.prop_flat_map(|n| {
        let fixed = prop_oneof![
            16 => Just(Fixed::Auto),
            1 => Just(Fixed::Vsc),
            2 => Just(Fixed::Csc),
        ];
        // Mostly moderate demands, where the answer has several DERs; sometimes extreme
        // ones, where Phi saturates at 0 or 1 and everything ties.
        let mean_frac = prop_oneof![9 => 0.2..1.0, 1 => -0.2..1.3];
        let log_std = prop_oneof![9 => -2.0..-0.5, 1 => -6.0..0.3];
        let neg_log_p = prop_oneof![3 => 1.0..4.0, 1 => 0.05..13.0];
        // Mostly well-meshed graphs; sometimes sparse or complete ones.
        let rho = prop_oneof![3 => 200.0..500.0, 1 => 0.0..1500.0];
        (
            (
                prop::collection::vec((0.0..1000.0, 0.0..1000.0), n),
                rho,
                prop::collection::vec(0u8..10, n),
                [1u32..40, 1u32..40, 1u32..40],
                prop::collection::vec(0.0..4000.0, n),
            ),
            (
                prop::collection::vec(fixed, n),
                prop::collection::vec(1u32..4, n),
                mean_frac,
                log_std,
                neg_log_p,
                any::<bool>(),
                any::<bool>(),
            ),
        )
            .prop_map(
                |(
                    (pos, rho, pick, pool, free),
                    (fixed, gap, mean_frac, log_std, neg_log_p, messy_links, integral),
                )| Raw {
                    pos,
                    rho,
                    pick,
                    pool: pool.map(|p| f64::from(p) * 100.0),
                    free,
                    fixed,
                    gap,
                    mean_frac,
                    log_std,
                    neg_log_p,
                    messy_links,
                    integral,
                },
            )
    })
}

pub(super) fn build(r: &Raw) -> Problem {
    let n = r.pos.len();
    let ids = r
        .gap
        .iter()
        .scan(0, |id, &g| {
            *id += g;
            Some(*id)
        })
        .collect();
    let capacity: Vec<f64> = (0..n)
        .map(|i| match r.pick[i] {
            0 => 0.0,
            p @ 1..=6 => r.pool[usize::from(p) % 3],
            _ if r.integral => r.free[i].round(),
            _ => r.free[i],
        })
        .collect();
    let mut links = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let (xa, ya) = r.pos[a];
            let (xb, yb) = r.pos[b];
            if (xa - xb).hypot(ya - yb) <= r.rho {
                links.push((a, b));
                if r.messy_links {
                    links.push((b, a));
                }
            }
        }
    }
    if r.messy_links {
        links.reverse();
    }
    let scale = capacity.iter().sum::<f64>().max(100.0);
    Problem {
        ids,
        capacity,
        fixed: r.fixed.clone(),
        links,
        demand: Demand {
            mean: r.mean_frac * scale,
            std: scale * 10f64.powf(r.log_std),
        },
        p_abs: 10f64.powf(-r.neg_log_p),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2048))]

    #[test]
    fn select_equals_exhaustive(r in raw()) {
        let p = build(&r);
        let fast = select(&p);
        let slow = select_exhaustive(&p);
        prop_assert_eq!(&fast, &slow);
        if let (Ok(f), Ok(s)) = (&fast, &slow) {
            prop_assert_eq!(f.j_cq.to_bits(), s.j_cq.to_bits());
            prop_assert!(!f.vsc.is_empty());
            prop_assert_eq!(f.feasible, f.j_cq < p.p_abs);
            let j = j_cq(&p, |i| f.vsc.contains(&p.ids[i]));
            prop_assert_eq!(f.j_cq.to_bits(), j.to_bits());
        }
    }

    /// The pruning bound never exceeds the canonical `J^cq` of a set it covers.
    #[test]
    fn j_bound_is_a_lower_bound(r in raw(), members in any::<u16>()) {
        let p = build(&r);
        let in_v = |i: usize| members >> i & 1 == 1;
        let cap: f64 = (0..p.ids.len()).filter(|&i| in_v(i)).map(|i| p.capacity[i]).sum();
        let bound = JBound::new(&p.capacity, p.demand);
        let j = j_cq(&p, in_v);
        prop_assert!(bound.lower(cap) <= j, "{} > {}", bound.lower(cap), j);
    }
}

/// Whether the DER indices `set` (non-empty) induce a connected subgraph of `p`'s links,
/// by a plain search over the link list.
pub(super) fn connected(p: &Problem, set: &[usize]) -> bool {
    let n = p.ids.len();
    let mut adjacent = vec![false; n * n];
    for &(a, b) in &p.links {
        adjacent[a * n + b] = true;
        adjacent[b * n + a] = true;
    }
    let Some(&first) = set.first() else {
        return false;
    };
    let mut seen = vec![first];
    let mut i = 0;
    while i < seen.len() {
        let u = seen[i];
        for &v in set {
            if !seen.contains(&v) && adjacent[u * n + v] {
                seen.push(v);
            }
        }
        i += 1;
    }
    seen.len() == set.len()
}

/// The robust rule by brute force over every subset: the plain selection if it is
/// infeasible or survives the loss of any member; else, of the connected feasible
/// surviving sets containing the forced DERs and at least as large, the smallest, then the
/// lowest `J^cq`, then the smallest id list; else the plain selection.
fn robust_by_brute_force(p: &Problem) -> Result<Selection, SelectionError> {
    let plain = select_exhaustive(p)?;
    let n = p.ids.len();
    let index = |id: u32| p.ids.iter().position(|&x| x == id).unwrap();
    let connected = |set: &[usize]| connected(p, set);
    let survives = |set: &[usize]| {
        set.len() < 3
            || (0..set.len()).all(|k| {
                let rest: Vec<usize> = set.iter().copied().filter(|&x| x != set[k]).collect();
                connected(&rest)
            })
    };
    let plain_set: Vec<usize> = plain.vsc.iter().map(|&id| index(id)).collect();
    if !plain.feasible || survives(&plain_set) {
        return Ok(plain);
    }
    let mut best: Option<(usize, f64, Vec<usize>)> = None;
    for mask in 1u32..1 << n {
        let set: Vec<usize> = (0..n).filter(|&i| mask >> i & 1 == 1).collect();
        let allowed = set.iter().all(|&i| p.fixed[i] != Fixed::Csc)
            && (0..n).all(|i| p.fixed[i] != Fixed::Vsc || set.contains(&i));
        if !allowed || set.len() < plain_set.len() || !connected(&set) || !survives(&set) {
            continue;
        }
        let j = j_cq(p, |i| set.contains(&i));
        if j >= p.p_abs {
            continue;
        }
        let better = best.as_ref().is_none_or(|(k, bj, bs)| {
            (set.len(), j, &set)
                .partial_cmp(&(*k, *bj, bs))
                .is_some_and(|o| o.is_lt())
        });
        if better {
            best = Some((set.len(), j, set));
        }
    }
    Ok(match best {
        Some((_, j, set)) => Selection {
            vsc: set.iter().map(|&i| p.ids[i]).collect(),
            j_cq: j,
            feasible: true,
            optimal: true,
            // No feasible set is smaller than the plain one.
            size_bound: plain.vsc.len(),
            j_cq_bound: j,
        },
        None => plain,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    /// `select_robust` is the robust rule as stated, and what it returns survives the loss
    /// of any member whenever it differs from the plain selection.
    #[test]
    fn select_robust_equals_brute_force(r in raw()) {
        let p = build(&r);
        let robust = select_robust(&p);
        prop_assert_eq!(&robust, &robust_by_brute_force(&p));
        if let (Ok(a), Ok(plain)) = (&robust, select(&p)) {
            prop_assert!(a.vsc.len() >= plain.vsc.len());
            prop_assert_eq!(a.feasible, a.j_cq < p.p_abs);
            if a != &plain {
                prop_assert!(a.feasible && plain.feasible);
            }
        }
    }
}
