//! Output channels: the `--channels` spec (`omega,V:1-39,p_branch:16-19`), its resolution
//! against a model into named probes, and their evaluation on a running simulation.
//!
//! Column names (pu on the system base unless noted; `<m>` is a machine's bus number,
//! `<bus>_<id>` when its ID is not 1):
//!
//! | channel    | columns                    | value                                           |
//! |------------|----------------------------|-------------------------------------------------|
//! | `delta`    | `delta_<m>`                | rotor angle, rad, synchronous frame             |
//! | `omega`    | `omega_<m>`                | rotor speed, pu                                 |
//! | `efd`      | `efd_<m>`                  | field voltage, pu                               |
//! | `pm`       | `pm_<m>`                   | mechanical power                                |
//! | `pe`, `qe` | `pe_<m>`, `qe_<m>`         | electrical P, Q at the terminal (machines and converters) |
//! | `ifd`      | `ifd_<m>`                  | field current XadIfd, pu (machines exposing it) |
//! | `V`        | `V_<bus>`                  | voltage magnitude                               |
//! | `theta`    | `theta_<bus>`              | voltage angle, rad, synchronous frame           |
//! | `f`        | `f_<bus>`                  | bus frequency, Hz (backward difference of θ)    |
//! | `p_branch`, `q_branch` | `p_branch_<from>_<to>_<ckt>` | flow into the branch at its from end |
//! | `i_branch` | `i_branch_<from>_<to>_<ckt>` | current magnitude at the from end             |
//! | `load_p`, `load_q` | `load_p_<bus>`, `load_q_<bus>` (`<bus>_<id>` when the ID is not 1) | P, Q consumed by each in-service case load (all its parts, at its current scale) |

use faer::c64;

use crate::case::Case;
use crate::dynamics::device::{Var, MAX_LOCAL};
use crate::dynamics::sim::{Column, Simulation};

/// The channels written when none are asked for (the historical column set).
pub const DEFAULT_CHANNELS: &str = "delta,omega,efd,pm,V";

/// Every channel name [`parse_spec`] accepts.
pub const CHANNEL_NAMES: [&str; 16] = [
    "delta", "omega", "efd", "pm", "pe", "qe", "ifd", "V", "theta", "f", "p_branch", "q_branch",
    "i_branch", "load_p", "load_q", "default",
];

/// An invalid or unresolvable channel spec.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ChannelError {
    /// A name that is not a channel.
    #[error("unknown channel `{0}` (known: delta, omega, efd, pm, pe, qe, ifd, V, theta, f, p_branch, q_branch, i_branch, load_p, load_q, default)")]
    Unknown(String),
    /// A malformed selection.
    #[error("channel `{channel}`: bad selection `{text}`: {why}")]
    Selection {
        /// Channel name.
        channel: String,
        /// The offending text.
        text: String,
        /// What was expected.
        why: &'static str,
    },
    /// A selected bus that is not in the case.
    #[error("channel `{channel}`: no bus {bus} in the case")]
    NoBus {
        /// Channel name.
        channel: String,
        /// Bus number.
        bus: u32,
    },
    /// A selected bus without a machine (or without one exposing the quantity).
    #[error("channel `{channel}`: no {what} at bus {bus}")]
    NoMachine {
        /// Channel name.
        channel: String,
        /// Bus number.
        bus: u32,
        /// What is missing (`machine`, `machine exposing its field current`).
        what: &'static str,
    },
    /// A selected bus without an in-service load.
    #[error("channel `{channel}`: no in-service load at bus {bus}")]
    NoLoad {
        /// Channel name.
        channel: String,
        /// Bus number.
        bus: u32,
    },
    /// A selected branch that is not in the case.
    #[error("channel `{channel}`: no branch {from}-{to}{ckt} in the case")]
    NoBranch {
        /// Channel name.
        channel: String,
        /// From bus number.
        from: u32,
        /// To bus number.
        to: u32,
        /// `-CKT` or empty.
        ckt: String,
    },
    /// A spec that selects nothing.
    #[error("the channel spec `{0}` selects no column")]
    Empty(String),
}

/// What one channel item selects.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Selection {
    /// Every element.
    All,
    /// Bus numbers (inclusive ranges) for bus and machine channels.
    Buses(Vec<(u32, u32)>),
    /// Branches `(from, to, ckt)` for branch channels.
    Branches(Vec<(u32, u32, Option<String>)>),
}

/// One parsed item of a spec: a channel and what it selects.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelItem {
    /// Channel name (one of [`CHANNEL_NAMES`] except `default`).
    pub channel: &'static str,
    /// Selected elements.
    pub selection: Selection,
}

fn is_branch(ch: &str) -> bool {
    ch.ends_with("_branch")
}

/// Parses a spec: comma-separated items `NAME[:SEL]`, where `SEL` lists bus numbers and
/// ranges (`1-39`) for bus and machine channels, or branches `FROM-TO[-CKT]` for branch
/// channels; further comma-separated selections continue the item before
/// (`delta:30,31,V`). `default` stands for [`DEFAULT_CHANNELS`].
pub fn parse_spec(spec: &str) -> Result<Vec<ChannelItem>, ChannelError> {
    let mut items: Vec<ChannelItem> = Vec::new();
    for tok in spec.split(',').map(str::trim) {
        if tok.is_empty() {
            continue;
        }
        let starts_digit = tok.as_bytes()[0].is_ascii_digit();
        let (name, sel) = if starts_digit {
            let Some(last) = items.last() else {
                return Err(ChannelError::Unknown(tok.to_string()));
            };
            if last.selection == Selection::All {
                return Err(ChannelError::Selection {
                    channel: last.channel.to_string(),
                    text: tok.to_string(),
                    why: "a selection follows `NAME:`",
                });
            }
            (last.channel, Some(tok))
        } else {
            let (n, s) = match tok.split_once(':') {
                Some((n, s)) => (n.trim(), Some(s.trim())),
                None => (tok, None),
            };
            let Some(&name) = CHANNEL_NAMES.iter().find(|&&c| c == n) else {
                return Err(ChannelError::Unknown(n.to_string()));
            };
            if name == "default" {
                if let Some(s) = s {
                    return Err(ChannelError::Selection {
                        channel: name.into(),
                        text: s.into(),
                        why: "`default` takes no selection",
                    });
                }
                items.extend(parse_spec(DEFAULT_CHANNELS)?);
                continue;
            }
            (name, s)
        };
        let selection = match sel {
            None => Selection::All,
            Some(s) => parse_selection(name, s)?,
        };
        match (starts_digit, items.last_mut(), selection) {
            (true, Some(last), Selection::Buses(b)) => match &mut last.selection {
                Selection::Buses(v) => v.extend(b),
                _ => unreachable!("continuations follow a selection of the same kind"),
            },
            (true, Some(last), Selection::Branches(b)) => match &mut last.selection {
                Selection::Branches(v) => v.extend(b),
                _ => unreachable!("continuations follow a selection of the same kind"),
            },
            (_, _, selection) => items.push(ChannelItem {
                channel: name,
                selection,
            }),
        }
    }
    if items.is_empty() {
        return Err(ChannelError::Empty(spec.to_string()));
    }
    Ok(items)
}

fn parse_selection(channel: &'static str, s: &str) -> Result<Selection, ChannelError> {
    let bad = |why| ChannelError::Selection {
        channel: channel.to_string(),
        text: s.to_string(),
        why,
    };
    let num = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|_| bad("expected a bus number"))
    };
    if s.is_empty() {
        return Err(bad("empty selection"));
    }
    let parts: Vec<&str> = s.split('-').collect();
    if is_branch(channel) {
        let (from, to, ckt) = match parts.as_slice() {
            [f, t] => (num(f)?, num(t)?, None),
            [f, t, c] if !c.trim().is_empty() => (num(f)?, num(t)?, Some(c.trim().to_string())),
            _ => return Err(bad("a branch is FROM-TO or FROM-TO-CKT")),
        };
        return Ok(Selection::Branches(vec![(from, to, ckt)]));
    }
    match parts.as_slice() {
        [b] => {
            let b = num(b)?;
            Ok(Selection::Buses(vec![(b, b)]))
        }
        [a, b] => {
            let (a, b) = (num(a)?, num(b)?);
            if a > b {
                return Err(bad("a range is LOW-HIGH"));
            }
            Ok(Selection::Buses(vec![(a, b)]))
        }
        _ => Err(bad("expected BUS or LOW-HIGH")),
    }
}

/// How one column is evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Probe {
    /// One of the simulation's standard columns.
    Column(Column),
    /// Bus voltage angle (bus index), rad, synchronous frame.
    BusAngle(usize),
    /// Bus frequency (bus index, slot in the sampler's frequency state), Hz.
    BusFreq(usize, usize),
    /// Electrical active power of device `0` at bus index `1`, system base.
    Pe(usize, usize),
    /// Electrical reactive power of device `0` at bus index `1`, system base.
    Qe(usize, usize),
    /// Active power into branch `k` at its from end, system base.
    BranchP(usize),
    /// Reactive power into branch `k` at its from end, system base.
    BranchQ(usize),
    /// Current magnitude into branch `k` at its from end, pu.
    BranchI(usize),
    /// Active power consumed by case load `k`, system base.
    LoadP(usize),
    /// Reactive power consumed by case load `k`, system base.
    LoadQ(usize),
}

/// Resolved channels: column names and their probes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChannelSet {
    /// Column names, without `t`.
    pub names: Vec<String>,
    /// How each column is evaluated.
    pub probes: Vec<Probe>,
    /// Bus index of each frequency slot.
    pub freq_buses: Vec<usize>,
}

/// A generating unit that fills a generator's machine slot.
struct Unit {
    device: usize,
    bus: usize,
    suffix: String,
    links: Option<crate::dynamics::device::MachineLinks>,
}

fn units(sim: &Simulation) -> Vec<Unit> {
    let (dae, meta) = (sim.dae(), sim.dae().meta());
    let n_bus = dae.n_bus();
    let mut out = Vec::new();
    for (g, id) in meta.gen_id.iter().enumerate() {
        let Some(d) = dae.machine_of_generator(g) else {
            continue;
        };
        let dev = &dae.devices()[d];
        let links = dev.machine_links();
        let bus = match links {
            Some(m) => Some(m.bus),
            None => dev.ports().outputs.iter().find_map(|v| match *v {
                Var::Y(k) if k < 2 * n_bus => Some(k / 2),
                _ => None,
            }),
        };
        let Some(bus) = bus else { continue };
        let id = id.trim();
        let number = meta.bus_number[bus];
        let suffix = if id == "1" {
            number.to_string()
        } else {
            format!("{number}_{id}")
        };
        out.push(Unit {
            device: d,
            bus,
            suffix,
            links,
        });
    }
    out
}

/// Resolves parsed items against a simulation of `case` (which names the branches).
pub fn resolve(
    items: &[ChannelItem],
    case: &Case,
    sim: &Simulation,
) -> Result<ChannelSet, ChannelError> {
    let meta = sim.dae().meta();
    let units = units(sim);
    let mut set = ChannelSet::default();
    let mut seen = std::collections::HashSet::new();
    let mut push = |set: &mut ChannelSet, name: String, probe: Probe| {
        if seen.insert(name.clone()) {
            if let Probe::BusFreq(b, _) = probe {
                let slot = set.freq_buses.len();
                set.freq_buses.push(b);
                set.probes.push(Probe::BusFreq(b, slot));
            } else {
                set.probes.push(probe);
            }
            set.names.push(name);
        }
    };
    for item in items {
        let ch = item.channel;
        let in_sel = |number: u32| match &item.selection {
            Selection::All => true,
            Selection::Buses(r) => r.iter().any(|&(a, b)| a <= number && number <= b),
            Selection::Branches(_) => false,
        };
        // Every single bus asked for must exist (ranges may span gaps in the numbering).
        if let Selection::Buses(r) = &item.selection {
            for &(a, b) in r {
                if a == b && !meta.bus_number.contains(&a) {
                    return Err(ChannelError::NoBus {
                        channel: ch.into(),
                        bus: a,
                    });
                }
            }
        }
        match ch {
            "delta" | "omega" | "efd" | "pm" | "pe" | "qe" | "ifd" => {
                let mut found = Vec::new();
                for u in &units {
                    let number = meta.bus_number[u.bus];
                    if !in_sel(number) {
                        continue;
                    }
                    let probe = match (ch, u.links) {
                        ("pe", _) => Probe::Pe(u.device, u.bus),
                        ("qe", _) => Probe::Qe(u.device, u.bus),
                        ("delta", Some(m)) => Probe::Column(Column::Angle(m.delta, m.bus)),
                        ("omega", Some(m)) => Probe::Column(Column::Var(m.omega, 1.0)),
                        ("efd", Some(m)) => Probe::Column(Column::Var(m.efd, 1.0)),
                        ("pm", Some(m)) => {
                            Probe::Column(Column::Var(m.pm, m.mbase / meta.base_mva))
                        }
                        ("ifd", Some(m)) => match m.outputs {
                            Some(o) => Probe::Column(Column::Var(o.xadifd, 1.0)),
                            None => continue,
                        },
                        _ => continue,
                    };
                    found.push(number);
                    push(&mut set, format!("{ch}_{}", u.suffix), probe);
                }
                if let Selection::Buses(r) = &item.selection {
                    for &(a, b) in r {
                        if a == b && !found.contains(&a) {
                            return Err(ChannelError::NoMachine {
                                channel: ch.into(),
                                bus: a,
                                what: match ch {
                                    "ifd" => "machine exposing its field current",
                                    "pe" | "qe" => "machine or converter",
                                    _ => "machine",
                                },
                            });
                        }
                    }
                }
            }
            "load_p" | "load_q" => {
                let mut found = Vec::new();
                for (k, l) in case.loads.iter().enumerate() {
                    let number = case.buses[l.bus].number;
                    if !l.in_service || !in_sel(number) {
                        continue;
                    }
                    found.push(number);
                    let id = l.id.trim();
                    let name = if id == "1" {
                        format!("{ch}_{number}")
                    } else {
                        format!("{ch}_{number}_{id}")
                    };
                    let probe = if ch == "load_p" {
                        Probe::LoadP(k)
                    } else {
                        Probe::LoadQ(k)
                    };
                    push(&mut set, name, probe);
                }
                if let Selection::Buses(r) = &item.selection {
                    for &(a, b) in r {
                        if a == b && !found.contains(&a) {
                            return Err(ChannelError::NoLoad {
                                channel: ch.into(),
                                bus: a,
                            });
                        }
                    }
                }
            }
            "V" | "theta" | "f" => {
                for (b, &number) in meta.bus_number.iter().enumerate() {
                    if !in_sel(number) {
                        continue;
                    }
                    let probe = match ch {
                        "V" => Probe::Column(Column::BusVm(b)),
                        "theta" => Probe::BusAngle(b),
                        _ => Probe::BusFreq(b, 0),
                    };
                    push(&mut set, format!("{ch}_{number}"), probe);
                }
            }
            _ => {
                let number = |i: usize| case.buses[i].number;
                let mut ks = Vec::new();
                match &item.selection {
                    Selection::Branches(list) => {
                        for (from, to, ckt) in list {
                            let matching: Vec<usize> = (0..case.branches.len())
                                .filter(|&k| {
                                    let br = &case.branches[k];
                                    let (f, t) = (number(br.from), number(br.to));
                                    ((f, t) == (*from, *to) || (t, f) == (*from, *to))
                                        && ckt.as_deref().is_none_or(|c| br.ckt.trim() == c)
                                })
                                .collect();
                            if matching.is_empty() {
                                return Err(ChannelError::NoBranch {
                                    channel: ch.into(),
                                    from: *from,
                                    to: *to,
                                    ckt: ckt.as_ref().map_or(String::new(), |c| format!("-{c}")),
                                });
                            }
                            ks.extend(matching);
                        }
                    }
                    _ => ks.extend(0..case.branches.len()),
                }
                for k in ks {
                    let br = &case.branches[k];
                    let name = format!(
                        "{ch}_{}_{}_{}",
                        number(br.from),
                        number(br.to),
                        br.ckt.trim()
                    );
                    let probe = match ch {
                        "p_branch" => Probe::BranchP(k),
                        "q_branch" => Probe::BranchQ(k),
                        _ => Probe::BranchI(k),
                    };
                    push(&mut set, name, probe);
                }
            }
        }
    }
    if set.names.is_empty() {
        let spec: Vec<&str> = items.iter().map(|i| i.channel).collect();
        return Err(ChannelError::Empty(spec.join(",")));
    }
    Ok(set)
}

impl Simulation {
    /// Complex power injected into bus index `bus` by device `d` (`V·I*`, system base;
    /// zero when the device is out of service): the device's current-balance terms at the
    /// bus, less its Norton admittance's current.
    pub fn device_power(&self, d: usize, bus: usize) -> c64 {
        let zero = c64::new(0.0, 0.0);
        if !self.device_on(d) {
            return zero;
        }
        let dev = &self.dae().devices()[d];
        let ports = dev.ports();
        let (n_in, n_out) = (ports.inputs.len(), ports.outputs.len());
        if n_in > MAX_LOCAL || n_out > MAX_LOCAL {
            return c64::new(f64::NAN, f64::NAN);
        }
        let mut inp = [0.0; MAX_LOCAL];
        let mut out = [0.0; MAX_LOCAL];
        for (slot, &v) in inp.iter_mut().zip(&ports.inputs) {
            *slot = self.var(v);
        }
        dev.eval(self.t(), &inp[..n_in], &mut out[..n_out]);
        let mut i = zero;
        for (k, row) in ports.outputs.iter().enumerate() {
            if *row == Var::Y(2 * bus) {
                i.re -= out[k];
            } else if *row == Var::Y(2 * bus + 1) {
                i.im -= out[k];
            }
        }
        let v = self.bus_voltage_local(bus);
        if let Some((b, y)) = dev.norton_admittance() {
            if b == bus {
                i -= y * v;
            }
        }
        v * i.conj()
    }

    /// Complex power consumed by case load `k`, system base: its admittance part at the
    /// load's scale (`|V|²·(scale·Y)*`) plus what its constant-current/constant-power
    /// device draws; zero when tripped.
    pub fn load_power(&self, k: usize) -> c64 {
        let dae = self.dae();
        let (bus, y, zip) = dae.load(k);
        let scale = dae.status().load_scale[k];
        let v = self.bus_voltage_local(bus);
        let mut s = (y * scale).conj() * v.norm_sqr();
        if let Some(d) = zip {
            s -= self.device_power(d, bus);
        }
        s
    }

    /// Complex power into branch `k` at its from end, system base (zero when open).
    pub fn branch_power_from(&self, k: usize) -> c64 {
        let (f, _) = self.dae().branch_ends(k);
        let (i_f, _) = self.branch_currents(k);
        self.bus_voltage(f) * i_f.conj()
    }

    /// Bus voltage angle of bus index `b` in the synchronous frame, rad (continuous while
    /// the angle within its island's frame stays within ±π).
    pub fn bus_angle(&self, b: usize) -> f64 {
        let v = self.bus_voltage_local(b);
        v.im.atan2(v.re) + self.dae().frame_angle(b, self.t())
    }
}

/// Which state vector a [`Run::Scaled`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum VarKind {
    X,
    Y,
}

/// Consecutive columns that one loop fills (a default channel set is a few long runs, so
/// the sampler dispatches per run, not per value).
#[derive(Debug, Clone)]
enum Run {
    /// Columns `col..`: `x[idx[j]]·scale[j]` (or `y`).
    Scaled {
        col: usize,
        kind: VarKind,
        idx: Vec<usize>,
        scale: Vec<f64>,
    },
    /// Columns `col..`: the voltage magnitude of bus index `buses[j]`.
    Vm { col: usize, buses: Vec<usize> },
    /// Column `c`, any other probe.
    One(usize),
}

/// The probes as runs, in column order.
fn runs(probes: &[Probe]) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for (c, p) in probes.iter().enumerate() {
        // Every column joins the last run or starts one, so the last run ends at c − 1.
        match (*p, runs.last_mut()) {
            (Probe::Column(Column::Var(v, k)), last) => {
                let (kind, i) = match v {
                    Var::X(i) => (VarKind::X, i),
                    Var::Y(i) => (VarKind::Y, i),
                };
                match last {
                    Some(Run::Scaled {
                        kind: last_kind,
                        idx,
                        scale,
                        ..
                    }) if *last_kind == kind => {
                        idx.push(i);
                        scale.push(k);
                    }
                    _ => runs.push(Run::Scaled {
                        col: c,
                        kind,
                        idx: vec![i],
                        scale: vec![k],
                    }),
                }
            }
            (Probe::Column(Column::BusVm(b)), Some(Run::Vm { buses, .. })) => buses.push(b),
            (Probe::Column(Column::BusVm(b)), _) => runs.push(Run::Vm {
                col: c,
                buses: vec![b],
            }),
            _ => runs.push(Run::One(c)),
        }
    }
    runs
}

/// Evaluates channels on a running simulation, carrying the state bus frequencies need.
/// [`Sampler::observe`] must see every instant the run reports; [`Sampler::sample`] then
/// fills a row without allocating.
#[derive(Debug, Clone)]
pub struct Sampler {
    set: ChannelSet,
    /// The probes grouped into runs of consecutive columns that one loop fills.
    runs: Vec<Run>,
    theta: Vec<f64>,
    freq: Vec<f64>,
    t_prev: f64,
    started: bool,
}

impl Sampler {
    /// A sampler of `set`.
    pub fn new(set: ChannelSet) -> Self {
        let n = set.freq_buses.len();
        Sampler {
            runs: runs(&set.probes),
            set,
            theta: vec![0.0; n],
            freq: vec![f64::NAN; n],
            t_prev: f64::NAN,
            started: false,
        }
    }

    /// The channels.
    pub fn channels(&self) -> &ChannelSet {
        &self.set
    }

    /// Updates the frequency estimates at the current instant: `f = f0 + Δθ/(2π·Δt)` over
    /// the last step; unchanged across an event instant (Δt = 0); `f0` times the frame
    /// speed at the first instant.
    pub fn observe(&mut self, sim: &Simulation) {
        if self.set.freq_buses.is_empty() {
            return;
        }
        let (t, f0) = (sim.t(), sim.dae().meta().f_nominal);
        for (s, &b) in self.set.freq_buses.iter().enumerate() {
            let th = sim.bus_angle(b);
            if !self.started {
                self.freq[s] = f0 * sim.dae().status().frame[b].speed;
            } else if t > self.t_prev {
                let d = th - self.theta[s];
                let d = d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
                self.freq[s] = f0 + d / (std::f64::consts::TAU * (t - self.t_prev));
            }
            self.theta[s] = th;
        }
        self.started = true;
        self.t_prev = t;
    }

    /// Writes the channels' values at the current state into `row`.
    pub fn sample(&self, sim: &Simulation, row: &mut [f64]) {
        let (x, y) = (&sim.state().x, &sim.state().y);
        for run in &self.runs {
            match run {
                Run::Scaled {
                    col,
                    kind,
                    idx,
                    scale,
                } => {
                    let values = if *kind == VarKind::X { x } else { y };
                    for ((r, &i), &k) in row[*col..].iter_mut().zip(idx).zip(scale) {
                        *r = values[i] * k;
                    }
                }
                Run::Vm { col, buses } => {
                    for (r, &b) in row[*col..].iter_mut().zip(buses) {
                        *r = sim.bus_vm(b);
                    }
                }
                Run::One(c) => row[*c] = self.probe(sim, &self.set.probes[*c]),
            }
        }
    }

    fn probe(&self, sim: &Simulation, p: &Probe) -> f64 {
        match *p {
            Probe::Column(c) => sim.column(c),
            Probe::BusAngle(b) => sim.bus_angle(b),
            Probe::BusFreq(_, s) => self.freq[s],
            Probe::Pe(d, b) => sim.device_power(d, b).re,
            Probe::Qe(d, b) => sim.device_power(d, b).im,
            Probe::BranchP(k) => sim.branch_power_from(k).re,
            Probe::BranchQ(k) => sim.branch_power_from(k).im,
            Probe::BranchI(k) => sim.branch_currents(k).0.norm(),
            Probe::LoadP(k) => sim.load_power(k).re,
            Probe::LoadQ(k) => sim.load_power(k).im,
        }
    }
}
