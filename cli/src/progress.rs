//! Progress of a long command: an indicatif bar (count, rate, ETA) when stderr is a
//! terminal, a plain line at most every ten seconds (and at the end) when it is not.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// Seconds between two plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(10);

/// The bar's template (also used by `sweep`).
pub const TEMPLATE: &str = "{elapsed_precise} [{bar:40}] {pos}/{len} {per_sec} ETA {eta} {msg}";

/// An indicatif bar on a terminal, or nothing.
pub fn bar(total: usize) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(total as u64);
        let style = ProgressStyle::with_template(TEMPLATE)
            .map(|s| s.progress_chars("=> "))
            .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar
    })
}

/// A counter of work items.
pub struct Progress {
    bar: Option<ProgressBar>,
    what: &'static str,
    total: AtomicUsize,
    done: AtomicUsize,
    start: Instant,
    last_line: Mutex<Instant>,
}

impl Progress {
    /// `total` items of `what` (e.g. "outages").
    pub fn new(total: usize, what: &'static str) -> Progress {
        Progress {
            bar: bar(total),
            what,
            total: AtomicUsize::new(total),
            done: AtomicUsize::new(0),
            start: Instant::now(),
            last_line: Mutex::new(Instant::now()),
        }
    }

    /// Changes the expected total (work found to be shorter or longer).
    pub fn set_total(&self, total: usize) {
        self.total.store(total, Ordering::Relaxed);
        if let Some(b) = &self.bar {
            b.set_length(total as u64);
        }
    }

    /// Counts one item done; `msg` says what it was.
    pub fn inc(&self, msg: &str) {
        self.set_done(self.done.load(Ordering::Relaxed) + 1, msg);
    }

    /// Sets the count of items done.
    pub fn set_done(&self, n: usize, msg: &str) {
        self.done.fetch_max(n, Ordering::Relaxed);
        let total = self.total.load(Ordering::Relaxed);
        if let Some(b) = &self.bar {
            b.set_message(msg.to_string());
            b.set_position(n as u64);
            return;
        }
        let Ok(mut last) = self.last_line.lock() else {
            return;
        };
        if last.elapsed() >= LINE_EVERY || n >= total {
            *last = Instant::now();
            let t = self.start.elapsed().as_secs_f64();
            let rate = n as f64 / t.max(1e-9);
            let eta = total.saturating_sub(n) as f64 / rate.max(1e-9);
            eprintln!(
                "{n}/{total} {}, {rate:.2}/s, ETA {eta:.0} s{}",
                self.what,
                if msg.is_empty() {
                    String::new()
                } else {
                    format!(" ({msg})")
                }
            );
        }
    }

    /// A line of its own, above the bar when there is one.
    pub fn note(&self, line: &str) {
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    /// Ends the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
