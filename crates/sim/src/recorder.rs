//! Streams decimated samples to a CSV writer: memory stays flat whatever the duration.

use std::io::{self, Write};

/// Writes `time,v_<bus>…,i_<der>…,mode_<der>…` rows.
///
/// Rows are formatted straight into one buffer that goes to the writer in 64 KiB chunks
/// (one copy per byte, no per-row allocation).
pub struct Recorder<W: Write> {
    out: W,
    buf: ryu::Buffer,
    pending: Vec<u8>,
}

const CHUNK: usize = 1 << 16;

impl<W: Write> Recorder<W> {
    /// Writes the header.
    pub fn new(out: W, buses: &[String], ders: &[u32]) -> io::Result<Self> {
        let mut header = String::from("time");
        for b in buses {
            header.push_str(&format!(",v_{b}"));
        }
        for d in ders {
            header.push_str(&format!(",i_{d}"));
        }
        for d in ders {
            header.push_str(&format!(",mode_{d}"));
        }
        header.push('\n');
        let mut pending = Vec::with_capacity(CHUNK + 4096);
        pending.extend_from_slice(header.as_bytes());
        Ok(Recorder {
            out,
            buf: ryu::Buffer::new(),
            pending,
        })
    }

    /// One row: time [s], bus voltages [V], DER currents [A], DER modes.
    pub fn row(&mut self, time: f64, v: &[f64], i: &[f64], modes: &[&str]) -> io::Result<()> {
        // Rounded to the nanosecond so that k·h prints as the decimal it stands for.
        let t = (time * 1e9).round() / 1e9;
        self.pending
            .extend_from_slice(self.buf.format(t).as_bytes());
        for &x in v.iter().chain(i) {
            self.pending.push(b',');
            self.pending
                .extend_from_slice(self.buf.format(x).as_bytes());
        }
        for m in modes {
            self.pending.push(b',');
            self.pending.extend_from_slice(m.as_bytes());
        }
        self.pending.push(b'\n');
        if self.pending.len() >= CHUNK {
            self.out.write_all(&self.pending)?;
            self.pending.clear();
        }
        Ok(())
    }

    /// Writes out every row so far.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.write_all(&self.pending)?;
        self.pending.clear();
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_header_and_rows() {
        let mut out = Vec::new();
        {
            let mut r = Recorder::new(&mut out, &["bus".into()], &[1, 2]).unwrap();
            r.row(0.1 + 0.2, &[380.0], &[1.5, -2.0], &["vsc", "csc"])
                .unwrap();
            r.flush().unwrap();
        }
        let text = String::from_utf8(out).unwrap();
        assert_eq!(
            text,
            "time,v_bus,i_1,i_2,mode_1,mode_2\n0.3,380.0,1.5,-2.0,vsc,csc\n"
        );
    }
}
