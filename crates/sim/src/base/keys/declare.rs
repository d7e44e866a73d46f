//! One declaration of an event kind's keys ([`keys!`]), from which its reader, its writer and
//! its JSON Schema all derive.
//!
//! A declaration is a struct of the kind's keys in the order they are read, written and listed,
//! each with its doc (unit and meaning: the schema's description), its rule (what it is and how
//! it is checked, with its unit) and, for a required key, what the error says when it is
//! missing:
//!
//! ```text
//! keys! {
//!     /// Recorded packets sent again later, with their spacing, over and over.
//!     pub struct Replay for "replay" {
//!         /// Time the recording starts [s].
//!         at;
//!         /// It records every datagram it hears on [at, record_until) [s]; later than `at`.
//!         record_until: later(at) = "a replay event needs `record_until` in s, …",
//!         /// The attacker's radio range [m]. Default to the farthest DER.
//!         range: positive("m"),
//!     }
//!     examples ["record_until = 2\nreplay_at = 3", …]
//! }
//! ```
//!
//! with the event's `kind` after `for` and, after `examples`, events of the kind as TOML keys
//! that together use every key ([`KeySet::EXAMPLES`]). It generates
//! - the struct itself, one field per key (`f64`, `Option<f64>`, …): the event's keys as
//!   written, DERs and buses by index;
//! - one reader per key on [`Read`]`<'_, ReplayKeys>` (`k.record_until()?`), which reads that
//!   key through [`Keys`] with its rule and unit and refuses it missing when it is required.
//!   The kind's parser calls them in declaration order; the checks across keys (`replay_at >=
//!   record_until`) stay in the kind's own file, between the reads, so that the first error
//!   of a file is the first in reading order;
//! - [`KeySet`]: the keys' names, units and optionality ([`KeySet::KEYS`]), the writer of the
//!   keys that have a value ([`KeySet::write`], in declaration order) and the schema of an
//!   event of the kind ([`KeySet::schema`], a `#[derive(JsonSchema)]` struct of the same keys
//!   and docs with the rule's schema type, e.g. `exclusiveMinimum: 0` for `positive`).
//!
//! The rules:
//!
//! | rule | value | read with | schema |
//! |---|---|---|---|
//! | `finite("u")` | `f64` | [`Keys::finite`] | number |
//! | `positive("u")` | `f64` | [`Keys::positive`] | number > 0 |
//! | `non_negative("u")` | `f64` | [`Keys::non_negative`] | number >= 0 |
//! | `fraction` | `f64` | [`Keys::unit_fraction`] | number in (0, 1] |
//! | `later(at)`, `later(key)` | `f64` [s] | [`Keys::later_than`] the event's `at` or the value of `key` (the reader's argument) | number |
//! | `point` | `[f64; 2]` [m] | [`Keys::point`] | `Point` |
//! | `points` | `Vec<[f64; 2]>` [m] | [`Keys::points`] | non-empty array of `Point` |
//! | `der` | DER index | [`Keys::der`] | `DerId` |
//! | `ders` | DER indices | [`Keys::ders`] | non-empty array of distinct `DerId` |
//! | `bus` | bus index | [`Keys::bus`] | string |
//! | `choice(T)` | `&'static str` | [`Keys::choice`] among [`Choice::OPTIONS`] | `T`'s |
//!
//! A `#[schemars(…)]` attribute after a key's doc adds to its schema a bound that the kind's
//! code checks with its own message (the largest capacity a claim carries).

use std::borrow::Cow;
use std::marker::PhantomData;

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};

use super::{Keys, ScenarioError};

/// One declared key, as the tests and the registry of attacks see it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Key {
    pub name: &'static str,
    /// The unit its value is checked and reported in; empty for none.
    pub unit: &'static str,
    /// Whether every event of the kind must have it (the schema's `required`).
    pub required: bool,
}

/// The keys of one event kind, declared once with [`keys!`].
pub(crate) trait KeySet: Sized {
    /// The event's `kind`.
    const KIND: &'static str;
    /// Events of the kind as TOML keys (without `at` and `kind`) that together use every
    /// declared key, each valid at `at = 1` in a scenario with DERs 1 and 2 and the single
    /// bus `"bus"`: the tests parse, write and schema-check each one.
    const EXAMPLES: &'static [&'static str];
    /// The keys, in the order they are read, written and listed (`at` and `kind` aside).
    const KEYS: &'static [Key];

    /// Writes the keys that have a value, in declaration order.
    fn write(&self, w: &mut dyn KeyWriter);

    /// The schema of an event of the kind: an object of `at` and the keys, with the
    /// declaration's docs; the caller adds the `kind` tag.
    fn schema(generator: &mut SchemaGenerator) -> Schema;
}

/// Where [`KeySet::write`] writes an event's keys: the canonical TOML (`scenario/write.rs`),
/// which turns indices back into ids.
pub(crate) trait KeyWriter {
    fn num(&mut self, key: &str, x: f64);
    fn point(&mut self, key: &str, p: [f64; 2]);
    fn points(&mut self, key: &str, ps: &[[f64; 2]]);
    fn str(&mut self, key: &str, s: &str);
    /// DER `der` (index), written as its id.
    fn der(&mut self, key: &str, der: usize);
    /// DERs (indices), written as their ids in this order.
    fn ders(&mut self, key: &str, ders: &[usize]);
    /// Bus `bus` (index), written as its id.
    fn bus(&mut self, key: &str, bus: usize);
}

/// The keys of one event of the kind whose declaration is `K`: [`keys!`] gives it one reader
/// per key; the rest is what a kind's checks across keys need.
pub(crate) struct Read<'a, K> {
    keys: &'a dyn Keys,
    at: f64,
    kind: PhantomData<fn() -> K>,
}

impl<'a, K: KeySet> Read<'a, K> {
    /// The keys `keys` of an event at `at` [s].
    pub(crate) fn new(keys: &'a dyn Keys, at: f64) -> Self {
        Read {
            keys,
            at,
            kind: PhantomData,
        }
    }

    /// The event's time [s].
    pub(crate) fn at(&self) -> f64 {
        self.at
    }

    /// The table's keys, for the generated readers.
    #[doc(hidden)]
    pub(crate) fn keys(&self) -> &'a dyn Keys {
        self.keys
    }

    /// An error at declared key `key`'s value, or at the table when it is absent.
    pub(crate) fn err(&self, key: &'static str, message: String) -> ScenarioError {
        debug_assert!(declares::<K>(key), "`{key}` is not declared");
        self.keys.err(key, message)
    }

    /// Declared key `key` is missing; `what` says what to write.
    pub(crate) fn missing(&self, key: &'static str, what: &str) -> ScenarioError {
        debug_assert!(declares::<K>(key), "`{key}` is not declared");
        self.keys.missing(key, what)
    }

    /// The id of the DER at index `der`.
    pub(crate) fn der_id(&self, der: usize) -> u32 {
        self.keys.der_id(der)
    }
}

fn declares<K: KeySet>(key: &str) -> bool {
    K::KEYS.iter().any(|k| k.name == key)
}

/// A string key's values (`choice(T)`), and their schema (`T`'s).
pub(crate) trait Choice: JsonSchema {
    const OPTIONS: &'static [&'static str];
}

/// The schema of a choice among `options`, with `description` when it is a definition of its
/// own.
pub(crate) fn choice_schema(options: &[&str], description: Option<&str>) -> Schema {
    let mut schema = json_schema!({ "type": "string", "enum": options });
    if let Some(d) = description {
        schema.insert("description".to_owned(), d.into());
    }
    schema
}

/// Declares the values of a string key (`choice(T)`): the type `T`, its [`Choice::OPTIONS`]
/// and its schema, a definition of its own with `description` (`Some`), else inlined where
/// the key is.
macro_rules! choice {
    ($(#[doc = $doc:tt])* $vis:vis $name:ident = $options:expr, $description:expr) => {
        $(#[doc = $doc])*
        $vis struct $name;

        impl $crate::keys::Choice for $name {
            const OPTIONS: &'static [&'static str] = $options;
        }

        impl ::schemars::JsonSchema for $name {
            fn inline_schema() -> bool {
                $description.is_none()
            }

            fn schema_name() -> ::std::borrow::Cow<'static, str> {
                stringify!($name).into()
            }

            fn json_schema(_generator: &mut ::schemars::SchemaGenerator) -> ::schemars::Schema {
                $crate::keys::choice_schema(
                    <Self as $crate::keys::Choice>::OPTIONS,
                    $description,
                )
            }
        }
    };
}

/// The schema types of the rules (see the module doc), inlined where the key is.
pub(crate) mod schema {
    use super::*;

    /// A schema type inlined where its key is; `|generator|` names the generator for a schema
    /// of other types'.
    macro_rules! inline {
        ($(#[doc = $doc:tt])* $name:ident => $schema:tt) => {
            inline!($(#[doc = $doc])* $name, |_generator| $schema);
        };
        ($(#[doc = $doc:tt])* $name:ident, |$generator:ident| $schema:tt) => {
            $(#[doc = $doc])*
            pub(crate) struct $name;

            impl JsonSchema for $name {
                fn inline_schema() -> bool {
                    true
                }

                fn schema_name() -> Cow<'static, str> {
                    stringify!($name).into()
                }

                fn json_schema($generator: &mut SchemaGenerator) -> Schema {
                    json_schema!($schema)
                }
            }
        };
    }

    inline!(
        /// A number.
        Number => { "type": "number" }
    );
    inline!(
        /// A number > 0.
        Positive => { "type": "number", "exclusiveMinimum": 0 }
    );
    inline!(
        /// A number >= 0.
        NonNegative => { "type": "number", "minimum": 0 }
    );
    inline!(
        /// A number in (0, 1].
        UnitFraction => { "type": "number", "exclusiveMinimum": 0, "maximum": 1 }
    );
    inline!(
        /// A bus id.
        BusName => { "type": "string" }
    );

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

    inline!(
        /// A non-empty list of points.
        Points, |generator| {
            "type": "array",
            "items": generator.subschema_for::<Point>(),
            "minItems": 1,
        }
    );
    inline!(
        /// A non-empty list of distinct DER ids.
        Ders, |generator| {
            "type": "array",
            "items": generator.subschema_for::<DerId>(),
            "minItems": 1,
            "uniqueItems": true,
        }
    );
}

/// Declares an event kind's keys once (see the module doc).
macro_rules! keys {
    (
        $(#[doc = $doc:tt])*
        $vis:vis struct $name:ident for $kind:literal {
            $(#[doc = $at_doc:tt])*
            at;
            $(
                $(#[doc = $key_doc:tt])*
                $(#[schemars $schema:tt])*
                $key:ident : $rule:ident $(( $($arg:tt)* ))? $(= $what:literal)?
            ),* $(,)?
        }
        examples [$($example:literal),* $(,)?]
    ) => {
        $(#[doc = $doc])*
        #[derive(Clone, Debug, PartialEq)]
        $vis struct $name {
            $(
                $(#[doc = $key_doc])*
                pub $key: $crate::keys::key_rule!(
                    @opt [$($what)?] $crate::keys::key_rule!(@ty $rule $(($($arg)*))?)
                ),
            )*
        }

        impl $crate::keys::Read<'_, $name> {
            $(
                $crate::keys::key_rule!(
                    @read [$(#[doc = $key_doc])*] $key [$($what)?] $rule $(($($arg)*))?
                );
            )*
        }

        impl $crate::keys::KeySet for $name {
            const KIND: &'static str = $kind;
            const EXAMPLES: &'static [&'static str] = &[$($example),*];
            const KEYS: &'static [$crate::keys::Key] = &[
                $(
                    $crate::keys::Key {
                        name: stringify!($key),
                        unit: $crate::keys::key_rule!(@unit $rule $(($($arg)*))?),
                        required: $crate::keys::key_rule!(@required [$($what)?]),
                    },
                )*
            ];

            fn write(&self, w: &mut dyn $crate::keys::KeyWriter) {
                $(
                    $crate::keys::key_rule!(
                        @write [$($what)?] w, stringify!($key), &self.$key, $rule
                    );
                )*
            }

            fn schema(generator: &mut ::schemars::SchemaGenerator) -> ::schemars::Schema {
                #[derive(::schemars::JsonSchema)]
                #[schemars(deny_unknown_fields)]
                $(#[doc = $doc])*
                #[allow(dead_code)]
                struct KindKeys {
                    $(#[doc = $at_doc])*
                    at: $crate::keys::schema::NonNegative,
                    $(
                        $(#[doc = $key_doc])*
                        $(#[schemars $schema])*
                        $key: $crate::keys::key_rule!(
                            @opt [$($what)?] $crate::keys::key_rule!(@schema $rule $(($($arg)*))?)
                        ),
                    )*
                }
                <KindKeys as ::schemars::JsonSchema>::json_schema(generator)
            }
        }
    };
}

/// The rules of [`keys!`]: per rule its value type, unit, schema type, reader and writer.
#[doc(hidden)]
macro_rules! key_rule {
    // A required key's type is the value's; an optional one's an `Option` of it.
    (@opt [] $t:ty) => { ::core::option::Option<$t> };
    (@opt [$what:literal] $t:ty) => { $t };
    (@required []) => { false };
    (@required [$what:literal]) => { true };

    (@ty finite($unit:literal)) => { f64 };
    (@ty positive($unit:literal)) => { f64 };
    (@ty non_negative($unit:literal)) => { f64 };
    (@ty fraction) => { f64 };
    (@ty later($after:ident)) => { f64 };
    (@ty point) => { [f64; 2] };
    (@ty points) => { ::std::vec::Vec<[f64; 2]> };
    (@ty der) => { usize };
    (@ty ders) => { ::std::vec::Vec<usize> };
    (@ty bus) => { usize };
    (@ty choice($c:ty)) => { &'static str };

    (@unit finite($unit:literal)) => { $unit };
    (@unit positive($unit:literal)) => { $unit };
    (@unit non_negative($unit:literal)) => { $unit };
    (@unit later($after:ident)) => { "s" };
    (@unit point) => { "m" };
    (@unit points) => { "m" };
    (@unit $rule:ident $(($($arg:tt)*))?) => { "" };

    (@schema finite($unit:literal)) => { $crate::keys::schema::Number };
    (@schema positive($unit:literal)) => { $crate::keys::schema::Positive };
    (@schema non_negative($unit:literal)) => { $crate::keys::schema::NonNegative };
    (@schema fraction) => { $crate::keys::schema::UnitFraction };
    (@schema later($after:ident)) => { $crate::keys::schema::Number };
    (@schema point) => { $crate::keys::schema::Point };
    (@schema points) => { $crate::keys::schema::Points };
    (@schema der) => { $crate::keys::schema::DerId };
    (@schema ders) => { $crate::keys::schema::Ders };
    (@schema bus) => { $crate::keys::schema::BusName };
    (@schema choice($c:ty)) => { $c };

    // The reader of one key: later than the event's `at`, later than another key's value
    // (the reader's argument), or read by its rule alone.
    (@read [$($doc:tt)*] $key:ident [$($what:literal)?] later(at)) => {
        $($doc)*
        pub(crate) fn $key(&self) -> ::core::result::Result<
            $crate::keys::key_rule!(@opt [$($what)?] f64),
            $crate::keys::ScenarioError,
        > {
            let v = self.keys().later_than(stringify!($key), "at", self.at())?;
            $crate::keys::key_rule!(@require self, $key, v [$($what)?])
        }
    };
    (@read [$($doc:tt)*] $key:ident [$($what:literal)?] later($after:ident)) => {
        $($doc)*
        pub(crate) fn $key(&self, $after: f64) -> ::core::result::Result<
            $crate::keys::key_rule!(@opt [$($what)?] f64),
            $crate::keys::ScenarioError,
        > {
            let v = self.keys().later_than(stringify!($key), stringify!($after), $after)?;
            $crate::keys::key_rule!(@require self, $key, v [$($what)?])
        }
    };
    (@read [$($doc:tt)*] $key:ident [$($what:literal)?] $rule:ident $(($($arg:tt)*))?) => {
        $($doc)*
        pub(crate) fn $key(&self) -> ::core::result::Result<
            $crate::keys::key_rule!(
                @opt [$($what)?] $crate::keys::key_rule!(@ty $rule $(($($arg)*))?)
            ),
            $crate::keys::ScenarioError,
        > {
            let v = $crate::keys::key_rule!(
                @get self.keys(), stringify!($key), $rule $(($($arg)*))?
            )?;
            $crate::keys::key_rule!(@require self, $key, v [$($what)?])
        }
    };
    (@require $read:ident, $key:ident, $v:ident []) => { Ok($v) };
    (@require $read:ident, $key:ident, $v:ident [$what:literal]) => {
        $v.ok_or_else(|| $read.missing(stringify!($key), $what))
    };

    (@get $f:expr, $key:expr, finite($unit:literal)) => { $f.finite($key, $unit) };
    (@get $f:expr, $key:expr, positive($unit:literal)) => { $f.positive($key, $unit) };
    (@get $f:expr, $key:expr, non_negative($unit:literal)) => { $f.non_negative($key, $unit) };
    (@get $f:expr, $key:expr, fraction) => { $f.unit_fraction($key) };
    (@get $f:expr, $key:expr, point) => { $f.point($key) };
    (@get $f:expr, $key:expr, points) => { $f.points($key) };
    (@get $f:expr, $key:expr, der) => { $f.der($key) };
    (@get $f:expr, $key:expr, ders) => { $f.ders($key) };
    (@get $f:expr, $key:expr, bus) => { $f.bus($key) };
    (@get $f:expr, $key:expr, choice($c:ty)) => {
        $f.choice($key, <$c as $crate::keys::Choice>::OPTIONS)
    };

    // The writer of one key: a required one always, an optional one when it has a value.
    (@write [] $w:ident, $key:expr, $v:expr, $rule:ident) => {
        if let Some(v) = $v {
            $crate::keys::key_rule!(@put $w, $key, v, $rule);
        }
    };
    (@write [$what:literal] $w:ident, $key:expr, $v:expr, $rule:ident) => {
        $crate::keys::key_rule!(@put $w, $key, $v, $rule)
    };
    (@put $w:ident, $key:expr, $v:expr, point) => { $w.point($key, *$v) };
    (@put $w:ident, $key:expr, $v:expr, points) => { $w.points($key, $v) };
    (@put $w:ident, $key:expr, $v:expr, der) => { $w.der($key, *$v) };
    (@put $w:ident, $key:expr, $v:expr, ders) => { $w.ders($key, $v) };
    (@put $w:ident, $key:expr, $v:expr, bus) => { $w.bus($key, *$v) };
    (@put $w:ident, $key:expr, $v:expr, choice) => { $w.str($key, $v) };
    (@put $w:ident, $key:expr, $v:expr, $number:ident) => { $w.num($key, *$v) };
}

pub(crate) use {choice, key_rule, keys};
