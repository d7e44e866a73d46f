//! The library's typed tables ([`sdmg_sim::table::Table`]) handed to Python in Arrow's
//! memory layout: per column one contiguous buffer of values (and, for strings, one of
//! offsets), and a validity bitmap when a value is missing. `sdmg._experiments` makes each
//! a `pyarrow.Array` with `Array.from_buffers`: no CSV, no Python object per value.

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

/// `table` as `(rows, [(name, type, validity, data, offsets), ...])`: `type` is one of
/// `f64`, `u64`, `i64`, `bool`, `str`, `large_str`; `validity` is None without a missing
/// value; `offsets` is None but for strings. One copy of each buffer, none per value.
pub fn table_out<'py>(py: Python<'py>, table: &Table) -> PyResult<Bound<'py, PyAny>> {
    let columns = PyList::empty(py);
    for c in table.columns() {
        let (ty, valid, data, offsets) = match &c.values {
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
    Ok((table.num_rows(), columns).into_pyobject(py)?.into_any())
}

/// `tables` (`(name, table)` pairs, in file order) as a list of `(name, table_out)`.
pub fn tables_out<'py>(py: Python<'py>, tables: &[(&str, Table)]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for (name, t) in tables {
        out.append((*name, table_out(py, t)?))?;
    }
    Ok(out)
}
