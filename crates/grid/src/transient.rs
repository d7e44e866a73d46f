//! Fixed-step time simulation of a [`Network`] (the discretization is derived in
//! [`crate::equations`]).
//!
//! One [`Transient::step`] advances the time by `h` with the converter injections held
//! constant over the step: it assembles the history vector, does one solve with the
//! prefactorized nodal matrix (a dense mat-vec for small networks, a sparse LU solve for large
//! ones), updates the states and checks that they are finite. It allocates nothing.

use crate::dc::DcSolution;
use crate::equations::{
    AlgebraicPlan, BusKind, Companion, check_grounded, classify_buses, load_conductances,
    network_pattern, transient_matrix,
};
use crate::error::{Analysis, Element, GridError, Quantity};
use crate::linsolve::{LinearSolver, Pattern, SolverChoice};
use crate::model::{Bound, Network, check_len, check_load_resistance, check_value};

/// An inductive line (`L_l > 0`) in the step loop.
#[derive(Debug, Clone, Copy)]
struct InductiveLine {
    line: usize,
    from: usize,
    to: usize,
    /// `g_l = 1/(R_l + 2L_l/h)` \[S\].
    g: f64,
    /// `β_l = (2L_l/h) g_l`.
    beta: f64,
}

/// A resistive line (`L_l = 0`) in the step loop.
#[derive(Debug, Clone, Copy)]
struct ResistiveLine {
    line: usize,
    from: usize,
    to: usize,
    /// `1/R_l` \[S\].
    g: f64,
}

/// The terminals `start..end` of the bus-sorted terminal order all feed `bus`.
#[derive(Debug, Clone, Copy)]
struct TerminalGroup {
    bus: usize,
    start: usize,
    end: usize,
}

/// `Σ x`, with four independent accumulators (vectorizes; no long dependency chain).
#[inline]
fn sum4(x: &[f64]) -> f64 {
    let (mut a0, mut a1, mut a2, mut a3) = (0.0, 0.0, 0.0, 0.0);
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        a0 += c[0];
        a1 += c[1];
        a2 += c[2];
        a3 += c[3];
    }
    let mut tail = 0.0;
    for v in chunks.remainder() {
        tail += v;
    }
    ((a0 + a1) + (a2 + a3)) + tail
}

/// `v^{k+1} = a v^k + b Σ u_j` for one capacitive bus: `a = (2C/h − G)/(2C/h + G)`,
/// `b = 2/(2C/h + G)` \[Ω\].
#[derive(Debug, Clone, Copy)]
struct ScalarStep {
    a: f64,
    b: f64,
}

/// The error for the first non-finite injection, if any.
#[cold]
fn non_finite_injection(injections: &[f64]) -> Option<GridError> {
    let (j, &u) = injections
        .iter()
        .enumerate()
        .find(|(_, u)| !u.is_finite())?;
    Some(GridError::InvalidValue {
        element: Element::Terminal,
        index: j,
        quantity: "injection [A]",
        value: u,
        expected: "finite",
    })
}

/// The algebraic-bus subsystem `Y_a z = rhs` with its factorization and buffers.
#[derive(Debug)]
struct Algebraic {
    plan: AlgebraicPlan,
    solver: LinearSolver,
    rhs: Vec<f64>,
    z: Vec<f64>,
}

impl Algebraic {
    fn new(
        net: &Network,
        kinds: &[BusKind],
        load_g: &[f64],
        choice: SolverChoice,
    ) -> Result<Option<Self>, GridError> {
        let Some(plan) = AlgebraicPlan::new(net, kinds) else {
            return Ok(None);
        };
        let solver = LinearSolver::new(&plan.matrix(net, load_g), choice, Analysis::Transient)?;
        let n = plan.buses.len();
        Ok(Some(Self {
            plan,
            solver,
            rhs: vec![0.0; n],
            z: vec![0.0; n],
        }))
    }

    /// Overwrites the algebraic bus voltages in `v` with `z(x, u)`, from the dynamic bus
    /// voltages in `v`, the inductive line currents in `i` and the injections `u`.
    #[inline]
    fn solve(&mut self, v: &mut [f64], i: &[f64], u: &[f64]) {
        self.rhs.fill(0.0);
        for &(j, a) in &self.plan.terminals {
            self.rhs[a] += u[j];
        }
        for &(a, c, g) in &self.plan.couplings {
            self.rhs[a] += g * v[c];
        }
        for &(a, l, s) in &self.plan.inductive {
            self.rhs[a] += s * i[l];
        }
        self.solver.solve(&self.rhs, &mut self.z);
        for (&b, &z) in self.plan.buses.iter().zip(&self.z) {
            v[b] = z;
        }
    }
}

/// Everything that depends on the load resistances: rebuilt (refactorized) on a load change.
#[derive(Debug)]
struct Factorized {
    load_r: Vec<f64>,
    /// `1/R_k` \[S\] per load.
    load_g: Vec<f64>,
    /// `Y`, factorized.
    solver: LinearSolver,
    /// The algebraic subsystem, if there are algebraic buses.
    algebraic: Option<Algebraic>,
    /// For a single capacitive bus on the dense path (the paper's case study), the scalar
    /// recurrence `v^{k+1} = a v^k + b Σ u_j` of [`Transient::step`].
    scalar: Option<ScalarStep>,
}

/// A fixed-step transient simulation of a [`Network`] (see [`crate::equations`] for the
/// discretization). Owns a copy of the network.
///
/// ```
/// use sdmg_grid::{NetworkBuilder, Transient};
/// let mut nb = NetworkBuilder::new();
/// let bus = nb.add_bus(2.2e-3); // C_DC [F]
/// nb.add_load(bus, 10.0); // [Ω]
/// let t = nb.add_terminal(bus);
/// let net = nb.build().unwrap();
/// let mut sim = Transient::new(&net, 1e-4).unwrap(); // h = T^pc [s]
/// sim.set_uniform_voltage(380.0).unwrap();
/// let mut u = [0.0; 1];
/// for _ in 0..100 {
///     u[t] = 38.0; // [A], from the converter controller
///     sim.step(&u).unwrap();
/// }
/// assert!((sim.bus_voltages()[bus] - 380.0).abs() < 1e-9); // 38 A × 10 Ω
/// ```
#[derive(Debug)]
pub struct Transient {
    net: Network,
    /// `h`, the fixed step \[s\] (the paper's `T^pc` in the main case study).
    h: f64,
    /// Number of steps taken: `t = k h`.
    k: u64,
    comp: Companion,
    pattern: Pattern,
    choice: SolverChoice,
    n_terminals: usize,
    /// Terminal indices sorted by bus (stable), grouped by [`TerminalGroup`].
    terminal_order: Vec<usize>,
    /// `true` if `terminal_order` is the identity: groups are slices of the injections.
    terminals_sorted: bool,
    terminal_groups: Vec<TerminalGroup>,
    /// Terminals on buses with `C = 0`: the only injections the algebraic refresh needs.
    zero_cap_terminals: Vec<usize>,
    inductive: Vec<InductiveLine>,
    resistive: Vec<ResistiveLine>,
    load_bus: Vec<usize>,
    fact: Factorized,
    // State (consistent at time t = k h).
    /// Bus voltages `v_b` \[V\].
    v: Vec<f64>,
    /// Line currents `i_l` \[A\], from → to.
    i: Vec<f64>,
    /// Load currents `v_b / R_k` \[A\].
    i_load: Vec<f64>,
    /// The injections held over the last step `u_j` \[A\] (zero before the first step), kept
    /// up to date for the terminals on `C = 0` buses only.
    u_prev: Vec<f64>,
    // Scratch, preallocated.
    rhs: Vec<f64>,
    v_mid: Vec<f64>,
    v_next: Vec<f64>,
    i_next: Vec<f64>,
}

impl Transient {
    /// A simulation with step `h` \[s\] and the automatic solver choice
    /// ([`SolverChoice::Auto`]); the state starts at zero, `t = 0`.
    pub fn new(net: &Network, h: f64) -> Result<Self, GridError> {
        Self::with_solver(net, h, SolverChoice::Auto)
    }

    /// As [`Transient::new`], with an explicit solver choice.
    ///
    /// Errors: [`GridError::InvalidTimeStep`], [`GridError::Singular`] when some part of the
    /// network has neither capacitance nor load (its lowest bus is named),
    /// [`GridError::NumericallySingular`].
    pub fn with_solver(net: &Network, h: f64, choice: SolverChoice) -> Result<Self, GridError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(GridError::InvalidTimeStep(h));
        }
        let comp = Companion::new(net, h);
        if comp
            .g_cap
            .iter()
            .chain(&comp.g_line)
            .any(|g| !g.is_finite())
        {
            // 2C/h overflowed: h is far too small for these capacitances.
            return Err(GridError::InvalidTimeStep(h));
        }
        let pattern = network_pattern(net);
        let load_r = net.nominal_load_resistances();
        let fact = Self::factorize(net, &comp, &pattern, load_r, None, choice)?;
        let mut inductive = Vec::new();
        let mut resistive = Vec::new();
        for (l, line) in net.lines().iter().enumerate() {
            if line.inductance > 0.0 {
                inductive.push(InductiveLine {
                    line: l,
                    from: line.from,
                    to: line.to,
                    g: comp.g_line[l],
                    beta: comp.beta[l],
                });
            } else {
                resistive.push(ResistiveLine {
                    line: l,
                    from: line.from,
                    to: line.to,
                    g: 1.0 / line.resistance,
                });
            }
        }
        let n = net.n_buses();
        let m = net.n_lines();
        let mut terminal_order: Vec<usize> = (0..net.n_terminals()).collect();
        terminal_order.sort_by_key(|&j| net.terminals()[j].bus);
        let terminals_sorted = terminal_order.iter().enumerate().all(|(k, &j)| k == j);
        let mut terminal_groups: Vec<TerminalGroup> = Vec::new();
        for (pos, &j) in terminal_order.iter().enumerate() {
            let bus = net.terminals()[j].bus;
            match terminal_groups.last_mut() {
                Some(g) if g.bus == bus => g.end = pos + 1,
                _ => terminal_groups.push(TerminalGroup {
                    bus,
                    start: pos,
                    end: pos + 1,
                }),
            }
        }
        let zero_cap_terminals = (0..net.n_terminals())
            .filter(|&j| net.buses()[net.terminals()[j].bus].capacitance == 0.0)
            .collect();
        let mut sim = Self {
            n_terminals: net.n_terminals(),
            terminal_order,
            terminals_sorted,
            terminal_groups,
            zero_cap_terminals,
            load_bus: net.loads().iter().map(|l| l.bus).collect(),
            net: net.clone(),
            h,
            k: 0,
            comp,
            pattern,
            choice,
            inductive,
            resistive,
            fact,
            v: vec![0.0; n],
            i: vec![0.0; m],
            i_load: vec![0.0; net.n_loads()],
            u_prev: vec![0.0; net.n_terminals()],
            rhs: vec![0.0; n],
            v_mid: vec![0.0; n],
            v_next: vec![0.0; n],
            i_next: vec![0.0; m],
        };
        sim.refresh_algebraic();
        Ok(sim)
    }

    /// Builds the factorization for the load resistances `load_r`, reusing the symbolic
    /// analysis of `previous` when given.
    fn factorize(
        net: &Network,
        comp: &Companion,
        pattern: &Pattern,
        load_r: Vec<f64>,
        previous: Option<&Factorized>,
        choice: SolverChoice,
    ) -> Result<Factorized, GridError> {
        let load_g = load_conductances(&load_r);
        let mut grounded: Vec<bool> = net.buses().iter().map(|b| b.capacitance > 0.0).collect();
        for (load, &g) in net.loads().iter().zip(&load_g) {
            grounded[load.bus] |= g > 0.0;
        }
        check_grounded(net, &grounded, Analysis::Transient)?;
        let y = transient_matrix(net, comp, &load_g, pattern);
        let solver = match previous {
            Some(p) => p.solver.refactorized(&y, Analysis::Transient)?,
            None => LinearSolver::new(&y, choice, Analysis::Transient)?,
        };
        let kinds = classify_buses(net, &load_g);
        let algebraic = Algebraic::new(net, &kinds, &load_g, choice)?;
        let scalar = match &solver {
            LinearSolver::Dense(d) if comp.g_cap[0] > 0.0 => d.scalar().map(|inv| ScalarStep {
                a: 2.0 * inv * comp.g_cap[0] - 1.0,
                b: 2.0 * inv,
            }),
            _ => None,
        };
        Ok(Factorized {
            load_r,
            load_g,
            solver,
            algebraic,
            scalar,
        })
    }

    /// Recomputes every algebraic quantity (voltages of algebraic buses, `L = 0` line currents,
    /// load currents) from the states and the held injections.
    fn refresh_algebraic(&mut self) {
        if let Some(alg) = self.fact.algebraic.as_mut() {
            alg.solve(&mut self.v, &self.i, &self.u_prev);
        }
        for r in &self.resistive {
            self.i[r.line] = (self.v[r.from] - self.v[r.to]) * r.g;
        }
        for (k, (&b, &g)) in self.load_bus.iter().zip(&self.fact.load_g).enumerate() {
            self.i_load[k] = self.v[b] * g;
        }
    }

    /// Advances the simulation by `h` with the injections `u_j` \[A\] (one per terminal, positive
    /// into the bus) held constant over the step. Allocates nothing.
    ///
    /// Errors (the state is unchanged): [`GridError::LengthMismatch`], a non-finite injection
    /// ([`GridError::InvalidValue`]), or a non-finite new state ([`GridError::NonFinite`], naming
    /// the time at the end of the step and the first non-finite bus voltage or line current).
    pub fn step(&mut self, injections: &[f64]) -> Result<(), GridError> {
        check_len(
            "injections (one per terminal)",
            self.n_terminals,
            injections.len(),
        )?;
        if let Some(scalar) = self.fact.scalar {
            return self.step_single_bus(scalar, injections);
        }
        // J^k + U^k.
        for ((r, &g), &v) in self.rhs.iter_mut().zip(&self.comp.g_cap).zip(&self.v) {
            *r = g * v;
        }
        let mut sum = 0.0;
        if self.terminals_sorted {
            for g in &self.terminal_groups {
                let s = sum4(&injections[g.start..g.end]);
                self.rhs[g.bus] += s;
                sum += s;
            }
        } else {
            for g in &self.terminal_groups {
                let mut s = 0.0;
                for &j in &self.terminal_order[g.start..g.end] {
                    s += injections[j];
                }
                self.rhs[g.bus] += s;
                sum += s;
            }
        }
        if !sum.is_finite()
            && let Some(err) = non_finite_injection(injections)
        {
            return Err(err);
        }
        for il in &self.inductive {
            let h = il.beta * self.i[il.line];
            self.rhs[il.from] -= h;
            self.rhs[il.to] += h;
        }
        // Y v̄ = U^k + J^k.
        self.fact.solver.solve(&self.rhs, &mut self.v_mid);
        // x^{k+1} = 2 x̄ − x^k (states; algebraic buses are overwritten below).
        for ((vn, &vm), &v) in self.v_next.iter_mut().zip(&self.v_mid).zip(&self.v) {
            *vn = 2.0 * vm - v;
        }
        for il in &self.inductive {
            let i_old = self.i[il.line];
            let i_mid = il.g * (self.v_mid[il.from] - self.v_mid[il.to]) + il.beta * i_old;
            self.i_next[il.line] = 2.0 * i_mid - i_old;
        }
        if let Some(alg) = self.fact.algebraic.as_mut() {
            alg.solve(&mut self.v_next, &self.i_next, injections);
        }
        for r in &self.resistive {
            self.i_next[r.line] = (self.v_next[r.from] - self.v_next[r.to]) * r.g;
        }
        // Finite check: one sum, a scan only on failure.
        let total: f64 = self.v_next.iter().sum::<f64>() + self.i_next.iter().sum::<f64>();
        if !total.is_finite() {
            let quantity = if let Some(b) = self.v_next.iter().position(|x| !x.is_finite()) {
                Some(Quantity::BusVoltage(b))
            } else {
                self.i_next
                    .iter()
                    .position(|x| !x.is_finite())
                    .map(Quantity::LineCurrent)
            };
            if let Some(quantity) = quantity {
                return Err(GridError::NonFinite {
                    time: (self.k + 1) as f64 * self.h,
                    quantity,
                });
            }
        }
        std::mem::swap(&mut self.v, &mut self.v_next);
        std::mem::swap(&mut self.i, &mut self.i_next);
        for &j in &self.zero_cap_terminals {
            self.u_prev[j] = injections[j];
        }
        for ((il, &b), &g) in self
            .i_load
            .iter_mut()
            .zip(&self.load_bus)
            .zip(&self.fact.load_g)
        {
            *il = self.v[b] * g;
        }
        self.k += 1;
        Ok(())
    }

    /// [`Transient::step`] for a network of one capacitive bus (no lines, every terminal on
    /// bus 0): `v̄ = (2C/h · v^k + Σ u_j) / (2C/h + G)` and `v^{k+1} = 2 v̄ − v^k`, folded into
    /// `v^{k+1} = a v^k + b Σ u_j` so the step-to-step dependency is one multiply-add.
    #[inline]
    fn step_single_bus(&mut self, s: ScalarStep, injections: &[f64]) -> Result<(), GridError> {
        let sum = sum4(injections);
        if !sum.is_finite()
            && let Some(err) = non_finite_injection(injections)
        {
            return Err(err);
        }
        let v_new = s.a * self.v[0] + s.b * sum;
        if !v_new.is_finite() {
            return Err(GridError::NonFinite {
                time: (self.k + 1) as f64 * self.h,
                quantity: Quantity::BusVoltage(0),
            });
        }
        self.v[0] = v_new;
        for (il, &g) in self.i_load.iter_mut().zip(&self.fact.load_g) {
            *il = v_new * g;
        }
        self.k += 1;
        Ok(())
    }

    /// Changes the resistance `R_k` \[Ω\] of load `load` (`f64::INFINITY` opens it) and
    /// refactorizes the nodal matrix (the symbolic analysis is reused). The states (capacitor
    /// voltages, inductor currents) are continuous; algebraic quantities are recomputed.
    ///
    /// Errors (nothing changed): [`GridError::IndexOutOfRange`], [`GridError::InvalidValue`],
    /// [`GridError::Singular`] (e.g. opening the only ground path of a capacitor-free part).
    pub fn set_load_resistance(&mut self, load: usize, ohms: f64) -> Result<(), GridError> {
        let count = self.net.n_loads();
        if load >= count {
            return Err(GridError::IndexOutOfRange {
                element: Element::Load,
                index: load,
                count,
            });
        }
        let mut load_r = self.fact.load_r.clone();
        load_r[load] = ohms;
        self.set_load_resistances(&load_r)
    }

    /// Sets all load resistances at once (one refactorization); see
    /// [`Transient::set_load_resistance`].
    pub fn set_load_resistances(&mut self, ohms: &[f64]) -> Result<(), GridError> {
        check_len("load resistances", self.net.n_loads(), ohms.len())?;
        for (k, &r) in ohms.iter().enumerate() {
            check_load_resistance(k, r)?;
        }
        self.fact = Self::factorize(
            &self.net,
            &self.comp,
            &self.pattern,
            ohms.to_vec(),
            Some(&self.fact),
            self.choice,
        )?;
        self.refresh_algebraic();
        Ok(())
    }

    /// Sets the state: bus voltages \[V\] (one per bus) and line currents \[A\] (one per line).
    ///
    /// The states are the voltages of capacitive buses, the currents of inductive lines and the
    /// voltages of floating `C = 0` buses; the other values given are ignored and recomputed
    /// from the states (algebraic quantities), with the injections of the last step (zero
    /// before the first). The time is not changed.
    pub fn set_state(
        &mut self,
        bus_voltages: &[f64],
        line_currents: &[f64],
    ) -> Result<(), GridError> {
        check_len("bus voltages", self.v.len(), bus_voltages.len())?;
        check_len("line currents", self.i.len(), line_currents.len())?;
        for (b, &v) in bus_voltages.iter().enumerate() {
            check_value(Element::Bus, b, "voltage [V]", v, Bound::Finite)?;
        }
        for (l, &i) in line_currents.iter().enumerate() {
            check_value(Element::Line, l, "current [A]", i, Bound::Finite)?;
        }
        self.v.copy_from_slice(bus_voltages);
        self.i.copy_from_slice(line_currents);
        self.refresh_algebraic();
        Ok(())
    }

    /// All buses at `v0` \[V\] and all line currents zero: the steady state of lines between
    /// equal voltages. (Algebraic buses are recomputed, see [`Transient::set_state`].)
    pub fn set_uniform_voltage(&mut self, v0: f64) -> Result<(), GridError> {
        let v = vec![v0; self.v.len()];
        let i = vec![0.0; self.i.len()];
        self.set_state(&v, &i)
    }

    /// Starts from a DC operating point (as returned by [`crate::dc_operating_point`] for the
    /// same network): with the same injections and loads, the simulation then stays there.
    pub fn set_state_from_dc(&mut self, dc: &DcSolution) -> Result<(), GridError> {
        self.set_state(&dc.bus_voltages, &dc.line_currents)
    }

    /// Sets the injections considered held before the first step (they only affect the
    /// algebraic buses that carry a terminal) and recomputes the algebraic quantities.
    pub fn set_held_injections(&mut self, injections: &[f64]) -> Result<(), GridError> {
        check_len(
            "injections (one per terminal)",
            self.u_prev.len(),
            injections.len(),
        )?;
        if let Some(err) = non_finite_injection(injections) {
            return Err(err);
        }
        self.u_prev.copy_from_slice(injections);
        self.refresh_algebraic();
        Ok(())
    }

    /// `t = k h`, the simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.k as f64 * self.h
    }
    /// `k`, the number of steps taken.
    pub fn steps(&self) -> u64 {
        self.k
    }
    /// `h`, the time step \[s\].
    pub fn h(&self) -> f64 {
        self.h
    }
    /// The simulated network (with its nominal loads).
    pub fn network(&self) -> &Network {
        &self.net
    }
    /// Bus voltages `v_b` \[V\], by bus index.
    pub fn bus_voltages(&self) -> &[f64] {
        &self.v
    }
    /// Line currents `i_l` \[A\], positive from `from` to `to`, by line index.
    pub fn line_currents(&self) -> &[f64] {
        &self.i
    }
    /// Load currents `v_b / R_k` \[A\] (into the load), by load index.
    pub fn load_currents(&self) -> &[f64] {
        &self.i_load
    }
    /// The load resistances in use `R_k` \[Ω\], by load index.
    pub fn load_resistances(&self) -> &[f64] {
        &self.fact.load_r
    }
    /// `true` if the main nodal system is solved by the precomputed dense inverse.
    pub fn uses_dense_solver(&self) -> bool {
        self.fact.solver.is_dense()
    }
}
