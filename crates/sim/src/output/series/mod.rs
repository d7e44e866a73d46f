//! The time series of a run: its one schema, and the sinks that receive its rows.
//!
//! The columns are `time` [s], `v_<bus>` [V] for every bus, `i_<der>` [A] for every DER (its
//! current into the grid), all `f64`, then `mode_<der>` ([`DerMode`]: `off`, `csc` or `vsc`).
//! [`Schema`] names them; every writer and reader of a time series (the CSV and Parquet
//! [`recorder`], the in-memory [`columns`], the Python package, the CLI's plots) takes the
//! names from it.
//!
//! The world hands rows to a [`RowSink`]; this module knows nothing of the world.

pub mod columns;
pub mod recorder;

use crate::table::Type;

/// What a DER's converter is to be now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DerMode {
    /// Off the bus (tripped, or not yet joined): inject nothing.
    Off,
    /// A current source.
    Csc,
    /// A voltage source.
    Vsc,
}

/// A DER's mode in a row: the names in the CSV, indexed by [`DerMode::code`].
pub const MODE_NAMES: [&str; 3] = ["off", "csc", "vsc"];

impl DerMode {
    /// 0 off, 1 CSC, 2 VSC (the FMU's integer output, the index into [`MODE_NAMES`]).
    pub fn code(self) -> i32 {
        match self {
            DerMode::Off => 0,
            DerMode::Csc => 1,
            DerMode::Vsc => 2,
        }
    }

    /// `off`, `csc` or `vsc`: the name in the time series' `mode_<der>` columns.
    pub fn as_str(self) -> &'static str {
        MODE_NAMES[self.code() as usize]
    }
}

/// Where the rows of the time series go, one at a time: a [`recorder::Recorder`] (which
/// hands them on in [`crate::table::Table`] chunks to a CSV, Parquet or in-memory sink), or
/// columns in memory ([`columns::Columns`], the Python package's arrays).
pub trait RowSink {
    /// One row: time [s], bus voltages [V], DER currents [A], DER modes.
    fn row(&mut self, time: f64, v: &[f64], i: &[f64], modes: &[DerMode]) -> std::io::Result<()>;
    /// Called once after the last row: completes the output.
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// `time` [s] rounded to the nanosecond, so that k·h prints as the decimal it stands for:
/// the time column of every sink.
#[inline]
pub fn round_ns(time: f64) -> f64 {
    (time * 1e9).round() / 1e9
}

/// Name of the time column.
pub const TIME: &str = "time";

/// The quantity of a column of the time series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// `time` [s].
    Time,
    /// `v_<bus>`, the bus voltage [V].
    Voltage,
    /// `i_<der>`, the DER's current into the grid [A].
    Current,
    /// `mode_<der>`, the DER's [`DerMode`].
    Mode,
}

impl Quantity {
    /// The prefix of the column names of this quantity (`time` has none).
    pub fn prefix(self) -> &'static str {
        match self {
            Quantity::Time => TIME,
            Quantity::Voltage => "v_",
            Quantity::Current => "i_",
            Quantity::Mode => "mode_",
        }
    }

    /// The column's value type.
    pub fn kind(self) -> Type {
        match self {
            Quantity::Mode => Type::Str,
            _ => Type::F64,
        }
    }

    /// The unit of the column's values (empty for the mode).
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Time => "s",
            Quantity::Voltage => "V",
            Quantity::Current => "A",
            Quantity::Mode => "",
        }
    }

    /// The name of this quantity's column for `owner` (a bus or a DER id).
    pub fn column(self, owner: impl std::fmt::Display) -> String {
        match self {
            Quantity::Time => TIME.to_owned(),
            q => format!("{}{owner}", q.prefix()),
        }
    }

    /// The quantity and owner of a column `name` of the time series, if it is one.
    pub fn of(name: &str) -> Option<(Quantity, &str)> {
        if name == TIME {
            return Some((Quantity::Time, ""));
        }
        [Quantity::Voltage, Quantity::Current, Quantity::Mode]
            .into_iter()
            .find_map(|q| name.strip_prefix(q.prefix()).map(|owner| (q, owner)))
    }
}

/// The columns of one run's time series: the grid's buses and its DERs, in the scenario's
/// order.
#[derive(Clone, Copy, Debug)]
pub struct Schema<'a> {
    /// The bus ids, in the grid's order.
    pub buses: &'a [String],
    /// The DER ids, in the scenario's order.
    pub ders: &'a [u32],
}

impl Schema<'_> {
    /// Every column, in order: its name and quantity.
    pub fn columns(&self) -> Vec<(String, Quantity)> {
        let mut out = vec![(TIME.to_owned(), Quantity::Time)];
        let by_bus = |q: Quantity| self.buses.iter().map(move |b| (q.column(b), q));
        let by_der = |q: Quantity| self.ders.iter().map(move |d| (q.column(d), q));
        out.extend(by_bus(Quantity::Voltage));
        out.extend(by_der(Quantity::Current));
        out.extend(by_der(Quantity::Mode));
        out
    }

    /// Every column's name, in order.
    pub fn names(&self) -> Vec<String> {
        self.columns().into_iter().map(|(n, _)| n).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_columns_are_time_then_voltages_currents_and_modes() {
        let buses = ["pcc".to_owned(), "b2".to_owned()];
        let schema = Schema {
            buses: &buses,
            ders: &[3, 7],
        };
        assert_eq!(
            schema.names(),
            ["time", "v_pcc", "v_b2", "i_3", "i_7", "mode_3", "mode_7"]
        );
        for (name, q) in schema.columns() {
            assert_eq!(Quantity::of(&name).map(|(q, _)| q), Some(q), "{name}");
        }
        assert_eq!(Quantity::of("v_pcc"), Some((Quantity::Voltage, "pcc")));
        assert_eq!(Quantity::of("mode_12"), Some((Quantity::Mode, "12")));
        assert_eq!(Quantity::of("j_sc"), None);
    }

    #[test]
    fn mode_codes_index_the_names() {
        for m in [DerMode::Off, DerMode::Csc, DerMode::Vsc] {
            assert_eq!(MODE_NAMES[m.code() as usize], m.as_str());
        }
    }
}
