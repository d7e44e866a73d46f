//! Droop control alone on a meshed multi-bus grid settles at the DC nodal solution: VSCs as
//! v_ref behind their droop resistance, CSCs as current sources, loads as resistances.
//! The reference is solved here, independently of `sdmg-grid`, by Gaussian elimination.

use sdmg_sim::scenario::Scenario;
use sdmg_sim::{Options, run};

mod common;
use common::MESHED;

/// Solves `a·x = b` by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, pivot);
        b.swap(col, pivot);
        let pivot_row = a[col].clone();
        for row in col + 1..n {
            let f = a[row][col] / pivot_row[col];
            for (x, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x
}

#[test]
fn droop_only_settles_at_the_dc_nodal_solution() {
    let s = Scenario::from_toml_str(MESHED, "meshed.toml").unwrap();
    let mut csv = Vec::new();
    let summary = run(&s, &Options::default(), &mut csv, &mut |_, _| {}).unwrap();

    // Nodal equations G·v = I at the final loads (ld stepped to 9 kW).
    let v_ref = 380.0;
    let n = 4;
    let mut g = vec![vec![0.0; n]; n];
    let mut inj = vec![0.0; n];
    let lines = [
        (0, 1, 0.08),
        (1, 2, 0.12),
        (2, 3, 0.05),
        (3, 0, 0.1),
        (0, 2, 0.2),
    ];
    for (f, t, r) in lines {
        g[f][f] += 1.0 / r;
        g[t][t] += 1.0 / r;
        g[f][t] -= 1.0 / r;
        g[t][f] -= 1.0 / r;
    }
    for (bus, power) in [(1, 6000.0), (3, 9000.0)] {
        g[bus][bus] += power / (v_ref * v_ref);
    }
    // VSCs 1 (bus a, 0.4 Ω) and 2 (bus c, 0.3 Ω): Norton v_ref/r in parallel with 1/r.
    for (bus, r) in [(0, 0.4), (2, 0.3)] {
        g[bus][bus] += 1.0 / r;
        inj[bus] += v_ref / r;
    }
    // CSCs 3 (bus b) and 4 (bus d) inject P_M / v_ref.
    for (bus, p) in [(1, 2500.0), (3, 1800.0)] {
        inj[bus] += p / v_ref;
    }
    let v = solve(g, inj);
    let i_vsc = [(v_ref - v[0]) / 0.4, (v_ref - v[2]) / 0.3];

    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() <= 1e-4 * want.abs(),
            "{what}: simulated {got}, nodal solution {want}"
        );
    };
    let fin = &summary.final_state;
    for (id, want) in ["a", "b", "c", "d"].iter().zip(&v) {
        close(
            *fin.bus_voltage.get(id).unwrap(),
            *want,
            &format!("bus {id}"),
        );
    }
    close(*fin.der_current.get("1").unwrap(), i_vsc[0], "DER 1");
    close(*fin.der_current.get("2").unwrap(), i_vsc[1], "DER 2");
    close(*fin.der_current.get("3").unwrap(), 2500.0 / v_ref, "DER 3");
    close(*fin.der_current.get("4").unwrap(), 1800.0 / v_ref, "DER 4");
    assert_eq!(fin.der_mode.get("1").map(String::as_str), Some("vsc"));
    assert_eq!(fin.der_mode.get("3").map(String::as_str), Some("csc"));

    // The load step really moved the operating point: the first row differs.
    let text = String::from_utf8(csv).unwrap();
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .take(5)
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(
        (first[4] - v[3]).abs() > 0.5,
        "bus d moved by the step: {} vs {}",
        first[4],
        v[3]
    );
}
