//! The cost of recording a time series, apart from the simulation that makes it: rows of the
//! case study's shape (1 bus, 9 DERs: 11 `f64` and 9 modes a row) pushed into each sink.
//! An hour at the default 1 ms is 3 600 001 rows: multiply the per-row figure
//! (docs/performance.md, "From Python").

use sdmg_sim::DerMode;
use sdmg_sim::RowSink;
use sdmg_sim::series::columns::Columns;
use sdmg_sim::series::recorder::{Csv, Recorder};

fn main() {
    divan::main();
}

const ROWS: usize = 100_000;
const DERS: usize = 9;

/// `ROWS` rows of varying values into `sink`.
fn feed(sink: &mut dyn RowSink) {
    let modes = [
        DerMode::Vsc,
        DerMode::Csc,
        DerMode::Vsc,
        DerMode::Off,
        DerMode::Csc,
        DerMode::Vsc,
        DerMode::Csc,
        DerMode::Csc,
        DerMode::Vsc,
    ];
    let mut i = [0.0; DERS];
    for k in 0..ROWS {
        let t = k as f64 * 1e-3;
        for (d, x) in i.iter_mut().enumerate() {
            *x = 1.5 + 0.01 * (k % 97) as f64 + d as f64;
        }
        sink.row(t, &[380.0 + 1e-3 * (k % 13) as f64], &i, &modes)
            .unwrap();
    }
    sink.flush().unwrap();
}

/// Into memory, a vector per column, reserved for the rows as `sdmg.simulate` does: what
/// it hands to Python.
#[divan::bench(sample_count = 20)]
fn columns_100k_rows(bencher: divan::Bencher) {
    bencher.bench(|| {
        let mut cols = Columns::new(1, DERS);
        cols.reserve(ROWS as u64);
        feed(&mut cols);
        cols
    });
}

/// As CSV text, to a writer that drops it: what `sdmg simulate` writes.
#[divan::bench(sample_count = 20)]
fn csv_100k_rows(bencher: divan::Bencher) {
    let ids: Vec<u32> = (1..=DERS as u32).collect();
    bencher.bench(|| {
        let mut out = Csv::new(std::io::sink());
        let mut r = Recorder::new(&mut out, &["bus".to_string()], &ids);
        feed(&mut r);
    });
}
