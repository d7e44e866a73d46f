//! One DER of the run as the world keeps it: its agent, and where it stands on the bus, in the
//! power-talk channel and in the period's averages.

use super::*;

/// Where a DER stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Presence {
    Online,
    Offline,
}

/// One DER of the run. Its current u_j is not here: the grid takes every DER's current as
/// one slice ([`World::injections`](super::World)).
pub(super) struct Der {
    /// Its id in the scenario.
    pub id: u32,
    /// Its bus, an index into the grid's buses.
    pub bus: usize,
    /// Its controller.
    pub agent: Agent,
    pub presence: Presence,
    /// P_{u,M}, its capacity in the running period [W].
    pub capacity: f64,
    /// It started the awaited period's power-talk channel (it was online at the period's
    /// start) and has not tripped before deciding: its decision is awaited.
    pub member: bool,
    /// Its last DVSSS decision ([`Output::Decision`]).
    pub outcome: Option<Box<Outcome>>,
    /// Sum of its current over the averaging window before a period's end [A·steps].
    pub current_sum: f64,
    /// Its end of the authenticated data plane (`[security] authentication`).
    pub link: Option<SecureLink>,
}

impl Der {
    pub fn online(&self) -> bool {
        self.presence == Presence::Online
    }

    /// Its converter mode: off the bus, or its agent's role.
    pub fn mode(&self) -> DerMode {
        match (self.online(), self.agent.mode()) {
            (false, _) => DerMode::Off,
            (true, Mode::Csc) => DerMode::Csc,
            (true, Mode::Vsc) => DerMode::Vsc,
        }
    }

    /// Online and a voltage source.
    pub fn online_vsc(&self) -> bool {
        self.online() && self.agent.mode() == Mode::Vsc
    }
}
