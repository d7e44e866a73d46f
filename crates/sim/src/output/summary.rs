//! What a run reports: the final state and one record per tertiary period (`summary.json`).

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::Serialize;
use serde::ser::SerializeMap;

/// A map serialized in insertion order (DER ids in ascending numeric order, buses in scenario
/// order), so the JSON reads naturally and is byte-identical across runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OrderedMap<T>(pub Vec<(String, T)>);

impl<T: Serialize> Serialize for OrderedMap<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// Reads the map in the file's order (a key given twice is an error).
impl<'de, T: serde::Deserialize<'de>> serde::Deserialize<'de> for OrderedMap<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit<T>(std::marker::PhantomData<T>);
        impl<'de, T: serde::Deserialize<'de>> serde::de::Visitor<'de> for Visit<T> {
            type Value = OrderedMap<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Self::Value, A::Error> {
                let mut entries: Vec<(String, T)> = Vec::new();
                while let Some((k, v)) = a.next_entry::<String, T>()? {
                    if entries.iter().any(|(e, _)| *e == k) {
                        return Err(serde::de::Error::custom(format!("duplicate key \"{k}\"")));
                    }
                    entries.push((k, v));
                }
                Ok(OrderedMap(entries))
            }
        }
        d.deserialize_map(Visit(std::marker::PhantomData))
    }
}

/// A JSON object whose values are `T`s (its keys are ids).
impl<T: JsonSchema> JsonSchema for OrderedMap<T> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        format!("Map_of_{}", T::schema_name()).into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        json_schema!({ "type": "object", "additionalProperties": generator.subschema_for::<T>() })
    }
}

/// The JSON Schema of `summary.json` ([`Summary`]) as serde writes it: a key that serde
/// leaves out when empty is not required. The Python package's typed dicts are checked
/// against it (crates/py/tests/test_types.py).
pub fn json_schema() -> serde_json::Value {
    let generator = schemars::generate::SchemaSettings::draft2020_12()
        .for_serialize()
        .into_generator();
    serde_json::to_value(generator.into_root_schema_for::<Summary>()).unwrap_or_default()
}

impl<T> OrderedMap<T> {
    pub fn get(&self, key: &str) -> Option<&T> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

/// The state at the end of the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, JsonSchema)]
pub struct Final {
    /// Time [s].
    pub time: f64,
    /// Bus id → voltage [V].
    pub bus_voltage: OrderedMap<f64>,
    /// DER id → output current [A], positive when injecting.
    pub der_current: OrderedMap<f64>,
    /// DER id → "vsc", "csc" or "off".
    pub der_mode: OrderedMap<String>,
}

/// One tertiary period.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct Period {
    /// k, counted from 0.
    pub index: u64,
    /// Start time [s].
    pub start: f64,
    /// V at the period's end: the online DERs in voltage-source mode then, sorted ids. It is
    /// [`Period::decision`]'s set without the DERs that tripped since, with the CSCs that took
    /// the bus over by the watchdog ([`Period::takeovers`]) and without the VSCs that left it
    /// ([`Period::stepped_down`]). For a period the run did not
    /// finish: the DERs in VSC mode when it stopped.
    pub vsc: Vec<u32>,
    /// J^cq of V with the period's true capacities P_{u,M} over the DERs online at the
    /// period's end (when the run stopped, for a period it did not finish).
    pub j_cq: f64,
    /// Whether V reaches J^cq < p_abs.
    pub feasible: bool,
    /// The set the tertiary level decided for the period (`null` when no decision came in
    /// within it: under the dynamic policy, a power-talk channel that did not end).
    pub decision: Option<Decision>,
    /// DERs that took the bus over by the watchdog during the period (a CSC that saw the bus
    /// run away became a VSC on plain droop), sorted ids. Left out when there were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub takeovers: Vec<u32>,
    /// VSCs of the decided set that left it during the period, cut off from the wireless
    /// network (no other VSC heard for T^cut, and the rest of the set could do without them:
    /// docs/model.md), sorted ids; they are CSCs at the period's end. Left out when there
    /// were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stepped_down: Vec<u32>,
    /// DERs whose gossip some VSC refused as implausible during the period (`[security]
    /// plausibility`), sorted ids. Left out when there were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub flagged: Vec<u32>,
    /// DERs that some DER's view of the period's power-talk channel took out of the
    /// voltage-source candidates (`[security] exclude_flagged`), sorted ids. Left out when
    /// there were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub excluded: Vec<u32>,
    /// J^sc [A] at the end of the period (`null` if the run stopped before).
    pub j_sc: Option<f64>,
    /// DER id → P_{u,M} [W] of the period.
    pub capacity: OrderedMap<f64>,
    /// The bus-voltage band `[min, max]` [V]: the extremes of every bus voltage over the
    /// period, sampled after every primary step T^pc (and at the period's start).
    pub v_band: [f64; 2],
    /// Σ_k P_k [W], the power of every load at v_ref at the period's end, averaged over its
    /// last secondary period like the currents J^sc compares (`null` if the run stopped
    /// before).
    pub load: Option<f64>,
    /// The online DERs at the period's end, sorted ids (`null` if the run stopped before).
    pub online: Option<Vec<u32>>,
    /// The power-talk channel of the period (dynamic policy).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ptch: Option<PtchWindow>,
    /// The least spare capacity during the period's power-talk channel [W] (dynamic policy),
    /// in the tighter direction with the roles in force: upwards Σ P_{u,M} of the online DERs
    /// minus Σ_k P_k at v_ref; downwards Σ_k P_k minus the CSCs' capacities plus the VSCs'
    /// (the VSCs absorb what the CSCs inject beyond the load, down to their ratings). Below
    /// one symbol's power, v_ref·a^pt/r_u, the converters cannot answer a symbol: the voltage
    /// sources are on their current limits, and the channel is physically cut off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub headroom: Option<f64>,
    /// DERs whose contention frames collided (dynamic policy).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collisions: Option<u32>,
    /// Every DER of `views` decoded the same complete view (dynamic policy).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub agreed: Option<bool>,
    /// DERs of `views` absent from the decoded roster of at least one of them, sorted ids
    /// (dynamic policy).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub missing: Option<Vec<u32>>,
    /// DER id → its decoded view and decision (dynamic policy), for every DER that started
    /// the period's power-talk channel (was online at the period's start) and decided. A DER
    /// that joins during the channel takes part from the next period; one that trips before
    /// deciding is left out.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub views: Option<OrderedMap<DerView>>,
}

impl Period {
    /// Period `index` as it starts at `start` [s]: its set `vsc` with `j_cq` (feasible below
    /// `p_abs`), the capacities and the bus band at its start; everything its run and its end
    /// add (events, J^sc, load, the power-talk channel's record) still empty.
    pub fn starting(
        index: u64,
        start: f64,
        vsc: Vec<u32>,
        j_cq: f64,
        p_abs: f64,
        capacity: OrderedMap<f64>,
        v_band: [f64; 2],
    ) -> Period {
        Period {
            index,
            start,
            vsc,
            j_cq,
            feasible: j_cq < p_abs,
            decision: None,
            takeovers: Vec::new(),
            stepped_down: Vec::new(),
            flagged: Vec::new(),
            excluded: Vec::new(),
            j_sc: None,
            capacity,
            v_band,
            load: None,
            online: None,
            ptch: None,
            headroom: None,
            collisions: None,
            agreed: None,
            missing: None,
            views: None,
        }
    }
}

/// The VSC set decided for a tertiary period.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct Decision {
    /// Sorted ids. Dynamic policy: the DERs that chose VSC at the end of the power-talk
    /// channel (the union of their own decisions; with differing views it need not be any
    /// DER's selection). Static policy: the set assigned at the period's start, the static
    /// set's online DERs (when none of them is online the previous roles stand, and this is
    /// the set they leave in VSC mode).
    pub vsc: Vec<u32>,
    /// J^cq of that set with the period's true capacities P_{u,M} over the DERs online when
    /// it was decided (the last decision in, or the period's start).
    pub j_cq: f64,
}

/// A power-talk channel: from the suspension of the secondary control to the last decision.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, JsonSchema)]
pub struct PtchWindow {
    /// [s]
    pub start: f64,
    /// [s]
    pub duration: f64,
}

/// What one DER decoded in a power-talk channel, and what it decided.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct DerView {
    /// DER id → P_{u,M} [W], as carried by the contention frames (the paper protocol's 10 W
    /// steps, or the resilient protocol's 12-bit log scale, ±0.169 %).
    pub roster: OrderedMap<f64>,
    /// Wireless edges [a, b], a < b, from the token phase.
    pub edges: Vec<[u32; 2]>,
    /// This DER's neighbours from discovery.
    pub neighbours: Vec<u32>,
    /// Every token message of the roster was received.
    pub complete: bool,
    /// Why the view is not complete (resilient protocol).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub doubt: Option<String>,
    /// The DERs that reported themselves cut off from the wireless network at the channel's
    /// end (resilient protocol), ascending; their links are not in `edges`. Left out when
    /// there were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cut_off: Vec<u32>,
    /// The DERs this view took out of the candidates, disowned by two or more of their
    /// claimed neighbours (`[security] exclude_flagged`); left out when there were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub excluded: Vec<u32>,
    /// Digest of the view.
    pub digest: u32,
    /// The selection on this view.
    pub selected: Option<Vec<u32>>,
    /// The mode taken: "vsc" or "csc".
    pub mode: String,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    pub seed: u64,
    /// Simulated duration [s].
    pub duration: f64,
    /// T^pc, the integration step [s].
    pub primary_period: f64,
    #[serde(rename = "final")]
    pub final_state: Final,
    pub periods: Vec<Period>,
    /// The intervals in which no DER was online (every one had tripped): the grid had no
    /// source. Left out when there were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub blackouts: Vec<Blackout>,
    /// What the data plane's defences saw: left out of a run without attack datagrams and
    /// without refusals.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub security: Option<SecurityCounts>,
    /// Why the run stopped early, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The wireless datagrams attackers put on the air and what the DERs refused, over the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, JsonSchema)]
pub struct SecurityCounts {
    /// Attacker datagrams that reached an online DER.
    pub injected: u64,
    /// Datagrams the authenticated data plane accepted (the DERs' own and any attacker's
    /// that passed; 0 without authentication).
    pub accepted: u64,
    /// Refused: too short or not decodable.
    pub malformed: u64,
    /// Refused: a sender that is not commissioned.
    pub unknown_sender: u64,
    /// Refused: a tag that does not match (forged or altered).
    pub bad_tag: u64,
    /// Refused: a counter seen already or behind the replay window (replayed).
    pub replayed: u64,
}

/// An interval in which no DER was online.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, JsonSchema)]
pub struct Blackout {
    /// When the last online DER tripped [s].
    pub start: f64,
    /// When a DER joined again [s]; `null` if none did before the end of the run.
    pub end: Option<f64>,
}
