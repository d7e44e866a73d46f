//! False data injection: an outsider's radio sends gossip packets in the name of DER `der`,
//! carrying the consensus state it last overheard plus a bias.
//!
//! `[[event]] kind = "forge"` with `der` (the DER impersonated), `v_bias` [V] and/or `i_bias`
//! [A] added to the voltage and per-unit current estimates, optionally `ramp` [s] (the bias
//! grows linearly from zero over that time: a slow attack that a threshold on jumps misses),
//! `until` [s], `period` [s] (how often it sends; the secondary period T^sc by default),
//! `position` [m] and `range` [m] of its radio (the impersonated DER's position and the
//! wireless range by default). Each packet copies the last gossip overheard from `der` (or,
//! before any, from any DER); on an authenticated data plane it carries a counter one above
//! the last overheard and a tag it cannot compute, so every DER refuses it.

use super::bias::Bias;
use super::{Attack, AttackKind, Keyed, Env, Injection, in_range, instant, running};
use crate::keys::{Read, ScenarioError, keys};
use sdmg_agent::auth::TAG_LEN;
use sdmg_agent::time::Span;
use sdmg_agent::{Gossip, Instant, Packet};

/// A validated `kind = "forge"` event.
#[derive(Clone, Debug, PartialEq)]
pub struct Forge {
    /// The DER impersonated, by index.
    pub der: usize,
    /// What it adds to the copied state.
    pub bias: Bias,
    /// When it stops [s]; `None`: never.
    pub until: Option<f64>,
    /// Interval between forged packets [s]; `None`: T^sc.
    pub period: Option<f64>,
    /// Position of the radio [m]; `None`: the impersonated DER's.
    pub position: Option<[f64; 2]>,
    /// Range of the radio [m]; `None`: the wireless range.
    pub range: Option<f64>,
}

keys! {
    /// False data injection: forged gossip in another DER's name.
    pub(crate) struct ForgeKeys for "forge" {
        /// Time the attack starts [s].
        at;
        /// The DER the forged packets claim to come from.
        der: der = "a forge event needs the id of the DER it impersonates",
        /// Added to the voltage estimate v̄ of the copied gossip [V]. `v_bias` or `i_bias` ≠ 0.
        v_bias: finite("V"),
        /// Added to the per-unit current estimate ī/α of the copied gossip [A].
        i_bias: finite("A"),
        /// The bias grows linearly from zero over this time [s]; needs a bias.
        ramp: non_negative("s"),
        /// When it stops [s], later than `at`. Default the end of the run.
        until: later(at),
        /// Interval between forged packets [s]. Default T^sc.
        period: positive("s"),
        /// Where the attacker's radio is [x, y] [m]. Default the impersonated DER's position.
        position: point,
        /// The attacker's radio range [m]. Default ρ.
        range: positive("m"),
    }
    examples [
        "der = 2\nv_bias = 2",
        "der = 2\ni_bias = -1\nramp = 4\nuntil = 9\nperiod = 0.02\nposition = [5, 5]\nrange = 50",
    ]
}

impl Keyed for Forge {
    type Keys = ForgeKeys;

    fn keys(&self) -> ForgeKeys {
        ForgeKeys {
            der: self.der,
            v_bias: Some(self.bias.v),
            i_bias: Some(self.bias.i),
            ramp: Some(self.bias.ramp),
            until: self.until,
            period: self.period,
            position: self.position,
            range: self.range,
        }
    }
}

impl AttackKind for Forge {
    type Runtime = Forger;

    fn parse(k: &Read<'_, ForgeKeys>) -> Result<Forge, ScenarioError> {
        let der = k.der()?;
        let bias = Bias::from_keys(k.v_bias()?, k.i_bias()?, k.ramp()?)
            .map_err(|m| k.err("ramp", m))?
            .ok_or_else(|| {
                k.missing(
                    "v_bias",
                    "a forge event needs a non-zero `v_bias` [V] and/or `i_bias` [A]",
                )
            })?;
        Ok(Forge {
            der,
            bias,
            until: k.until()?,
            period: k.period()?,
            position: k.position()?,
            range: k.range()?,
        })
    }

    fn build(&self, at: Instant, env: &Env<'_>) -> Forger {
        let position = self.position.unwrap_or(env.positions[self.der]);
        let mut targets = in_range(env, position, self.range.unwrap_or(env.range));
        targets.retain(|&u| u != self.der);
        Forger {
            spec: self.clone(),
            start: at,
            until: instant(self.until),
            period: self.period.map_or(env.secondary_period, Span::period),
            id: env.ids[self.der],
            targets,
            authenticated: env.authenticated,
            next: at,
            base: None,
            counter: 0,
        }
    }
}

/// A running forger.
#[derive(Clone, Debug)]
pub struct Forger {
    spec: Forge,
    start: Instant,
    until: Option<Instant>,
    period: Span,
    /// The impersonated DER's id.
    id: u32,
    /// Receivers in range, by index.
    targets: Vec<usize>,
    authenticated: bool,
    /// When the next packet goes.
    next: Instant,
    /// The last gossip overheard (of the impersonated DER once it has been heard), and
    /// whether it was its own.
    base: Option<(Gossip, bool)>,
    /// The last counter overheard from the impersonated DER.
    counter: u64,
}

impl Attack for Forger {
    fn listens(&self) -> bool {
        true
    }

    fn overhear(&mut self, _now: Instant, from: usize, wire: &[u8]) {
        let body = &wire[..wire.len().min(Packet::MAX_WIRE_SIZE)];
        let Some(Packet::Gossip(g)) = Packet::decode(body) else {
            return;
        };
        let own = from == self.spec.der;
        if own || !self.base.is_some_and(|(_, was_own)| was_own) {
            self.base = Some((g, own));
        }
        if own && self.authenticated && wire.len() >= Packet::MAX_WIRE_SIZE + 16 {
            let c = &wire[Packet::MAX_WIRE_SIZE..Packet::MAX_WIRE_SIZE + 8];
            self.counter = u64::from_le_bytes(c.try_into().expect("8 bytes"));
        }
    }

    fn inject(&mut self, now: Instant, out: &mut Vec<Injection>) {
        if !running(now, self.next, self.until) {
            return;
        }
        // The next send time after `now`, in one step whatever the period.
        self.next = self.next + self.period * (now.span_since(self.next).whole(self.period) + 1);
        let Some((base, _)) = self.base else {
            return;
        };
        let mut forged = Gossip {
            from: self.id,
            ..base
        };
        self.spec
            .bias
            .apply(now.span_since(self.start), &mut forged);
        let forged = Packet::Gossip(forged);
        let (body, n) = forged.encode();
        let mut wire = body[..n].to_vec();
        if self.authenticated {
            // Kerckhoffs: the attacker knows the format (a fresh counter, the present time),
            // not the key.
            self.counter += 1;
            wire.extend_from_slice(&self.counter.to_le_bytes());
            wire.extend_from_slice(&now.nanos().to_le_bytes());
            wire.extend_from_slice(&[0u8; TAG_LEN]);
        }
        for &to in &self.targets {
            out.push(Injection {
                to,
                wire: wire.clone(),
            });
        }
    }
}
