//! An insider: a compromised DER that holds valid keys and lies under its own name, where the
//! authenticated data plane cannot tell: in the consensus state it gossips, and in what it
//! claims on power talk.
//!
//! `[[event]] kind = "insider"` with `der` (the compromised DER), `until` [s], and at least
//! one lie:
//! - gossip: `v_bias` [V] and/or `i_bias` [A] added to its v̄ and ī/α, optionally `ramp` [s]
//!   (the bias grows from zero over that time);
//! - power talk (dynamic policy): `capacity_factor` (it claims that multiple of its P_{u,M})
//!   or `capacity` [W] (it claims that), `claim_links = [ids]` (links that discovery did not
//!   find, e.g. to merge subgraphs) and `deny_links = [ids]` (links it found, to split them),
//!   in the channels that start (at the end of discovery) from `at` until `until`.
//!
//! The defences: resilient consensus (`[security] trim`, W-MSR) with the plausibility check
//! (`[security] plausibility`) that flags it, and power-talk plausibility (`[security]
//! claims`: a claim above its rating capped, a link counted only when both ends claim it).

use super::bias::Bias;
use super::{Attack, AttackKind, Keyed, Env, instant, running};
use crate::keys::{Read, ScenarioError, keys};
use sdmg_agent::Packet;
use sdmg_agent::dvsss::claims::Lie;
use sdmg_agent::time::{Instant, Span};

/// The capacity a compromised DER claims on power talk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Claimed {
    /// This multiple of its true P_{u,M} (`capacity_factor`).
    Factor(f64),
    /// This capacity [W] (`capacity`).
    Watts(f64),
}

/// A validated `kind = "insider"` event.
#[derive(Clone, Debug, PartialEq)]
pub struct Insider {
    /// The compromised DER, by index.
    pub der: usize,
    /// What it adds to its own gossiped state, if anything.
    pub bias: Option<Bias>,
    /// The capacity it claims on power talk; `None`: its own.
    pub capacity: Option<Claimed>,
    /// DERs (by index) it claims links to that discovery did not find.
    pub claim_links: Vec<usize>,
    /// DERs (by index) found by discovery that it claims no link to.
    pub deny_links: Vec<usize>,
    /// When it stops [s]; `None`: never.
    pub until: Option<f64>,
}

keys! {
    /// A compromised DER biasing its own gossip and/or lying on power talk (at least one lie).
    pub(crate) struct InsiderKeys for "insider" {
        /// Time the attack starts [s].
        at;
        /// The compromised DER.
        der: der = "an insider event needs the id of the compromised DER",
        /// Added to its own voltage estimate v̄ on its gossip [V].
        v_bias: finite("V"),
        /// Added to its own per-unit current estimate ī/α on its gossip [A].
        i_bias: finite("A"),
        /// The bias grows linearly from zero over this time [s]; needs a bias.
        ramp: non_negative("s"),
        /// On power talk it claims this multiple of its capacity P_{u,M}; not with `capacity`.
        capacity_factor: non_negative(""),
        /// On power talk it claims this capacity [W]; not with `capacity_factor`.
        capacity: non_negative("W"),
        /// DER ids it claims wireless links to on power talk (not itself, no repeats).
        claim_links: ders,
        /// DER ids it claims no link to on power talk (not itself, none in claim_links).
        deny_links: ders,
        /// When it stops [s], later than `at`. Default the end of the run.
        until: later(at),
    }
    examples [
        "der = 1\nv_bias = 25",
        "der = 1\ni_bias = 1\nramp = 2\ncapacity_factor = 2\nclaim_links = [2]\nuntil = 30",
        "der = 2\ncapacity = 9000\ndeny_links = [1]",
    ]
}

impl Keyed for Insider {
    type Keys = InsiderKeys;

    fn keys(&self) -> InsiderKeys {
        let (capacity_factor, capacity) = match self.capacity {
            None => (None, None),
            Some(Claimed::Factor(k)) => (Some(k), None),
            Some(Claimed::Watts(w)) => (None, Some(w)),
        };
        let list = |l: &[usize]| (!l.is_empty()).then(|| l.to_vec());
        InsiderKeys {
            der: self.der,
            v_bias: self.bias.map(|b| b.v),
            i_bias: self.bias.map(|b| b.i),
            ramp: self.bias.map(|b| b.ramp),
            capacity_factor,
            capacity,
            claim_links: list(&self.claim_links),
            deny_links: list(&self.deny_links),
            until: self.until,
        }
    }
}

impl AttackKind for Insider {
    type Runtime = Corrupt;

    fn parse(k: &Read<'_, InsiderKeys>) -> Result<Insider, ScenarioError> {
        let der = k.der()?;
        let bias =
            Bias::from_keys(k.v_bias()?, k.i_bias()?, k.ramp()?).map_err(|m| k.err("ramp", m))?;
        let factor = k.capacity_factor()?;
        let watts = k.capacity()?;
        let capacity = match (factor, watts) {
            (Some(_), Some(_)) => {
                return Err(k.err(
                    "capacity",
                    "give either `capacity_factor` (a multiple of its capacity) or `capacity` \
                     [W], not both"
                        .to_owned(),
                ));
            }
            (Some(x), None) => Some(Claimed::Factor(x)),
            (None, Some(w)) => Some(Claimed::Watts(w)),
            (None, None) => None,
        };
        let links = |key: &'static str, list: Option<Vec<usize>>| {
            let list = list.unwrap_or_default();
            if list.contains(&der) {
                return Err(k.err(
                    key,
                    format!("lists the insider, DER {}, itself", k.der_id(der)),
                ));
            }
            Ok(list)
        };
        let claim_links = links("claim_links", k.claim_links()?)?;
        let deny_links = links("deny_links", k.deny_links()?)?;
        if let Some(&both) = claim_links.iter().find(|j| deny_links.contains(j)) {
            return Err(k.err(
                "deny_links",
                format!(
                    "DER {} is in both claim_links and deny_links",
                    k.der_id(both)
                ),
            ));
        }
        if bias.is_none() && capacity.is_none() && claim_links.is_empty() && deny_links.is_empty() {
            return Err(k.missing(
                "v_bias",
                "an insider event needs a lie: a non-zero `v_bias` [V] and/or `i_bias` [A] on \
                 its gossip, or on power talk `capacity_factor`, `capacity` [W], \
                 `claim_links` or `deny_links`",
            ));
        }
        Ok(Insider {
            der,
            bias,
            capacity,
            claim_links,
            deny_links,
            until: k.until()?,
        })
    }

    fn build(&self, at: Instant, env: &Env<'_>) -> Corrupt {
        let ids = |list: &[usize]| list.iter().map(|&j| env.ids[j]).collect();
        let lies =
            self.capacity.is_some() || !self.claim_links.is_empty() || !self.deny_links.is_empty();
        Corrupt {
            spec: self.clone(),
            start: at,
            until: instant(self.until),
            discovery: env.discovery,
            lie: lies.then(|| Lie {
                capacity: None,
                claim_links: ids(&self.claim_links),
                deny_links: ids(&self.deny_links),
            }),
        }
    }
}

/// A running insider.
#[derive(Clone, Debug)]
pub struct Corrupt {
    spec: Insider,
    start: Instant,
    until: Option<Instant>,
    /// T^d: a period's channel starts this long after the period.
    discovery: Span,
    /// Its power-talk claims but the capacity (which follows the true one), if it lies there.
    lie: Option<Lie>,
}

impl Attack for Corrupt {
    fn tampers(&self) -> bool {
        self.spec.bias.is_some()
    }

    fn outgoing(&mut self, now: Instant, from: usize, packet: &mut Packet) {
        if from != self.spec.der || !running(now, self.start, self.until) {
            return;
        }
        if let (Packet::Gossip(g), Some(bias)) = (packet, &self.spec.bias) {
            bias.apply(now.span_since(self.start), g);
        }
    }

    fn power_talk(&self, period_start: Instant, der: usize, capacity: f64) -> Option<Lie> {
        let channel = period_start + self.discovery;
        if der != self.spec.der || !running(channel, self.start, self.until) {
            return None;
        }
        let mut lie = self.lie.clone()?;
        lie.capacity = self.spec.capacity.map(|c| match c {
            Claimed::Factor(k) => k * capacity,
            Claimed::Watts(w) => w,
        });
        Some(lie)
    }
}
