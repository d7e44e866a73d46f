//! The library's typed tables ([`sdmg_sim::table::Table`]) handed to Python in Arrow's
//! memory layout: per column one contiguous buffer of values (and, for strings and lists,
//! one of offsets), and a validity bitmap when a value is missing. `sdmg._experiments` makes
//! each a `pyarrow.Array` with `Array.from_buffers`: no CSV, no Python object per value.
//!
//! The library writes a set of DER ids as a string (`{1, 2, 4}`, [`sdmg_sim::table::id_set`]),
//! the CSV's notation; the columns of [`SET_COLUMNS`] go to Python as lists of ids instead
//! (Arrow `list<int64>`). Each table carries the key-value metadata of the CLI's Parquet file.

use crate::InternalError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyList};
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

/// The columns that hold sets of DER ids, by experiment and table: every string column
/// whose values are [`sdmg_sim::table::id_set`]'s. (The tests check that no other column
/// of an experiment's tables holds only sets.)
pub const SET_COLUMNS: &[(&str, &str, &[&str])] = &[
    ("realizations", "histogram", &["set"]),
    ("realizations", "samples", &["vsc"]),
    ("topologies", "boxplots", &["static_set"]),
    ("topologies", "samples", &["vsc"]),
    (
        "campaign",
        "periods",
        &["missing", "dynamic_vsc", "static_vsc"],
    ),
    ("security", "runs", &["final_v", "flagged"]),
    ("attack", "table", &["dynamic_vsc"]),
];

/// The set columns of the table `table` of the experiment `experiment`.
pub fn set_columns(experiment: &str, table: &str) -> &'static [&'static str] {
    SET_COLUMNS
        .iter()
        .find(|(e, t, _)| *e == experiment && *t == table)
        .map_or(&[], |(_, _, columns)| columns)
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

/// `table` as `(rows, [(name, type, validity, data, offsets), ...], metadata)`: `type` is
/// one of `f64`, `u64`, `i64`, `bool`, `str`, `large_str`, `list_i64` (the columns named in
/// `set_columns`: `data` the ids, `offsets` where each set starts); `validity` is None
/// without a missing value; `offsets` is None but for strings and lists; `metadata` the
/// table's key-value pairs. One copy of each buffer, none per value.
pub fn table_out<'py>(
    py: Python<'py>,
    table: &Table,
    set_columns: &[&str],
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyAny>> {
    let columns = PyList::empty(py);
    for c in table.columns() {
        let (ty, valid, data, offsets) = match &c.values {
            Values::Str(v) if set_columns.contains(&c.name.as_str()) => {
                let (ids, offsets) = sets(&c.name, v)?;
                (
                    "list_i64",
                    validity(v.iter().map(Option::is_some)),
                    ids,
                    Some(offsets),
                )
            }
            Values::F64(v) => (
                "f64",
                validity(v.iter().map(Option::is_some)),
                fixed(v, f64::to_le_bytes),
                None,
            ),
            Values::U64(v) => (
                "u64",
                validity(v.iter().map(Option::is_some)),
                fixed(v, u64::to_le_bytes),
                None,
            ),
            Values::I64(v) => (
                "i64",
                validity(v.iter().map(Option::is_some)),
                fixed(v, i64::to_le_bytes),
                None,
            ),
            Values::Bool(v) => (
                "bool",
                validity(v.iter().map(Option::is_some)),
                bits(v),
                None,
            ),
            Values::Str(v) => {
                let (ty, data, offsets) = strings(v);
                (
                    ty,
                    validity(v.iter().map(Option::is_some)),
                    data,
                    Some(offsets),
                )
            }
        };
        columns.append((
            c.name.as_str(),
            ty,
            valid.map(|b| PyBytes::new(py, &b)),
            PyBytes::new(py, &data),
            offsets.map(|b| PyBytes::new(py, &b)),
        ))?;
    }
    Ok((table.num_rows(), columns, metadata.to_vec())
        .into_pyobject(py)?
        .into_any())
}

/// The tables (`(name, table)` pairs, in file order) of the experiment `experiment` as a
/// list of `(name, table_out)`, each with `metadata`.
pub fn tables_out<'py>(
    py: Python<'py>,
    experiment: &str,
    tables: &[(&str, Table)],
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for (name, t) in tables {
        out.append((
            *name,
            table_out(py, t, set_columns(experiment, name), metadata)?,
        ))?;
    }
    Ok(out)
}
