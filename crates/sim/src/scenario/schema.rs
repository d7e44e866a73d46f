//! The JSON Schema of the scenario format ([`json_schema`], `sdmg schema`), generated from the
//! serde types of `raw.rs` and, for `[[event]]` (read key by key by the kinds' parsers), from
//! [`Event`] below, which tests hold to the parsers' keys. JSON Schema draft-07, the dialect
//! TOML editors (taplo, Even Better TOML) read; it checks each key alone (type, range, spelling),
//! the cross-key rules stay in `validate.rs`. It accepts every file `sdmg` accepts.

use schemars::generate::SchemaSettings;
use schemars::transform::{Transform, transform_subschemas};
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde_json::Value;

use super::raw::RawScenario;

/// The JSON Schema (draft-07) of a scenario file as a JSON value: `sdmg schema` prints it and
/// `docs/scenario.schema.json` is it, for TOML editors to complete and check scenario files.
pub fn json_schema() -> Value {
    let settings = SchemaSettings::draft07().with(|s| s.transforms.insert(0, Box::new(NoNull)));
    let mut schema = settings
        .into_generator()
        .into_root_schema_for::<RawScenario>();
    schema.insert("title".to_owned(), "sdmg scenario".into());
    schema.to_value()
}

/// TOML has no null: drops the `null` that schemars adds to the schema of an `Option`, so that
/// editors neither offer nor describe it; and drops `format` (`double`, `int64`), no format of
/// JSON Schema's.
#[derive(Clone, Debug)]
struct NoNull;

impl Transform for NoNull {
    fn transform(&mut self, schema: &mut Schema) {
        transform_subschemas(self, schema);
        let Some(obj) = schema.as_object_mut() else {
            return;
        };
        obj.remove("format");
        if let Some(Value::Array(types)) = obj.get_mut("type") {
            types.retain(|t| t != "null");
            if let [one] = types.as_slice() {
                let one = one.clone();
                obj.insert("type".to_owned(), one);
            }
        }
        if let Some(Value::Array(values)) = obj.get_mut("enum") {
            values.retain(|v| !v.is_null());
        }
        let is_null = |v: &Value| v.get("type").is_some_and(|t| t == "null");
        if let Some(Value::Array(any)) = obj.get_mut("anyOf") {
            any.retain(|v| !is_null(v));
            if let [Value::Object(one)] = any.as_slice() {
                let one = one.clone();
                obj.remove("anyOf");
                for (k, v) in one {
                    obj.entry(k).or_insert(v);
                }
            }
        }
    }
}

/// `[[event]]`: one event at time `at`; the other keys depend on `kind` (docs/scenario.md,
/// docs/security.md).
// Schema only: the parsers of `events.rs` and `crate::attack` read the event; the tests of the
// schema check that each kind here has exactly the keys its parser takes.
#[derive(JsonSchema)]
#[schemars(
    tag = "kind",
    rename_all = "lowercase",
    deny_unknown_fields,
    transform = by_kind
)]
#[allow(dead_code)]
pub(crate) enum Event {
    /// A load's power changes.
    Load {
        /// Time of the event [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// The load whose power changes (its id).
        load: String,
        /// P_d, the new power drawn at v_ref [W].
        #[schemars(extend("exclusiveMinimum" = 0))]
        power: f64,
    },
    /// A DER disconnects (it must be online then).
    Trip {
        /// Time of the event [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// The DER that disconnects.
        der: DerId,
    },
    /// A DER plugs in (it must be offline then: online = false, or tripped before).
    Join {
        /// Time of the event [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// The DER that plugs in.
        der: DerId,
    },
    /// Denial of service: a disk where no DER sends or receives; duty-cycled (period, duty),
    /// during discovery only, or mobile (path, speed).
    Jam {
        /// Time the jammer starts [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// Centre [x, y] of the jammed disk [m].
        center: Point,
        /// Radius of the jammed disk [m]: every packet sent or received inside is blocked.
        #[schemars(extend("exclusiveMinimum" = 0))]
        radius: f64,
        /// When it stops [s], later than `at`. Default the end of the run.
        until: Option<f64>,
        /// A duty-cycled jammer's cycle [s], with `duty`.
        #[schemars(extend("exclusiveMinimum" = 0))]
        period: Option<f64>,
        /// Share of each `period` it is on, from the period's start, in (0, 1].
        #[schemars(extend("exclusiveMinimum" = 0), range(max = 1))]
        duty: Option<f64>,
        /// "discovery": on only during neighbour discovery (the first T^d of every tertiary
        /// period); not with period/duty.
        during: Option<During>,
        /// A mobile jammer's waypoints [[x, y], …] [m], driven from `center` at `speed`.
        #[schemars(length(min = 1))]
        path: Option<Vec<Point>>,
        /// A mobile jammer's speed [m/s]; needs `path`.
        #[schemars(extend("exclusiveMinimum" = 0))]
        speed: Option<f64>,
    },
    /// False data injection: forged gossip in another DER's name.
    Forge {
        /// Time the attack starts [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// The DER the forged packets claim to come from.
        der: DerId,
        /// Added to the voltage estimate v̄ of the copied gossip [V]. `v_bias` or `i_bias` ≠ 0.
        v_bias: Option<f64>,
        /// Added to the per-unit current estimate ī/α of the copied gossip [A].
        i_bias: Option<f64>,
        /// The bias grows linearly from zero over this time [s]; needs a bias.
        #[schemars(range(min = 0))]
        ramp: Option<f64>,
        /// When it stops [s], later than `at`. Default the end of the run.
        until: Option<f64>,
        /// Interval between forged packets [s]. Default T^sc.
        #[schemars(extend("exclusiveMinimum" = 0))]
        period: Option<f64>,
        /// Where the attacker's radio is [x, y] [m]. Default the impersonated DER's position.
        position: Option<Point>,
        /// The attacker's radio range [m]. Default ρ.
        #[schemars(extend("exclusiveMinimum" = 0))]
        range: Option<f64>,
    },
    /// Recorded packets sent again later, with their spacing, over and over.
    Replay {
        /// Time the recording starts [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// It records every datagram it hears on [at, record_until) [s]; later than `at`.
        record_until: f64,
        /// It sends the recording again from then on [s]; >= record_until.
        replay_at: f64,
        /// When it stops [s], later than `replay_at`. Default the end of the run.
        until: Option<f64>,
        /// Where the attacker's radio is [x, y] [m]. Default the DERs' centroid.
        position: Option<Point>,
        /// The attacker's radio range [m]. Default to the farthest DER.
        #[schemars(extend("exclusiveMinimum" = 0))]
        range: Option<f64>,
    },
    /// A compromised DER biasing its own gossip and/or lying on power talk (at least one lie).
    Insider {
        /// Time the attack starts [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// The compromised DER.
        der: DerId,
        /// Added to its own voltage estimate v̄ on its gossip [V].
        v_bias: Option<f64>,
        /// Added to its own per-unit current estimate ī/α on its gossip [A].
        i_bias: Option<f64>,
        /// The bias grows linearly from zero over this time [s]; needs a bias.
        #[schemars(range(min = 0))]
        ramp: Option<f64>,
        /// On power talk it claims this multiple of its capacity P_{u,M}; not with `capacity`.
        #[schemars(range(min = 0))]
        capacity_factor: Option<f64>,
        /// On power talk it claims this capacity [W]; not with `capacity_factor`.
        #[schemars(range(min = 0))]
        capacity: Option<f64>,
        /// DER ids it claims wireless links to on power talk (not itself, no repeats).
        #[schemars(length(min = 1), extend("uniqueItems" = true))]
        claim_links: Option<Vec<DerId>>,
        /// DER ids it claims no link to on power talk (not itself, none in claim_links).
        #[schemars(length(min = 1), extend("uniqueItems" = true))]
        deny_links: Option<Vec<DerId>>,
        /// When it stops [s], later than `at`. Default the end of the run.
        until: Option<f64>,
    },
    /// A device on a bus modulating its power against power talk.
    Interference {
        /// Time the device starts [s].
        #[schemars(range(min = 0))]
        at: f64,
        /// The bus the attacker's device is connected to ("bus" for the implicit single bus).
        bus: String,
        /// Modulation amplitude [W]: the device draws +power or −power as a current
        /// power/v_ref.
        #[schemars(extend("exclusiveMinimum" = 0))]
        power: f64,
        /// "noise": a random sign every symbol period; "collide": the same, only while a
        /// power-talk channel runs; "imitate": a forged claim frame in the name of `der` with
        /// `capacity`.
        #[schemars(schema_with = "patterns")]
        pattern: String,
        /// pattern = "imitate": the DER in whose name the forged claim is sent.
        der: Option<DerId>,
        /// pattern = "imitate": the capacity the forged claim carries [W], at most 1e6.
        #[schemars(
            extend("exclusiveMinimum" = 0),
            range(max = sdmg_agent::powertalk::capacity::WIDE_MAX_WATTS)
        )]
        capacity: Option<f64>,
        /// When it stops [s], later than `at`. Default the end of the run.
        until: Option<f64>,
    },
}

/// Turns the `oneOf` of the kinds into `kind` (one of the kinds), `at`, and one
/// `if kind = K then …` per kind, so that a validator names the wrong key of an event by its
/// path (`/event/0/radius`) rather than "no kind matches", and an unknown kind as `/event/0/kind`.
fn by_kind(schema: &mut Schema) {
    let Some(Value::Array(variants)) = schema.remove("oneOf") else {
        return;
    };
    let kinds: Vec<Value> = variants
        .iter()
        .filter_map(|v| v.pointer("/properties/kind/const").cloned())
        .collect();
    let at = variants
        .first()
        .and_then(|v| v.pointer("/properties/at").cloned())
        .unwrap_or_default();
    let rules: Vec<Value> = variants
        .into_iter()
        .zip(&kinds)
        .map(|(then, kind)| {
            serde_json::json!({
                "if": { "properties": { "kind": { "const": kind } }, "required": ["kind"] },
                "then": then,
            })
        })
        .collect();
    schema.insert("type".to_owned(), "object".into());
    schema.insert("required".to_owned(), serde_json::json!(["at", "kind"]));
    schema.insert(
        "properties".to_owned(),
        serde_json::json!({
            "at": at,
            "kind": {
                "description": "What happens: a grid event (load, trip, join) or an attack.",
                "type": "string",
                "enum": kinds,
            },
        }),
    );
    schema.insert("allOf".to_owned(), Value::Array(rules));
}

/// A DER id as written, 1 ..= 4294967295.
#[derive(JsonSchema)]
#[schemars(transparent)]
#[allow(dead_code)]
pub(crate) struct DerId(#[schemars(range(min = 1, max = 4294967295_i64))] i64);

/// A point [x, y] [m].
#[derive(JsonSchema)]
#[schemars(transparent)]
#[allow(dead_code)]
pub(crate) struct Point(#[schemars(length(equal = 2))] Vec<f64>);

/// When a jammer is on, besides always or duty-cycled.
#[derive(JsonSchema)]
#[schemars(rename_all = "lowercase")]
#[allow(dead_code)]
pub(crate) enum During {
    Discovery,
}

fn patterns(_: &mut SchemaGenerator) -> Schema {
    json_schema!({ "type": "string", "enum": crate::attack::interference::PATTERNS })
}
