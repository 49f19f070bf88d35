//! Disturbances: what a user asks for (`EventSpec`, with external bus numbers) and what the
//! simulator applies (`Action`, with indices into the case).

use crate::case::Case;
use std::fmt;

/// A disturbance as a user states it, with external bus numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventSpec {
    /// Bus fault to ground through `r + jx` (pu, system base) from `t_on` to `t_off`.
    Fault {
        /// Faulted bus.
        bus: u32,
        /// Fault application time, s.
        t_on: f64,
        /// Fault clearing time, s.
        t_off: f64,
        /// Fault resistance, pu.
        #[serde(default)]
        r: f64,
        /// Fault reactance, pu.
        #[serde(default = "default_fault_x")]
        x: f64,
    },
    /// Opening of a branch (line or transformer).
    Trip {
        /// From bus.
        from: u32,
        /// To bus.
        to: u32,
        /// Circuit identifier; `None` matches the first branch between the buses.
        #[serde(default)]
        ckt: Option<String>,
        /// Time, s.
        t: f64,
    },
    /// Closing of a branch.
    Close {
        /// From bus.
        from: u32,
        /// To bus.
        to: u32,
        /// Circuit identifier.
        #[serde(default)]
        ckt: Option<String>,
        /// Time, s.
        t: f64,
    },
    /// Generator trip.
    GenTrip {
        /// Generator bus.
        bus: u32,
        /// Machine identifier; `None` matches the first machine at the bus.
        #[serde(default)]
        id: Option<String>,
        /// Time, s.
        t: f64,
    },
    /// Scaling of every load at a bus by `factor` (0 trips them).
    Load {
        /// Load bus.
        bus: u32,
        /// Time, s.
        t: f64,
        /// New demand as a fraction of the initial demand.
        factor: f64,
    },
    /// Disconnection of a bus with everything attached to it.
    BusDisconnect {
        /// Bus.
        bus: u32,
        /// Time, s.
        t: f64,
    },
}

fn default_fault_x() -> f64 {
    DEFAULT_FAULT_X
}

/// Default fault reactance, pu (a solid fault that keeps the Jacobian regular).
pub const DEFAULT_FAULT_X: f64 = 1e-4;

/// A change the simulator applies at an exact time, with indices into the case.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionKind {
    /// Apply a shunt fault admittance (pu) at a bus index.
    FaultOn {
        /// Bus index.
        bus: usize,
        /// Fault resistance, pu.
        r: f64,
        /// Fault reactance, pu.
        x: f64,
    },
    /// Remove the fault at a bus index.
    FaultOff {
        /// Bus index.
        bus: usize,
    },
    /// Set a branch's status.
    Branch {
        /// Branch index.
        branch: usize,
        /// New status.
        in_service: bool,
    },
    /// Trip a generator (its machine and controllers).
    GenTrip {
        /// Generator index.
        generator: usize,
    },
    /// Set a load's scale relative to its initial demand.
    LoadScale {
        /// Load index.
        load: usize,
        /// New scale (0 = tripped).
        scale: f64,
    },
    /// Disconnect a bus.
    BusDisconnect {
        /// Bus index.
        bus: usize,
    },
}

/// A timed action.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// Time, s.
    pub t: f64,
    /// What happens.
    pub kind: ActionKind,
}

/// An event that names something the case does not have, or bad numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("event `{spec}`: {message}")]
pub struct EventError {
    /// The event as written.
    pub spec: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for EventSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ckt = |c: &Option<String>| c.as_ref().map(|c| format!("-{c}")).unwrap_or_default();
        match self {
            EventSpec::Fault {
                bus,
                t_on,
                t_off,
                x,
                ..
            } => write!(f, "fault:{bus}:{t_on}:{t_off}:{x}"),
            EventSpec::Trip {
                from,
                to,
                ckt: c,
                t,
            } => write!(f, "trip:{from}-{to}{}:{t}", ckt(c)),
            EventSpec::Close {
                from,
                to,
                ckt: c,
                t,
            } => {
                write!(f, "close:{from}-{to}{}:{t}", ckt(c))
            }
            EventSpec::GenTrip { bus, id, t } => write!(f, "gentrip:{bus}{}:{t}", ckt(id)),
            EventSpec::Load { bus, t, factor } => write!(f, "load:{bus}:{t}:{factor}"),
            EventSpec::BusDisconnect { bus, t } => write!(f, "busdisconnect:{bus}:{t}"),
        }
    }
}

impl std::str::FromStr for EventSpec {
    type Err = EventError;

    /// Parses the command-line forms `fault:BUS:T_ON:T_OFF[:X_PU]`, `trip:FROM-TO[-CKT]:T`,
    /// `close:FROM-TO[-CKT]:T`, `gentrip:BUS[-ID]:T`, `load:BUS:T:FACTOR` and
    /// `busdisconnect:BUS:T`.
    fn from_str(s: &str) -> Result<Self, EventError> {
        let err = |m: &str| EventError {
            spec: s.to_string(),
            message: m.to_string(),
        };
        let parts: Vec<&str> = s.trim().split(':').collect();
        let num = |i: usize, what: &str| -> Result<f64, EventError> {
            let v: f64 = parts
                .get(i)
                .ok_or_else(|| err(&format!("missing {what}")))?
                .trim()
                .parse()
                .map_err(|_| err(&format!("{what} must be a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(&format!("{what} must be finite")))
            }
        };
        let bus = |i: usize| -> Result<u32, EventError> {
            parts
                .get(i)
                .ok_or_else(|| err("missing bus"))?
                .trim()
                .parse()
                .map_err(|_| err("bus must be a positive integer"))
        };
        let expect_len = |lo: usize, hi: usize| {
            if parts.len() < lo || parts.len() > hi {
                Err(err(&format!("expected {lo} to {hi} ':'-separated fields")))
            } else {
                Ok(())
            }
        };
        match parts[0].trim().to_ascii_lowercase().as_str() {
            "fault" => {
                expect_len(4, 5)?;
                let (t_on, t_off) = (num(2, "T_ON")?, num(3, "T_OFF")?);
                if t_off <= t_on {
                    return Err(err("T_OFF must be after T_ON"));
                }
                let x = if parts.len() == 5 {
                    num(4, "X_PU")?
                } else {
                    DEFAULT_FAULT_X
                };
                Ok(EventSpec::Fault {
                    bus: bus(1)?,
                    t_on,
                    t_off,
                    r: 0.0,
                    x,
                })
            }
            kind @ ("trip" | "close") => {
                expect_len(3, 3)?;
                let ends: Vec<&str> = parts[1].split('-').collect();
                if ends.len() < 2 || ends.len() > 3 {
                    return Err(err("branch must be FROM-TO or FROM-TO-CKT"));
                }
                let from = ends[0].trim().parse().map_err(|_| err("FROM must be a bus number"))?;
                let to = ends[1].trim().parse().map_err(|_| err("TO must be a bus number"))?;
                let ckt = ends.get(2).map(|c| c.trim().to_string());
                let t = num(2, "T")?;
                Ok(if kind == "trip" {
                    EventSpec::Trip { from, to, ckt, t }
                } else {
                    EventSpec::Close { from, to, ckt, t }
                })
            }
            "gentrip" => {
                expect_len(3, 3)?;
                let (b, id) = match parts[1].split_once('-') {
                    Some((b, id)) => (b, Some(id.trim().to_string())),
                    None => (parts[1], None),
                };
                let bus = b.trim().parse().map_err(|_| err("BUS must be a bus number"))?;
                Ok(EventSpec::GenTrip {
                    bus,
                    id,
                    t: num(2, "T")?,
                })
            }
            "load" => {
                expect_len(4, 4)?;
                let factor = num(3, "FACTOR")?;
                if factor < 0.0 {
                    return Err(err("FACTOR must be ≥ 0"));
                }
                Ok(EventSpec::Load {
                    bus: bus(1)?,
                    t: num(2, "T")?,
                    factor,
                })
            }
            "busdisconnect" => {
                expect_len(3, 3)?;
                Ok(EventSpec::BusDisconnect {
                    bus: bus(1)?,
                    t: num(2, "T")?,
                })
            }
            other => Err(err(&format!(
                "unknown event kind `{other}` (expected fault, trip, close, gentrip, load or busdisconnect)"
            ))),
        }
    }
}

impl EventSpec {
    /// Resolves the event against a case into timed actions (a fault gives two).
    pub fn resolve(&self, case: &Case) -> Result<Vec<Action>, EventError> {
        let err = |m: String| EventError {
            spec: self.to_string(),
            message: m,
        };
        let bus_idx = |b: u32| {
            case.bus_idx(b)
                .ok_or_else(|| err(format!("bus {b} is not in the case")))
        };
        let check_t = |t: f64| {
            if t.is_finite() && t >= 0.0 {
                Ok(t)
            } else {
                Err(err(format!("time {t} must be finite and ≥ 0")))
            }
        };
        Ok(match self {
            EventSpec::Fault {
                bus,
                t_on,
                t_off,
                r,
                x,
            } => {
                let b = bus_idx(*bus)?;
                if *r == 0.0 && *x == 0.0 {
                    return Err(err("fault impedance must be non-zero".into()));
                }
                vec![
                    Action {
                        t: check_t(*t_on)?,
                        kind: ActionKind::FaultOn {
                            bus: b,
                            r: *r,
                            x: *x,
                        },
                    },
                    Action {
                        t: check_t(*t_off)?,
                        kind: ActionKind::FaultOff { bus: b },
                    },
                ]
            }
            EventSpec::Trip { from, to, ckt, t } | EventSpec::Close { from, to, ckt, t } => {
                let branch = find_branch(case, *from, *to, ckt.as_deref())
                    .ok_or_else(|| err(format!("no branch {from}-{to} in the case")))?;
                let in_service = matches!(self, EventSpec::Close { .. });
                vec![Action {
                    t: check_t(*t)?,
                    kind: ActionKind::Branch { branch, in_service },
                }]
            }
            EventSpec::GenTrip { bus, id, t } => {
                let b = bus_idx(*bus)?;
                let generator = case
                    .generators
                    .iter()
                    .position(|g| g.bus == b && id.as_deref().is_none_or(|id| g.id.trim() == id))
                    .ok_or_else(|| err(format!("no generator at bus {bus}")))?;
                vec![Action {
                    t: check_t(*t)?,
                    kind: ActionKind::GenTrip { generator },
                }]
            }
            EventSpec::Load { bus, t, factor } => {
                let b = bus_idx(*bus)?;
                let t = check_t(*t)?;
                let actions: Vec<Action> = case
                    .loads
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| l.bus == b)
                    .map(|(load, _)| Action {
                        t,
                        kind: ActionKind::LoadScale {
                            load,
                            scale: *factor,
                        },
                    })
                    .collect();
                if actions.is_empty() {
                    return Err(err(format!("no load at bus {bus}")));
                }
                actions
            }
            EventSpec::BusDisconnect { bus, t } => vec![Action {
                t: check_t(*t)?,
                kind: ActionKind::BusDisconnect {
                    bus: bus_idx(*bus)?,
                },
            }],
        })
    }
}

/// Index of the branch between buses `from` and `to` (either orientation) with circuit `ckt`
/// (any circuit when `None`).
pub fn find_branch(case: &Case, from: u32, to: u32, ckt: Option<&str>) -> Option<usize> {
    let (f, t) = (case.bus_idx(from)?, case.bus_idx(to)?);
    case.branches.iter().position(|br| {
        ((br.from == f && br.to == t) || (br.from == t && br.to == f))
            && ckt.is_none_or(|c| br.ckt.trim() == c.trim())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_cli_forms() {
        let f: EventSpec = "fault:16:1.0:1.083".parse().unwrap();
        assert_eq!(
            f,
            EventSpec::Fault {
                bus: 16,
                t_on: 1.0,
                t_off: 1.083,
                r: 0.0,
                x: DEFAULT_FAULT_X
            }
        );
        let t: EventSpec = "trip:19-20-1:1".parse().unwrap();
        assert_eq!(
            t,
            EventSpec::Trip {
                from: 19,
                to: 20,
                ckt: Some("1".into()),
                t: 1.0
            }
        );
        let g: EventSpec = "gentrip:38:2.5".parse().unwrap();
        assert!(matches!(
            g,
            EventSpec::GenTrip {
                bus: 38,
                id: None,
                ..
            }
        ));
        let l: EventSpec = "load:4:1:0.5".parse().unwrap();
        assert!(matches!(l, EventSpec::Load { bus: 4, factor, .. } if factor == 0.5));
    }

    #[test]
    fn rejects_bad_forms() {
        for bad in [
            "fault:16:1.0",
            "fault:16:2:1",
            "fault:x:1:2",
            "trip:19:1",
            "trip:19-20:abc",
            "load:4:1:-1",
            "explode:1:2",
            "gentrip:38:inf",
        ] {
            assert!(bad.parse::<EventSpec>().is_err(), "{bad} should fail");
        }
    }

    #[test]
    fn display_round_trips() {
        for s in ["trip:19-20:1", "gentrip:38-2:1.5", "load:4:1:0.5"] {
            let e: EventSpec = s.parse().unwrap();
            assert_eq!(e.to_string().parse::<EventSpec>().unwrap(), e);
        }
    }
}
