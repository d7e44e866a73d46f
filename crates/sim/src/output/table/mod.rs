//! Typed tables: the time series of a run and the experiments' tables, as named columns of
//! one type each, and one writer per file format.
//!
//! A [`Table`] is a list of [`Column`]s of equal length; each column has a name and
//! [`Values`] of one [`Type`] (`f64`, `u64`, `i64`, `bool` or a string), every value
//! optional (`None` is a missing value). The same tables go to every format:
//!
//! - CSV ([`Table::write_csv`], [`Table::to_csv`]): a header of the names, then one line per
//!   row; a number as the shortest text that reads back to the same value (ryu's text for `f64`:
//!   `0.5`, `1.0`, `1e-12`, `NaN`, `inf`), a bool as `true`/`false`, a string as it is,
//!   quoted (`"a,b"`, `"a""b"`) only when it holds a comma, a quote or a line break, and a
//!   missing value as an empty cell. This is the text of every CSV file sdmg writes.
//! - Parquet ([`parquet`], with the `parquet` feature): one Arrow field per column (`Float64`,
//!   `UInt64`, `Int64`, `Boolean`, `Utf8`, all nullable; a missing value is a null), snappy
//!   compression, and key-value metadata (see [`provenance`]).
//! - Other users (the Python package) turn the same columns into DataFrames.
//!
//! A set of DER ids is a string column in the tables' own notation (`{1, 2, 4}`, every id:
//! [`id_set`]), as in the CSV files; what people read prints it compactly ([`compact_set`]).

mod compact;
#[cfg(feature = "parquet")]
pub mod parquet;

pub use compact::{SET_WIDTH, compact_set};

use sha2::{Digest, Sha256};
use std::borrow::Cow;
use std::io::{self, Write};

/// The type of a column's values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    F64,
    U64,
    I64,
    Bool,
    Str,
}

/// A column's values, in row order; `None` is a missing value (an empty CSV cell, a
/// Parquet null).
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    F64(Vec<Option<f64>>),
    U64(Vec<Option<u64>>),
    I64(Vec<Option<i64>>),
    Bool(Vec<Option<bool>>),
    /// Owned text, or a name the code holds (`Cow::Borrowed`: the recorder's DER modes,
    /// no allocation per row).
    Str(Vec<Option<Cow<'static, str>>>),
}

impl Values {
    /// No values of type `ty`.
    pub fn empty(ty: Type) -> Values {
        match ty {
            Type::F64 => Values::F64(Vec::new()),
            Type::U64 => Values::U64(Vec::new()),
            Type::I64 => Values::I64(Vec::new()),
            Type::Bool => Values::Bool(Vec::new()),
            Type::Str => Values::Str(Vec::new()),
        }
    }

    pub fn ty(&self) -> Type {
        match self {
            Values::F64(_) => Type::F64,
            Values::U64(_) => Type::U64,
            Values::I64(_) => Type::I64,
            Values::Bool(_) => Type::Bool,
            Values::Str(_) => Type::Str,
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::Str(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `k` as a cell.
    ///
    /// # Panics
    /// When `k` is not below [`Values::len`].
    pub fn get(&self, k: usize) -> Cell {
        match self {
            Values::F64(v) => Cell::F64(v[k]),
            Values::U64(v) => Cell::U64(v[k]),
            Values::I64(v) => Cell::I64(v[k]),
            Values::Bool(v) => Cell::Bool(v[k]),
            Values::Str(v) => Cell::Str(v[k].as_ref().map(|s| s.to_string())),
        }
    }

    /// Appends `cell`; hands it back when its type is not this column's.
    fn push(&mut self, cell: Cell) -> Result<(), Cell> {
        match (self, cell) {
            (Values::F64(v), Cell::F64(x)) => v.push(x),
            (Values::U64(v), Cell::U64(x)) => v.push(x),
            (Values::I64(v), Cell::I64(x)) => v.push(x),
            (Values::Bool(v), Cell::Bool(x)) => v.push(x),
            (Values::Str(v), Cell::Str(x)) => v.push(x.map(Cow::Owned)),
            (_, cell) => return Err(cell),
        }
        Ok(())
    }

    fn clear(&mut self) {
        match self {
            Values::F64(v) => v.clear(),
            Values::U64(v) => v.clear(),
            Values::I64(v) => v.clear(),
            Values::Bool(v) => v.clear(),
            Values::Str(v) => v.clear(),
        }
    }

    /// Moves the values of `other` (of the same type) to the end of these.
    fn append(&mut self, other: Values) -> Result<(), Values> {
        match (self, other) {
            (Values::F64(a), Values::F64(mut b)) => a.append(&mut b),
            (Values::U64(a), Values::U64(mut b)) => a.append(&mut b),
            (Values::I64(a), Values::I64(mut b)) => a.append(&mut b),
            (Values::Bool(a), Values::Bool(mut b)) => a.append(&mut b),
            (Values::Str(a), Values::Str(mut b)) => a.append(&mut b),
            (_, other) => return Err(other),
        }
        Ok(())
    }
}

/// One value of a row, of one of the column types; `None` is a missing value.
///
/// `From` gives a cell of any supported Rust value: `f64`; `u64`, `u32` and `usize` as
/// [`Type::U64`]; `i64`; `bool`; `String` and `&str`; and `Option`s of them.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    F64(Option<f64>),
    U64(Option<u64>),
    I64(Option<i64>),
    Bool(Option<bool>),
    Str(Option<String>),
}

impl Cell {
    pub fn ty(&self) -> Type {
        match self {
            Cell::F64(_) => Type::F64,
            Cell::U64(_) => Type::U64,
            Cell::I64(_) => Type::I64,
            Cell::Bool(_) => Type::Bool,
            Cell::Str(_) => Type::Str,
        }
    }
}

macro_rules! cell_from {
    ($variant:ident: $($t:ty => $conv:expr),+) => {$(
        impl From<$t> for Cell {
            fn from(x: $t) -> Cell {
                Cell::$variant(Some($conv(x)))
            }
        }
        impl From<Option<$t>> for Cell {
            fn from(x: Option<$t>) -> Cell {
                Cell::$variant(x.map($conv))
            }
        }
    )+};
}

cell_from!(F64: f64 => |x| x);
cell_from!(U64: u64 => |x| x, u32 => u64::from, usize => |x: usize| x as u64);
cell_from!(I64: i64 => |x| x);
cell_from!(Bool: bool => |x| x);
cell_from!(Str: String => |x| x, &str => str::to_owned);

/// A named column.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub name: String,
    pub values: Values,
}

impl Column {
    pub fn new(name: impl Into<String>, values: Values) -> Column {
        Column {
            name: name.into(),
            values,
        }
    }
}

/// Why columns do not make a table.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TableError {
    #[error("column \"{name}\" has {len} values, the first column {expected}")]
    Length {
        name: String,
        len: usize,
        expected: usize,
    },
    #[error("two columns are named \"{0}\"")]
    Duplicate(String),
    #[error("the tables differ in their columns (names and types): {0}")]
    Schema(String),
}

/// Columns of equal length with distinct names: see the [module documentation](self).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    columns: Vec<Column>,
}

impl Table {
    /// An empty table (no rows) of the columns `schema`, names and types in order.
    ///
    /// # Panics
    /// When two columns have the same name (the schemas are written in the code).
    pub fn new<S: Into<String>>(schema: impl IntoIterator<Item = (S, Type)>) -> Table {
        let columns = schema
            .into_iter()
            .map(|(name, ty)| Column::new(name, Values::empty(ty)))
            .collect();
        Table::from_columns(columns).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The table of `columns`, which must have equal lengths and distinct names.
    pub fn from_columns(columns: Vec<Column>) -> Result<Table, TableError> {
        let expected = columns.first().map_or(0, |c| c.values.len());
        for (k, c) in columns.iter().enumerate() {
            if c.values.len() != expected {
                return Err(TableError::Length {
                    name: c.name.clone(),
                    len: c.values.len(),
                    expected,
                });
            }
            if columns[..k].iter().any(|d| d.name == c.name) {
                return Err(TableError::Duplicate(c.name.clone()));
            }
        }
        Ok(Table { columns })
    }

    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    pub fn into_columns(self) -> Vec<Column> {
        self.columns
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The columns, to push values of their types (the recorder's fast path); the caller
    /// keeps their lengths equal.
    pub(crate) fn columns_mut(&mut self) -> &mut [Column] {
        &mut self.columns
    }

    /// The names and types of the columns.
    pub fn schema(&self) -> Vec<(&str, Type)> {
        self.columns
            .iter()
            .map(|c| (c.name.as_str(), c.values.ty()))
            .collect()
    }

    pub fn num_rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// Appends a row, one cell per column in order.
    ///
    /// # Panics
    /// When the row has not one cell per column, or a cell is not of its column's type: the
    /// tables are built by code, so either is a bug there.
    pub fn row(&mut self, cells: Vec<Cell>) {
        assert_eq!(
            cells.len(),
            self.columns.len(),
            "a row of {} cells for the {} columns {:?}",
            cells.len(),
            self.columns.len(),
            self.schema()
        );
        for (c, cell) in self.columns.iter_mut().zip(cells) {
            if let Err(cell) = c.values.push(cell) {
                panic!(
                    "a {:?} cell for column \"{}\" of type {:?}",
                    cell.ty(),
                    c.name,
                    c.values.ty()
                );
            }
        }
    }

    /// Removes every row, keeping the columns (and the memory they had).
    pub fn clear(&mut self) {
        for c in &mut self.columns {
            c.values.clear();
        }
    }

    /// Moves the rows of `other`, a table of the same columns (names and types), to the end
    /// of this one.
    pub fn append(&mut self, other: Table) -> Result<(), TableError> {
        if self.schema() != other.schema() {
            return Err(TableError::Schema(format!(
                "{:?} and {:?}",
                self.schema(),
                other.schema()
            )));
        }
        for (a, b) in self.columns.iter_mut().zip(other.columns) {
            a.values.append(b.values).expect("the types were compared");
        }
        Ok(())
    }

    /// Writes the table as CSV (see the [module documentation](self)): the header line when
    /// `header`, then the rows.
    pub fn write_csv<W: Write + ?Sized>(&self, out: &mut W, header: bool) -> io::Result<()> {
        let mut line = Vec::with_capacity(1 << 16);
        let mut buf = zmij::Buffer::new();
        if header {
            for (k, c) in self.columns.iter().enumerate() {
                if k > 0 {
                    line.push(b',');
                }
                push_text(&mut line, &c.name);
            }
            line.push(b'\n');
        }
        for r in 0..self.num_rows() {
            for (k, c) in self.columns.iter().enumerate() {
                if k > 0 {
                    line.push(b',');
                }
                match &c.values {
                    Values::F64(v) => {
                        if let Some(x) = v[r] {
                            push_f64(&mut line, &mut buf, x);
                        }
                    }
                    Values::U64(v) => {
                        if let Some(x) = v[r] {
                            let _ = write!(line, "{x}");
                        }
                    }
                    Values::I64(v) => {
                        if let Some(x) = v[r] {
                            let _ = write!(line, "{x}");
                        }
                    }
                    Values::Bool(v) => {
                        if let Some(x) = v[r] {
                            line.extend_from_slice(if x { b"true" } else { b"false" });
                        }
                    }
                    Values::Str(v) => {
                        if let Some(s) = &v[r] {
                            push_text(&mut line, s);
                        }
                    }
                }
            }
            line.push(b'\n');
            if line.len() >= 1 << 16 {
                out.write_all(&line)?;
                line.clear();
            }
        }
        out.write_all(&line)
    }

    /// The table as CSV text, header included.
    pub fn to_csv(&self) -> String {
        let mut out = Vec::new();
        self.write_csv(&mut out, true)
            .expect("writing to memory cannot fail");
        String::from_utf8(out).expect("the cells are UTF-8")
    }
}

/// A number as a CSV field: the shortest decimal that reads back as `x`, written as ryu
/// writes it (`1e16`, `1.5e-7`, `380.0`, `NaN`, `inf`).
#[inline]
pub(crate) fn push_f64(line: &mut Vec<u8>, buf: &mut zmij::Buffer, x: f64) {
    let s = buf.format(x).as_bytes();
    // zmij signs a positive exponent (`1e+16`), at least two digits of it: the `+` can only
    // be third or fourth from the end.
    let n = s.len();
    let plus = if n >= 4 && s[n - 3] == b'+' {
        Some(n - 3)
    } else if n >= 5 && s[n - 4] == b'+' {
        Some(n - 4)
    } else {
        None
    };
    match plus {
        Some(p) => {
            line.extend_from_slice(&s[..p]);
            line.extend_from_slice(&s[p + 1..]);
        }
        None => line.extend_from_slice(s),
    }
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
#[inline]
pub(crate) fn push_text(line: &mut Vec<u8>, s: &str) {
    // bytes, not chars: these are ASCII, and the scan of a short name stays a few compares
    if s.bytes().any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r')) {
        line.push(b'"');
        line.extend_from_slice(s.replace('"', "\"\"").as_bytes());
        line.push(b'"');
    } else {
        line.extend_from_slice(s.as_bytes());
    }
}

/// A set of DER ids as the tables' files write it, every id: `{1, 2, 4}` (`{}` when empty).
/// People read [`compact_set`].
pub fn id_set(ids: &[u32]) -> String {
    let inner: Vec<String> = ids.iter().map(u32::to_string).collect();
    format!("{{{}}}", inner.join(", "))
}

/// The key-value metadata sdmg puts in its Parquet files: where the data comes from.
///
/// - `sdmg.version`: the version of sdmg that wrote the file;
/// - `sdmg.seed`: the seed of the run (or of the experiment);
/// - `sdmg.scenario_sha256`: the SHA-256 (lowercase hex) of `scenario_text`, the scenario
///   as the caller has it: the CLI passes the scenario file's bytes as read (the embedded
///   case study's text when no file is given), so `sha256sum scenario.toml` gives the same;
/// - `sdmg.record_every`: the interval between rows of a time series [s], when there is one.
pub fn provenance(
    seed: u64,
    scenario_text: &[u8],
    record_every: Option<f64>,
) -> Vec<(String, String)> {
    let mut kv = vec![
        (
            "sdmg.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("sdmg.seed".to_string(), seed.to_string()),
        (
            "sdmg.scenario_sha256".to_string(),
            sha256_hex(scenario_text),
        ),
    ];
    if let Some(dt) = record_every {
        kv.push((
            "sdmg.record_every".to_string(),
            ryu::Buffer::new().format(dt).to_string(),
        ));
    }
    kv
}

/// SHA-256 of `bytes` as 64 lowercase hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::push_f64;
    use rand::{Rng, SeedableRng};

    /// The CSV text of a number is ryu's, digit for digit: every file sdmg wrote before
    /// it formatted with zmij reads the same.
    #[test]
    fn numbers_are_written_as_ryu_writes_them() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(23);
        let specials = [
            0.0,
            -0.0,
            1.0,
            380.0,
            0.1 + 0.2,
            1e15,
            1e16,
            1.5e16,
            -2.5e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            1e-5,
            1e-7,
            1.25e-100,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let random_bits = (0..300_000).map(|_| f64::from_bits(rng.random::<u64>()));
        let mut rng2 = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(24);
        let run_values = (0..300_000).map(|k| match k % 3 {
            0 => 380.0 + rng2.random_range(-5.0..5.0),
            1 => rng2.random_range(-40.0..40.0),
            _ => (k as f64 * 1e-4 * 1e9).round() / 1e9,
        });
        let (mut z, mut r, mut line) = (zmij::Buffer::new(), ryu::Buffer::new(), Vec::new());
        for x in specials.into_iter().chain(random_bits).chain(run_values) {
            line.clear();
            push_f64(&mut line, &mut z, x);
            assert_eq!(std::str::from_utf8(&line).unwrap(), r.format(x), "{x:e}");
        }
    }
}
