//! What a run reports: the time series, the band and J^sc averages of each period, the
//! divergence check and the summary.

use super::*;

impl World {
    /// A bus voltage beyond ±[`DIVERGED`]·v_ref: the controllers have lost the grid (bad
    /// gains), and what follows would be numbers without physical meaning. `extremes` are the
    /// lowest and highest of the grid's bus voltages now ([`World::track_band`]): the buses are
    /// looked through only when one of them is beyond.
    #[inline]
    pub(super) fn implausible(&self, now: Instant, extremes: [f64; 2]) -> Option<RunError> {
        let limit = DIVERGED * self.scenario.grid.v_ref;
        if extremes[0] >= -limit && extremes[1] <= limit {
            return None;
        }
        let v = self.grid.bus_voltages();
        let b = v.iter().position(|x| x.abs() > limit)?;
        Some(RunError::Diverged {
            time: now.secs(),
            detail: format!(
                "the voltage of bus \"{}\" reached {} V, beyond ±{DIVERGED} × v_ref",
                self.scenario.grid.buses[b].id, v[b]
            ),
        })
    }

    /// Adds the currents of this step to the average that J^sc is taken from.
    #[inline]
    pub(super) fn accumulate_currents(&mut self) {
        for (d, i) in self.ders.iter_mut().zip(&self.injections) {
            d.current_sum += i;
        }
        self.load_sum += self.load_power.iter().sum::<f64>();
        self.averaged += 1;
    }

    /// Widens the running period's bus-voltage band by the voltages now on the buses, and
    /// returns their lowest and highest.
    #[inline]
    pub(super) fn track_band(&mut self) -> [f64; 2] {
        let [lo, hi] = extremes(self.voltages());
        if let Some(p) = self.periods.last_mut() {
            p.v_band = [p.v_band[0].min(lo), p.v_band[1].max(hi)];
        }
        [lo, hi]
    }

    pub(super) fn record(
        &mut self,
        recorder: &mut dyn RowSink,
        now: Instant,
    ) -> std::io::Result<()> {
        for (m, d) in self.mode_row.iter_mut().zip(&self.ders) {
            *m = d.mode();
        }
        recorder.row(
            now.secs(),
            self.grid.bus_voltages(),
            &self.injections,
            &self.mode_row,
        )
    }

    pub(super) fn modes(&self) -> Vec<&'static str> {
        self.ders.iter().map(|d| d.mode().as_str()).collect()
    }

    pub(super) fn summary(&self, end: Instant) -> Summary {
        let s = &*self.scenario;
        let modes = self.modes();
        Summary {
            scenario: s.name.clone(),
            seed: s.seed,
            duration: end.secs(),
            primary_period: s.control.primary_period,
            final_state: Final {
                time: end.secs(),
                bus_voltage: OrderedMap(
                    s.grid
                        .buses
                        .iter()
                        .zip(self.grid.bus_voltages())
                        .map(|(b, &v)| (b.id.clone(), v))
                        .collect(),
                ),
                der_current: OrderedMap(
                    s.ders
                        .iter()
                        .zip(&self.injections)
                        .map(|(d, &i)| (d.id.to_string(), i))
                        .collect(),
                ),
                der_mode: OrderedMap(
                    s.ders
                        .iter()
                        .zip(&modes)
                        .map(|(d, m)| (d.id.to_string(), m.to_string()))
                        .collect(),
                ),
            },
            periods: self.periods.clone(),
            blackouts: self.blackouts.clone(),
            security: self.security_counts(),
            error: None,
        }
    }
}

impl World {
    fn security_counts(&self) -> Option<SecurityCounts> {
        let mut c = SecurityCounts {
            injected: self.injected,
            ..SecurityCounts::default()
        };
        for link in self.ders.iter().filter_map(|d| d.link.as_ref()) {
            let r = link.rejected();
            c.accepted += link.accepted();
            c.malformed += r.malformed;
            c.unknown_sender += r.unknown_sender;
            c.bad_tag += r.bad_tag;
            c.replayed += r.replayed;
        }
        let refused = c.malformed + c.unknown_sender + c.bad_tag + c.replayed;
        (c.injected > 0 || refused > 0).then_some(c)
    }
}

/// The lowest and highest of `v` (NaNs left out), in four independent chains.
#[inline]
fn extremes(v: &[f64]) -> [f64; 2] {
    let mut lo = [f64::INFINITY; 4];
    let mut hi = [f64::NEG_INFINITY; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    for &x in chunks.remainder() {
        lo[0] = lo[0].min(x);
        hi[0] = hi[0].max(x);
    }
    [
        lo[0].min(lo[1]).min(lo[2].min(lo[3])),
        hi[0].max(hi[1]).max(hi[2].max(hi[3])),
    ]
}

#[cfg(test)]
mod tests {
    use super::extremes;

    #[test]
    fn extremes_of_any_length_skip_nans() {
        for n in 1..12 {
            let v: Vec<f64> = (0..n)
                .map(|k| 380.0 + ((k * 7) % 5) as f64 - k as f64)
                .collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(extremes(&v), [lo, hi], "n = {n}");
            let mut with_nan = v.clone();
            with_nan.insert(n / 2, f64::NAN);
            assert_eq!(extremes(&with_nan), [lo, hi], "n = {n}, a NaN");
        }
    }
}
