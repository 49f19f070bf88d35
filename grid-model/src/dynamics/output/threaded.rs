//! A sink that runs another sink on a writer thread: rows are copied into chunks, and
//! full chunks go to the thread through a bounded channel, so formatting, compression and
//! file writes overlap the simulation when a second core is free. Chunks come back to be
//! reused, so a steady run allocates nothing per row; at most [`IN_FLIGHT`] + 2 chunks
//! exist at once.

use std::io;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

use super::Sink;

/// Values (f64) per chunk handed to the writer thread: small, because the rows of the last
/// chunk are written after the simulation ends (a chunk of 32 k values left 4–5 ms of
/// IEEE 39's Parquet to do after the run), large enough that a hand-over (a wake-up of the
/// thread) costs little beside the rows it carries.
const CHUNK_VALUES: usize = 8 << 10;

/// Chunks queued for the writer thread before [`Threaded::row`] waits for it.
pub const IN_FLIGHT: usize = 8;

enum Msg {
    Begin(Vec<String>),
    /// Rows of `1 + names` values each (`t` first).
    Rows(Vec<f64>),
}

/// Runs a [`Sink`] on its own thread (see the module documentation). Errors of the inner
/// sink show up at the next row handed over or at [`Sink::finish`].
pub struct Threaded {
    tx: Option<SyncSender<Msg>>,
    back: Receiver<Vec<f64>>,
    handle: Option<JoinHandle<io::Result<()>>>,
    chunk: Vec<f64>,
    width: usize,
    chunk_rows: usize,
}

impl Threaded {
    /// Starts a writer thread that owns `inner`.
    pub fn new(mut inner: Box<dyn Sink + Send>) -> io::Result<Self> {
        let (tx, rx) = mpsc::sync_channel::<Msg>(IN_FLIGHT);
        let (back_tx, back) = mpsc::channel::<Vec<f64>>();
        let handle = std::thread::Builder::new()
            .name("trajectory-writer".into())
            .spawn(move || -> io::Result<()> {
                let mut width = 1;
                for msg in rx {
                    match msg {
                        Msg::Begin(names) => {
                            width = names.len() + 1;
                            inner.begin(&names)?;
                        }
                        Msg::Rows(mut rows) => {
                            for r in rows.chunks_exact(width) {
                                inner.row(r[0], &r[1..])?;
                            }
                            rows.clear();
                            // The other side may be gone after an error; nothing to do then.
                            let _ = back_tx.send(rows);
                        }
                    }
                }
                inner.finish()
            })?;
        Ok(Threaded {
            tx: Some(tx),
            back,
            handle: Some(handle),
            chunk: Vec::new(),
            width: 1,
            chunk_rows: 1,
        })
    }

    /// Hands `msg` to the thread; if the thread has stopped, returns its error.
    fn send(&mut self, msg: Msg) -> io::Result<()> {
        let sent = match &self.tx {
            Some(tx) => tx.send(msg).is_ok(),
            None => false,
        };
        if sent {
            Ok(())
        } else {
            Err(self
                .join()
                .err()
                .unwrap_or_else(|| io::Error::other("the trajectory writer thread stopped")))
        }
    }

    fn join(&mut self) -> io::Result<()> {
        self.tx = None;
        match self.handle.take() {
            Some(h) => h
                .join()
                .map_err(|_| io::Error::other("the trajectory writer thread panicked"))?,
            None => Ok(()),
        }
    }
}

impl Sink for Threaded {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.width = names.len() + 1;
        self.chunk_rows = (CHUNK_VALUES / self.width).max(1);
        self.chunk = Vec::with_capacity(self.chunk_rows * self.width);
        self.send(Msg::Begin(names.to_vec()))
    }

    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        self.chunk.push(t);
        self.chunk.extend_from_slice(&values[..self.width - 1]);
        if self.chunk.len() >= self.chunk_rows * self.width {
            let next = match self.back.try_recv() {
                Ok(v) => v,
                Err(_) => Vec::with_capacity(self.chunk_rows * self.width),
            };
            let full = std::mem::replace(&mut self.chunk, next);
            self.send(Msg::Rows(full))?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        if !self.chunk.is_empty() {
            let last = std::mem::take(&mut self.chunk);
            self.send(Msg::Rows(last))?;
        }
        self.join()
    }
}

impl Drop for Threaded {
    fn drop(&mut self) {
        // Without `finish` (an earlier error), still let the thread end.
        self.tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
