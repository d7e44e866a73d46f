//! An insider: a compromised DER that holds valid keys and biases the consensus state it
//! gossips under its own name (the authenticated data plane cannot tell).
//!
//! `[[event]] kind = "insider"` with `der` (the compromised DER), `v_bias` [V] and/or
//! `i_bias` [A] added to its v̄ and ī/α, optionally `ramp` [s] (the bias grows from zero over
//! that time) and `until` [s]. The defence is resilient consensus (`[security] trim`, W-MSR)
//! with the plausibility check (`[security] plausibility`) that flags it.

use super::bias::Bias;
use super::{Attack, Env};
use crate::scenario::{Fields, ScenarioError};
use sdmg_agent::Packet;

/// A validated `kind = "insider"` event.
#[derive(Clone, Debug, PartialEq)]
pub struct Insider {
    /// The compromised DER, by index.
    pub der: usize,
    /// What it adds to its own state.
    pub bias: Bias,
    /// When it stops [s]; `None`: never.
    pub until: Option<f64>,
}

impl Insider {
    pub(crate) fn parse(at: f64, f: &Fields<'_>) -> Result<Insider, ScenarioError> {
        let der = f.req_der(
            "der",
            "an insider event needs the id of the compromised DER",
        )?;
        let bias = Bias::parse(f, "an insider event")?;
        Ok(Insider {
            der,
            bias,
            until: f.later_than("until", "at", at)?,
        })
    }

    pub(crate) fn build(&self, at: f64, _env: &Env<'_>) -> Corrupt {
        Corrupt {
            spec: self.clone(),
            start: at,
            until: self.until.unwrap_or(f64::INFINITY),
        }
    }
}

/// A running insider.
#[derive(Clone, Debug)]
pub struct Corrupt {
    spec: Insider,
    start: f64,
    until: f64,
}

impl Attack for Corrupt {
    fn tampers(&self) -> bool {
        true
    }

    fn outgoing(&mut self, t: f64, from: usize, packet: &mut Packet) {
        if from != self.spec.der || t < self.start || t >= self.until {
            return;
        }
        if let Packet::Gossip(g) = packet {
            self.spec.bias.apply(self.start, t, g);
        }
    }
}
