//! The grid events (load steps, trips, joins) applied at their time; the attacks run in the
//! wireless channel ([`crate::attack`]).

use super::*;

impl World {
    /// Applies every scheduled action due at `now` (within half a step).
    pub(super) fn apply_due(&mut self, now: Instant) {
        while let Some((at, kind)) = self.schedule.get(self.next_action) {
            if *at > now + self.half_step {
                break;
            }
            let kind = kind.clone();
            self.next_action += 1;
            let changes_spare = matches!(
                kind,
                EventKind::Load { .. } | EventKind::Trip { .. } | EventKind::Join { .. }
            );
            self.apply(now, kind);
            if changes_spare {
                self.spare.push((now, self.spare_now()));
            }
        }
    }

    pub(super) fn apply(&mut self, now: Instant, kind: EventKind) {
        match kind {
            EventKind::Attack(_) => {}
            EventKind::Load { load, power } => {
                self.load_power[load] = power;
                let r = network::load_resistance(&self.scenario, power);
                // The resistance was validated with the scenario; a failure here would be
                // a bug in the conversion, not bad input.
                self.grid
                    .set_load_resistance(load, r)
                    .expect("validated load resistance");
            }
            EventKind::Trip { der } => {
                self.ders[der].presence = Presence::Offline;
                self.injections[der] = 0.0;
                if !self.ders.iter().any(Der::online) {
                    self.blackouts.push(Blackout {
                        start: now.secs(),
                        end: None,
                    });
                }
                // A DER that trips before deciding is no longer awaited; the others may
                // all have decided already.
                if let Some(k) = self.awaiting
                    && self.ders[der].member
                    && self.ders[der]
                        .outcome
                        .as_ref()
                        .is_none_or(|o| o.period != k)
                {
                    self.ders[der].member = false;
                    self.collect_decisions();
                }
            }
            EventKind::Join { der } => {
                let d = &mut self.ders[der];
                d.presence = Presence::Online;
                if let Some(b) = self.blackouts.last_mut().filter(|b| b.end.is_none()) {
                    b.end = Some(now.secs());
                }
                // A joiner is a current source until the next selection.
                let role = Role {
                    mode: Mode::Csc,
                    capacity: d.capacity,
                    alpha: 0.0,
                    vsc_count: 0,
                };
                d.agent.handle(now, Input::Join(role));
            }
        }
    }
}
