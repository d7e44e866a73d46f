//! The time series in memory, one column per quantity: what `sdmg simulate` writes to
//! `timeseries.csv` ([`crate::recorder::Recorder`]), the same values, for a caller that wants
//! arrays (the Python package's Arrow table) rather than text.

use crate::world::RowSink;

/// A DER's mode in a row: the codes of [`Columns::modes`], and their names in the CSV.
pub const MODE_NAMES: [&str; 3] = ["off", "csc", "vsc"];

/// The columns `time, v_<bus>…, i_<der>…, mode_<der>…` of the CSV, in that order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    /// Time [s], rounded to the nanosecond as the CSV prints it.
    pub time: Vec<f64>,
    /// By bus, its voltage [V].
    pub voltage: Vec<Vec<f64>>,
    /// By DER, its current [A].
    pub current: Vec<Vec<f64>>,
    /// By DER, its mode as an index into [`MODE_NAMES`].
    pub modes: Vec<Vec<u8>>,
}

impl Columns {
    /// Empty columns for `buses` buses and `ders` DERs.
    pub fn new(buses: usize, ders: usize) -> Columns {
        Columns {
            time: Vec::new(),
            voltage: vec![Vec::new(); buses],
            current: vec![Vec::new(); ders],
            modes: vec![Vec::new(); ders],
        }
    }

    /// Rows so far.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Takes the rows so far, leaving the columns empty.
    pub fn take(&mut self) -> Columns {
        let empty = Columns::new(self.voltage.len(), self.current.len());
        std::mem::replace(self, empty)
    }
}

impl RowSink for Columns {
    fn row(&mut self, time: f64, v: &[f64], i: &[f64], modes: &[&str]) -> std::io::Result<()> {
        // as the CSV: rounded to the nanosecond
        self.time.push((time * 1e9).round() / 1e9);
        for (col, &x) in self.voltage.iter_mut().zip(v) {
            col.push(x);
        }
        for (col, &x) in self.current.iter_mut().zip(i) {
            col.push(x);
        }
        for (col, m) in self.modes.iter_mut().zip(modes) {
            let code = MODE_NAMES.iter().position(|n| n == m).unwrap_or(0);
            col.push(code as u8);
        }
        Ok(())
    }
}
