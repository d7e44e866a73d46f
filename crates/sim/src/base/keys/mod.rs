//! Reading the keys of a scenario's tables: what every parser shares, below the scenario and
//! the attacks that it is made of.
//!
//! - [`ScenarioError`]: what is wrong, in which file, at which line and key;
//! - [`Keys`]: the keys of one `[[event]]` table, as its kind reads them (a number with its
//!   unit and range, a point, a DER or bus id, a choice), each read remembered so that a key
//!   nobody read is refused. The scenario implements it over its parsed TOML; an attack's
//!   parser (`crate::attack`) sees only this trait, so attacks do not depend on the scenario;
//! - [`keys!`]: an attack's keys declared once, from which its readers (over [`Keys`]), its
//!   writer ([`KeySet::write`]) and its JSON Schema ([`KeySet::schema`]) derive.

mod declare;
mod error;

pub use declare::Key;
pub(crate) use declare::{
    Choice, KeySet, KeyWriter, Read, choice, choice_schema, key_rule, keys, schema,
};
pub use error::{ErrorKind, ScenarioError};

type Result<T> = std::result::Result<T, ScenarioError>;

/// The keys of one `[[event]]`, read by its kind. Numbers are checked against their rule and
/// reported with their unit; ids are resolved to indices (DERs in the scenario's order, buses
/// in the grid's).
pub(crate) trait Keys {
    /// An error at `key`'s value, or at the table when it is absent.
    fn err(&self, key: &'static str, message: String) -> ScenarioError;
    /// A missing `key`; `what` says what to write.
    fn missing(&self, key: &'static str, what: &str) -> ScenarioError;
    /// An optional finite number [`unit`].
    fn finite(&self, key: &'static str, unit: &str) -> Result<Option<f64>>;
    /// An optional number > 0 [`unit`].
    fn positive(&self, key: &'static str, unit: &str) -> Result<Option<f64>>;
    /// An optional number >= 0 [`unit`].
    fn non_negative(&self, key: &'static str, unit: &str) -> Result<Option<f64>>;
    /// An optional share in (0, 1].
    fn unit_fraction(&self, key: &'static str) -> Result<Option<f64>>;
    /// An optional time [s] later than `after`, the time named `name` (the event's `at`).
    fn later_than(&self, key: &'static str, name: &str, after: f64) -> Result<Option<f64>>;
    /// An optional point `[x, y]` [m].
    fn point(&self, key: &'static str) -> Result<Option<[f64; 2]>>;
    /// An optional non-empty list of points `[[x, y], …]` [m].
    fn points(&self, key: &'static str) -> Result<Option<Vec<[f64; 2]>>>;
    /// An optional string among `options`.
    fn choice(&self, key: &'static str, options: &[&'static str]) -> Result<Option<&'static str>>;
    /// An optional bus id, as its index in the grid.
    fn bus(&self, key: &'static str) -> Result<Option<usize>>;
    /// An optional non-empty list of distinct DER ids, as their indices in the scenario (in
    /// the order written).
    fn ders(&self, key: &'static str) -> Result<Option<Vec<usize>>>;
    /// An optional DER id, as its index in the scenario.
    fn der(&self, key: &'static str) -> Result<Option<usize>>;
    /// The id of the DER at index `der`.
    fn der_id(&self, der: usize) -> u32;

    /// A required number > 0 [`unit`]; `what` explains it when missing.
    fn req_positive(&self, key: &'static str, unit: &str, what: &str) -> Result<f64> {
        self.positive(key, unit)?
            .ok_or_else(|| self.missing(key, what))
    }
}
