//! The tertiary level's bookkeeping: each period's capacities and roles, the decisions of
//! the power-talk channel as they come in, and the period's record at its end.

use super::*;
use crate::summary::PtchWindow;

impl World {
    /// The tertiary level at the start of period `k`: metrics of the closing period, the
    /// capacities, and the roles: assigned here under the static policy (and for the first
    /// period under the dynamic one), chosen by the agents themselves at the end of the
    /// power-talk channel under the dynamic policy.
    pub(super) fn tertiary(&mut self, k: u64, now: Instant) {
        if k > 0 {
            self.close_period();
        }
        for (d, p) in self.ders.iter_mut().zip(capacities(&self.scenario, k)) {
            d.capacity = p;
        }
        if !self.dynamic || k == 0 {
            self.assign_roles(now);
        }
        // Under the static policy the assigned roles are the period's decision.
        let decision = (!self.dynamic).then(|| {
            let vsc = self.vsc_ids();
            Decision {
                j_cq: self.j_cq_of(&vsc),
                vsc,
            }
        });
        if k == 0 {
            self.start_steady();
        }
        if self.dynamic {
            let mut rng = stream(self.scenario.seed, Purpose::Backoff, k);
            for (u, d) in self.ders.iter_mut().enumerate() {
                // One draw per DER, offline or not, so a trip never shifts the others' draws.
                let draw: f64 = rng.random();
                d.member = d.online();
                if d.member {
                    // A compromised DER's power-talk claims for this period's channel.
                    let lie = self.attacks.power_talk(now, u, d.capacity);
                    d.agent.handle(now, Input::Compromise(lie.as_ref()));
                    d.agent.handle(
                        now,
                        Input::PeriodStart {
                            period: k,
                            capacity: d.capacity,
                            draw,
                        },
                    );
                }
            }
            self.awaiting = Some(k);
        } else {
            for d in &mut self.ders {
                d.agent.handle(
                    now,
                    Input::PeriodStart {
                        period: k,
                        capacity: d.capacity,
                        draw: 0.0,
                    },
                );
            }
        }
        // The spare capacity with the roles in force as the period starts (the power-talk
        // channel runs with them).
        self.spare.clear();
        self.spare.push((now, self.spare_now()));
        // V, J^cq and feasibility as the period starts, until its end says otherwise.
        let vsc = self.vsc_ids();
        let j = self.j_cq_of(&vsc);
        let v = self.voltages();
        let v_band = [
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ];
        let capacity = OrderedMap(
            self.ders
                .iter()
                .map(|d| (d.id.to_string(), d.capacity))
                .collect(),
        );
        let p_abs = self.scenario.selection.p_abs;
        let mut period = Period::starting(k, now.secs(), vsc, j, p_abs, capacity, v_band);
        period.decision = decision;
        self.periods.push(period);
    }

    /// Roles from the static set (or, before the first power-talk channel of a dynamic run,
    /// from `[selection] static` if given, else every DER not fixed to CSC: commissioning).
    pub(super) fn assign_roles(&mut self, now: Instant) {
        let s = &*self.scenario;
        let listed = s.selection.static_set.as_deref();
        let chosen: Vec<usize> = (0..self.ders.len())
            .filter(|&u| self.online(u))
            .filter(|&u| match listed {
                Some(ids) => ids.contains(&self.ders[u].id),
                None => s.ders[u].mode != ScenarioMode::Csc,
            })
            .collect();
        // An empty set (every static DER offline) keeps the previous roles: the tertiary
        // level never leaves the grid without a voltage source.
        if chosen.is_empty() {
            return;
        }
        let alpha = alphas(
            &chosen
                .iter()
                .map(|&u| self.ders[u].capacity)
                .collect::<Vec<_>>(),
        );
        for (u, d) in self.ders.iter_mut().enumerate() {
            let role = match chosen.iter().position(|&v| v == u) {
                Some(pos) => Role {
                    mode: Mode::Vsc,
                    capacity: d.capacity,
                    alpha: alpha[pos],
                    vsc_count: chosen.len(),
                },
                None => Role {
                    mode: Mode::Csc,
                    capacity: d.capacity,
                    alpha: 0.0,
                    vsc_count: 0,
                },
            };
            d.agent.handle(now, Input::Role(role));
        }
    }

    /// Once every agent that started the running period's power-talk channel (and has not
    /// tripped before deciding) has decided: the period's record of the channel, the views and
    /// the decision. A DER that joined during the channel is not waited for: it never heard
    /// the channel's start and takes part from the next period.
    pub(super) fn collect_decisions(&mut self) {
        let Some(k) = self.awaiting else {
            return;
        };
        self.decisions = 0;
        let mut outcomes = Vec::with_capacity(self.ders.len());
        for (u, d) in self.ders.iter().enumerate() {
            if !d.member {
                continue;
            }
            match d.outcome.as_deref() {
                Some(o) if o.period == k => outcomes.push((u, o)),
                _ => return,
            }
        }
        self.awaiting = None;
        if outcomes.is_empty() {
            // Every DER of the channel tripped before deciding: no decision in this period.
            return;
        }
        let all: Vec<&Outcome> = outcomes.iter().map(|(_, o)| *o).collect();
        let views = OrderedMap(
            outcomes
                .iter()
                .map(|(u, o)| (self.ders[*u].id.to_string(), views::der_view(o)))
                .collect(),
        );
        let (window, collisions, agreed) = (
            views::window(&all),
            views::collisions(&all),
            views::agreed(&all),
        );
        // The DERs that decided and that some of them did not decode into its roster.
        let missing = outcomes
            .iter()
            .map(|(u, _)| self.ders[*u].id)
            .filter(|id| all.iter().any(|o| !o.roster.iter().any(|(r, _)| r == id)))
            .collect();
        let mut vsc: Vec<u32> = outcomes
            .iter()
            .filter(|(_, o)| o.vsc)
            .map(|(u, _)| self.ders[*u].id)
            .collect();
        vsc.sort_unstable();
        let decision = Decision {
            j_cq: self.j_cq_of(&vsc),
            vsc,
        };
        let headroom = window.and_then(|(start, end)| self.least_spare(start, end));
        let mut excluded: Vec<u32> = all
            .iter()
            .flat_map(|o| o.excluded.iter().copied())
            .collect();
        excluded.sort_unstable();
        excluded.dedup();
        if let Some(p) = self.periods.last_mut() {
            p.excluded = excluded;
            p.ptch = window.map(|(start, end)| PtchWindow {
                start: start.secs(),
                duration: end.span_since(start).secs(),
            });
            p.headroom = headroom;
            p.collisions = Some(collisions);
            p.agreed = Some(agreed);
            p.missing = Some(missing);
            p.views = Some(views);
            p.decision = Some(decision);
        }
    }

    /// The running period's end: V, J^cq and feasibility from the agents' modes, J^sc from
    /// the currents now flowing, the load and the online DERs.
    pub(super) fn close_period(&mut self) {
        self.record_end_state();
        let v_ref = self.scenario.grid.v_ref;
        let online_vsc: Vec<usize> = (0..self.ders.len())
            .filter(|&u| self.ders[u].online_vsc())
            .collect();
        // The currents averaged over the last secondary period: the steady value, without the
        // sample-to-sample measurement noise.
        let current = |u: usize| match self.averaged {
            0 => self.injections[u],
            n => self.ders[u].current_sum / n as f64,
        };
        let caps: Vec<f64> = online_vsc.iter().map(|&u| self.ders[u].capacity).collect();
        let csc_power: f64 = (0..self.ders.len())
            .filter(|&u| self.online(u) && !online_vsc.contains(&u))
            .map(|u| self.ders[u].capacity)
            .sum();
        // The load over the same window as the currents (an event at the boundary step is
        // applied before the period closes).
        let load = match self.averaged {
            0 => self.load_power.iter().sum(),
            n => self.load_sum / n as f64,
        };
        let ideal = ideal_currents(&alphas(&caps), load, csc_power, v_ref);
        let actual: Vec<f64> = online_vsc.iter().map(|&u| current(u)).collect();
        let j = j_sc(&actual, &ideal);
        let online = self
            .ders
            .iter()
            .filter(|d| d.online())
            .map(|d| d.id)
            .collect();
        if let Some(period) = self.periods.last_mut() {
            period.j_sc = Some(j);
            period.load = Some(load);
            period.online = Some(online);
        }
        for d in &mut self.ders {
            d.current_sum = 0.0;
        }
        self.load_sum = 0.0;
        self.averaged = 0;
    }

    /// V, its J^cq and feasibility from the agents' modes now: the running period's end
    /// state (also when the run stops within it).
    pub(super) fn record_end_state(&mut self) {
        let vsc = self.vsc_ids();
        let j = self.j_cq_of(&vsc);
        if let Some(p) = self.periods.last_mut() {
            p.feasible = j < self.scenario.selection.p_abs;
            p.j_cq = j;
            p.vsc = vsc;
        }
    }

    /// Sorted ids of the online DERs now in VSC mode.
    pub(super) fn vsc_ids(&self) -> Vec<u32> {
        self.ders
            .iter()
            .filter(|d| d.online_vsc())
            .map(|d| d.id)
            .collect()
    }

    /// J^cq of a VSC set with the period's true capacities over the online DERs.
    pub(super) fn j_cq_of(&self, vsc: &[u32]) -> f64 {
        let present: Vec<bool> = self.ders.iter().map(Der::online).collect();
        let capacity: Vec<f64> = self.ders.iter().map(|d| d.capacity).collect();
        let (problem, _) = problem(&self.scenario, &capacity, &present);
        j_cq(&problem, |i| vsc.contains(&problem.ids[i]))
    }

    /// The spare capacity [W] in the direction that has less: the VSCs must supply
    /// `L − Σ_{CSC} P_{u,M}` (online DERs, loads at v_ref) within `±Σ_{VSC} P_{u,M}`, so
    /// upwards `Σ_{online} P_{u,M} − L` is left, downwards `L − Σ_{CSC} P_{u,M} + Σ_{VSC}
    /// P_{u,M}` (the CSCs alone exceeding the load leave the VSCs absorbing on their limits).
    pub(super) fn spare_now(&self) -> f64 {
        let (mut vsc, mut csc) = (0.0, 0.0);
        for d in &self.ders {
            match d.mode() {
                DerMode::Vsc => vsc += d.capacity,
                DerMode::Csc => csc += d.capacity,
                DerMode::Off => {}
            }
        }
        let load: f64 = self.load_power.iter().sum();
        (vsc + csc - load).min(load - csc + vsc)
    }

    /// The least spare capacity [W] over `[start, end]`, from the running period's log.
    pub(super) fn least_spare(&self, start: Instant, end: Instant) -> Option<f64> {
        let ends = self.spare.iter().skip(1).map(|e| Some(e.0)).chain([None]);
        self.spare
            .iter()
            .zip(ends)
            .filter(|&(&(from, _), until)| from <= end && until.is_none_or(|u| u > start))
            .map(|(&(_, spare), _)| spare)
            .reduce(f64::min)
    }
}
