//! What the searches certify beyond 64 DERs and at a work budget, against independent
//! checks: Alg. 1 ([`select_exhaustive`]) where the candidates are few, the narrow search
//! where the extra DERs cannot matter, and the set's own properties everywhere.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::bits::Wide;
use super::graph::Graph;
use super::proptests::{build, connected, raw};
use super::search::search_within;
use super::*;

/// Checks that hold for any selection of `p`: `V` is connected, holds the DERs fixed to
/// vsc and none fixed to csc, its `J^cq` is the canonical one, and the bounds are
/// consistent with it.
fn assert_valid(p: &Problem, s: &Selection) -> Result<(), TestCaseError> {
    let index: Vec<usize> = s
        .vsc
        .iter()
        .map(|id| p.ids.binary_search(id).expect("V holds ids of the problem"))
        .collect();
    prop_assert!(connected(p, &index), "V = {:?} is not connected", s.vsc);
    for (i, f) in p.fixed.iter().enumerate() {
        match f {
            Fixed::Vsc => prop_assert!(index.contains(&i)),
            Fixed::Csc => prop_assert!(!index.contains(&i)),
            Fixed::Auto => {}
        }
    }
    let j = j_cq(p, |i| index.contains(&i));
    prop_assert_eq!(s.j_cq.to_bits(), j.to_bits());
    prop_assert_eq!(s.feasible, s.j_cq < p.p_abs);
    prop_assert!(s.j_cq_bound <= s.j_cq);
    if s.feasible {
        prop_assert!(s.size_bound <= s.vsc.len());
    }
    if s.optimal {
        prop_assert_eq!(s.j_cq_bound.to_bits(), s.j_cq.to_bits());
    }
    Ok(())
}

/// `p` with `total - n` DERs fixed to csc slotted between its `n`, so that its candidates
/// sit at indices up to `total - 1`; the extra DERs have no capacity (then every `J^cq` is
/// bit for bit `p`'s) or some, and links to anyone. Returns the index of each DER of `p`.
fn embed(p: &Problem, total: usize, seed: u64, zero: bool) -> (Problem, Vec<usize>) {
    let n = p.ids.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut slots: Vec<usize> = (0..total).collect();
    // A uniform n-subset, sorted: the order of p's DERs is kept.
    for i in 0..n {
        let j = rng.random_range(i..total);
        slots.swap(i, j);
    }
    let mut slots = slots[..n].to_vec();
    slots.sort_unstable();
    let mut capacity: Vec<f64> = (0..total)
        .map(|_| {
            if zero {
                0.0
            } else {
                f64::from(rng.random_range(0..400u32)) * 10.0
            }
        })
        .collect();
    let mut fixed = vec![Fixed::Csc; total];
    for (j, &s) in slots.iter().enumerate() {
        capacity[s] = p.capacity[j];
        fixed[s] = p.fixed[j];
    }
    let mut links: Vec<(usize, usize)> =
        p.links.iter().map(|&(a, b)| (slots[a], slots[b])).collect();
    for _ in 0..2 * total {
        let (a, b) = (rng.random_range(0..total), rng.random_range(0..total));
        let extra = |i: usize| fixed[i] == Fixed::Csc && slots.binary_search(&i).is_err();
        if a != b && (extra(a) || extra(b)) {
            links.push((a, b));
        }
    }
    let problem = Problem {
        ids: (1..=total as u32).collect(),
        capacity,
        fixed,
        links,
        demand: p.demand,
        p_abs: p.p_abs,
    };
    (problem, slots)
}

/// A random geometric layout of `u` DERs linked within `range` (a fraction of the side),
/// capacities in [1, 4] kW rounded to 10 W, or not; demand as the benchmark scales it
/// (`mu` 64 % of the mean total capacity, `sigma = 1200 W * sqrt(u / 9)`) times `load`.
fn geometric(u: usize, seed: u64, range: f64, integral: bool, load: f64) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pos: Vec<(f64, f64)> = (0..u).map(|_| (rng.random(), rng.random())).collect();
    let capacity = (0..u)
        .map(|_| {
            let c = rng.random_range(1000.0..4000.0);
            if integral {
                (c / 10.0f64).round() * 10.0
            } else {
                c
            }
        })
        .collect();
    let mut links = Vec::new();
    for a in 0..u {
        for b in a + 1..u {
            if (pos[a].0 - pos[b].0).hypot(pos[a].1 - pos[b].1) <= range {
                links.push((a, b));
            }
        }
    }
    let scale = u as f64 / 9.0;
    Problem {
        ids: (1..=u as u32).collect(),
        capacity,
        fixed: vec![Fixed::Auto; u],
        links,
        demand: Demand {
            mean: 14440.0 * scale * load,
            std: 1200.0 * scale.sqrt(),
        },
        p_abs: 0.01,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    /// However small the budget, the set is valid and the bounds hold for the rule's set
    /// as Alg. 1 finds it; when the search says it is optimal, it is that set.
    #[test]
    fn a_budgeted_search_certifies_what_it_proved(r in raw(), budget in 1u64..400) {
        let p = build(&r);
        let Ok(graph) = Graph::<u64>::new(&p) else {
            return Ok(());
        };
        let s = graph.selection(search_within(&graph, Some(budget)));
        let exact = select_exhaustive(&p).unwrap();
        assert_valid(&p, &s)?;
        if s.optimal {
            prop_assert_eq!(&s, &exact);
        }
        // No feasible set has fewer than size_bound DERs, and J^cq(V*) >= j_cq_bound.
        prop_assert!(!exact.feasible || exact.vsc.len() >= s.size_bound);
        prop_assert!(exact.j_cq >= s.j_cq_bound, "{} < {}", exact.j_cq, s.j_cq_bound);
        prop_assert!(exact.feasible || !s.feasible);
    }

    /// Problems of 65 to 256 DERs whose candidates are few: the wide search is Alg. 1, and
    /// where the extra DERs hold no capacity, it is the narrow search on the candidates.
    /// Few: all their subsets fit in the passes' half of the node budget, so the search ends
    /// whatever the ties (with 14 candidates and every J^cq within a rounding of 1 it does
    /// not, and says so: `optimal` false with a valid bound, as the budgeted search above).
    #[test]
    fn wide_problems_of_few_candidates_are_solved_exactly(
        r in raw().prop_filter("candidates whose subsets fit in half the node budget", |r| {
            (1u64 << r.pos.len()) <= crate::selection::NODE_BUDGET / 2
        }),
        total in 65usize..=MAX_DERS,
        seed in any::<u64>(),
        zero in any::<bool>(),
    ) {
        let compact = build(&r);
        let (p, slots) = embed(&compact, total, seed, zero);
        let wide = select(&p);
        prop_assert_eq!(&wide, &select_exhaustive(&p));
        if let Ok(s) = &wide {
            assert_valid(&p, s)?;
            prop_assert!(s.optimal);
        }
        if zero {
            // Errors name the ids, which differ: only their kind must agree.
            let narrow = select(&compact).map(|s| Selection {
                vsc: s.vsc.iter().map(|id| {
                    let j = compact.ids.binary_search(id).unwrap();
                    p.ids[slots[j]]
                }).collect(),
                ..s
            });
            match (&wide, &narrow) {
                (Ok(_), Ok(_)) => prop_assert_eq!(&wide, &narrow),
                (Err(a), Err(b)) => {
                    prop_assert_eq!(core::mem::discriminant(a), core::mem::discriminant(b));
                }
                _ => prop_assert!(false, "{:?} against {:?}", wide, narrow),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Campaign-sized random layouts: the set is valid, the same whatever the order of the
    /// links, within the node budget's bounds; the robust rule's set is valid too and,
    /// where it differs, feasible and no smaller.
    #[test]
    fn wide_selections_are_valid_and_certified(
        u in 65usize..=255,
        seed in any::<u64>(),
        range in prop_oneof![0.08..0.2, 0.3..1.0],
        integral in any::<bool>(),
        load in 0.8..1.1,
    ) {
        let p = geometric(u, seed, range, integral, load);
        let s = select(&p).unwrap();
        assert_valid(&p, &s)?;
        let mut shuffled = p.clone();
        shuffled.links = p.links.iter().rev().flat_map(|&(a, b)| [(b, a), (a, b)]).collect();
        prop_assert_eq!(&select(&shuffled).unwrap(), &s);
        let robust = select_robust(&p).unwrap();
        assert_valid(&p, &robust)?;
        if robust != s {
            prop_assert!(robust.feasible && s.feasible && s.optimal);
            prop_assert!(robust.vsc.len() >= s.vsc.len());
        }
    }
}

/// The narrow and the wide sets give the same search on a problem that fits in one word.
#[test]
fn both_widths_search_alike() {
    let p = geometric(60, 7, 0.25, true, 1.0);
    let narrow = Graph::<u64>::new(&p).unwrap();
    let wide = Graph::<Wide>::new(&p).unwrap();
    for budget in [Some(50), Some(2000), None] {
        assert_eq!(
            narrow.selection(search_within(&narrow, budget)),
            wide.selection(search_within(&wide, budget)),
            "budget {budget:?}"
        );
    }
}

#[test]
fn the_limit_is_256_ders() {
    let p = geometric(256, 1, 0.3, true, 1.0);
    assert!(select(&p).is_ok());
    let mut p = p;
    p.ids.push(257);
    p.capacity.push(1000.0);
    p.fixed.push(Fixed::Auto);
    let err = SelectionError::TooManyDers {
        count: 257,
        max: 256,
    };
    assert_eq!(select(&p), Err(err.clone()));
    assert_eq!(select_robust(&p), Err(err));
}
