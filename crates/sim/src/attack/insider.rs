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
use super::{Attack, Env, instant, running};
use crate::keys::{Keys, ScenarioError};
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

impl Insider {
    pub(crate) fn parse(at: f64, f: &dyn Keys) -> Result<Insider, ScenarioError> {
        let der = f.req_der(
            "der",
            "an insider event needs the id of the compromised DER",
        )?;
        let bias = Bias::parse_optional(f)?;
        let factor = f.non_negative("capacity_factor", "")?;
        let watts = f.non_negative("capacity", "W")?;
        let capacity = match (factor, watts) {
            (Some(_), Some(_)) => {
                return Err(f.err(
                    "capacity",
                    "give either `capacity_factor` (a multiple of its capacity) or `capacity` \
                     [W], not both"
                        .to_owned(),
                ));
            }
            (Some(k), None) => Some(Claimed::Factor(k)),
            (None, Some(w)) => Some(Claimed::Watts(w)),
            (None, None) => None,
        };
        let links = |key: &'static str| -> Result<Vec<usize>, ScenarioError> {
            let list = f.ders(key)?.unwrap_or_default();
            if list.contains(&der) {
                return Err(f.err(
                    key,
                    format!("lists the insider, DER {}, itself", f.der_id(der)),
                ));
            }
            Ok(list)
        };
        let claim_links = links("claim_links")?;
        let deny_links = links("deny_links")?;
        if let Some(&both) = claim_links.iter().find(|j| deny_links.contains(j)) {
            return Err(f.err(
                "deny_links",
                format!(
                    "DER {} is in both claim_links and deny_links",
                    f.der_id(both)
                ),
            ));
        }
        if bias.is_none() && capacity.is_none() && claim_links.is_empty() && deny_links.is_empty() {
            return Err(f.missing(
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
            until: f.later_than("until", "at", at)?,
        })
    }

    pub(crate) fn build(&self, at: Instant, env: &Env<'_>) -> Corrupt {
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
