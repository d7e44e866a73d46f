//! The bias that a forger ([`super::forge`]) or an insider ([`super::insider`]) adds to a
//! consensus state: `v_bias` [V] and `i_bias` [A], grown in from zero over `ramp` [s].

use sdmg_agent::Gossip;
use sdmg_agent::time::Span;

/// Biases on a gossiped state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bias {
    /// Added to v̄ [V].
    pub v: f64,
    /// Added to ī/α [A].
    pub i: f64,
    /// Time over which the bias grows from zero [s]; 0: at once.
    pub ramp: f64,
}

impl Bias {
    /// The bias of `v_bias`, `i_bias` and `ramp` as read, or `None` when both biases are
    /// absent or zero; `Err` when a `ramp` then has nothing to ramp (the message, at `ramp`).
    pub(crate) fn from_keys(
        v: Option<f64>,
        i: Option<f64>,
        ramp: Option<f64>,
    ) -> Result<Option<Bias>, String> {
        let (v, i) = (v.unwrap_or(0.0), i.unwrap_or(0.0));
        if v == 0.0 && i == 0.0 {
            if ramp.is_some() {
                return Err(
                    "ramps a bias in: give a non-zero `v_bias` [V] and/or `i_bias` [A]".to_owned(),
                );
            }
            return Ok(None);
        }
        Ok(Some(Bias {
            v,
            i,
            ramp: ramp.unwrap_or(0.0),
        }))
    }

    /// Adds the bias to `g`, `elapsed` after the attack started.
    pub fn apply(&self, elapsed: Span, g: &mut Gossip) {
        let k = if self.ramp > 0.0 {
            (elapsed.secs() / self.ramp).clamp(0.0, 1.0)
        } else {
            1.0
        };
        g.v_bar += k * self.v;
        g.i_bar_pu += k * self.i;
    }
}
