//! Streamed CSV: header `t,<names>`, one line per row, numbers in their shortest
//! round-trip form (`zmij`, the same digits as `ryu`), so reading a file back gives the
//! written values exactly: the computed `f64`s, or with [`Precision::F32`] the channel values
//! rounded to `f32` (read back as `f32`).

use std::io::{self, Write};

use super::{Precision, Sink};

/// Bytes a [`CsvSink`] gathers before it writes them out.
const CHUNK: usize = 128 << 10;

/// A CSV writer of trajectory rows. It formats straight into its own buffer and writes
/// to `out` in chunks of about [`CHUNK`] bytes, so `out` needs no `BufWriter`.
pub struct CsvSink<W: Write> {
    out: W,
    buf: Vec<u8>,
    fmt: zmij::Buffer,
    precision: Precision,
}

impl<W: Write> CsvSink<W> {
    /// A writer into `out`.
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            buf: Vec::with_capacity(CHUNK + 4096),
            fmt: zmij::Buffer::new(),
            precision: Precision::F64,
        }
    }

    /// Channel values written at `precision` (`t` stays `f64`).
    pub fn with_precision(mut self, precision: Precision) -> Self {
        self.precision = precision;
        self
    }

    /// The underlying writer (after [`Sink::finish`], everything is in it).
    pub fn into_inner(self) -> W {
        self.out
    }

    fn spill(&mut self) -> io::Result<()> {
        if self.buf.len() >= CHUNK {
            self.out.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }
}

impl<W: Write> Sink for CsvSink<W> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.buf.push(b't');
        for n in names {
            self.buf.push(b',');
            self.buf.extend_from_slice(n.as_bytes());
            self.spill()?;
        }
        self.buf.push(b'\n');
        self.spill()
    }

    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        // Integers print as `1.0`, large exponents as `1e+16`: any float parser reads both.
        self.buf.extend_from_slice(self.fmt.format(t).as_bytes());
        for &v in values {
            self.buf.push(b',');
            let text = match self.precision {
                Precision::F64 => self.fmt.format(v),
                Precision::F32 => self.fmt.format(v as f32),
            };
            self.buf.extend_from_slice(text.as_bytes());
        }
        self.buf.push(b'\n');
        self.spill()
    }

    fn finish(&mut self) -> io::Result<()> {
        self.out.write_all(&self.buf)?;
        self.buf.clear();
        self.out.flush()
    }
}
