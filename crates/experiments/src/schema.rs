//! One schema per output: the JSON Schema of each experiment's `result.json`, derived from
//! its Rust type (schemars), and the schema of each of its tables (`NAME.csv`,
//! `NAME.parquet`, Python's `pyarrow` tables), declared once in `tables.toml`.
//!
//! The tables of [`crate::tables`] are built from [`table_schema`]'s columns, so the CSV and
//! Parquet writers write what the schema says; the Python package takes the id-set columns
//! and the units of its Arrow fields from it, and its tests hold its typed dicts to
//! [`result_schema`].

use crate::attack::AttackResult;
use crate::campaign::result::CampaignResult;
use crate::realizations::RealizationsResult;
use crate::security::result::SecurityResult;
use crate::topologies::TopologiesResult;
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use sdmg_sim::table::{Table, Type};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// The experiments, each with one `result.json` and its tables.
pub const EXPERIMENTS: [&str; 5] = [
    "realizations",
    "topologies",
    "attack",
    "campaign",
    "security",
];

/// The JSON Schema (draft 2020-12) of `experiment`'s `result.json` as serde writes it (a key
/// that serde leaves out when empty is not required); `None` for another name.
pub fn result_schema(experiment: &str) -> Option<serde_json::Value> {
    fn of<T: JsonSchema>() -> serde_json::Value {
        let generator = schemars::generate::SchemaSettings::draft2020_12()
            .for_serialize()
            .into_generator();
        serde_json::to_value(generator.into_root_schema_for::<T>()).unwrap_or_default()
    }
    Some(match experiment {
        "realizations" => of::<RealizationsResult>(),
        "topologies" => of::<TopologiesResult>(),
        "attack" => of::<AttackResult>(),
        "campaign" => of::<CampaignResult>(),
        "security" => of::<SecurityResult>(),
        _ => return None,
    })
}

/// The `experiment` tag of a sweep's result: one of the sweeps' names.
impl JsonSchema for crate::Kind {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Kind".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "type": "string",
            "enum": ["realizations", "topologies", "campaign", "security"]
        })
    }
}

/// What a column's values are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColumnType {
    F64,
    U64,
    Bool,
    Str,
    /// A set of DER ids: a string in the tables' notation (`{1, 2, 4}`,
    /// [`sdmg_sim::table::id_set`]) in CSV and Parquet, a list of ids in Python.
    Ids,
}

impl ColumnType {
    /// The type of the column's values in a [`Table`].
    pub fn ty(self) -> Type {
        match self {
            ColumnType::F64 => Type::F64,
            ColumnType::U64 => Type::U64,
            ColumnType::Bool => Type::Bool,
            ColumnType::Str | ColumnType::Ids => Type::Str,
        }
    }
}

/// One column of a table's schema (a `[name, type, unit, meaning]` row of `tables.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "(String, ColumnType, String, String)")]
pub struct ColumnSchema {
    /// Its name; with `{policy}` or `{period}`, a name per policy or per period (module
    /// doc of `tables.toml`).
    pub name: String,
    #[serde(rename = "type")]
    pub ty: ColumnType,
    /// SI unit of its values (`s`, `V`, `A`, `W`, `m`), empty for a count, a probability,
    /// an id or a text.
    pub unit: String,
    /// What a value is.
    pub meaning: String,
}

impl From<(String, ColumnType, String, String)> for ColumnSchema {
    fn from((name, ty, unit, meaning): (String, ColumnType, String, String)) -> Self {
        ColumnSchema {
            name,
            ty,
            unit,
            meaning,
        }
    }
}

/// What a column name's placeholder stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Repeat {
    /// No placeholder: one column.
    Once,
    /// `{policy}`: `dynamic`, then `static`.
    Policy,
    /// `{period}`: 1, 2, … n.
    Period,
}

const POLICY: &str = "{policy}";
const PERIOD: &str = "{period}";

impl Repeat {
    fn of(name: &str) -> Repeat {
        if name.contains(POLICY) {
            Repeat::Policy
        } else if name.contains(PERIOD) {
            Repeat::Period
        } else {
            Repeat::Once
        }
    }

    /// The placeholder and the values it takes in a table of `periods` periods.
    fn values(self, periods: u64) -> (&'static str, Vec<String>) {
        match self {
            Repeat::Once => ("", vec![String::new()]),
            Repeat::Policy => (POLICY, vec!["dynamic".into(), "static".into()]),
            Repeat::Period => (PERIOD, (1..=periods).map(|k| k.to_string()).collect()),
        }
    }

    /// Whether `value` is one this placeholder takes (any period).
    fn takes(self, value: &str) -> bool {
        match self {
            Repeat::Once => value.is_empty(),
            Repeat::Policy => value == "dynamic" || value == "static",
            Repeat::Period => !value.is_empty() && value.bytes().all(|b| b.is_ascii_digit()),
        }
    }
}

/// The schema of one table of one experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSchema {
    /// The experiment whose output it is.
    pub experiment: String,
    /// The table's name: the file is `NAME.csv` or `NAME.parquet`.
    pub name: String,
    /// What a row is.
    pub about: String,
    /// Its columns, in order.
    pub columns: Vec<ColumnSchema>,
}

impl TableSchema {
    /// The columns of this table when its runs have `periods` tertiary periods, in order:
    /// each name with its placeholder replaced, and the schema's column.
    pub fn columns(&self, periods: u64) -> Vec<(String, &ColumnSchema)> {
        let mut out = Vec::new();
        let mut rest = &self.columns[..];
        while let Some(first) = rest.first() {
            let repeat = Repeat::of(&first.name);
            let n = rest
                .iter()
                .take_while(|c| Repeat::of(&c.name) == repeat)
                .count();
            let (group, after) = rest.split_at(n);
            let (placeholder, values) = repeat.values(periods);
            for value in &values {
                for c in group {
                    let name = match repeat {
                        Repeat::Once => c.name.clone(),
                        _ => c.name.replace(placeholder, value),
                    };
                    out.push((name, c));
                }
            }
            rest = after;
        }
        out
    }

    /// An empty table of these columns (see [`TableSchema::columns`]).
    pub fn table(&self, periods: u64) -> Table {
        Table::new(
            self.columns(periods)
                .into_iter()
                .map(|(name, c)| (name, c.ty.ty())),
        )
    }

    /// The schema's column of the column named `name` of a table (`dynamic_vsc` is
    /// `{policy}_vsc`'s).
    pub fn column(&self, name: &str) -> Option<&ColumnSchema> {
        self.columns.iter().find(|c| {
            let repeat = Repeat::of(&c.name);
            let (placeholder, _) = repeat.values(0);
            match c.name.split_once(placeholder) {
                Some((pre, post)) if repeat != Repeat::Once => name
                    .strip_prefix(pre)
                    .and_then(|n| n.strip_suffix(post))
                    .is_some_and(|value| repeat.takes(value)),
                _ => c.name == name,
            }
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TablesFile {
    table: Vec<TableSchema>,
}

/// Every table of every experiment, in [`EXPERIMENTS`]' and each experiment's file order.
pub fn table_schemas() -> &'static [TableSchema] {
    static SCHEMAS: OnceLock<Vec<TableSchema>> = OnceLock::new();
    SCHEMAS.get_or_init(|| {
        let file: TablesFile = toml::from_str(include_str!("tables.toml"))
            .unwrap_or_else(|e| panic!("crates/experiments/src/tables.toml: {e}"));
        file.table
    })
}

/// The tables of `experiment`, in file order.
pub fn tables_of(experiment: &str) -> impl Iterator<Item = &'static TableSchema> + '_ {
    table_schemas()
        .iter()
        .filter(move |t| t.experiment == experiment)
}

/// The schema of the table `name` of `experiment`.
pub fn table_schema(experiment: &str, name: &str) -> Option<&'static TableSchema> {
    tables_of(experiment).find(|t| t.name == name)
}

/// The table `name` of `experiment`, empty, with `periods` tertiary periods per run.
///
/// # Panics
/// When `tables.toml` has no such table: the names are the code's, so this is a bug there.
pub(crate) fn empty_table(experiment: &str, name: &str, periods: u64) -> Table {
    table_schema(experiment, name)
        .unwrap_or_else(|| panic!("tables.toml has no table {experiment}.{name}"))
        .table(periods)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_table_schema_is_of_an_experiment_and_unique() {
        let all = table_schemas();
        assert_eq!(all.len(), 3 + 4 + 1 + 5 + 3);
        for (k, t) in all.iter().enumerate() {
            assert!(
                EXPERIMENTS.contains(&t.experiment.as_str()),
                "{}",
                t.experiment
            );
            assert!(
                all[..k]
                    .iter()
                    .all(|u| (&u.experiment, &u.name) != (&t.experiment, &t.name)),
                "{}.{} twice",
                t.experiment,
                t.name
            );
            assert!(!t.columns.is_empty() && !t.about.is_empty());
            for c in &t.columns {
                assert!(!c.meaning.is_empty(), "{}.{}", t.name, c.name);
                assert!(
                    ["", "s", "V", "A", "W", "m"].contains(&c.unit.as_str()),
                    "{}.{}: unit {:?}",
                    t.name,
                    c.name,
                    c.unit
                );
            }
        }
        let experiments: Vec<&str> = all.iter().map(|t| t.experiment.as_str()).collect();
        let mut order = experiments.clone();
        order.dedup();
        assert_eq!(order, EXPERIMENTS, "tables grouped by experiment, in order");
    }

    #[test]
    fn placeholders_repeat_their_group() {
        let periods = table_schema("campaign", "periods").expect("declared");
        let names: Vec<String> = periods.columns(2).into_iter().map(|(n, _)| n).collect();
        assert_eq!(names[5..8], ["headroom", "dynamic_vsc", "dynamic_j_cq"]);
        assert_eq!(names[14], "static_vsc");
        assert_eq!(names.len(), 6 + 2 * 8);
        let security = table_schema("security", "security").expect("declared");
        let names: Vec<String> = security.columns(3).into_iter().map(|(n, _)| n).collect();
        let k = names
            .iter()
            .position(|n| n == "j_sc_mean_1")
            .expect("expanded");
        assert_eq!(
            names[k..k + 6],
            [
                "j_sc_mean_1",
                "j_sc_max_1",
                "j_sc_mean_2",
                "j_sc_max_2",
                "j_sc_mean_3",
                "j_sc_max_3"
            ]
        );
        assert_eq!(security.columns(0).len(), security.columns.len() - 2);
    }

    #[test]
    fn a_concrete_name_finds_its_column() {
        let periods = table_schema("campaign", "periods").expect("declared");
        let vsc = periods.column("static_vsc").expect("a policy column");
        assert_eq!(
            (vsc.name.as_str(), vsc.ty),
            ("{policy}_vsc", ColumnType::Ids)
        );
        assert_eq!(
            periods.column("headroom").map(|c| c.unit.as_str()),
            Some("W")
        );
        assert_eq!(periods.column("other_vsc"), None);
        let security = table_schema("security", "security").expect("declared");
        let max = security.column("j_sc_max_12").expect("a period column");
        assert_eq!(
            (max.name.as_str(), max.unit.as_str()),
            ("j_sc_max_{period}", "A")
        );
        assert_eq!(security.column("j_sc_max_"), None);
        assert_eq!(security.column("j_sc_max_x"), None);
    }

    #[test]
    fn every_result_has_a_schema_with_its_experiment_tag() {
        for e in EXPERIMENTS {
            let s = result_schema(e).expect("a schema");
            assert_eq!(s["type"], "object", "{e}");
            assert!(s["properties"]["experiment"].is_object(), "{e}");
            assert!(
                s["required"]
                    .as_array()
                    .is_some_and(|r| r.iter().any(|k| k == "experiment")),
                "{e}"
            );
        }
        assert_eq!(result_schema("summary"), None);
    }
}
