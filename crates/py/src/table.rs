//! The library's typed tables ([`sdmg_sim::table::Table`]) handed to Python in Arrow's
//! memory layout: per column one contiguous buffer of values (and, for strings and lists,
//! one of offsets), and a validity bitmap when a value is missing. `sdmg._experiments` makes
//! each a `pyarrow.Array` with `Array.from_buffers`: no CSV, no Python object per value.
//!
//! The library writes a set of DER ids as a string (`{1, 2, 4}`, [`sdmg_sim::table::id_set`]),
//! the CSV's notation; the columns whose schema says `ids`
//! ([`sdmg_experiments::schema::ColumnType::Ids`]) go to Python as lists of ids instead
//! (Arrow `list<int64>`). Each table carries the key-value metadata of the CLI's Parquet
//! file, and each column its unit (from the table's schema, or the time series'
//! [`Quantity`]), which `sdmg._experiments` puts in the Arrow field's metadata.

use crate::InternalError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyList};
use sdmg_experiments::schema::{ColumnType, table_schema};
use sdmg_sim::series::Quantity;
use sdmg_sim::table::{Table, Values};
use std::borrow::Cow;

/// Arrow's validity bitmap of `present` (bit k of byte k/8, least significant first), or
/// `None` when every value is present (Arrow's "no nulls").
fn validity(present: impl ExactSizeIterator<Item = bool>) -> Option<Vec<u8>> {
    let n = present.len();
    let mut bits = vec![0u8; n.div_ceil(8)];
    let mut all = true;
    for (k, p) in present.enumerate() {
        if p {
            bits[k / 8] |= 1 << (k % 8);
        } else {
            all = false;
        }
    }
    (!all).then_some(bits)
}

/// The little-endian bytes of fixed-width values, a missing one as zero.
fn fixed<T: Copy + Default, const W: usize>(
    values: &[Option<T>],
    bytes: impl Fn(T) -> [u8; W],
) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * W);
    for v in values {
        out.extend_from_slice(&bytes(v.unwrap_or_default()));
    }
    out
}

/// Bit-packed booleans (a missing one as false).
fn bits(values: &[Option<bool>]) -> Vec<u8> {
    let mut out = vec![0u8; values.len().div_ceil(8)];
    for (k, v) in values.iter().enumerate() {
        if *v == Some(true) {
            out[k / 8] |= 1 << (k % 8);
        }
    }
    out
}

/// Arrow's string layout: the UTF-8 bytes one after the other and the offsets of their
/// starts and of the end (a missing string is empty), as `i32`, or `i64` when the bytes do
/// not fit `i32` (`large_str`).
fn strings(values: &[Option<Cow<'static, str>>]) -> (&'static str, Vec<u8>, Vec<u8>) {
    let total: usize = values.iter().flatten().map(|s| s.len()).sum();
    let large = i32::try_from(total).is_err();
    let width = if large { 8 } else { 4 };
    let mut data = Vec::with_capacity(total);
    let mut offsets = Vec::with_capacity((values.len() + 1) * width);
    let push = |at: usize, offsets: &mut Vec<u8>| {
        if large {
            offsets.extend_from_slice(&(at as i64).to_le_bytes());
        } else {
            // at <= total, which fits i32 here.
            offsets.extend_from_slice(&(at as i32).to_le_bytes());
        }
    };
    push(0, &mut offsets);
    for v in values {
        if let Some(s) = v {
            data.extend_from_slice(s.as_bytes());
        }
        push(data.len(), &mut offsets);
    }
    (if large { "large_str" } else { "str" }, data, offsets)
}

/// The ids of a set as the tables write it (`{1, 2, 4}`, `{}`), or None when `s` is not one.
fn parse_set(s: &str) -> Option<Vec<i64>> {
    let inner = s.strip_prefix('{')?.strip_suffix('}')?;
    if inner.is_empty() {
        return Some(Vec::new());
    }
    inner.split(", ").map(|x| x.parse().ok()).collect()
}

/// Arrow's `list<int64>` layout of sets written as strings: the ids one after the other and
/// the `i32` offsets of each set's start and of the end (a missing set is empty).
fn sets(column: &str, values: &[Option<Cow<'static, str>>]) -> PyResult<(Vec<u8>, Vec<u8>)> {
    let mut ids = Vec::new();
    let mut offsets = Vec::with_capacity((values.len() + 1) * 4);
    offsets.extend_from_slice(&0i32.to_le_bytes());
    for v in values {
        if let Some(s) = v {
            let set = parse_set(s).ok_or_else(|| {
                InternalError::new_err(format!(
                    "internal error: column {column}: {s:?} is not a set of DER ids"
                ))
            })?;
            for id in set {
                ids.extend_from_slice(&id.to_le_bytes());
            }
        }
        let end = i32::try_from(ids.len() / 8).map_err(|_| {
            InternalError::new_err(format!(
                "internal error: column {column}: more than 2^31 ids"
            ))
        })?;
        offsets.extend_from_slice(&end.to_le_bytes());
    }
    Ok((ids, offsets))
}

/// Whether a column's values go to Python as lists of DER ids, and their unit.
struct Described<'a> {
    ids: bool,
    unit: &'a str,
}

/// One column as `(name, type, validity, data, offsets, unit)`: `type` is one of `f64`,
/// `u64`, `i64`, `bool`, `str`, `large_str`, `list_i64` (a column of sets of DER ids:
/// `data` the ids, `offsets` where each set starts); `validity` is None without a missing
/// value; `offsets` is None but for strings and lists; `unit` the values' SI unit, empty
/// without one. One copy of each buffer, none per value.
fn column_out<'py>(
    py: Python<'py>,
    name: &str,
    values: &Values,
    how: Described<'_>,
) -> PyResult<Bound<'py, PyAny>> {
    let valid = match values {
        Values::F64(v) => validity(v.iter().map(Option::is_some)),
        Values::U64(v) => validity(v.iter().map(Option::is_some)),
        Values::I64(v) => validity(v.iter().map(Option::is_some)),
        Values::Bool(v) => validity(v.iter().map(Option::is_some)),
        Values::Str(v) => validity(v.iter().map(Option::is_some)),
    };
    let (ty, data, offsets) = match values {
        Values::Str(v) if how.ids => {
            let (ids, offsets) = sets(name, v)?;
            ("list_i64", ids, Some(offsets))
        }
        Values::F64(v) => ("f64", fixed(v, f64::to_le_bytes), None),
        Values::U64(v) => ("u64", fixed(v, u64::to_le_bytes), None),
        Values::I64(v) => ("i64", fixed(v, i64::to_le_bytes), None),
        Values::Bool(v) => ("bool", bits(v), None),
        Values::Str(v) => {
            let (ty, data, offsets) = strings(v);
            (ty, data, Some(offsets))
        }
    };
    Ok((
        name,
        ty,
        valid.map(|b| PyBytes::new(py, &b)),
        PyBytes::new(py, &data),
        offsets.map(|b| PyBytes::new(py, &b)),
        how.unit,
    )
        .into_pyobject(py)?
        .into_any())
}

/// `table` as `(rows, [column_out, ...], metadata)`, `metadata` the table's key-value
/// pairs; `describe` says what each column (by name) is.
fn table_with<'py, 'a>(
    py: Python<'py>,
    table: &Table,
    describe: impl Fn(&str) -> Described<'a>,
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyAny>> {
    let columns = PyList::empty(py);
    for c in table.columns() {
        columns.append(column_out(py, &c.name, &c.values, describe(&c.name))?)?;
    }
    Ok((table.num_rows(), columns, metadata.to_vec())
        .into_pyobject(py)?
        .into_any())
}

/// A run's time series as [`table_with`] gives it, each column with the unit of its
/// [`Quantity`] (`s`, `V`, `A`; none for a mode).
pub fn table_out<'py>(
    py: Python<'py>,
    table: &Table,
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyAny>> {
    let describe = |name: &str| Described {
        ids: false,
        unit: Quantity::of(name).map_or("", |(q, _)| q.unit()),
    };
    table_with(py, table, describe, metadata)
}

/// The tables (`(name, table)` pairs, in file order) of the experiment `experiment` as a
/// list of `(name, table)` as [`table_with`] gives them, each with `metadata`: the sets of
/// DER ids and the units are those of the table's schema
/// ([`sdmg_experiments::schema::table_schema`]).
pub fn tables_out<'py>(
    py: Python<'py>,
    experiment: &str,
    tables: &[(&str, Table)],
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for (name, t) in tables {
        let schema = table_schema(experiment, name).ok_or_else(|| {
            InternalError::new_err(format!(
                "internal error: the {experiment} experiment has no schema of table {name}"
            ))
        })?;
        let describe = |column: &str| {
            schema.column(column).map_or(
                Described {
                    ids: false,
                    unit: "",
                },
                |c| Described {
                    ids: c.ty == ColumnType::Ids,
                    unit: &c.unit,
                },
            )
        };
        out.append((*name, table_with(py, t, describe, metadata)?))?;
    }
    Ok(out)
}
