//! Oracle cases with hand-computed answers; every case runs both searches.

mod common;
use common::{CASE_CAPACITIES, CASE_POSITIONS};
use sdmg_agent::selection::{
    Demand, Fixed, Problem, Selection, SelectionError, j_cq, phi, select, select_exhaustive,
};

/// Runs both searches, checks they agree bit for bit and that the reported `J^cq` is the
/// canonical one of the reported set.
fn both(p: &Problem) -> Result<Selection, SelectionError> {
    let fast = select(p);
    let slow = select_exhaustive(p);
    assert_eq!(fast, slow, "select and select_exhaustive disagree on {p:?}");
    if let Ok(s) = &fast {
        assert_eq!(s.j_cq.to_bits(), slow.as_ref().unwrap().j_cq.to_bits());
        let j = j_cq(p, |i| s.vsc.contains(&p.ids[i]));
        assert_eq!(s.j_cq.to_bits(), j.to_bits());
        assert_eq!(s.feasible, s.j_cq < p.p_abs);
    }
    fast
}

fn ok(p: &Problem) -> Selection {
    both(p).unwrap_or_else(|e| panic!("no selection for {p:?}: {e}"))
}

fn assert_rel(actual: f64, expected: f64, tol: f64) {
    let rel = ((actual - expected) / expected).abs();
    assert!(
        rel <= tol,
        "{actual:e} vs {expected:e}: relative error {rel:e}"
    );
}

/// A problem with links given by DER id pairs.
fn problem(ids: &[u32], capacity: &[f64], links: &[(u32, u32)], mean: f64, std: f64) -> Problem {
    let index = |id: u32| ids.iter().position(|&i| i == id).unwrap();
    Problem {
        ids: ids.to_vec(),
        capacity: capacity.to_vec(),
        fixed: vec![Fixed::Auto; ids.len()],
        links: links.iter().map(|&(a, b)| (index(a), index(b))).collect(),
        demand: Demand { mean, std },
        p_abs: 0.01,
    }
}

/// DERs 1, 2 and 3 of `capacity` [W] on the wireless path 1-2-3.
fn path(capacity: [f64; 3], mean: f64, std: f64) -> Problem {
    problem(&[1, 2, 3], &capacity, &[(1, 2), (2, 3)], mean, std)
}

/// `rho`, the wireless range of the case study [m].
const RHO: f64 = 175.0;

const CASE_LINKS: [(u32, u32); 9] = [
    (1, 2),
    (1, 4),
    (1, 7),
    (2, 5),
    (4, 5),
    (4, 7),
    (3, 6),
    (3, 8),
    (6, 8),
];

/// The case study: `P_{u,M}` [W] of DERs 1..=9, `mu` = 14.44 kW, `sigma` = 1.2 kW,
/// `p_abs` = 0.01.
fn case_study() -> Problem {
    problem(
        &[1, 2, 3, 4, 5, 6, 7, 8, 9],
        &CASE_CAPACITIES,
        &CASE_LINKS,
        14440.0,
        1200.0,
    )
}

fn with_fixed(mut p: Problem, id: u32, f: Fixed) -> Problem {
    let i = p.ids.iter().position(|&x| x == id).unwrap();
    p.fixed[i] = f;
    p
}

#[test]
fn phi_matches_reference_values() {
    // 40-digit values of the standard normal CDF (mpmath.ncdf), rounded to f64.
    let table = [
        (-3.0, 1.3498980316300946e-3),
        (-7.0, 1.279812543885835e-12),
        (-3.7, 1.0779973347738834e-4),
        (-1.0, 0.15865525393145705),
        (0.0, 0.5),
        (0.5, 0.6914624612740131),
        (2.625, 0.9956675516369874),
        (-10.0, 7.619853024160525e-24),
    ];
    for (x, expected) in table {
        assert_rel(phi(x), expected, 1e-14);
    }
    // Far out, Phi's condition number (about x^2) turns the rounding of x / sqrt(2) alone
    // into a few 1e-14.
    assert_rel(phi(-20.0), 2.7536241186062337e-89, 1e-13);
}

#[test]
fn j_cq_sums_the_csc_capacities() {
    let p = case_study();
    // V = {1, 2, 4, 5}: the CSCs 3, 6, 7, 8, 9 give 2000 + 2200 + 1500 + 1800 + 2500 W.
    let j = j_cq(&p, |i| [0, 1, 3, 4].contains(&i));
    assert_eq!(j, phi((10000.0 - 14440.0) / 1200.0));
    // V = U: no CSC capacity, x = -mu / sigma.
    assert_eq!(j_cq(&p, |_| true), phi(-14440.0 / 1200.0));
}

#[test]
fn case_study_links_follow_from_the_positions() {
    let mut links = Vec::new();
    for (a, &(xa, ya)) in (1..).zip(&CASE_POSITIONS) {
        for (b, &(xb, yb)) in (1..).zip(&CASE_POSITIONS).skip(a as usize) {
            if (xa - xb).hypot(ya - yb) <= RHO {
                links.push((a, b));
            }
        }
    }
    let mut expected = CASE_LINKS;
    expected.sort();
    assert_eq!(links, expected);
}

#[test]
fn case_study_selects_1_2_4_5() {
    let s = ok(&case_study());
    assert_eq!(s.vsc, [1, 2, 4, 5]);
    assert!(s.feasible);
    // Phi(-3.7) by mpmath, independent of libm.
    assert_rel(s.j_cq, 1.0779973347738834e-4, 1e-14);
}

#[test]
fn case_study_with_der_7_fixed_vsc() {
    // Triples reach at most 9.3 kW, so 4 DERs; among the connected sets with 7 the best
    // is {1, 2, 5, 7} (10.8 kW, x = (11400 - 14440) / 1200).
    let s = ok(&with_fixed(case_study(), 7, Fixed::Vsc));
    assert_eq!(s.vsc, [1, 2, 5, 7]);
    assert!(s.feasible);
    assert_rel(s.j_cq, 5.64917275556064e-3, 1e-14);
}

#[test]
fn case_study_with_der_5_fixed_csc() {
    // Without 5, the component {1, 2, 4, 7} (10.6 kW) is the only 4-set left.
    let p = with_fixed(case_study(), 5, Fixed::Csc);
    let s = ok(&p);
    assert_eq!(s.vsc, [1, 2, 4, 7]);
    assert!(s.feasible);
    assert_eq!(s.j_cq, phi((11600.0 - 14440.0) / 1200.0));
}

#[test]
fn case_study_with_der_3_fixed_vsc_falls_back_to_its_component() {
    // {3, 6, 8} holds only 6 kW: x = (16200 - 14440) / 1200.
    let s = ok(&with_fixed(case_study(), 3, Fixed::Vsc));
    assert_eq!(s.vsc, [3, 6, 8]);
    assert!(!s.feasible);
    assert_rel(s.j_cq, 0.9287666225860138, 1e-14);
}

#[test]
fn case_study_infeasible_takes_the_largest_component() {
    let mut p = case_study();
    p.demand.mean = 5000.0;
    // {1, 2, 4, 5, 7} holds 13.7 kW: x = (8500 - 5000) / 1200.
    let s = ok(&p);
    assert_eq!(s.vsc, [1, 2, 4, 5, 7]);
    assert!(!s.feasible);
    assert_rel(s.j_cq, 0.9982310317608889, 1e-14);
}

#[test]
fn fallback_leaves_out_zero_capacity_ders_unless_they_relay() {
    // J^cq >= Phi(0) = 0.5 for every set: infeasible; a zero-capacity leaf changes
    // nothing in J^cq, so the smaller set wins.
    let p = path([1000.0, 1000.0, 0.0], 0.0, 1000.0);
    let s = ok(&p);
    assert_eq!(
        (s.vsc.as_slice(), s.j_cq, s.feasible),
        (&[1, 2][..], 0.5, false)
    );
    // A zero-capacity DER in the middle is the only wireless path.
    let p = path([1000.0, 0.0, 1000.0], 0.0, 1000.0);
    let s = ok(&p);
    assert_eq!(
        (s.vsc.as_slice(), s.j_cq, s.feasible),
        (&[1, 2, 3][..], 0.5, false)
    );
}

#[test]
fn zero_capacity_ders_are_valid_vscs() {
    // All capacities zero: J^cq = Phi(-mu / sigma) = Phi(-3) for every set.
    let p = problem(&[4, 8], &[0.0, 0.0], &[(4, 8)], 3000.0, 1000.0);
    let s = ok(&p);
    assert_eq!(s.vsc, [4]);
    assert!(s.feasible);
    assert_rel(s.j_cq, 1.3498980316300946e-3, 1e-14);
}

#[test]
fn ties_are_broken_by_the_id_list() {
    // Ring 10-20-30-40-10, equal capacities: one VSC gives x = 0, two give x = -4.
    let ring = [(10, 20), (20, 30), (30, 40), (40, 10)];
    let p = problem(&[10, 20, 30, 40], &[2000.0; 4], &ring, 6000.0, 500.0);
    let s = ok(&p);
    assert_eq!(s.vsc, [10, 20]);
    assert_eq!(s.j_cq, phi(-4.0));
    // Without 10, {20, 30} and {30, 40} are left; 20-40 is no link.
    let s = ok(&with_fixed(p, 10, Fixed::Csc));
    assert_eq!(s.vsc, [20, 30]);

    // Star around 4, three VSCs needed: the tie is decided past the first id.
    let star = [(1, 4), (2, 4), (3, 4)];
    let p = problem(&[1, 2, 3, 4], &[1000.0; 4], &star, 2000.0, 100.0);
    assert_eq!(ok(&p).vsc, [1, 2, 4]);
}

#[test]
fn lower_j_cq_beats_the_id_list() {
    // Path 1-2-3: no single DER suffices (best {3}: x = -1.6); {1, 2} gives x = -2.6,
    // {2, 3} x = -6.6.
    let p = path([1000.0, 2500.0, 3000.0], 4300.0, 500.0);
    let s = ok(&p);
    assert_eq!(s.vsc, [2, 3]);
    assert_eq!(s.j_cq, phi((1000.0 - 4300.0) / 500.0));
}

#[test]
fn connectivity_is_that_of_the_induced_subgraph() {
    // 1 and 3 hold enough together but only 2, fixed to csc, links them.
    let mut p = path([3000.0, 100.0, 3000.0], 3000.0, 100.0);
    p.fixed[1] = Fixed::Csc;
    let s = ok(&p);
    assert_eq!(s.vsc, [1]);
    assert!(!s.feasible);
}

#[test]
fn every_der_fixed_vsc() {
    let mut p = case_study();
    p.ids.truncate(2);
    p.capacity.truncate(2);
    p.fixed = vec![Fixed::Vsc; 2];
    p.links = vec![(1, 0), (0, 1)];
    let s = ok(&p);
    assert_eq!(s.vsc, [1, 2]);
    assert_eq!(s.j_cq, phi(-14440.0 / 1200.0));
}

#[test]
fn single_der() {
    let mut p = problem(&[7], &[1000.0], &[], 2000.0, 500.0);
    let s = ok(&p);
    assert_eq!(s.vsc, [7]);
    assert!(s.feasible);
    assert_eq!(s.j_cq, phi(-4.0));
    p.demand.mean = 0.0;
    let s = ok(&p);
    assert_eq!(
        (s.vsc.as_slice(), s.j_cq, s.feasible),
        (&[7][..], 0.5, false)
    );
}

#[test]
fn saturated_j_cq_picks_the_smallest_then_first_set() {
    // J^cq = 0 for every set (x < -38): one VSC, the lowest id.
    let mut p = case_study();
    p.demand = Demand {
        mean: 1e9,
        std: 1.0,
    };
    let s = ok(&p);
    assert_eq!(
        (s.vsc.as_slice(), s.j_cq, s.feasible),
        (&[1][..], 0.0, true)
    );
    // J^cq = 1 for every set: no set is feasible and all tie.
    p.demand.mean = -1e9;
    let s = ok(&p);
    assert_eq!(
        (s.vsc.as_slice(), s.j_cq, s.feasible),
        (&[1][..], 1.0, false)
    );
    // With 5 and 7 fixed to vsc, the shortest link between them is 4.
    let s = ok(&with_fixed(with_fixed(p, 5, Fixed::Vsc), 7, Fixed::Vsc));
    assert_eq!(s.vsc, [4, 5, 7]);
}

#[test]
fn select_handles_more_ders_than_the_exhaustive_search() {
    // A path of 64 DERs, 1 kW each: k VSCs give x = (64 - k - 56) kW / 1 kW, so 11 are
    // needed (x = -3), and all 11-DER stretches tie.
    let ids: Vec<u32> = (0..64).collect();
    let links: Vec<(u32, u32)> = (1..64).map(|i| (i - 1, i)).collect();
    let p = problem(&ids, &[1000.0; 64], &links, 56000.0, 1000.0);
    assert_eq!(
        select_exhaustive(&p),
        Err(SelectionError::TooManyForExhaustive { count: 64, max: 24 })
    );
    let s = select(&p).unwrap();
    assert_eq!(s.vsc, (0..11).collect::<Vec<_>>());
    assert_eq!(s.j_cq, phi(-3.0));

    // A 65th DER (1 W, unlinked) needs sets wider than a word; the answer stays.
    let mut p = p;
    p.ids.push(64);
    p.capacity.push(1.0);
    p.fixed.push(Fixed::Auto);
    let wide = select(&p).unwrap();
    assert_eq!((&wide.vsc, wide.optimal), (&s.vsc, true));
    assert_eq!(
        select_exhaustive(&p),
        Err(SelectionError::TooManyForExhaustive { count: 65, max: 24 })
    );
}

#[test]
fn many_exact_ties_are_proven_not_enumerated() {
    // 40 DERs of 1 kW, all linked: k VSCs give x = (40 - k - 20) kW / 1 kW, so 23 are
    // needed, and all C(40, 23) ~ 9e10 sets of 23 tie. Whole watts sum exactly, which
    // lets the search prove the ties instead of visiting them.
    let ids: Vec<u32> = (1..=40).collect();
    let mut links = Vec::new();
    for a in 1..=40 {
        for b in a + 1..=40 {
            links.push((a, b));
        }
    }
    let p = problem(&ids, &[1000.0; 40], &links, 20000.0, 1000.0);
    let s = select(&p).unwrap();
    assert_eq!(s.vsc, (1..=23).collect::<Vec<_>>());
    assert_eq!((s.j_cq, s.feasible), (phi(-3.0), true));
}

#[test]
fn invalid_problems_are_errors() {
    use SelectionError as E;
    let base = case_study;
    let cases: Vec<(Problem, SelectionError)> = vec![
        (
            Problem {
                ids: vec![],
                capacity: vec![],
                fixed: vec![],
                links: vec![],
                ..base()
            },
            E::Empty,
        ),
        (
            Problem {
                capacity: vec![1.0; 8],
                ..base()
            },
            E::LengthMismatch {
                field: "capacity",
                expected: 9,
                found: 8,
            },
        ),
        (
            Problem {
                fixed: vec![Fixed::Auto; 10],
                ..base()
            },
            E::LengthMismatch {
                field: "fixed",
                expected: 9,
                found: 10,
            },
        ),
        (
            Problem {
                ids: vec![1, 2, 3, 4, 4, 6, 7, 8, 9],
                ..base()
            },
            E::IdsNotAscending { prev: 4, next: 4 },
        ),
        (
            {
                let mut p = base();
                p.capacity[2] = -1.0;
                p
            },
            E::BadCapacity { id: 3, value: -1.0 },
        ),
        (
            {
                let mut p = base();
                p.capacity[8] = f64::INFINITY;
                p
            },
            E::BadCapacity {
                id: 9,
                value: f64::INFINITY,
            },
        ),
        (
            Problem {
                demand: Demand {
                    mean: 1.0,
                    std: 0.0,
                },
                ..base()
            },
            E::BadDemand {
                mean: 1.0,
                std: 0.0,
            },
        ),
        (
            Problem {
                demand: Demand {
                    mean: f64::INFINITY,
                    std: 1.0,
                },
                ..base()
            },
            E::BadDemand {
                mean: f64::INFINITY,
                std: 1.0,
            },
        ),
        (
            Problem {
                p_abs: 0.0,
                ..base()
            },
            E::BadPAbs(0.0),
        ),
        (
            Problem {
                p_abs: 1.0,
                ..base()
            },
            E::BadPAbs(1.0),
        ),
        (
            Problem {
                links: vec![(0, 1), (3, 9)],
                ..base()
            },
            E::LinkOutOfRange {
                a: 3,
                b: 9,
                index: 9,
                len: 9,
            },
        ),
        (
            Problem {
                links: vec![(0, 1), (4, 4)],
                ..base()
            },
            E::SelfLoop { id: 5 },
        ),
        (
            Problem {
                fixed: vec![Fixed::Csc; 9],
                ..base()
            },
            E::AllCsc,
        ),
        (
            with_fixed(with_fixed(base(), 9, Fixed::Vsc), 2, Fixed::Vsc),
            E::FixedVscDisconnected { first: 2, other: 9 },
        ),
        (
            // 1 and 5 are linked only through 2 and 4, both fixed to csc.
            with_fixed(
                with_fixed(
                    with_fixed(with_fixed(base(), 1, Fixed::Vsc), 5, Fixed::Vsc),
                    2,
                    Fixed::Csc,
                ),
                4,
                Fixed::Csc,
            ),
            E::FixedVscDisconnected { first: 1, other: 5 },
        ),
    ];
    for (p, err) in cases {
        assert_eq!(both(&p), Err(err), "{p:?}");
    }
}

#[test]
fn error_messages_name_the_ders() {
    let p = with_fixed(with_fixed(case_study(), 9, Fixed::Vsc), 2, Fixed::Vsc);
    assert_eq!(
        select(&p).unwrap_err().to_string(),
        "DERs 2 and 9 are fixed to vsc, but no wireless path through DERs not fixed to csc joins them"
    );
    let mut p = case_study();
    p.capacity[6] = f64::NAN;
    assert_eq!(
        select(&p).unwrap_err().to_string(),
        "DER 7 has capacity P_M = NaN W; it must be finite and >= 0"
    );
}
