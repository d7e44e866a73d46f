//! The JSON Schema of the scenario format ([`json_schema`], `sdmg schema`), generated from the
//! serde types of `raw.rs` and, for `[[event]]` (read key by key by the kinds' parsers), from
//! [`Event`] below: the grid's kinds ([`GridEvent`], which tests hold to the parsers' keys),
//! then each registered attack's declared keys (`crate::attack::registry`). JSON Schema draft-07, the dialect
//! TOML editors (taplo, Even Better TOML) read; it checks each key alone (type, range, spelling),
//! the cross-key rules stay in `validate.rs`. It accepts every file `sdmg` accepts.

use schemars::generate::SchemaSettings;
use schemars::transform::{Transform, transform_subschemas};
use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde_json::Value;
use std::borrow::Cow;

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
pub(crate) struct Event;

impl JsonSchema for Event {
    fn schema_name() -> Cow<'static, str> {
        "Event".into()
    }

    /// The grid's kinds, then each attack's: one object per kind, tagged with its `kind` (as
    /// `#[schemars(tag = "kind")]` tags a variant), turned into `if kind = K then …` rules.
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let mut schema = GridEvent::json_schema(generator);
        let Some(Value::Array(variants)) = schema.get_mut("oneOf") else {
            unreachable!("the grid's kinds are a oneOf");
        };
        for attack in crate::attack::registry() {
            let mut variant = (attack.schema)(generator);
            let obj = variant.ensure_object();
            let mut properties = serde_json::Map::new();
            properties.insert(
                "kind".to_owned(),
                serde_json::json!({ "type": "string", "const": attack.kind }),
            );
            if let Some(Value::Object(keys)) = obj.remove("properties") {
                properties.extend(keys);
            }
            obj.insert("properties".to_owned(), Value::Object(properties));
            match obj.get_mut("required") {
                Some(Value::Array(required)) => required.insert(0, "kind".into()),
                _ => {
                    obj.insert("required".to_owned(), serde_json::json!(["kind"]));
                }
            }
            variants.push(variant.to_value());
        }
        by_kind(&mut schema);
        schema
    }
}

/// `[[event]]`: one event at time `at`; the other keys depend on `kind` (docs/scenario.md,
/// docs/security.md).
// Schema only: the parser of `events.rs` reads the grid's events; the tests of the schema check
// that each kind here has exactly the keys its parser takes. The attacks' kinds follow in
// [`Event`].
#[derive(JsonSchema)]
#[schemars(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
#[allow(dead_code)]
pub(crate) enum GridEvent {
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

pub(crate) use crate::keys::schema::DerId;
