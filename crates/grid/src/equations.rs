//! The network equations and their time discretization (nodal analysis with trapezoidal
//! companion models, zero-order-hold inputs).
//!
//! # Continuous model
//! Symbols: bus voltage `v_b` \[V\], capacitance `C_b` \[F\], load conductance at the bus
//! `G_b = Σ_k 1/R_k` \[S\] (loads `k` at bus `b`), total injection `U_b = Σ_j u_j` \[A\] (terminals `j`
//! at bus `b`), line current `i_l` \[A\] from `f_l` to `t_l`, line resistance `R_l` \[Ω\] and
//! inductance `L_l` \[H\]. The network is the DAE
//!
//! ```text
//! C_b dv_b/dt = U_b(t) − G_b v_b − Σ_{l: f_l = b} i_l + Σ_{l: t_l = b} i_l    (KCL; algebraic if C_b = 0)
//! L_l di_l/dt = v_{f_l} − v_{t_l} − R_l i_l                                 (algebraic if L_l = 0)
//! ```
//!
//! The states are `x = (v_b for C_b > 0, i_l for L_l > 0)`.
//!
//! # Zero-order-hold input
//! The controller commands the injections once per step and holds them:
//! `U(t) = U^k` for `t ∈ [t_k, t_{k+1})`, `t_k = k h` (`h = T^pc`, the primary control period).
//! Integrating the DAE over one interval, the input integral is exact, `∫ U dt = h U^k`, and
//! every state-dependent term is integrated by the trapezoidal rule `(h/2)(y(t_k⁺) + y(t_{k+1}⁻))`,
//! where both end values are taken *under the held input `U^k`*. Because the equations are
//! linear, the average of the two end values is the value at the average state, so the scheme
//! is exactly the implicit midpoint rule with midpoint values `x̄ = (x^k + x^{k+1})/2`:
//!
//! ```text
//! C_b (v_b^{k+1} − v_b^k)/h = U_b^k − G_b v̄_b − Σ_{out} ī_l + Σ_{in} ī_l
//! L_l (i_l^{k+1} − i_l^k)/h = v̄_{f_l} − v̄_{t_l} − R_l ī_l
//! ```
//!
//! With `x^{k+1} = 2 x̄ − x^k` the line equation gives the companion of the series R-L branch,
//!
//! ```text
//! ī_l = g_l (v̄_{f_l} − v̄_{t_l}) + β_l i_l^k,   g_l = 1/(R_l + 2L_l/h),   β_l = (2L_l/h) g_l
//! ```
//!
//! (`L_l = 0`: `g_l = 1/R_l`, `β_l = 0`, the plain conductance), and KCL becomes the nodal system
//! solved once per step for the midpoint voltages `v̄`:
//!
//! ```text
//! Y v̄ = U^k + J^k
//! Y    = diag(2C_b/h + G_b) + Σ_l g_l (e_{f_l} − e_{t_l})(e_{f_l} − e_{t_l})ᵀ
//! J_b^k = (2C_b/h) v_b^k − Σ_{l: f_l = b} β_l i_l^k + Σ_{l: t_l = b} β_l i_l^k
//! ```
//!
//! followed by the state update `v_b^{k+1} = 2 v̄_b − v_b^k`, `i_l^{k+1} = 2 ī_l − i_l^k`.
//! `Y` depends on `h`, the topology and the loads only: it is factorized once per load change.
//!
//! Eliminating `x̄` recovers the textbook trapezoidal companions: `i_l^{k+1} = g_l (v_{ft}^{k+1} +
//! v_{ft}^k) + (2L_l/h − R_l) g_l i_l^k` for a line, and `i_C^{k+1} = (2C/h)(v^{k+1} − v^k) − i_C^k`
//! with conductance `2C/h` for a capacitor, **where `i_C^k` is the capacitor current at `t_k⁺`,
//! after the input switched to `U^k`**. A companion that stores `i_C` from the previous solve
//! (computed with `U^{k−1}`) integrates the input as `(U^{k−1} + U^k)/2` over the interval: a
//! half-step delay of every command. The midpoint form keeps no capacitor-current state and
//! cannot make that mistake.
//!
//! Properties:
//! - second order (`O(h²)` global error) and exact for the input integral under ZOH;
//! - A-stable: a mode `e^{λt}` is multiplied by `(1 + hλ/2)/(1 − hλ/2)` per step, of modulus `< 1`
//!   for `Re λ < 0`, so any passive network is stable for every `h` (from 1e-6 to 1e-2 s and
//!   beyond); very stiff modes (`|hλ| ≫ 1`, e.g. tiny inductances) are not damped but alternate
//!   in sign with a factor close to `−1` (trapezoidal ringing) — `L = 0` lines avoid this, they
//!   are algebraic;
//! - the fixed point for a constant input (`x̄ = x^k = x^{k+1}`) gives `i_l = (v_f − v_t)/R_l`
//!   (inductors short) and no capacitor current (capacitors open): the transient steady state
//!   *is* the DC operating point of [`crate::dc`].
//!
//! # Algebraic quantities
//! Reported values at `t_{k+1}` are those consistent with the states `x^{k+1}` and the input
//! `U^k` held on the interval just simulated (the left limit at `t_{k+1}`):
//! - `L_l = 0` line currents `(v_f − v_t)/R_l`, load currents `v_b / R_k`;
//! - voltages of buses with `C_b = 0`. Group them by the connected components of the graph of
//!   `C = 0` buses joined by `L = 0` lines:
//!   - a *grounded* component (a member has a finite load, or an `L = 0` line to a capacitive bus)
//!     has voltages `z = z(x, U)`, linear, given by its own KCL
//!     `Y_a z = U_a + Σ g_l v_c + Σ ±i_l` (couplings to capacitive buses `c` through `L = 0`
//!     lines, inductive line currents into the bus), solved every step with a second
//!     factorized matrix `Y_a` (only the algebraic buses). The tempting shortcut
//!     `z^{k+1} = 2 z̄ − z^k` is wrong when a terminal at such a bus changes its injection
//!     (`z̄` is computed with `U^k`, `z^k` with `U^{k−1}`, and the difference rings as
//!     `(−1)^k`) and, even without terminals, lets rounding errors random-walk;
//!   - a *floating* component (reached only through inductive lines: an inductor cut-set, an
//!     index-2 DAE) has no voltage determined by the states; it is advanced like a state,
//!     `v^{k+1} = 2 v̄ − v^k`. An injection step there excites the undamped `(−1)^k` mode: give
//!     such a bus a capacitance.
//!
//! # DC steady state
//! Capacitors open, inductors short: `Y_dc v = U_dc` with
//! `Y_dc = diag(G_b + Σ_{Thevenin j at b} 1/r_j) + Σ_l (1/R_l)(e_f − e_t)(e_f − e_t)ᵀ` and
//! `U_dc,b = Σ_{current j at b} I_j + Σ_{Thevenin j at b} E_j/r_j`.

use crate::error::{Analysis, GridError};
use crate::linsolve::{Assembly, Pattern};
use crate::model::Network;

/// Load conductances `G_k = 1/R_k` \[S\] (`R_k = +inf` gives `0`, an open load).
pub(crate) fn load_conductances(resistances: &[f64]) -> Vec<f64> {
    resistances.iter().map(|r| 1.0 / r).collect()
}

/// Per-bus sum of load conductances `G_b` \[S\].
pub(crate) fn bus_load_conductance(net: &Network, load_g: &[f64]) -> Vec<f64> {
    let mut g = vec![0.0; net.n_buses()];
    for (load, &gk) in net.loads().iter().zip(load_g) {
        g[load.bus] += gk;
    }
    g
}

/// The companion coefficients of the transient system for step `h` \[s\].
#[derive(Debug, Clone)]
pub(crate) struct Companion {
    /// `2 C_b / h` \[S\] per bus.
    pub(crate) g_cap: Vec<f64>,
    /// `g_l = 1/(R_l + 2 L_l/h)` \[S\] per line.
    pub(crate) g_line: Vec<f64>,
    /// `β_l = (2 L_l / h) g_l` [1] per line.
    pub(crate) beta: Vec<f64>,
}

impl Companion {
    pub(crate) fn new(net: &Network, h: f64) -> Self {
        let g_cap = net
            .buses()
            .iter()
            .map(|b| 2.0 * b.capacitance / h)
            .collect();
        let mut g_line = Vec::with_capacity(net.n_lines());
        let mut beta = Vec::with_capacity(net.n_lines());
        for line in net.lines() {
            let z_l = 2.0 * line.inductance / h;
            let g = 1.0 / (line.resistance + z_l);
            g_line.push(g);
            beta.push(z_l * g);
        }
        Self {
            g_cap,
            g_line,
            beta,
        }
    }
}

/// The pattern of a nodal matrix over all buses with every line as an edge.
pub(crate) fn network_pattern(net: &Network) -> Pattern {
    Pattern::new(net.n_buses(), net.lines().iter().map(|l| (l.from, l.to)))
}

/// Assembles `Y = diag(2C_b/h + G_b) + Σ_l g_l (e_f − e_t)(e_f − e_t)ᵀ`.
pub(crate) fn transient_matrix<'p>(
    net: &Network,
    comp: &Companion,
    load_g: &[f64],
    pattern: &'p Pattern,
) -> Assembly<'p> {
    let mut a = Assembly::new(pattern);
    let g_bus = bus_load_conductance(net, load_g);
    for (b, (&gc, &gl)) in comp.g_cap.iter().zip(&g_bus).enumerate() {
        a.add(b, b, gc + gl);
    }
    for (line, &g) in net.lines().iter().zip(&comp.g_line) {
        a.conductance(line.from, line.to, g);
    }
    a
}

/// Assembles `Y_dc = diag(G_b + G_thevenin,b) + Σ_l (1/R_l)(e_f − e_t)(e_f − e_t)ᵀ`.
pub(crate) fn dc_matrix<'p>(
    net: &Network,
    bus_shunt_g: &[f64],
    pattern: &'p Pattern,
) -> Assembly<'p> {
    let mut a = Assembly::new(pattern);
    for (b, &g) in bus_shunt_g.iter().enumerate() {
        a.add(b, b, g);
    }
    for line in net.lines() {
        a.conductance(line.from, line.to, 1.0 / line.resistance);
    }
    a
}

/// A minimal union-find over `0..n`.
struct Dsu {
    parent: Vec<usize>,
}

impl Dsu {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
        }
    }
    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // Keep the smaller index as the root: the root is the lowest bus of the component.
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi] = lo;
        }
    }
}

/// Structural regularity: every connected component of the network (all lines are finite
/// conductances in both analyses) must contain a bus with a conductance to ground
/// (`grounded[b]`). Otherwise the nodal matrix is singular; the error names the lowest bus of
/// the first floating component.
pub(crate) fn check_grounded(
    net: &Network,
    grounded: &[bool],
    analysis: Analysis,
) -> Result<(), GridError> {
    let n = net.n_buses();
    let mut dsu = Dsu::new(n);
    for line in net.lines() {
        dsu.union(line.from, line.to);
    }
    let mut comp_grounded = vec![false; n];
    for (b, &g) in grounded.iter().enumerate() {
        if g {
            let r = dsu.find(b);
            comp_grounded[r] = true;
        }
    }
    for b in 0..n {
        let r = dsu.find(b);
        if !comp_grounded[r] {
            return Err(GridError::Singular { bus: r, analysis });
        }
    }
    Ok(())
}

/// How a bus voltage evolves in the transient simulation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BusKind {
    /// `C_b > 0`: a state.
    Dynamic,
    /// `C_b = 0` in a grounded component: algebraic, a function of the states.
    Algebraic,
    /// `C_b = 0` in a floating component (inductor cut-set): advanced like a state.
    Floating,
}

/// Classifies every bus (see the module docs) for the given load conductances.
pub(crate) fn classify_buses(net: &Network, load_g: &[f64]) -> Vec<BusKind> {
    let n = net.n_buses();
    let capacitive: Vec<bool> = net.buses().iter().map(|b| b.capacitance > 0.0).collect();
    let mut dsu = Dsu::new(n);
    for line in net.lines() {
        if line.inductance == 0.0 && !capacitive[line.from] && !capacitive[line.to] {
            dsu.union(line.from, line.to);
        }
    }
    let mut grounded = vec![false; n];
    let g_bus = bus_load_conductance(net, load_g);
    for b in 0..n {
        if !capacitive[b] && g_bus[b] > 0.0 {
            let r = dsu.find(b);
            grounded[r] = true;
        }
    }
    for line in net.lines() {
        if line.inductance == 0.0 {
            for (a, c) in [(line.from, line.to), (line.to, line.from)] {
                if !capacitive[a] && capacitive[c] {
                    let r = dsu.find(a);
                    grounded[r] = true;
                }
            }
        }
    }
    (0..n)
        .map(|b| {
            if capacitive[b] {
                BusKind::Dynamic
            } else if grounded[dsu.find(b)] {
                BusKind::Algebraic
            } else {
                BusKind::Floating
            }
        })
        .collect()
}

/// The KCL of the algebraic buses with the states given:
/// `Y_a z = Σ_{j at a} u_j + Σ_{L=0 lines to capacitive c} v_c/R_l + Σ_{L>0 lines} ±i_l`.
#[derive(Debug, Clone)]
pub(crate) struct AlgebraicPlan {
    /// Global bus index of each algebraic bus (its local index is the position).
    pub(crate) buses: Vec<usize>,
    /// Pattern of `Y_a` (local indices; edges are `L = 0` lines between algebraic buses).
    pub(crate) pattern: Pattern,
    /// `(terminal j, local a)`: `rhs_a += u_j`.
    pub(crate) terminals: Vec<(usize, usize)>,
    /// `(local a, bus c, g)`: `rhs_a += g v_c` (an `L = 0` line to a non-algebraic bus).
    pub(crate) couplings: Vec<(usize, usize, f64)>,
    /// `(local a, line l, s)`: `rhs_a += s i_l` (`s = +1` if the line enters the bus).
    pub(crate) inductive: Vec<(usize, usize, f64)>,
    /// `L = 0` lines between two algebraic buses: `(local a, local b, g)`.
    internal: Vec<(usize, usize, f64)>,
}

impl AlgebraicPlan {
    /// `None` when the network has no algebraic bus.
    pub(crate) fn new(net: &Network, kinds: &[BusKind]) -> Option<Self> {
        let mut local = vec![usize::MAX; net.n_buses()];
        let mut buses = Vec::new();
        for (b, &k) in kinds.iter().enumerate() {
            if k == BusKind::Algebraic {
                local[b] = buses.len();
                buses.push(b);
            }
        }
        if buses.is_empty() {
            return None;
        }
        let terminals = net
            .terminals()
            .iter()
            .enumerate()
            .filter(|(_, t)| local[t.bus] != usize::MAX)
            .map(|(j, t)| (j, local[t.bus]))
            .collect();
        let mut couplings = Vec::new();
        let mut inductive = Vec::new();
        let mut internal = Vec::new();
        for (l, line) in net.lines().iter().enumerate() {
            let (lf, lt) = (local[line.from], local[line.to]);
            if line.inductance > 0.0 {
                if lf != usize::MAX {
                    inductive.push((lf, l, -1.0));
                }
                if lt != usize::MAX {
                    inductive.push((lt, l, 1.0));
                }
            } else {
                let g = 1.0 / line.resistance;
                match (lf != usize::MAX, lt != usize::MAX) {
                    (true, true) => internal.push((lf, lt, g)),
                    (true, false) => couplings.push((lf, line.to, g)),
                    (false, true) => couplings.push((lt, line.from, g)),
                    (false, false) => {}
                }
            }
        }
        let pattern = Pattern::new(buses.len(), internal.iter().map(|&(a, b, _)| (a, b)));
        Some(Self {
            buses,
            pattern,
            terminals,
            couplings,
            inductive,
            internal,
        })
    }

    /// Assembles `Y_a`: load conductances and every `L = 0` line at an algebraic bus.
    pub(crate) fn matrix(&self, net: &Network, load_g: &[f64]) -> Assembly<'_> {
        let mut a = Assembly::new(&self.pattern);
        let g_bus = bus_load_conductance(net, load_g);
        for (la, &b) in self.buses.iter().enumerate() {
            a.add(la, la, g_bus[b]);
        }
        for &(la, _, g) in &self.couplings {
            a.add(la, la, g);
        }
        for &(la, lb, g) in &self.internal {
            a.conductance(la, lb, g);
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::NetworkBuilder;

    #[test]
    fn companion_of_resistive_line_is_plain_conductance() {
        let mut nb = NetworkBuilder::new();
        let a = nb.add_bus(1e-3);
        let b = nb.add_bus(1e-3);
        nb.add_line(a, b, 0.5, 0.0);
        nb.add_line(a, b, 0.5, 1e-3);
        let net = nb.build().unwrap();
        let c = Companion::new(&net, 1e-4);
        assert_eq!(c.g_line[0], 2.0);
        assert_eq!(c.beta[0], 0.0);
        assert!((c.g_line[1] - 1.0 / (0.5 + 20.0)).abs() < 1e-15);
        assert!((c.beta[1] - 20.0 / 20.5).abs() < 1e-15);
        assert!((c.g_cap[0] - 20.0).abs() < 1e-12);
    }

    #[test]
    fn classification() {
        // 0 (C) --R-- 1 (C=0, load) --R-- 2 (C=0) --RL-- 3 (C=0) --RL-- 4 (C)
        let mut nb = NetworkBuilder::new();
        let b: Vec<usize> = [1e-3, 0.0, 0.0, 0.0, 1e-3]
            .iter()
            .map(|&c| nb.add_bus(c))
            .collect();
        nb.add_line(b[0], b[1], 0.1, 0.0);
        nb.add_line(b[1], b[2], 0.1, 0.0);
        nb.add_line(b[2], b[3], 0.1, 1e-4);
        nb.add_line(b[3], b[4], 0.1, 1e-4);
        nb.add_load(b[1], 10.0);
        let net = nb.build().unwrap();
        let kinds = classify_buses(&net, &load_conductances(&[10.0]));
        use BusKind::*;
        assert_eq!(
            kinds,
            vec![Dynamic, Algebraic, Algebraic, Floating, Dynamic]
        );
        let plan = AlgebraicPlan::new(&net, &kinds).unwrap();
        assert_eq!(plan.buses, vec![1, 2]);
        assert_eq!(plan.couplings, vec![(0, 0, 10.0)]);
        assert_eq!(plan.inductive, vec![(1, 2, -1.0)]);
    }

    #[test]
    fn grounding_check_names_lowest_bus() {
        let mut nb = NetworkBuilder::new();
        for c in [1e-3, 0.0, 0.0, 0.0] {
            nb.add_bus(c);
        }
        nb.add_line(0, 1, 0.1, 0.0);
        nb.add_line(3, 2, 0.1, 1e-3);
        let net = nb.build().unwrap();
        let grounded = [true, false, false, false];
        assert_eq!(
            check_grounded(&net, &grounded, Analysis::Transient),
            Err(GridError::Singular {
                bus: 2,
                analysis: Analysis::Transient
            })
        );
    }
}
