//! The protection event log: every relay operation and every consequence (branch, generator
//! or load lost, island formed, bus de-energised, collapse), with time and cause.

use std::fmt;
use std::io::Write;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A relay operated.
    RelayOperation,
    /// A branch left the network.
    BranchLost,
    /// A machine went out of service (tripped or on a de-energised bus).
    GeneratorLost,
    /// Part of a load was shed.
    LoadShed,
    /// A load was lost entirely (shed to zero or on a de-energised bus).
    LoadLost,
    /// The network split into more islands.
    IslandFormed,
    /// A bus lost its supply.
    BusDeenergised,
    /// The numerical solution failed: the system collapsed.
    Collapse,
}

impl fmt::Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            EventKind::RelayOperation => "relay_operation",
            EventKind::BranchLost => "branch_lost",
            EventKind::GeneratorLost => "generator_lost",
            EventKind::LoadShed => "load_shed",
            EventKind::LoadLost => "load_lost",
            EventKind::IslandFormed => "island_formed",
            EventKind::BusDeenergised => "bus_deenergised",
            EventKind::Collapse => "collapse",
        };
        f.write_str(s)
    }
}

/// One log entry.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Event {
    /// Time, s.
    pub t: f64,
    /// What happened.
    pub kind: EventKind,
    /// The element: `branch 16-19(1)`, `generator 33(1)`, `load 4(1)`, `bus 12`, `islands 2`.
    pub element: String,
    /// Why: the relay and its measurement, `event` for a scheduled disturbance, or the
    /// mechanism (`island without generation`).
    pub cause: String,
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "t = {:8.4} s  {:<16} {:<22} {}",
            self.t, self.kind, self.element, self.cause
        )
    }
}

/// Quotes a CSV field when needed.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes `events` as CSV with header `t,kind,element,cause` (time to 0.1 ms).
pub fn write_csv<W: Write>(events: &[Event], mut w: W) -> std::io::Result<()> {
    writeln!(w, "t,kind,element,cause")?;
    for e in events {
        writeln!(
            w,
            "{:.4},{},{},{}",
            e.t,
            e.kind,
            csv_field(&e.element),
            csv_field(&e.cause)
        )?;
    }
    Ok(())
}
