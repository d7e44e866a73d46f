//! The time series in memory, one column per quantity: what `sdmg simulate` writes to
//! `timeseries.csv` ([`super::recorder::Recorder`]), the same values, for a caller that wants
//! arrays (the Python package's Arrow table) rather than text.

use super::{DerMode, RowSink, round_ns};

/// Rows kept row by row before they go into the columns together.
const STAGED_ROWS: usize = 256;

/// The columns `time, v_<bus>…, i_<der>…, mode_<der>…` of the CSV, in that order.
///
/// Rows come in one at a time between simulation steps, whose work pushes the ends of twenty
/// columns out of the cache; so a row is first written whole into a small row-major stage,
/// and every [`STAGED_ROWS`] rows the stage goes into the columns in one pass. The fields
/// hold every row once the sink is flushed ([`RowSink::flush`], which a run's end calls).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    /// Time [s], rounded to the nanosecond as the CSV prints it.
    pub time: Vec<f64>,
    /// By bus, its voltage [V].
    pub voltage: Vec<Vec<f64>>,
    /// By DER, its current [A].
    pub current: Vec<Vec<f64>>,
    /// By DER, its mode as an index into [`super::MODE_NAMES`].
    pub modes: Vec<Vec<u8>>,
    /// Rows not yet in the columns: their numbers (time, voltages, currents) row after row.
    staged: Vec<f64>,
    /// Their mode codes, row after row.
    staged_modes: Vec<u8>,
}

impl Columns {
    /// Empty columns for `buses` buses and `ders` DERs.
    pub fn new(buses: usize, ders: usize) -> Columns {
        Columns {
            time: Vec::new(),
            voltage: vec![Vec::new(); buses],
            current: vec![Vec::new(); ders],
            modes: vec![Vec::new(); ders],
            staged: Vec::new(),
            staged_modes: Vec::new(),
        }
    }

    /// The numbers of a row: time, the voltages, the currents.
    fn width(&self) -> usize {
        1 + self.voltage.len() + self.current.len()
    }

    /// Moves the staged rows into the fields ([`RowSink::flush`] does it too).
    pub fn unstage(&mut self) {
        let width = self.width();
        let columns = std::iter::once(&mut self.time)
            .chain(&mut self.voltage)
            .chain(&mut self.current);
        for (k, col) in columns.enumerate() {
            col.extend(self.staged.iter().skip(k).step_by(width));
        }
        let ders = self.modes.len();
        for (k, col) in self.modes.iter_mut().enumerate() {
            col.extend(self.staged_modes.iter().skip(k).step_by(ders));
        }
        self.staged.clear();
        self.staged_modes.clear();
    }

    /// Makes room for `rows` more rows where the memory allows it (e.g.
    /// [`crate::Simulation::rows_left`]), so that the columns do not move while they grow.
    /// Only address space is taken: a run that stops early touches no more than it records.
    pub fn reserve(&mut self, rows: u64) {
        let Ok(rows) = usize::try_from(rows) else {
            return;
        };
        // try_: a reservation the allocator refuses leaves the columns to grow on demand
        let _ = self.time.try_reserve_exact(rows);
        for c in self.voltage.iter_mut().chain(&mut self.current) {
            let _ = c.try_reserve_exact(rows);
        }
        for c in &mut self.modes {
            let _ = c.try_reserve_exact(rows);
        }
    }

    /// Rows so far, staged ones included.
    pub fn len(&self) -> usize {
        self.time.len() + self.staged.len() / self.width()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Takes the rows so far, all in the columns, leaving these empty.
    pub fn take(&mut self) -> Columns {
        self.unstage();
        let empty = Columns::new(self.voltage.len(), self.current.len());
        std::mem::replace(self, empty)
    }
}

impl RowSink for Columns {
    fn row(&mut self, time: f64, v: &[f64], i: &[f64], modes: &[DerMode]) -> std::io::Result<()> {
        // the row's values must match the columns: a short one would shift every later row
        assert_eq!(
            (v.len(), i.len(), modes.len()),
            (self.voltage.len(), self.current.len(), self.modes.len()),
            "a row of the columns' shape"
        );
        self.staged.push(round_ns(time));
        self.staged.extend_from_slice(v);
        self.staged.extend_from_slice(i);
        self.staged_modes
            .extend(modes.iter().map(|m| m.code() as u8));
        if self.staged.len() >= STAGED_ROWS * self.width() {
            self.unstage();
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.unstage();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows across several stages, and a part stage: every value in its column, in order,
    /// whether the rows are flushed or taken.
    #[test]
    fn staged_rows_reach_their_columns() {
        let n = 2 * STAGED_ROWS + 7;
        let mut cols = Columns::new(2, 3);
        let modes = [DerMode::Off, DerMode::Csc, DerMode::Vsc];
        for k in 0..n {
            let x = k as f64;
            cols.row(x * 1e-3, &[x, -x], &[x + 0.5, x + 1.5, x + 2.5], &modes)
                .unwrap();
            assert_eq!(cols.len(), k + 1);
        }
        let mut taken = cols.clone().take();
        assert_eq!(taken.time.len(), n);
        cols.flush().unwrap();
        assert_eq!(cols.time.len(), n);
        for k in 0..n {
            let x = k as f64;
            assert_eq!(cols.time[k], round_ns(x * 1e-3));
            assert_eq!((cols.voltage[0][k], cols.voltage[1][k]), (x, -x));
            assert_eq!(cols.current[2][k], x + 2.5);
            assert_eq!(
                [cols.modes[0][k], cols.modes[1][k], cols.modes[2][k]],
                [0, 1, 2]
            );
        }
        taken.unstage();
        assert_eq!(taken, cols);
    }

    #[test]
    #[should_panic(expected = "a row of the columns' shape")]
    fn a_row_of_another_shape_is_a_bug() {
        let mut cols = Columns::new(1, 2);
        let _ = cols.row(0.0, &[1.0], &[1.0], &[DerMode::Csc, DerMode::Csc]);
    }
}
