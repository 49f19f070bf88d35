//! Streamed CSV: header `t,<names>`, one line per row, numbers in their shortest
//! round-trip form (`ryu`), so reading a file back gives the written values exactly.

use std::io::{self, Write};

use super::Sink;

/// A CSV writer of trajectory rows (buffers one line; wrap files in a `BufWriter`).
pub struct CsvSink<W: Write> {
    out: W,
    line: Vec<u8>,
    fmt: ryu::Buffer,
}

impl<W: Write> CsvSink<W> {
    /// A writer into `out`.
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            line: Vec::with_capacity(1 << 16),
            fmt: ryu::Buffer::new(),
        }
    }

    /// The underlying writer.
    pub fn into_inner(self) -> W {
        self.out
    }

    fn number(&mut self, v: f64) {
        // ryu writes integers as `1.0`; any float parser reads them back.
        self.line.extend_from_slice(self.fmt.format(v).as_bytes());
    }
}

impl<W: Write> Sink for CsvSink<W> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.line.clear();
        self.line.push(b't');
        for n in names {
            self.line.push(b',');
            self.line.extend_from_slice(n.as_bytes());
        }
        self.line.push(b'\n');
        self.out.write_all(&self.line)
    }

    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        self.line.clear();
        self.number(t);
        for &v in values {
            self.line.push(b',');
            self.number(v);
        }
        self.line.push(b'\n');
        self.out.write_all(&self.line)
    }

    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}
