//! The time series of a run: rows gathered in [`Table`] chunks of at most [`CHUNK_ROWS`] rows
//! and [`CHUNK_CELLS`] values and handed to a [`Sink`] (a CSV file, a Parquet file, memory):
//! memory stays flat whatever the duration and the number of buses and DERs.
//!
//! The columns are those of [`Schema`].

use super::{DerMode, RowSink, Schema, round_ns};
use crate::table::{Table, Values, push_f64, push_text};
use std::borrow::Cow;
use std::io::{self, Write};

/// The most rows a chunk holds before it goes to the sink.
pub const CHUNK_ROWS: usize = 4096;

/// The most values a chunk holds (rows × columns, at 16 to 24 bytes each): a wide time series
/// (a thousand buses and DERs, three thousand columns) goes out in chunks of fewer rows, so
/// its buffer stays at a few megabytes. Up to 64 columns a chunk has [`CHUNK_ROWS`] rows.
pub const CHUNK_CELLS: usize = CHUNK_ROWS * 64;

/// Where the chunks of a time series go.
pub trait Sink {
    /// Takes the next rows. The first call gives the columns (its chunk may have no rows);
    /// every chunk has the same columns.
    fn write(&mut self, chunk: &Table) -> io::Result<()>;
    /// Called once after the last chunk: completes the output.
    fn finish(&mut self) -> io::Result<()>;
    /// A sink that writes CSV gives its text stream here: after a first chunk with the
    /// columns and no rows (the header), the recorder writes the rows to it as CSV lines,
    /// formatted straight from each row's values. `None` (the default): every row goes
    /// through [`Sink::write`].
    fn csv_text(&mut self) -> Option<&mut dyn Write> {
        None
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn write(&mut self, chunk: &Table) -> io::Result<()> {
        (**self).write(chunk)
    }
    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
    fn csv_text(&mut self) -> Option<&mut dyn Write> {
        (**self).csv_text()
    }
}

/// CSV text ([`Table::write_csv`]): the header, then the rows.
pub struct Csv<W: Write> {
    out: W,
    started: bool,
}

impl<W: Write> Csv<W> {
    pub fn new(out: W) -> Self {
        Csv {
            out,
            started: false,
        }
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> Sink for Csv<W> {
    fn write(&mut self, chunk: &Table) -> io::Result<()> {
        chunk.write_csv(&mut self.out, !self.started)?;
        self.started = true;
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
    fn csv_text(&mut self) -> Option<&mut dyn Write> {
        Some(&mut self.out)
    }
}

/// A Parquet file ([`crate::table::parquet::Writer`]), completed by [`Sink::finish`].
#[cfg(feature = "parquet")]
pub struct Parquet<W: Write + Send> {
    writer: Option<crate::table::parquet::Writer<W>>,
}

#[cfg(feature = "parquet")]
impl<W: Write + Send> Parquet<W> {
    /// A file to `out` with `metadata` (see [`crate::table::provenance`]).
    pub fn new(out: W, metadata: Vec<(String, String)>) -> Self {
        Parquet {
            writer: Some(crate::table::parquet::Writer::new(out, metadata)),
        }
    }
}

#[cfg(feature = "parquet")]
impl<W: Write + Send> Sink for Parquet<W> {
    fn write(&mut self, chunk: &Table) -> io::Result<()> {
        match &mut self.writer {
            Some(w) => w.write(chunk).map_err(io::Error::other),
            None => Err(io::Error::other("the Parquet file is already complete")),
        }
    }
    fn finish(&mut self) -> io::Result<()> {
        match self.writer.take() {
            Some(w) => match w.finish().map_err(io::Error::other)? {
                Some(mut out) => out.flush(),
                None => Ok(()),
            },
            None => Ok(()),
        }
    }
}

/// Every row in memory: the whole time series as one [`Table`] (`None` before the first
/// chunk).
#[derive(Clone, Debug, Default)]
pub struct Collect {
    pub table: Option<Table>,
}

impl Sink for Collect {
    fn write(&mut self, chunk: &Table) -> io::Result<()> {
        match &mut self.table {
            Some(t) => t.append(chunk.clone()).map_err(io::Error::other),
            None => {
                self.table = Some(chunk.clone());
                Ok(())
            }
        }
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Gathers the rows of a run and passes them to its sink chunk by chunk.
pub struct Recorder<'a> {
    sink: &'a mut dyn Sink,
    chunk: Table,
    /// Rows of a full chunk: [`CHUNK_ROWS`], fewer for a wide table ([`CHUNK_CELLS`]).
    chunk_rows: usize,
    /// Whether a chunk went to the sink (the first one gives the columns, even if empty).
    started: bool,
    /// The rows as CSV lines not yet written to the sink's text stream ([`Sink::csv_text`]):
    /// `Some` once the header went out to a CSV sink. A wide row read back from a table of
    /// columns touches one cache line per column; formatted from the row's own slices, it
    /// streams.
    text: Option<Vec<u8>>,
}

/// Bytes of CSV lines gathered before they go to the sink's text stream.
const TEXT_BUFFER: usize = 1 << 16;

/// The columns of the time series of `buses` and `ders`, with no rows.
pub fn columns(buses: &[String], ders: &[u32]) -> Table {
    let schema = Schema { buses, ders };
    Table::new(
        schema
            .columns()
            .into_iter()
            .map(|(name, q)| (name, q.kind())),
    )
}

impl RowSink for Recorder<'_> {
    fn row(&mut self, time: f64, v: &[f64], i: &[f64], modes: &[DerMode]) -> io::Result<()> {
        Recorder::row(self, time, v, i, modes)
    }

    fn flush(&mut self) -> io::Result<()> {
        Recorder::finish(self)
    }
}

impl<'a> Recorder<'a> {
    /// A recorder of the columns of `buses` and `ders` ([`columns`]) to `sink`.
    pub fn new(sink: &'a mut dyn Sink, buses: &[String], ders: &[u32]) -> Self {
        let chunk = columns(buses, ders);
        let chunk_rows = (CHUNK_CELLS / chunk.columns().len().max(1)).clamp(1, CHUNK_ROWS);
        Recorder {
            sink,
            chunk,
            chunk_rows,
            started: false,
            text: None,
        }
    }

    /// One row: time [s], bus voltages [V], DER currents [A], DER modes.
    pub fn row(&mut self, time: f64, v: &[f64], i: &[f64], modes: &[DerMode]) -> io::Result<()> {
        let t = round_ns(time);
        if !self.started && self.sink.csv_text().is_some() {
            self.send()?;
            self.text = Some(Vec::with_capacity(TEXT_BUFFER + 4096));
        }
        if let Some(line) = &mut self.text {
            assert_eq!(
                self.chunk.columns().len(),
                1 + v.len() + i.len() + modes.len(),
                "a row of the recorder's columns"
            );
            let mut buf = zmij::Buffer::new();
            push_f64(line, &mut buf, t);
            for &x in v.iter().chain(i) {
                line.push(b',');
                push_f64(line, &mut buf, x);
            }
            for m in modes {
                line.push(b',');
                push_text(line, m.as_str());
            }
            line.push(b'\n');
            if line.len() >= TEXT_BUFFER {
                self.write_text()?;
            }
            return Ok(());
        }
        let columns = self.chunk.columns_mut();
        assert_eq!(
            columns.len(),
            1 + v.len() + i.len() + modes.len(),
            "a row of the recorder's columns"
        );
        let (numbers, strings) = columns.split_at_mut(1 + v.len() + i.len());
        for (c, x) in numbers
            .iter_mut()
            .zip(std::iter::once(&t).chain(v).chain(i))
        {
            match &mut c.values {
                Values::F64(values) => values.push(Some(*x)),
                _ => unreachable!("the recorder's numeric columns are f64"),
            }
        }
        for (c, m) in strings.iter_mut().zip(modes) {
            match &mut c.values {
                // the name itself, not a copy: no allocation per row
                Values::Str(values) => values.push(Some(Cow::Borrowed(m.as_str()))),
                _ => unreachable!("the recorder's mode columns are strings"),
            }
        }
        if self.chunk.num_rows() >= self.chunk_rows {
            self.send()?;
        }
        Ok(())
    }

    fn send(&mut self) -> io::Result<()> {
        self.sink.write(&self.chunk)?;
        self.started = true;
        self.chunk.clear();
        Ok(())
    }

    /// Passes on the rows not yet passed (the columns, if no chunk was), and completes the
    /// output.
    /// Writes the gathered CSV lines to the sink's text stream.
    fn write_text(&mut self) -> io::Result<()> {
        if let Some(line) = &mut self.text {
            let out = self
                .sink
                .csv_text()
                .expect("a sink that gave its text stream keeps it");
            out.write_all(line)?;
            line.clear();
        }
        Ok(())
    }

    pub fn finish(&mut self) -> io::Result<()> {
        self.write_text()?;
        if !self.started || self.chunk.num_rows() > 0 {
            self.send()?;
        }
        self.sink.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Cell;

    fn csv_of(rows: usize) -> String {
        let mut sink = Csv::new(Vec::new());
        {
            let mut r = Recorder::new(&mut sink, &["bus".into()], &[1, 2]);
            for k in 0..rows {
                r.row(
                    0.1 + 0.2 + k as f64,
                    &[380.0],
                    &[1.5, -2.0],
                    &[DerMode::Vsc, DerMode::Csc],
                )
                .unwrap();
            }
            r.finish().unwrap();
        }
        String::from_utf8(sink.into_inner()).unwrap()
    }

    #[test]
    fn writes_header_and_rows() {
        assert_eq!(
            csv_of(1),
            "time,v_bus,i_1,i_2,mode_1,mode_2\n0.3,380.0,1.5,-2.0,vsc,csc\n"
        );
        assert_eq!(csv_of(0), "time,v_bus,i_1,i_2,mode_1,mode_2\n");
    }

    /// A wide table goes out in chunks of fewer rows, each at most `CHUNK_CELLS` values; a
    /// narrow one in chunks of `CHUNK_ROWS`.
    #[test]
    fn chunks_hold_a_bounded_number_of_values() {
        struct Sizes(Vec<(usize, usize)>);
        impl Sink for Sizes {
            fn write(&mut self, chunk: &Table) -> io::Result<()> {
                self.0.push((chunk.num_rows(), chunk.columns().len()));
                Ok(())
            }
            fn finish(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        for (buses, ders, rows) in [(1, 9, CHUNK_ROWS), (1000, 1000, CHUNK_CELLS / 3001)] {
            let names: Vec<String> = (0..buses).map(|b| format!("b{b}")).collect();
            let ids: Vec<u32> = (1..=ders).collect();
            let mut sizes = Sizes(Vec::new());
            {
                let mut r = Recorder::new(&mut sizes, &names, &ids);
                let (v, i) = (vec![380.0; buses], vec![1.0; ders as usize]);
                let modes = vec![DerMode::Csc; ders as usize];
                for k in 0..2 * rows + 1 {
                    r.row(k as f64, &v, &i, &modes).unwrap();
                }
                r.finish().unwrap();
            }
            let width = 1 + buses + 2 * ders as usize;
            assert_eq!(sizes.0, [(rows, width), (rows, width), (1, width)]);
            assert!(rows * width <= CHUNK_CELLS);
        }
    }

    /// Rows across chunks: one header, every row once, in order.
    #[test]
    fn chunks_make_one_file() {
        let n = 2 * CHUNK_ROWS + 5;
        let text = csv_of(n);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), n + 1);
        assert_eq!(text.matches("time").count(), 1);
        assert!(lines[1].starts_with("0.3,"));
        assert!(lines[n].ends_with(",vsc,csc"));
        let mut c = Collect::default();
        {
            let mut r = Recorder::new(&mut c, &["bus".into()], &[1]);
            for k in 0..n {
                r.row(k as f64, &[1.0], &[2.0], &[DerMode::Off]).unwrap();
            }
            r.finish().unwrap();
        }
        let t = c.table.unwrap();
        assert_eq!(t.num_rows(), n);
        assert_eq!(t.columns()[0].name, "time");
        assert_eq!(
            t.columns()[0].values.get(n - 1),
            Cell::F64(Some((n - 1) as f64))
        );
    }
}
