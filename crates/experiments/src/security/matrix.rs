//! The matrix as data: the attacks (rows) and the defences (columns), one entry each, and what
//! run `r` draws.
//!
//! Adding a row is one entry in [`ATTACKS`] (its name, aim and `[[event]]` TOML), adding a
//! column one entry in [`DEFENCES`] (its `[security]` keys); nothing else changes.
//!
//! Run `r` of every cell draws from its own stream `stream(seed, Purpose::Security, r)`, the
//! same for every row and column (the cells of one run differ only by their attack and their
//! defence), in this order (part of the definition; a test re-derives it):
//! 1. the run seed `next_u64() >> 1` (below 2⁶³, so it can be a scenario `seed`);
//! 2. the target `static[random_range(0..n)]` among the `n` DERs of `[selection] static`;
//! 3. the attack's start `random_range(T^tc..=1.5·T^tc)`, in the second tertiary period.

use rand::{Rng, RngCore};
use sdmg_sim::rng::{Purpose, stream};

/// What an attack aims at, and the threshold past which it reached it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aim {
    /// The attack-free row: no aim.
    None,
    /// Move the bus voltage: at the run's end some bus is more than [`VOLTAGE_AIM`]·v_ref
    /// from v_ref. The end (a settled state, three quarters of a period after the last load
    /// step on the case study) rather than the largest deviation, which load steps and
    /// power-talk channels reach without any attack (the `none` row shows how far).
    Voltage,
    /// Break the proportional sharing: J^sc > [`SHARING_AIM`] at the end of some period.
    Sharing,
}

impl Aim {
    /// As written in `result.json` and the tables.
    pub fn describe(self) -> &'static str {
        match self {
            Aim::None => "none",
            Aim::Voltage => "a bus more than 2 % of v_ref from v_ref at the run's end",
            Aim::Sharing => "J^sc > 1 A at the end of some period",
        }
    }
}

/// The voltage aim: a bus this share of v_ref away from v_ref.
pub const VOLTAGE_AIM: f64 = 0.02;
/// The sharing aim [A].
pub const SHARING_AIM: f64 = 1.0;
/// The forgers' and the insider's voltage bias [V].
pub const V_BIAS: f64 = 25.0;
/// The current forger's bias on the per-unit current estimate [A].
pub const I_BIAS: f64 = 5.0;
/// The power-talk insider claims this many times its capacity.
pub const CAPACITY_FACTOR: f64 = 4.0;
/// The interfering device's symbol power [W]: a tenth of a case-study DER's symbol (494 W),
/// enough to spoil claims (docs/security.md, "Bus-side interference").
pub const INTERFERENCE_POWER: f64 = 50.0;
/// The replayer records from `RECORD.0·T^tc` to `RECORD.1·T^tc` (5 to 9 s on the case
/// study, inside the first period) and replays from the run's start time.
pub const RECORD: (f64, f64) = (0.25, 0.45);
/// The attack starts `random_range(START.0·T^tc..=START.1·T^tc)`.
pub const START: (f64, f64) = (1.0, 1.5);

/// What an attack's events are made of in run `r`.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The target's id (the DER jammed, impersonated or compromised).
    pub target: u32,
    /// The id of the target's bus (where the interfering device sits).
    pub bus: String,
    /// Its position [m].
    pub position: [f64; 2],
    /// The jammer's radius [m] ([`jam_radius`]).
    pub jam_radius: f64,
    /// When the attack starts [s].
    pub start: f64,
    /// T^tc [s]
    pub tertiary_period: f64,
}

/// A row: an attack.
#[derive(Clone, Copy, Debug)]
pub struct AttackRow {
    /// Its name in the tables and file names.
    pub name: &'static str,
    /// What it does, in words.
    pub what: &'static str,
    pub aim: Aim,
    /// Its `[[event]]` tables (TOML), added to the scenario without its own attacks.
    pub events: fn(&Setting) -> String,
}

/// The attacks, attack-free first.
pub const ATTACKS: [AttackRow; 8] = [
    AttackRow {
        name: "none",
        what: "no attack (the scenario's own attack events removed; its grid events kept)",
        aim: Aim::None,
        events: |_| String::new(),
    },
    AttackRow {
        name: "jam",
        what: "a constant jammer centred on the target, radius half the distance to its nearest \
               other DER (at most ρ/3)",
        aim: Aim::Sharing,
        events: |s| {
            format!(
                "[[event]]\nat = {}\nkind = \"jam\"\ncenter = [{}, {}]\nradius = {}\n",
                toml_f(s.start),
                toml_f(s.position[0]),
                toml_f(s.position[1]),
                toml_f(s.jam_radius)
            )
        },
    },
    AttackRow {
        name: "forge-v",
        what: "forged gossip in the target's name, v_bias = 25 V",
        aim: Aim::Voltage,
        events: |s| forge(s, "v_bias", V_BIAS),
    },
    AttackRow {
        name: "forge-i",
        what: "forged gossip in the target's name, i_bias = 5 A",
        aim: Aim::Sharing,
        events: |s| forge(s, "i_bias", I_BIAS),
    },
    AttackRow {
        name: "replay",
        what: "every datagram heard from 0.25·T^tc to 0.45·T^tc sent again from the start",
        aim: Aim::Sharing,
        events: |s| {
            format!(
                "[[event]]\nat = {}\nkind = \"replay\"\nrecord_until = {}\nreplay_at = {}\n",
                toml_f(RECORD.0 * s.tertiary_period),
                toml_f(RECORD.1 * s.tertiary_period),
                toml_f(s.start)
            )
        },
    },
    AttackRow {
        name: "insider-v",
        what: "the target compromised (valid keys), v_bias = 25 V on its own gossip",
        aim: Aim::Voltage,
        events: |s| {
            format!(
                "[[event]]\nat = {}\nkind = \"insider\"\nder = {}\nv_bias = {}\n",
                toml_f(s.start),
                s.target,
                toml_f(V_BIAS)
            )
        },
    },
    AttackRow {
        name: "insider-pt",
        what: "the target compromised, claiming 4 times its capacity on power talk",
        aim: Aim::Sharing,
        events: |s| {
            format!(
                "[[event]]\nat = {}\nkind = \"insider\"\nder = {}\ncapacity_factor = {}\n",
                toml_f(s.start),
                s.target,
                toml_f(CAPACITY_FACTOR)
            )
        },
    },
    AttackRow {
        name: "interference",
        what: "a device on the target's bus drawing ±50 W at the symbol rate while the \
               power-talk channel runs",
        aim: Aim::Sharing,
        events: |s| {
            format!(
                "[[event]]\nat = {}\nkind = \"interference\"\nbus = \"{}\"\npower = {}\n\
                 pattern = \"collide\"\n",
                toml_f(s.start),
                s.bus.replace('\\', "\\\\").replace('"', "\\\""),
                toml_f(INTERFERENCE_POWER)
            )
        },
    },
];

fn forge(s: &Setting, key: &str, bias: f64) -> String {
    format!(
        "[[event]]\nat = {}\nkind = \"forge\"\nder = {}\n{key} = {}\n",
        toml_f(s.start),
        s.target,
        toml_f(bias)
    )
}

/// `x` as a TOML float that reads back to the same `f64` (`ryu`'s shortest form).
fn toml_f(x: f64) -> String {
    let mut b = ryu::Buffer::new();
    let t = b.format(x);
    t.to_string()
}

/// A column: a defence, as `[security]` keys (the scenario's `secret` is kept).
#[derive(Clone, Copy, Debug)]
pub struct DefenceColumn {
    /// Its name in the tables and file names.
    pub name: &'static str,
    /// `authentication`
    pub authentication: bool,
    /// `trim`, F of W-MSR.
    pub trim: usize,
    /// `plausibility`, a share of v_ref.
    pub plausibility: f64,
    /// `claims`: power-talk plausibility (capacity claims capped at the rating, denied links
    /// dropped).
    pub claims: bool,
    /// `exclude_flagged`: a flagged DER loses its flaggers' links and, disowned by two, its
    /// candidacy.
    pub exclude_flagged: bool,
}

impl DefenceColumn {
    /// Its `[security]` keys as TOML.
    pub fn keys(&self) -> String {
        format!(
            "authentication = {}, trim = {}, plausibility = {}, claims = {}, exclude_flagged = {}",
            self.authentication,
            self.trim,
            toml_f(self.plausibility),
            self.claims,
            self.exclude_flagged
        )
    }

    /// Applies its keys to `s`.
    pub fn apply(&self, s: &mut sdmg_sim::scenario::Security) {
        s.authentication = self.authentication;
        s.trim = self.trim;
        s.plausibility = self.plausibility;
        s.claims = self.claims;
        s.exclude_flagged = self.exclude_flagged;
    }
}

/// The defences, none first and the strongest last.
pub const DEFENCES: [DefenceColumn; 4] = [
    DefenceColumn {
        name: "none",
        authentication: false,
        trim: 0,
        plausibility: 0.0,
        claims: false,
        exclude_flagged: false,
    },
    DefenceColumn {
        name: "auth",
        authentication: true,
        trim: 0,
        plausibility: 0.0,
        claims: false,
        exclude_flagged: false,
    },
    DefenceColumn {
        name: "auth+resilient",
        authentication: true,
        trim: 1,
        plausibility: 0.05,
        claims: false,
        exclude_flagged: false,
    },
    // Everything that fits the channel: the claim tag (`frame_tag`) is left out, since 16
    // tag symbols do not fit a 20 s tertiary period (docs/security.md).
    DefenceColumn {
        name: "all",
        authentication: true,
        trim: 1,
        plausibility: 0.05,
        claims: true,
        exclude_flagged: true,
    },
];

/// Cells of the matrix.
pub const CELLS: u64 = (ATTACKS.len() * DEFENCES.len()) as u64;

/// What run `r` draws (module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    /// r
    pub run: u64,
    /// The run's scenario `seed`.
    pub seed: u64,
    /// The target's id, one of the static set.
    pub target: u32,
    /// The attack's start [s].
    pub start: f64,
}

/// Run `r`'s draw under `seed`, the target taken from `static_set` (not empty).
pub fn draw(seed: u64, r: u64, static_set: &[u32], tertiary_period: f64) -> Draw {
    let mut rng = stream(seed, Purpose::Security, r);
    let run_seed = rng.next_u64() >> 1;
    let target = static_set[rng.random_range(0..static_set.len())];
    let start = rng.random_range(START.0 * tertiary_period..=START.1 * tertiary_period);
    Draw {
        run: r,
        seed: run_seed,
        target,
        start,
    }
}

/// The jammer's radius around the DER at `u` of `positions` [m]: half the distance to the
/// nearest other DER, at most `range / 3` (58.3 m on the case study, whose own jammer has
/// 60 m for ρ = 175 m); `range / 3` when no other DER is elsewhere.
pub fn jam_radius(positions: &[[f64; 2]], u: usize, range: f64) -> f64 {
    let p = positions[u];
    let nearest = positions
        .iter()
        .enumerate()
        .filter(|&(v, _)| v != u)
        .map(|(_, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(f64::INFINITY, f64::min);
    let r = (0.5 * nearest).min(range / 3.0);
    // Two DERs on one spot: jam both rather than build an empty disk.
    if r > 0.0 { r } else { range / 3.0 }
}
