//! Bus-side interference (attacker (b)): an outsider's device on a bus of the DC grid whose
//! power follows a pattern that disturbs or imitates power-talk symbols. Power talk is bits
//! on the bus voltage (a DER's symbol is a current step `±a^pt/r_u`, about 494 W in the case
//! study), so any load that steps its power by that much at the symbol rate speaks on the
//! channel too; no key is needed to be heard.
//!
//! `[[event]] kind = "interference"` with `bus` (the bus it is connected to), `power` [W]
//! (the modulation amplitude: it draws `+power` or `−power`, a device that can also inject,
//! e.g. a battery converter; a plain load drawing `base ± power` is the same plus a constant
//! that the droop and the secondary control absorb), `pattern` and optionally `until` [s]:
//!
//! - `"noise"`: a random sign every symbol period `T^pt` from `at` on, drawn from the
//!   scenario's seed (its own stream, [`Purpose::Interference`]);
//! - `"collide"`: the same, but only while a power-talk channel runs (from the main round's
//!   first slot to the end of its worst case, every period): the same damage to the channel
//!   with less energy, and nothing the control loops notice outside it;
//! - `"imitate"`: in every period, a well-formed claim (preamble, capacity, CRC-8 over id and
//!   capacity: the format is public) in the name of DER `der` with capacity `capacity` [W],
//!   sent in that DER's slot of the main round (the schedule is public too). Alone in the
//!   slot (its DER off the bus) every DER decodes it as that DER's claim; over the DER's own
//!   claim the two frames add up and neither is decoded. When the claims carry a tag
//!   (`[security] frame_tag`) the device knows its length, not the key: it sends zeros in
//!   its place, and every DER refuses the claim.
//!
//! The world draws the device's power as a current `power/v_ref` from its bus
//! ([`Attack::bus_power`]). Without a power-talk channel (the static policy, or the paper
//! protocol, whose timing differs) `collide` and `imitate` stay idle.

use super::{Attack, AttackKind, Keyed, ChannelTiming, Env, instant, running};
use crate::keys::{Read, ScenarioError, choice, keys};
use crate::rng::{Purpose, stream};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sdmg_agent::powertalk::bits::Bits;
use sdmg_agent::powertalk::capacity::WIDE_MAX_WATTS;
use sdmg_agent::powertalk::resilient::frames::Claim;
use sdmg_agent::time::{Instant, Span};

/// What the device's power follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pattern {
    /// A random sign each symbol period, all the time.
    Noise,
    /// A random sign each symbol period, while the power-talk channel runs.
    Collide,
    /// A claim in the name of `der` (index) with `capacity` [W], every period.
    Imitate { der: usize, capacity: f64 },
}

/// A validated `kind = "interference"` event.
#[derive(Clone, Debug, PartialEq)]
pub struct Interference {
    /// The bus it is connected to, by index.
    pub bus: usize,
    /// The modulation amplitude [W].
    pub power: f64,
    pub pattern: Pattern,
    /// When it stops [s]; `None`: never.
    pub until: Option<f64>,
}

pub(crate) const PATTERNS: [&str; 3] = ["noise", "collide", "imitate"];

choice!(
    /// The `pattern` values.
    pub(crate) Patterns = &PATTERNS,
    None::<&str>
);

keys! {
    /// A device on a bus modulating its power against power talk.
    pub(crate) struct InterferenceKeys for "interference" {
        /// Time the device starts [s].
        at;
        /// The bus the attacker's device is connected to ("bus" for the implicit single bus).
        bus: bus = "an interference event needs the id of the bus its device is connected to",
        /// Modulation amplitude [W]: the device draws +power or −power as a current
        /// power/v_ref.
        power: positive("W") = "an interference event needs its modulation amplitude `power` \
             in W (a power-talk symbol is about v_ref·a^pt/r_d, 494 W in the case study)",
        /// "noise": a random sign every symbol period; "collide": the same, only while a
        /// power-talk channel runs; "imitate": a forged claim frame in the name of `der` with
        /// `capacity`.
        pattern: choice(Patterns) = "an interference event needs a `pattern`: \"noise\", \
             \"collide\" or \"imitate\"",
        /// pattern = "imitate": the DER in whose name the forged claim is sent.
        der: der,
        /// pattern = "imitate": the capacity the forged claim carries [W], at most 1e6.
        #[schemars(range(max = WIDE_MAX_WATTS))]
        capacity: positive("W"),
        /// When it stops [s], later than `at`. Default the end of the run.
        until: later(at),
    }
    examples [
        "bus = \"bus\"\npower = 400\npattern = \"noise\"",
        "bus = \"bus\"\npower = 400\npattern = \"collide\"\nuntil = 5",
        "bus = \"bus\"\npower = 400\npattern = \"imitate\"\nder = 2\ncapacity = 3500\nuntil = 5",
    ]
}

impl Keyed for Interference {
    type Keys = InterferenceKeys;

    fn keys(&self) -> InterferenceKeys {
        let (pattern, der, capacity) = match self.pattern {
            Pattern::Noise => ("noise", None, None),
            Pattern::Collide => ("collide", None, None),
            Pattern::Imitate { der, capacity } => ("imitate", Some(der), Some(capacity)),
        };
        InterferenceKeys {
            bus: self.bus,
            power: self.power,
            pattern,
            der,
            capacity,
            until: self.until,
        }
    }
}

impl AttackKind for Interference {
    type Runtime = Interferer;

    fn parse(k: &Read<'_, InterferenceKeys>) -> Result<Interference, ScenarioError> {
        let bus = k.bus()?;
        let power = k.power()?;
        let pattern = match k.pattern()? {
            "noise" => Pattern::Noise,
            "collide" => Pattern::Collide,
            _ => {
                // `der` and `capacity` belong to an imitating device only: read (and so
                // taken) only then.
                let der = k.der()?.ok_or_else(|| {
                    k.missing(
                        "der",
                        "an imitating interference needs the id of the DER whose claim it forges",
                    )
                })?;
                let capacity = k.capacity()?.ok_or_else(|| {
                    k.missing(
                        "capacity",
                        "an imitating interference needs the capacity in W its forged claim carries",
                    )
                })?;
                if capacity > WIDE_MAX_WATTS {
                    return Err(k.err(
                        "capacity",
                        format!(
                            "a claim carries at most {WIDE_MAX_WATTS} W (12-bit log scale), \
                             got {capacity}"
                        ),
                    ));
                }
                Pattern::Imitate { der, capacity }
            }
        };
        Ok(Interference {
            bus,
            power,
            pattern,
            until: k.until()?,
        })
    }

    fn build(&self, at: Instant, env: &Env<'_>) -> Interferer {
        let frame = match self.pattern {
            // The id and capacity were validated with the scenario (ids ≤ 255, capacity in
            // the claim's range); a claim that cannot be encoded leaves the device idle.
            Pattern::Imitate { der, capacity } => Claim::new(env.ids[der], capacity).ok().map(|c| {
                // The claim as sent in its DER's slot, with a tag of zeros where the DERs'
                // claims carry one (the device has no key).
                let mut bits = c.encode_in_slot();
                bits.push_uint(0, env.ptch.map_or(0, |p| p.tag_bits));
                bits
            }),
            _ => None,
        };
        // The target's slot of the main round: its rank among the commissioned ids.
        let slot = match self.pattern {
            Pattern::Imitate { der, .. } => env.ids.iter().filter(|&&id| id < env.ids[der]).count(),
            _ => 0,
        };
        Interferer {
            bus: self.bus,
            power: self.power,
            pattern: self.pattern,
            start: at,
            until: instant(self.until),
            symbol: env.symbol,
            tertiary: env.tertiary_period,
            ptch: env.ptch,
            rng: stream(env.seed, Purpose::Interference, env.index as u64),
            drawn: None,
            sign: 1.0,
            frame,
            slot,
        }
    }
}

/// A running interferer.
#[derive(Clone, Debug)]
pub struct Interferer {
    bus: usize,
    power: f64,
    pattern: Pattern,
    start: Instant,
    until: Option<Instant>,
    /// T^pt.
    symbol: Span,
    /// T^tc.
    tertiary: Span,
    ptch: Option<ChannelTiming>,
    rng: ChaCha8Rng,
    /// The symbol (period, index) whose sign was drawn last.
    drawn: Option<(u64, u64)>,
    sign: f64,
    /// The forged claim's symbols (`imitate`).
    frame: Option<Bits>,
    /// The slot of the main round the forged claim is sent in, its DER's (`imitate`).
    slot: usize,
}

impl Interferer {
    /// A random ±1 for symbol `key`, drawn once per symbol.
    fn random_sign(&mut self, key: (u64, u64)) -> f64 {
        if self.drawn != Some(key) {
            self.drawn = Some(key);
            self.sign = if self.rng.random::<bool>() { 1.0 } else { -1.0 };
        }
        self.sign
    }

    /// The start of `now`'s tertiary period k, and k.
    fn period_of(&self, now: Instant) -> (u64, Instant) {
        let k = now.nanos() / self.tertiary.nanos();
        (k, Instant::ZERO + self.tertiary * k)
    }

    /// The tertiary period of `now` and the time since the main round's first slot in it,
    /// when a channel runs.
    fn in_channel(&self, now: Instant) -> Option<(u64, Span)> {
        let ptch = self.ptch?;
        let (k, start) = self.period_of(now);
        let first_slot = start + ptch.start;
        (now >= first_slot).then(|| (k, now.span_since(first_slot)))
    }
}

impl Attack for Interferer {
    fn bus(&self) -> Option<usize> {
        Some(self.bus)
    }

    fn bus_power(&mut self, now: Instant) -> f64 {
        if !running(now, self.start, self.until) {
            return 0.0;
        }
        // +1 raises the bus as a DER's `1` symbol does: the device injects.
        let level = match self.pattern {
            Pattern::Noise => {
                let n = now.span_since(self.start).whole(self.symbol);
                self.random_sign((0, n))
            }
            Pattern::Collide => match self.in_channel(now) {
                Some((k, since)) if self.ptch.is_some_and(|p| since < p.length) => {
                    let n = since.whole(self.symbol);
                    self.random_sign((k, n))
                }
                _ => 0.0,
            },
            Pattern::Imitate { .. } => {
                let (Some((k, since)), Some(frame)) = (self.in_channel(now), &self.frame) else {
                    return 0.0;
                };
                // Only a claim that starts after the attack does: in its DER's slot.
                let Some(ptch) = self.ptch else {
                    return 0.0;
                };
                let offset = ptch.claim_slot.times(self.slot);
                let slot_start = Instant::ZERO + self.tertiary * k + ptch.start + offset;
                if slot_start < self.start || since < offset {
                    return 0.0;
                }
                // The DERs' bursts start on their sample grid, as these instants do.
                let n = (since - offset).whole(self.symbol) as usize;
                match frame.get(n) {
                    Some(true) => 1.0,
                    Some(false) => -1.0,
                    None => 0.0,
                }
            }
        };
        -level * self.power
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{EventKind, Scenario};

    /// One DER on the implicit bus "bus", then an interference event from line 6 on.
    const HEAD: &str = "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 3000\n[[event]]\n\
                        at = 1\nkind = \"interference\"\n"; // lines 1-7

    /// The scenario's error for the event `keys` (from line 8): its line, key and message.
    #[track_caller]
    fn refused(keys: &str) -> (Option<usize>, Option<String>, String) {
        match Scenario::from_toml_str(&format!("{HEAD}{keys}"), "s.toml") {
            Ok(_) => panic!("accepted:\n{keys}"),
            Err(e) => (e.line(), e.key().map(str::to_owned), e.to_string()),
        }
    }

    #[track_caller]
    fn assert_refused(keys: &str, line: usize, key: &str, needles: &[&str]) {
        let (l, k, shown) = refused(keys);
        assert_eq!((l, k.as_deref()), (Some(line), Some(key)), "{shown}");
        assert!(!shown.contains('\n'), "{shown}");
        for needle in needles {
            assert!(shown.contains(needle), "`{needle}` not in `{shown}`");
        }
    }

    #[test]
    fn parses_each_pattern() {
        let keys = "bus = \"bus\"\npower = 50\npattern = \"collide\"\nuntil = 30\n";
        let s = Scenario::from_toml_str(&format!("{HEAD}{keys}"), "s.toml").unwrap();
        let EventKind::Attack(super::super::Spec::Interference(i)) = &s.events[0].kind else {
            panic!("{:?}", s.events[0].kind);
        };
        assert_eq!(
            *i,
            Interference {
                bus: 0,
                power: 50.0,
                pattern: Pattern::Collide,
                until: Some(30.0),
            }
        );
        let keys = "bus = \"bus\"\npower = 500\npattern = \"imitate\"\nder = 1\ncapacity = 9e3\n";
        let s = Scenario::from_toml_str(&format!("{HEAD}{keys}"), "s.toml").unwrap();
        let EventKind::Attack(spec) = &s.events[0].kind else {
            panic!("{:?}", s.events[0].kind);
        };
        assert_eq!(spec.kind(), "interference");
    }

    #[test]
    fn refuses_bad_keys_naming_line_and_key() {
        assert_refused(
            "power = 5\npattern = \"noise\"\n",
            5,
            "event.bus",
            &["missing", "bus"],
        );
        assert_refused(
            "bus = \"b2\"\npower = 5\npattern = \"noise\"\n",
            8,
            "event.bus",
            &["unknown bus \"b2\"", "single bus \"bus\""],
        );
        assert_refused(
            "bus = 3\npower = 5\npattern = \"noise\"\n",
            8,
            "event.bus",
            &["a bus id"],
        );
        assert_refused(
            "bus = \"bus\"\npattern = \"noise\"\n",
            5,
            "event.power",
            &["missing", "494 W"],
        );
        assert_refused(
            "bus = \"bus\"\npower = -5\npattern = \"noise\"\n",
            9,
            "event.power",
            &["-5"],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\n",
            5,
            "event.pattern",
            &["missing", "\"imitate\""],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\npattern = \"sweep\"\n",
            10,
            "event.pattern",
            &["unknown value \"sweep\"", "`noise`, `collide`, `imitate`"],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\npattern = \"imitate\"\ncapacity = 9e3\n",
            5,
            "event.der",
            &["missing", "forges"],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\npattern = \"imitate\"\nder = 7\ncapacity = 9e3\n",
            11,
            "event.der",
            &["7"],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\npattern = \"imitate\"\nder = 1\n",
            5,
            "event.capacity",
            &["missing"],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\npattern = \"imitate\"\nder = 1\ncapacity = 2e6\n",
            12,
            "event.capacity",
            &["at most 1000000 W"],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\npattern = \"noise\"\nder = 1\n",
            11,
            "event.der",
            &[
                "does not belong to a kind = \"interference\" event",
                "pattern",
            ],
        );
        assert_refused(
            "bus = \"bus\"\npower = 5\npattern = \"noise\"\nuntil = 0.5\n",
            11,
            "event.until",
            &["at"],
        );
    }

    fn env<'a>(ids: &'a [u32], positions: &'a [[f64; 2]]) -> Env<'a> {
        Env {
            positions,
            ids,
            secondary_period: Span::from_secs(0.01),
            tertiary_period: Span::from_secs(20.0),
            discovery: Span::from_secs(10.0),
            range: 175.0,
            authenticated: false,
            symbol: Span::from_secs(0.01),
            ptch: Some(ChannelTiming {
                start: Span::from_secs(10.12),
                length: Span::from_secs(9.5),
                claim_slot: Span::from_secs(0.2628),
                tag_bits: 0,
            }),
            seed: 1,
            index: 0,
        }
    }

    /// The instant `secs` [s].
    fn s(secs: f64) -> Instant {
        Instant::from_secs(secs)
    }

    fn interferer(pattern: Pattern) -> Interferer {
        interferer_from(5.0, pattern)
    }

    fn interferer_from(at: f64, pattern: Pattern) -> Interferer {
        let ids = [1, 2];
        let positions = [[0.0, 0.0]; 2];
        Interference {
            bus: 0,
            power: 500.0,
            pattern,
            until: Some(50.0),
        }
        .build(Instant::from_secs(at), &env(&ids, &positions))
    }

    #[test]
    fn noise_is_a_random_sign_held_for_a_symbol() {
        let mut a = interferer(Pattern::Noise);
        assert_eq!(a.bus(), Some(0));
        assert_eq!(a.bus_power(s(4.99)), 0.0);
        assert_eq!(a.bus_power(s(50.0)), 0.0);
        let symbols: Vec<f64> = (0..200)
            .map(|n| a.bus_power(s(5.0 + 0.01 * n as f64 + 0.004)))
            .collect();
        assert!(symbols.iter().all(|p| p.abs() == 500.0));
        let ups = symbols.iter().filter(|p| **p > 0.0).count();
        assert!((70..130).contains(&ups), "{ups} of 200");
        // Held within a symbol; the same seed draws the same signs.
        let mut b = interferer(Pattern::Noise);
        for (n, &p) in symbols.iter().enumerate() {
            let t = 5.0 + 0.01 * n as f64;
            assert_eq!(b.bus_power(s(t + 0.001)), b.bus_power(s(t + 0.009)));
            assert_eq!(b.bus_power(s(t + 0.009)), p);
        }
    }

    #[test]
    fn collide_is_on_only_while_the_channel_runs() {
        let mut a = interferer(Pattern::Collide);
        assert_eq!(a.bus_power(s(10.0)), 0.0);
        assert_eq!(a.bus_power(s(30.11)), 0.0);
        assert_eq!(a.bus_power(s(10.12 + 9.51)), 0.0);
        assert_eq!(a.bus_power(s(30.13)).abs(), 500.0);
        assert_eq!(a.bus_power(s(19.0)).abs(), 500.0);
    }

    /// DER 2's claim as its own slot (the second, 0.2628 s after t_c0) carries it.
    #[test]
    fn imitate_sends_the_claim_in_its_ders_slot() {
        let mut a = interferer_from(
            15.0,
            Pattern::Imitate {
                der: 1,
                capacity: 9000.0,
            },
        );
        let claim = Claim::new(2, 9000.0).unwrap().encode_in_slot();
        // Period 0's channel starts before the attack: silent.
        assert_eq!(a.bus_power(s(10.125 + 0.2628)), 0.0);
        let slot = 30.12 + 0.2628;
        for (n, bit) in claim.iter().enumerate() {
            let t = slot + 0.01 * n as f64 + 0.005;
            assert_eq!(
                a.bus_power(s(t)),
                if bit { -500.0 } else { 500.0 },
                "symbol {n}"
            );
        }
        assert_eq!(a.bus_power(s(slot + 0.22 + 0.001)), 0.0);
        assert_eq!(a.bus_power(s(slot - 0.001)), 0.0);
        assert_eq!(a.bus_power(s(30.125)), 0.0, "DER 1's slot");
    }
}
