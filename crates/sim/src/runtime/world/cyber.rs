//! The cyber layer without the grid: every DER's agent, the wireless channel with its jammers
//! and losses, the scenario's events and the tertiary level, driven one primary period at a
//! time by the measurements of a plant simulated elsewhere (the FMU's importer, `crates/fmu`).
//!
//! A step is the simulator's step without the grid's: events due, the tertiary level at a
//! period's boundary, then every online agent samples the measured voltage and current and
//! commands its converter. Fed the voltages and currents of the grid that `sdmg simulate`
//! integrates, it gives the same commands, decisions and period records (the test in
//! `crates/fmu/tests`).

use super::*;

/// Bad measurements handed to [`CyberLayer`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CyberError {
    #[error("{quantity}: {got} values for {expected} DERs")]
    Length {
        quantity: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("DER {der}: the measured {quantity} is {value}")]
    NonFinite {
        der: u32,
        quantity: &'static str,
        value: f64,
    },
}

/// The agents, the wireless network and the tertiary level of one scenario, stepped by a
/// plant outside (see the module doc).
pub struct CyberLayer {
    world: World,
    /// Steps done; the next one is at `steps·T^pc`.
    steps: u64,
    per_tertiary: u64,
    per_secondary: u64,
    /// The grid simulated here at the start: by DER, its bus voltage [V].
    start_voltage: Vec<f64>,
    /// By DER, its current at the start [A].
    start_current: Vec<f64>,
    closed: bool,
}

impl CyberLayer {
    /// The cyber layer of `scenario` at t = 0: the events due then applied, the first
    /// period's capacities drawn and roles assigned, every agent primed at the droop-only DC
    /// operating point of the scenario's own grid ([`CyberLayer::start_voltage`]) until
    /// [`CyberLayer::prime`] says otherwise.
    pub fn new(scenario: Scenario) -> Result<Self, RunError> {
        let mut world = World::new(Arc::new(scenario))?;
        if !world.terminals.is_empty() {
            return Err(RunError::Setup(
                "a bus-side attack (kind = \"interference\") needs the grid simulated here, \
                 not a plant outside"
                    .to_owned(),
            ));
        }
        world.apply_due(Instant::ZERO);
        world.tertiary(0, Instant::ZERO);
        let s = &world.scenario;
        let start_voltage: Vec<f64> = s
            .ders
            .iter()
            .map(|d| world.grid.bus_voltages()[d.bus])
            .collect();
        let start_current = world.injections.clone();
        world.external = Some(start_voltage.clone());
        let c = &world.scenario.control;
        Ok(CyberLayer {
            per_tertiary: c.primary_per_tertiary().max(1),
            per_secondary: c.primary_per_secondary().max(1),
            world,
            steps: 0,
            start_voltage,
            start_current,
            closed: false,
        })
    }

    pub fn scenario(&self) -> &Scenario {
        &self.world.scenario
    }

    /// Number of DERs, the length of every slice in and out.
    pub fn ders(&self) -> usize {
        self.world.ders.len()
    }

    /// T^pc [s], the one step size.
    pub fn primary_period(&self) -> f64 {
        self.world.scenario.control.primary_period
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time of the next step [s].
    pub fn time(&self) -> f64 {
        self.now().secs()
    }

    /// The instant of the next step: steps done × T^pc.
    pub fn now(&self) -> Instant {
        Instant::ZERO + Span::period(self.primary_period()) * self.steps
    }

    /// By DER, the voltage [V] of its bus at the droop-only DC operating point of the first
    /// period on the scenario's grid (what `sdmg simulate` starts from).
    pub fn start_voltage(&self) -> &[f64] {
        &self.start_voltage
    }

    /// By DER, its current [A] at that operating point (0 when offline).
    pub fn start_current(&self) -> &[f64] {
        &self.start_current
    }

    /// Starts every agent in steady state at the measured output voltages `v` [V] and
    /// currents `i` [A] (by DER), so that its first commands continue them.
    pub fn prime(&mut self, v: &[f64], i: &[f64]) -> Result<(), CyberError> {
        self.check(v, i)?;
        let now = self.now();
        for (u, d) in self.world.ders.iter_mut().enumerate() {
            d.agent.handle(now, Input::Steady { v: v[u], i: i[u] });
        }
        self.world.injections.copy_from_slice(i);
        self.world
            .external
            .get_or_insert_with(Vec::new)
            .clone_from_slice(v);
        Ok(())
    }

    /// One primary period at [`CyberLayer::time`]: with the measured output voltages `v`
    /// [V] and currents `i` [A] of every DER (an offline DER's are ignored), the events due,
    /// the tertiary level at a period's start, and every online agent's command, then in
    /// [`CyberLayer::commands`].
    pub fn step(&mut self, v: &[f64], i: &[f64]) -> Result<(), CyberError> {
        self.check(v, i)?;
        let (n, now) = (self.steps, self.now());
        let w = &mut self.world;
        w.external.get_or_insert_with(Vec::new).clone_from_slice(v);
        for ((held, &measured), d) in w.injections.iter_mut().zip(i).zip(&w.ders) {
            *held = if d.online() { measured } else { 0.0 };
        }
        w.apply_due(now);
        if n > 0 && n % self.per_tertiary == 0 {
            w.tertiary(n / self.per_tertiary, now);
        }
        w.sample(now);
        if n % self.per_tertiary + self.per_secondary >= self.per_tertiary {
            w.accumulate_currents();
        }
        w.track_band();
        self.steps += 1;
        Ok(())
    }

    fn check(&self, v: &[f64], i: &[f64]) -> Result<(), CyberError> {
        let expected = self.ders();
        for (quantity, x) in [("voltage", v), ("current", i)] {
            if x.len() != expected {
                return Err(CyberError::Length {
                    quantity,
                    expected,
                    got: x.len(),
                });
            }
            if let Some((u, &value)) = x.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(CyberError::NonFinite {
                    der: self.world.scenario.ders[u].id,
                    quantity,
                    value,
                });
            }
        }
        Ok(())
    }

    /// By DER, the current command [A] to hold until the next step (0 when offline).
    pub fn commands(&self) -> &[f64] {
        &self.world.injections
    }

    /// DER `u`'s v*_u [V], the droop reference its last command tracked, when it is an online
    /// VSC.
    pub fn voltage_reference(&self, u: usize) -> Option<f64> {
        self.world
            .online(u)
            .then(|| self.world.ders[u].agent.voltage_reference())
            .flatten()
    }

    pub fn mode(&self, u: usize) -> DerMode {
        self.world.ders[u].mode()
    }

    /// DER `u`'s capacity P_{u,M} in the running period [W].
    pub fn capacity(&self, u: usize) -> f64 {
        self.world.ders[u].capacity
    }

    /// The periods so far, the last one running (its `j_sc` comes at its end).
    pub fn periods(&self) -> &[Period] {
        &self.world.periods
    }

    /// Closes the running period (its J^sc from the currents now) and returns the run's
    /// summary, as `sdmg simulate` writes it but without bus voltages: the grid is outside.
    /// Later steps start no new record.
    pub fn finish(&mut self) -> Summary {
        if !self.closed {
            self.world.close_period();
            self.closed = true;
        }
        let mut summary = self.world.summary(self.now());
        summary.final_state.bus_voltage = OrderedMap(Vec::new());
        summary
    }
}
