//! The wireless network graph `G` of the DERs: a unit-disk graph with communication range `ρ`.
//!
//! Two DERs are neighbours (`N_u` in the paper) when their distance is at most `ρ`; links are
//! bidirectional, so the graph is undirected. Depending on the positions the graph splits into
//! `ω >= 1` connected subgraphs `G_j` whose DER sets `U_j` partition `U` ([`components`]).
//!
//! Distances are compared squared (`dx² + dy² <= ρ²`), which is exact IEEE arithmetic and so gives
//! the same graph on every platform (no `hypot`/`sqrt` from the system maths library).

// Units are written `[s]`, `[V]`, … in doc comments, which rustdoc would take for links.
#![allow(rustdoc::broken_intra_doc_links)]

/// Whether `point` lies in the closed disk of `radius` [m] around `center` [m].
///
/// Used for the range test of two DERs and for the area a jammer covers.
pub fn in_disk(center: [f64; 2], radius: f64, point: [f64; 2]) -> bool {
    let dx = point[0] - center[0];
    let dy = point[1] - center[1];
    dx * dx + dy * dy <= radius * radius
}

/// The links of the unit-disk graph: every pair `(i, j)` with `i < j` whose positions [m] are at
/// most `range` (`ρ`, [m]) apart, in lexicographic order.
///
/// A negative or NaN `range` gives no links. The cost is `O(n²)`, fine for the tens to hundreds
/// of DERs of a microgrid.
pub fn unit_disk_links(positions: &[[f64; 2]], range: f64) -> Vec<(usize, usize)> {
    let mut links = Vec::new();
    if range.is_nan() || range < 0.0 {
        return links;
    }
    for (i, &a) in positions.iter().enumerate() {
        for (j, &b) in positions.iter().enumerate().skip(i + 1) {
            if in_disk(a, range, b) {
                links.push((i, j));
            }
        }
    }
    links
}

/// The connected components of the undirected graph on the nodes `0..n` with the given `links`.
///
/// Each component is sorted ascending and the components are ordered by their smallest member,
/// so an isolated node is a component of its own. Links that name a node `>= n` are ignored.
pub fn components(n: usize, links: &[(usize, usize)]) -> Vec<Vec<usize>> {
    // Union-find with path halving; the root of a set is always its smallest member, which makes
    // the output order fall out of a single scan.
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for &(a, b) in links {
        if a >= n || b >= n {
            continue;
        }
        let ra = find(&mut parent, a);
        let rb = find(&mut parent, b);
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            parent[hi] = lo;
        }
    }
    let mut slot_of_root = vec![usize::MAX; n];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for x in 0..n {
        let r = find(&mut parent, x);
        if slot_of_root[r] == usize::MAX {
            slot_of_root[r] = out.len();
            out.push(Vec::new());
        }
        out[slot_of_root[r]].push(x);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_are_pairs_within_range_in_lexicographic_order() {
        let p = [[0.0, 0.0], [3.0, 4.0], [10.0, 0.0], [0.0, 1.0]];
        assert_eq!(unit_disk_links(&p, 5.0), vec![(0, 1), (0, 3), (1, 3)]);
        // exactly at the range counts as a link
        assert_eq!(unit_disk_links(&p[..2], 5.0), vec![(0, 1)]);
        assert_eq!(unit_disk_links(&p[..2], 4.999), vec![]);
    }

    #[test]
    fn degenerate_inputs() {
        assert!(unit_disk_links(&[], 10.0).is_empty());
        assert!(unit_disk_links(&[[0.0, 0.0]], 10.0).is_empty());
        assert!(unit_disk_links(&[[0.0, 0.0], [0.0, 0.0]], -1.0).is_empty());
        assert!(unit_disk_links(&[[0.0, 0.0], [0.0, 0.0]], f64::NAN).is_empty());
        // coincident nodes are linked even with range 0
        assert_eq!(
            unit_disk_links(&[[1.0, 1.0], [1.0, 1.0]], 0.0),
            vec![(0, 1)]
        );
        assert!(components(0, &[]).is_empty());
        assert_eq!(components(3, &[(0, 7)]), vec![vec![0], vec![1], vec![2]]);
    }

    #[test]
    fn components_sorted_and_ordered_by_smallest_member() {
        let links = [(3, 5), (1, 4), (0, 5), (2, 6)];
        assert_eq!(
            components(8, &links),
            vec![vec![0, 3, 5], vec![1, 4], vec![2, 6], vec![7]]
        );
        // a chain given in reverse order still ends up as one sorted component
        let chain = [(4, 5), (3, 4), (2, 3), (1, 2), (0, 1)];
        assert_eq!(components(6, &chain), vec![vec![0, 1, 2, 3, 4, 5]]);
    }

    #[test]
    fn paper_case_study_subgraphs() {
        // The case study of the paper, DERs 1..=9 at indices 0..=8, rho = 175 m
        let p = [
            [0.0, 0.0],
            [150.0, 0.0],
            [500.0, 0.0],
            [0.0, 150.0],
            [150.0, 150.0],
            [650.0, 0.0],
            [-150.0, 75.0],
            [575.0, 130.0],
            [300.0, 400.0],
        ];
        let links = unit_disk_links(&p, 175.0);
        assert_eq!(
            components(p.len(), &links),
            vec![vec![0, 1, 3, 4, 6], vec![2, 5, 7], vec![8]]
        );
    }

    #[test]
    fn disk_membership() {
        assert!(in_disk([0.0, 0.0], 5.0, [3.0, 4.0]));
        assert!(!in_disk([0.0, 0.0], 5.0, [3.0, 4.001]));
        assert!(!in_disk([0.0, 0.0], f64::NAN, [0.0, 0.0]));
    }
}
