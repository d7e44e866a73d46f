//! One primary step of the agents: each online agent samples its bus and its current and
//! commands its converter; the packets it sends cross the wireless channel.

use super::*;
use sdmg_agent::host::fire_timeouts_before;

impl World {
    /// Every online agent samples and commands; packets cross the wireless channel.
    #[inline]
    pub(super) fn sample(&mut self, now: Instant) {
        if self.attacks.jam_due(now, self.half_step) {
            self.jam(now + self.half_step);
        }
        let (grid, external) = (self.grid.bus_voltages(), self.external.as_deref());
        for (u, der) in self.ders.iter_mut().enumerate() {
            if !der.online() {
                continue;
            }
            let agent = &mut der.agent;
            // Sensor noise matters where bits are decoded; in the control loops 10 mV on 380 V
            // is immaterial, and drawing it there would cost more than the rest of the step.
            let noise = if agent.in_ptch() {
                self.noise.sample(u)
            } else {
                0.0
            };
            let v = match external {
                Some(v) => v[u],
                None => grid[der.bus],
            };
            let measured = v + noise;
            let id = der.id;
            let sample = Input::Sample {
                v: measured,
                i: self.injections[u],
            };
            // The agent's timers due before the sample, through its contract; their outputs
            // stay queued and come out with the sample's.
            fire_timeouts_before(agent, now);
            agent.handle(now, sample);
            while let Some(out) = agent.poll() {
                match out {
                    Output::Command(i) => self.injections[u] = i,
                    Output::Transmit(p) => self.outbox.push((u, p)),
                    Output::Decision(outcome) => {
                        der.outcome = Some(outcome);
                        self.decisions += 1;
                    }
                    Output::TookOver => {
                        if let Some(p) = self.periods.last_mut() {
                            insert_sorted(&mut p.takeovers, id);
                        }
                    }
                    Output::SteppedDown => {
                        if let Some(p) = self.periods.last_mut() {
                            insert_sorted(&mut p.stepped_down, id);
                        }
                    }
                    Output::Flagged(sender) => {
                        if let Some(p) = self.periods.last_mut() {
                            insert_sorted(&mut p.flagged, sender);
                        }
                    }
                }
            }
        }
        if self.decisions > 0 && self.awaiting.is_some() {
            self.collect_decisions();
        }
        self.injections(now);
        if self.outbox.is_empty() {
            return;
        }
        let mut outbox = std::mem::take(&mut self.outbox);
        let (ders, channel, attacks) = (&mut self.ders, &mut self.channel, &mut self.attacks);
        for (from, mut packet) in outbox.drain(..) {
            attacks.tamper(now, from, &mut packet);
            // A jammed sender is heard by no one, attackers included.
            let overheard = attacks.listening() && !channel.is_jammed(from);
            let sealed = ders[from]
                .link
                .as_mut()
                .map(|link| (link.seal(&packet, now), Arc::clone(link.keys())));
            match sealed {
                Some((sealed, keys)) => {
                    if overheard {
                        attacks.overhear(now, from, sealed.bytes());
                    }
                    // The tag is the same for every receiver holding the sender's ring:
                    // checked once per broadcast, not once per receiver.
                    let checked = keys.check(sealed.bytes());
                    channel.broadcast(from, |to| {
                        let d = &mut ders[to];
                        if d.online()
                            && !attacks.suppresses(from, to)
                            && let Some(link) = &mut d.link
                            && let Ok(p) = link.open_checked(&checked, now)
                        {
                            d.agent.handle(now, Input::Packet(&p));
                        }
                    });
                }
                None => {
                    if overheard {
                        let (wire, len) = packet.encode();
                        attacks.overhear(now, from, &wire[..len]);
                    }
                    channel.broadcast(from, |to| {
                        let d = &mut ders[to];
                        if d.online() && !attacks.suppresses(from, to) {
                            d.agent.handle(now, Input::Packet(&packet));
                        }
                    });
                }
            }
        }
        self.outbox = outbox;
    }

    /// The grid's step from `t` with the commands held, and the attackers' devices on the bus
    /// drawing their power as a current `P/v_ref`.
    #[inline]
    pub(super) fn step_grid(&mut self, now: Instant) -> Result<(), GridError> {
        if self.terminals.is_empty() {
            return self.grid.step(&self.injections);
        }
        let n = self.injections.len();
        let v_ref = self.scenario.grid.v_ref;
        self.terminals[..n].copy_from_slice(&self.injections);
        let devices = &mut self.terminals[n..];
        self.attacks.bus_power(now, devices);
        for i in devices {
            *i = -*i / v_ref;
        }
        self.grid.step(&self.terminals)
    }

    /// The attackers' datagrams of the step: opened by the receiving DER's end of the
    /// authenticated data plane, or decoded as they are when there is none.
    #[inline]
    pub(super) fn injections(&mut self, now: Instant) {
        if self.attacks.is_empty() {
            return;
        }
        let (ders, injected) = (&mut self.ders, &mut self.injected);
        self.attacks.inject(now, &mut self.injections_out);
        self.channel.deliver(&mut self.injections_out, |to, wire| {
            let d = &mut ders[to];
            if !d.online() {
                return;
            }
            *injected += 1;
            let packet = match &mut d.link {
                Some(link) => link.open(wire, now).ok(),
                None => Packet::decode(wire),
            };
            if let Some(p) = packet {
                d.agent.handle(now, Input::Packet(&p));
            }
        });
    }
}

/// Adds `id` to the sorted set `ids`.
fn insert_sorted(ids: &mut Vec<u32>, id: u32) {
    if let Err(at) = ids.binary_search(&id) {
        ids.insert(at, id);
    }
}
