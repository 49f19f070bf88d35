//! Streamed trajectory output: channels chosen by a spec ([`channels`]), rows picked by a
//! stride that always keeps event instants ([`Streamer`]), written as they are produced to
//! one or more [`Sink`]s (CSV here, Parquet in the CLI, a bounded in-memory copy for plots),
//! optionally on a writer thread ([`Threaded`]).

pub mod channels;
pub mod csv;
pub mod threaded;

use std::io;

use super::sim::Simulation;
use super::trajectory::Trajectory;
pub use channels::{parse_spec, resolve, ChannelError, ChannelSet, Sampler, DEFAULT_CHANNELS};
pub use csv::CsvSink;
pub use threaded::Threaded;

/// Width of the channel values a trajectory file stores; `t` is always `f64`, so event
/// instants stay exact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    /// The computed values, exactly.
    #[default]
    F64,
    /// Each value rounded to the nearest `f32` (relative error ≤ 6e-8), as PSS/E's channel
    /// files store them: half the bytes before compression.
    F32,
}

/// A destination of trajectory rows.
pub trait Sink {
    /// Called once, before any row, with the column names (without `t`).
    fn begin(&mut self, names: &[String]) -> io::Result<()>;
    /// One row at time `t` (`values.len()` equals the number of names).
    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()>;
    /// Called once after the last row: flushes and closes.
    fn finish(&mut self) -> io::Result<()>;
}

impl Sink for Trajectory {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        self.push(t, values);
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        (**self).begin(names)
    }
    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        (**self).row(t, values)
    }
    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
}

/// A bounded in-memory copy of some columns (for a plot): the columns whose names start
/// with one of the prefixes, at most `2·cap` rows — when full, every other row is dropped
/// and the stride doubles, so any run length fits.
#[derive(Debug, Clone, Default)]
pub struct Decimated {
    /// The kept rows.
    pub traj: Trajectory,
    prefixes: Vec<String>,
    cols: Vec<usize>,
    row: Vec<f64>,
    cap: usize,
    stride: u64,
    seen: u64,
}

impl Decimated {
    /// Keeps columns starting with any of `prefixes`, about `cap` rows (at least 2).
    pub fn new(prefixes: &[&str], cap: usize) -> Self {
        Decimated {
            prefixes: prefixes.iter().map(|p| p.to_string()).collect(),
            cap: cap.max(2),
            stride: 1,
            ..Default::default()
        }
    }

    fn compact(&mut self) {
        let n = self.traj.names.len();
        let rows = self.traj.t.len();
        let mut w = 0;
        for r in (0..rows).step_by(2) {
            self.traj.t[w] = self.traj.t[r];
            self.traj.values.copy_within(r * n..(r + 1) * n, w * n);
            w += 1;
        }
        self.traj.t.truncate(w);
        self.traj.values.truncate(w * n);
        self.stride *= 2;
    }
}

impl Sink for Decimated {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.cols = (0..names.len())
            .filter(|&c| {
                self.prefixes
                    .iter()
                    .any(|p| names[c].starts_with(p.as_str()))
            })
            .collect();
        self.traj = Trajectory::new(self.cols.iter().map(|&c| names[c].clone()).collect());
        self.row = vec![0.0; self.cols.len()];
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        let keep = self.seen % self.stride == 0;
        self.seen += 1;
        if !keep {
            return Ok(());
        }
        for (r, &c) in self.row.iter_mut().zip(&self.cols) {
            *r = values[c];
        }
        self.traj.push(t, &self.row);
        if self.traj.len() >= 2 * self.cap {
            self.compact();
        }
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Which instants become rows: every `every`-th step (counted from the start), every
/// event instant (the row before and the row after the event, both at the event time),
/// the first instant and the last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stride {
    /// Write every this many steps (≥ 1).
    pub every: u64,
}

impl Default for Stride {
    fn default() -> Self {
        Stride { every: 1 }
    }
}

impl Stride {
    /// The stride giving rows every `dt` seconds with step `h`: `dt` must be a positive
    /// multiple of `h` (to 1e-6 relative).
    pub fn from_dt(dt: f64, h: f64) -> Result<Stride, String> {
        let n = (dt / h).round();
        if !(dt.is_finite() && dt > 0.0 && n >= 1.0 && ((n * h - dt).abs() <= 1e-6 * dt)) {
            return Err(format!(
                "output interval {dt} s must be a positive multiple of the step {h} s"
            ));
        }
        Ok(Stride { every: n as u64 })
    }
}

/// Samples a simulation at every instant it reports and writes the rows a [`Stride`] picks
/// to every sink as they come. Holds the last sampled row, so the row just before an
/// event can be written when the event shows up. Writing stops at the first I/O error, which
/// [`Streamer::finish`] returns.
pub struct Streamer<'a> {
    sampler: Sampler,
    sinks: Vec<Box<dyn Sink + 'a>>,
    stride: Stride,
    steps: u64,
    prev: Vec<f64>,
    prev_t: f64,
    prev_written: bool,
    started: bool,
    rows: u64,
    error: Option<io::Error>,
}

impl<'a> Streamer<'a> {
    /// A streamer of `set` into `sinks`; calls each sink's [`Sink::begin`].
    pub fn new(
        set: ChannelSet,
        stride: Stride,
        mut sinks: Vec<Box<dyn Sink + 'a>>,
    ) -> io::Result<Self> {
        for s in &mut sinks {
            s.begin(&set.names)?;
        }
        let n = set.names.len();
        Ok(Streamer {
            sampler: Sampler::new(set),
            sinks,
            stride: Stride {
                every: stride.every.max(1),
            },
            steps: 0,
            prev: vec![0.0; n],
            prev_t: f64::NAN,
            prev_written: true,
            started: false,
            rows: 0,
            error: None,
        })
    }

    /// The column names.
    pub fn names(&self) -> &[String] {
        &self.sampler.channels().names
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    fn write(&mut self, t: f64) {
        if self.error.is_some() {
            return;
        }
        let row = &self.prev;
        for s in &mut self.sinks {
            if let Err(e) = s.row(t, row) {
                self.error = Some(e);
                return;
            }
        }
        self.rows += 1;
    }

    /// Observes the current instant of `sim` (call at the start and from the run's
    /// observer). Returns `false` after a write error (to stop the run).
    pub fn observe(&mut self, sim: &Simulation) -> bool {
        self.sampler.observe(sim);
        let t = sim.t();
        let event = self.started && t == self.prev_t;
        if event && !self.prev_written {
            self.write(self.prev_t);
        } else if self.started && !event {
            self.steps += 1;
        }
        let write = !self.started || event || self.steps % self.stride.every == 0;
        self.sampler.sample(sim, &mut self.prev);
        self.prev_t = t;
        self.started = true;
        self.prev_written = write;
        if write {
            self.write(t);
        }
        self.error.is_none()
    }

    /// Writes the last instant if the stride skipped it, then finishes every sink.
    pub fn finish(mut self) -> io::Result<u64> {
        if self.started && !self.prev_written {
            self.write(self.prev_t);
        }
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        for s in &mut self.sinks {
            s.finish()?;
        }
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests;
