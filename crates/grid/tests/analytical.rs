//! The transient solver against closed-form solutions, with error bounds derived from the
//! trapezoidal rule's local error and the observed order of convergence.

mod common;

use common::assert_halving_divides;
use sdmg_grid::{NetworkBuilder, Transient};

/// RC discharge error at time `t` for step `h`: |v_num − v_exact|.
fn rc_discharge_error(h: f64, t_end: f64) -> (f64, f64) {
    let (c, r, v0) = (2.2e-3, 10.0, 380.0);
    let tau = r * c;
    let mut nb = NetworkBuilder::new();
    let b = nb.add_bus(c);
    nb.add_load(b, r);
    let net = nb.build().unwrap();
    let mut sim = Transient::new(&net, h).unwrap();
    sim.set_uniform_voltage(v0).unwrap();
    let steps = (t_end / h).round() as u64;
    for _ in 0..steps {
        sim.step(&[]).unwrap();
    }
    let t = sim.time();
    assert!((t - t_end).abs() < 1e-12);
    let exact = v0 * (-t / tau).exp();
    let err = (sim.bus_voltages()[b] - exact).abs();
    // The trapezoidal amplification factor (1 − a)/(1 + a), a = h/(2τ), has
    // ln = −h/τ − h³/(12τ³) + O(h⁵): after t/h steps the relative error is
    // (t/τ) h²/(12 τ²) to leading order.
    let bound = v0 * (-t / tau).exp() * (t / tau) * h * h / (12.0 * tau * tau);
    (err, bound)
}

#[test]
fn rc_discharge_matches_exponential_with_second_order_error() {
    let t_end = 0.05; // ≈ 2.3 τ
    let mut errors = Vec::new();
    for h in [1e-3, 5e-4, 2.5e-4, 1.25e-4] {
        let (err, bound) = rc_discharge_error(h, t_end);
        eprintln!("RC discharge h = {h:e}: error {err:.3e} V, bound {bound:.3e} V");
        assert!(
            err <= 1.05 * bound + 1e-11,
            "h = {h}: error {err} above the trapezoidal bound {bound}"
        );
        assert!(
            err >= 0.9 * bound,
            "h = {h}: error {err} suspiciously below {bound}"
        );
        errors.push(err);
    }
    assert_halving_divides(&errors, 3.9..4.1);
    // At the paper's T^pc the error is tiny.
    let (err, _) = rc_discharge_error(1e-4, t_end);
    assert!(err < 1e-3 * 380.0 * 1e-3);
}

/// Step response of an RC bus fed by a zero-order-held current from rest: v = IR(1 − e^{−t/τ}).
/// The input is applied from t = 0⁺; an implementation delaying it by half a step (the
/// stored-capacitor-current pitfall) would be first order.
#[test]
fn zoh_step_response_is_second_order() {
    let (c, r, i) = (1e-3, 5.0, 20.0);
    let tau = r * c;
    let t_end = 0.01;
    let mut errors = Vec::new();
    for h in [1e-3, 5e-4, 2.5e-4, 1.25e-4] {
        let mut nb = NetworkBuilder::new();
        let b = nb.add_bus(c);
        nb.add_load(b, r);
        nb.add_terminal(b);
        let net = nb.build().unwrap();
        let mut sim = Transient::new(&net, h).unwrap();
        let steps = (t_end / h).round() as u64;
        for _ in 0..steps {
            sim.step(&[i]).unwrap();
        }
        let exact = i * r * (1.0 - (-sim.time() / tau).exp());
        errors.push((sim.bus_voltages()[b] - exact).abs());
        eprintln!("ZOH step h = {h:e}: error {:.3e} V", errors.last().unwrap());
    }
    assert_halving_divides(&errors, 3.8..4.2);
    // First step: v_1 = (h/C) I / (1 + h/(2τ)) exactly (midpoint rule with the held input).
    let h = 1e-4;
    let mut nb = NetworkBuilder::new();
    let b = nb.add_bus(c);
    nb.add_load(b, r);
    nb.add_terminal(b);
    let mut sim = Transient::new(&nb.build().unwrap(), h).unwrap();
    sim.step(&[i]).unwrap();
    let expected = h / c * i / (1.0 + h / (2.0 * tau));
    assert!((sim.bus_voltages()[b] - expected).abs() < 1e-12);
}

/// Two equal capacitive buses joined by an R-L line, one charged to V0: the differential
/// voltage is a series RLC with C_eq = C/2, v1 + v2 = V0 is conserved.
fn rlc_max_error(h: f64, t_end: f64) -> (f64, f64) {
    let (c, r, l, v0) = (1e-3, 0.2, 100e-6, 100.0);
    let mut nb = NetworkBuilder::new();
    let b1 = nb.add_bus(c);
    let b2 = nb.add_bus(c);
    let line = nb.add_line(b1, b2, r, l);
    let net = nb.build().unwrap();
    let mut sim = Transient::new(&net, h).unwrap();
    sim.set_state(&[v0, 0.0], &[0.0]).unwrap();
    let c_eq = c / 2.0;
    let alpha = r / (2.0 * l);
    let omega = (1.0 / (l * c_eq) - alpha * alpha).sqrt();
    let steps = (t_end / h).round() as u64;
    let mut max_err: f64 = 0.0;
    for _ in 0..steps {
        sim.step(&[]).unwrap();
        let t = sim.time();
        let vd = v0 * (-alpha * t).exp() * ((omega * t).cos() + alpha / omega * (omega * t).sin());
        let i = v0 / (omega * l) * (-alpha * t).exp() * (omega * t).sin();
        let v = sim.bus_voltages();
        // Charge conservation holds to rounding.
        assert!((v[b1] + v[b2] - v0).abs() < 1e-9);
        max_err = max_err
            .max((v[b1] - (v0 + vd) / 2.0).abs())
            .max((v[b2] - (v0 - vd) / 2.0).abs())
            .max((sim.line_currents()[line] - i).abs() * omega * l);
    }
    // Trapezoidal phase error: ω t (ωh)²/12 radians after t, on an oscillation of amplitude
    // ≤ V0 e^{−αt} (the voltages swing by V0/2 · e^{−αt}, ωL·i by V0 e^{−αt}); the product
    // t e^{−αt} peaks at t = 1/α. Amplitude (damping) errors are of the same order and smaller.
    let w0 = (1.0 / (l * c_eq)).sqrt();
    let t_star = t_end.min(1.0 / alpha);
    let bound = 1.1 * v0 * w0 * (w0 * h).powi(2) / 12.0 * t_star * (-alpha * t_star).exp();
    (max_err, bound)
}

#[test]
fn rlc_two_bus_matches_analytical() {
    let t_end = 0.01; // ~7 periods of 2π/ω ≈ 1.4 ms
    let mut errors = Vec::new();
    for h in [2e-5, 1e-5, 5e-6] {
        let (err, bound) = rlc_max_error(h, t_end);
        eprintln!("RLC h = {h:e}: max error {err:.3e} V, bound {bound:.3e} V");
        assert!(
            err <= bound,
            "h = {h}: max error {err} above the phase-error bound {bound}"
        );
        errors.push(err);
    }
    assert_halving_divides(&errors, 3.8..4.2);
}

/// Stiff lines are stable at every step size of interest. A 1 µH, 1 mΩ line between two
/// 10 µF buses has ω ≈ 3.2e5 rad/s (ω h up to 3e3 at h = 1e-2). The trapezoidal (midpoint)
/// rule dissipates exactly like the circuit: the energy of the deviation from the DC state,
/// E = Σ C e_v²/2 + Σ L e_i²/2, changes per step by −h·(midpoint resistive power) ≤ 0. So E
/// must never increase, at any h; stiff modes are only weakly damped at large h (the known
/// trapezoidal ringing), so convergence to DC is asserted where ω h is moderate.
#[test]
fn stiff_line_is_stable_for_all_step_sizes() {
    let (c, r_line, l_line, i_in) = (10e-6, 1e-3, 1e-6, 100.0);
    let r_par = 1.0 * (1.0 + r_line) / (2.0 + r_line);
    let va = i_in * r_par;
    let vb = va / (1.0 + r_line);
    let il = vb;
    for h in [1e-6, 1e-5, 1e-4, 1e-3, 1e-2] {
        let mut nb = NetworkBuilder::new();
        let a = nb.add_bus(c);
        let b = nb.add_bus(c);
        nb.add_line(a, b, r_line, l_line);
        nb.add_load(b, 1.0);
        nb.add_load(a, 1.0);
        nb.add_terminal(a);
        let net = nb.build().unwrap();
        let mut sim = Transient::new(&net, h).unwrap();
        let energy = |sim: &Transient| {
            let v = sim.bus_voltages();
            let i = sim.line_currents()[0];
            0.5 * c * ((v[a] - va).powi(2) + (v[b] - vb).powi(2)) + 0.5 * l_line * (i - il).powi(2)
        };
        let e0 = energy(&sim);
        let mut e_prev = e0;
        for _ in 0..20_000 {
            sim.step(&[i_in]).unwrap();
            let e = energy(&sim);
            assert!(
                e <= e_prev * (1.0 + 1e-9) + 1e-18,
                "h = {h}: energy grew {e_prev} -> {e}"
            );
            e_prev = e;
        }
        assert!(e_prev < e0, "h = {h}: no dissipation at all");
        if h <= 1e-5 {
            assert!(
                (sim.bus_voltages()[a] - va).abs() < 1e-9 * va,
                "h = {h}: {} vs {va}",
                sim.bus_voltages()[a]
            );
        }
    }
}
