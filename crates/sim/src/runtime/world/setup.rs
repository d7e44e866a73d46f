//! Building a run: the agents from the scenario, the wireless channel with its jammers,
//! the event schedule, DVSSS when the policy is dynamic, and the steady start.

use super::*;

impl World {
    pub(super) fn new(scenario: Arc<Scenario>) -> Result<Self, RunError> {
        let shared = Arc::clone(&scenario);
        let scenario: &Scenario = &shared;
        let setup = |e: GridError| RunError::Setup(format!("the electrical network: {e}"));
        let c = &scenario.control;
        let v_ref = scenario.grid.v_ref;
        let secondary = c.secondary.then_some(SecondaryGains {
            kp_v: c.kp_v,
            ki_v: c.ki_v,
            kp_i: c.kp_i,
            ki_i: c.ki_i,
            period: c.secondary_period,
            limit: 0.05 * v_ref,
            form: c.secondary_form,
            trim: scenario.security.trim,
            plausibility: scenario.security.plausibility * v_ref,
        });
        let csc = |capacity| Role {
            mode: Mode::Csc,
            capacity,
            alpha: 0.0,
            vsc_count: 0,
        };
        let channel = Channel::new(
            scenario.positions(),
            scenario.wireless.range,
            scenario.wireless.loss,
            scenario.seed,
        );
        let (positions, ids) = (
            scenario.positions(),
            scenario.ders.iter().map(|d| d.id).collect::<Vec<_>>(),
        );
        let env = attack_env(scenario, &positions, &ids, 0);
        let mut schedule = Vec::new();
        let mut attacks = Attacks::default();
        // By time (stable), each with its position in the file (an attack's random stream).
        let mut order: Vec<usize> = (0..scenario.events.len()).collect();
        order.sort_by(|&a, &b| scenario.events[a].at.total_cmp(&scenario.events[b].at));
        for index in order {
            let e = &scenario.events[index];
            let at = Instant::from_secs(e.at);
            match &e.kind {
                // The attacks keep their own timing.
                EventKind::Attack(spec) => {
                    attacks.add(spec.build(at, &attack::Env { index, ..env }))
                }
                kind => schedule.push((at, kind.clone())),
            }
        }
        // The attackers' devices on the bus are terminals after the DERs'.
        let devices = attacks.buses();
        let net = network::build_with(scenario, &devices).map_err(setup)?;
        let grid = Transient::new(&net, c.primary_period).map_err(setup)?;
        let dynamic = scenario.selection.policy == Policy::Dynamic;
        if dynamic {
            // The DERs must be able to select some set, and to say so over power talk.
            let (problem, _) = crate::selection::nominal_problem(scenario);
            select(&problem)
                .map_err(|e| RunError::Setup(format!("no voltage-source set is possible: {e}")))?;
            powertalk::check(scenario).map_err(RunError::Setup)?;
            // Every run checks the channel's fit itself: a caller cannot start a channel that
            // the next period would cut short.
            if let Some(m) = crate::fit::misfit(scenario) {
                return Err(RunError::Setup(m.message));
            }
        }
        let n = scenario.ders.len();
        // The DVSSS every agent commissions, under the dynamic policy.
        let dvsss = dynamic.then(|| Commissioning {
            config: Arc::new(powertalk::config(scenario)),
            ders: scenario.ders.iter().filter(|d| d.online).count(),
            vsc_count: match &scenario.selection.static_set {
                Some(ids) => ids.len(),
                None => scenario
                    .ders
                    .iter()
                    .filter(|d| d.mode != ScenarioMode::Csc)
                    .count(),
            },
        });
        // One key ring for the whole data plane, shared by every DER's end.
        let keys = scenario
            .security
            .authentication
            .then(|| KeyRing::new(&ids, scenario.security.secret.as_bytes()));
        let ders = scenario
            .ders
            .iter()
            .map(|d| {
                let config = AgentConfig {
                    id: d.id,
                    v_ref,
                    droop: d.droop,
                    primary: sdmg_agent::primary::PrimaryGains {
                        period: c.primary_period,
                        kp: c.kp_primary,
                        ki: c.ki_primary,
                        current_filter: c.current_filter,
                    },
                    secondary,
                    fixed: match d.mode {
                        ScenarioMode::Auto => None,
                        ScenarioMode::Vsc => Some(Mode::Vsc),
                        ScenarioMode::Csc => Some(Mode::Csc),
                    },
                    dvsss: dvsss.clone(),
                };
                let agent = Agent::new(config, csc(d.capacity), Instant::ZERO)
                    .map_err(|e| RunError::Setup(format!("DER {}: {e}", d.id)))?;
                Ok(Der {
                    id: d.id,
                    bus: d.bus,
                    agent,
                    presence: if d.online {
                        Presence::Online
                    } else {
                        Presence::Offline
                    },
                    capacity: 0.0,
                    member: false,
                    outcome: None,
                    current_sum: 0.0,
                    link: keys.as_ref().map(|k| {
                        SecureLink::with_keys(d.id, Arc::clone(k))
                            .expect("every DER of the scenario is commissioned")
                    }),
                })
            })
            .collect::<Result<Vec<Der>, RunError>>()?;
        let mut world = World {
            scenario: Arc::clone(&shared),
            grid,
            ders,
            injections: vec![0.0; n],
            terminals: if devices.is_empty() {
                Vec::new()
            } else {
                vec![0.0; n + devices.len()]
            },
            channel,
            attacks,
            injections_out: Vec::new(),
            half_step: Span::from_nanos(Span::period(c.primary_period).nanos() / 2),
            injected: 0,
            load_power: scenario.loads.iter().map(|l| l.power).collect(),
            schedule,
            next_action: 0,
            periods: Vec::new(),
            outbox: Vec::with_capacity(2 * n),
            mode_row: vec![DerMode::Csc; n],
            dynamic,
            awaiting: None,
            decisions: 0,
            noise: Noise::new(scenario.seed, n, scenario.powertalk.noise),
            averaged: 0,
            load_sum: 0.0,
            blackouts: Vec::new(),
            spare: Vec::new(),
            external: None,
        };
        world.jam(Instant::ZERO);
        Ok(world)
    }

    /// Which DERs the attacks jam at `now`.
    pub(super) fn jam(&mut self, now: Instant) {
        let (positions, jammed) = self.channel.jammed_mut();
        self.attacks.jam(now, positions, jammed);
    }

    /// Starts the grid and the agents at the droop-only DC operating point of the first
    /// period, so a run does not begin with an artificial start-up transient.
    pub(super) fn start_steady(&mut self) {
        let v_ref = self.scenario.grid.v_ref;
        let n = self.ders.len();
        // The attackers' devices start idle.
        let models: Vec<TerminalModel> = (0..self.terminals.len().max(n))
            .map(|u| match self.ders.get(u).map(|d| (d, d.mode())) {
                None | Some((_, DerMode::Off)) => TerminalModel::Current(0.0),
                Some((d, DerMode::Csc)) => TerminalModel::Current(d.capacity / v_ref),
                Some((_, DerMode::Vsc)) => TerminalModel::Thevenin {
                    emf: v_ref,
                    resistance: self.scenario.ders[u].droop,
                },
            })
            .collect();
        let loads = self.grid.load_resistances().to_vec();
        let Ok(dc) = dc_operating_point(self.grid.network(), &models, &loads) else {
            // No DC point (e.g. a part of the grid without load or VSC): start flat.
            let _ = self.grid.set_uniform_voltage(v_ref);
            return;
        };
        if self.grid.set_state_from_dc(&dc).is_err() {
            let _ = self.grid.set_uniform_voltage(v_ref);
            return;
        }
        for (u, der) in self.ders.iter_mut().enumerate() {
            let v = dc.bus_voltages[der.bus];
            let i = dc.terminal_currents[u];
            der.agent.handle(Instant::ZERO, Input::Steady { v, i });
            self.injections[u] = i;
        }
        if self.terminals.is_empty() {
            let _ = self.grid.set_held_injections(&self.injections);
        } else {
            self.terminals[..n].copy_from_slice(&self.injections);
            let _ = self.grid.set_held_injections(&self.terminals);
        }
    }
}

/// What an attack of event `index` may know of the grid of `scenario`, whose DER positions
/// and ids are `positions` and `ids`.
pub(super) fn attack_env<'a>(
    scenario: &Scenario,
    positions: &'a [[f64; 2]],
    ids: &'a [u32],
    index: usize,
) -> attack::Env<'a> {
    let c = &scenario.control;
    attack::Env {
        positions,
        ids,
        secondary_period: Span::period(c.secondary_period),
        tertiary_period: Span::period(c.tertiary_period),
        discovery: Span::from_secs(scenario.powertalk.discovery),
        range: scenario.wireless.range,
        authenticated: scenario.security.authentication,
        symbol: Span::period(scenario.powertalk.symbol),
        ptch: powertalk::channel_timing(scenario),
        seed: scenario.seed,
        index,
    }
}
