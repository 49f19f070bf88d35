//! The protection driver: advances a simulation relay interval by relay interval, evaluates
//! every relay at each grid point, applies the trips at once (`Simulation::apply_now`, so
//! islands are recomputed and the algebraic states re-initialised) and logs every operation
//! and its consequences.

use std::sync::Arc;

use grid_model::dynamics::event::ActionKind;
use grid_model::dynamics::sim::{CollapseCause, SimError, Simulation};
use grid_model::io::dyr::DynamicData;
use grid_model::Case;

use crate::distance::Distance;
use crate::error::RelayError;
use crate::events::{Event, EventKind};
use crate::generator::GeneratorProtection;
use crate::limits::LineLimits;
use crate::load_shedding::{Ufls, Uvls};
use crate::outcome::Outcome;
use crate::overcurrent::Overcurrent;
use crate::relay::{Relay, RelayKind, Trip, TripTarget};
use crate::sample::{GridInfo, Sample};
use crate::settings::{Rating, Settings};

/// What the event log last saw of the network, to report consequences.
#[derive(Debug, Clone, PartialEq)]
struct Observed {
    branch_on: Vec<bool>,
    bus_live: Vec<bool>,
    machine_on: Vec<bool>,
    load_served: Vec<f64>,
    islands: usize,
    generation: u64,
}

/// Every piece of protection state that evolves: relay timers and integrators, what the log
/// last saw and the position on the relay grid. Snapshot it with the simulation's snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct ProtectionState {
    /// Branch overcurrent relays.
    pub overcurrent: Overcurrent,
    /// Under-voltage load shedding.
    pub uvls: Uvls,
    /// Under-frequency load shedding.
    pub ufls: Ufls,
    /// Generator protection.
    pub generator: GeneratorProtection,
    /// Distance zone 1.
    pub distance: Distance,
    observed: Observed,
    /// Index of the next relay-grid point.
    next_point: u64,
    /// Time of the collapse, if the simulation collapsed.
    collapsed_at: Option<f64>,
    /// Why it collapsed.
    collapse_cause: Option<CollapseCause>,
}

/// How a protected run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunEnd {
    /// The end time was reached.
    Completed,
    /// The simulation collapsed at this time.
    Collapsed(f64),
}

/// Protection of one simulation.
#[derive(Debug, Clone)]
pub struct Protection {
    grid: Arc<GridInfo>,
    settings: Settings,
    t0: f64,
    state: ProtectionState,
    sample: Sample,
    trips: Vec<Trip>,
    actions: Vec<ActionKind>,
}

impl Protection {
    /// Protection of `sim` (built from `case`), starting on the relay grid at `sim.t()`.
    /// `dyn_data` gives the machines' H for the centre of inertia; `limits` (N-1 limits)
    /// replace the case ratings of the overcurrent relays.
    pub fn new(
        case: &Case,
        sim: &Simulation,
        dyn_data: Option<&DynamicData>,
        settings: &Settings,
        limits: Option<&LineLimits>,
    ) -> Result<Self, RelayError> {
        settings.validate()?;
        let grid = GridInfo::new(case, sim, dyn_data);
        let limits_mva = match limits {
            Some(l) => l.mva_for(case)?,
            None => rating_limits(&grid, settings.overcurrent.rating),
        };
        Ok(Self::from_parts(grid, settings, &limits_mva, sim))
    }

    /// Protection from prebuilt grid data and per-branch limits (MVA).
    pub fn from_parts(
        grid: GridInfo,
        settings: &Settings,
        limits_mva: &[f64],
        sim: &Simulation,
    ) -> Self {
        let mut sample = Sample::default();
        sample.fill(&grid, sim);
        let observed = Observed {
            branch_on: sample.branch_on.clone(),
            bus_live: sample.bus_live.clone(),
            machine_on: sample.machine_on.clone(),
            load_served: served_fractions(&grid, &sample),
            islands: sim.dae().islands().count,
            generation: sim.dae().generation(),
        };
        let state = ProtectionState {
            overcurrent: Overcurrent::new(&settings.overcurrent, &grid, limits_mva),
            uvls: Uvls::new(&settings.uvls, &grid),
            ufls: Ufls::new(&settings.ufls, &grid),
            generator: GeneratorProtection::new(&settings.generator, &grid),
            distance: Distance::new(&settings.distance, &grid),
            observed,
            next_point: 1,
            collapsed_at: None,
            collapse_cause: None,
        };
        Protection {
            grid: Arc::new(grid),
            settings: settings.clone(),
            t0: sim.t(),
            state,
            sample,
            trips: Vec::new(),
            actions: Vec::new(),
        }
    }

    /// The static grid data.
    pub fn grid(&self) -> &GridInfo {
        &self.grid
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The evolving state (for snapshots).
    pub fn snapshot(&self) -> ProtectionState {
        self.state.clone()
    }

    /// Restores a state taken with [`Protection::snapshot`] (restore the simulation's
    /// snapshot of the same instant alongside).
    pub fn restore(&mut self, state: &ProtectionState) {
        self.state.clone_from(state);
    }

    /// Time of the next relay-grid point, s.
    pub fn next_grid_time(&self) -> f64 {
        self.t0 + self.state.next_point as f64 * self.settings.interval_s
    }

    /// Time of the collapse, if the simulation collapsed.
    pub fn collapsed_at(&self) -> Option<f64> {
        self.state.collapsed_at
    }

    /// Why the simulation collapsed, if it did.
    pub fn collapse_cause(&self) -> Option<&CollapseCause> {
        self.state.collapse_cause.as_ref()
    }

    /// Samples `sim` and evaluates every enabled relay without applying anything; the
    /// operations are returned (timers and integrators advance by one interval).
    pub fn evaluate(&mut self, sim: &Simulation) -> &[Trip] {
        self.sample.fill(&self.grid, sim);
        self.trips.clear();
        let dt = self.settings.interval_s;
        let (grid, s, st, on) = (&*self.grid, &self.sample, &mut self.state, &self.settings);
        let relays: [(bool, &mut dyn Relay); 5] = [
            (on.generator.enabled, &mut st.generator),
            (on.overcurrent.enabled, &mut st.overcurrent),
            (on.distance.enabled, &mut st.distance),
            (on.uvls.enabled, &mut st.uvls),
            (on.ufls.enabled, &mut st.ufls),
        ];
        for (enabled, relay) in relays {
            if enabled {
                relay.evaluate(grid, s, dt, &mut self.trips);
            }
        }
        &self.trips
    }

    /// Outcome metrics of `sim` now.
    pub fn outcome(&mut self, sim: &Simulation) -> Outcome {
        self.sample.fill(&self.grid, sim);
        let collapsed = self.state.collapsed_at.is_some();
        let mut o = Outcome::of_sample(&self.grid, &self.sample, &self.settings.band, collapsed);
        o.collapse_cause.clone_from(&self.state.collapse_cause);
        o
    }

    /// Runs `sim` to `t_end`, stopping at every relay-grid point on the way to evaluate the
    /// relays and apply their trips. Every operation and consequence goes to `on_event`.
    pub fn run_until<F>(
        &mut self,
        sim: &mut Simulation,
        t_end: f64,
        on_event: F,
    ) -> Result<RunEnd, RelayError>
    where
        F: FnMut(&Event),
    {
        self.run_until_observed(sim, t_end, on_event, |_| {})
    }

    /// [`Protection::run_until`], also calling `on_step` after every integration step and
    /// after every relay operation (for trajectory recording).
    pub fn run_until_observed<F, G>(
        &mut self,
        sim: &mut Simulation,
        t_end: f64,
        mut on_event: F,
        mut on_step: G,
    ) -> Result<RunEnd, RelayError>
    where
        F: FnMut(&Event),
        G: FnMut(&Simulation),
    {
        if let Some(t) = self.state.collapsed_at {
            return Ok(RunEnd::Collapsed(t));
        }
        let eps = 1e-9 * self.settings.interval_s;
        loop {
            let t_grid = self.next_grid_time();
            let stop = t_grid.min(t_end);
            if let Err(e) = self.advance(sim, stop, &mut on_event, &mut on_step) {
                return self.collapse(e, &mut on_event);
            }
            if stop < t_grid - eps {
                return Ok(RunEnd::Completed);
            }
            self.state.next_point += 1;
            match self.operate(sim, &mut on_event) {
                Err(e) => return self.collapse(e, &mut on_event),
                Ok(true) => on_step(sim),
                Ok(false) => {}
            }
            if t_grid >= t_end - eps {
                return Ok(RunEnd::Completed);
            }
        }
    }

    /// Integrates to `stop`, logging the consequences of scheduled events as they happen.
    fn advance<F: FnMut(&Event), G: FnMut(&Simulation)>(
        &mut self,
        sim: &mut Simulation,
        stop: f64,
        on_event: &mut F,
        on_step: &mut G,
    ) -> Result<(), SimError> {
        let (grid, observed, sample) = (&*self.grid, &mut self.state.observed, &mut self.sample);
        sim.run_until(stop, |s| {
            if s.dae().generation() != observed.generation {
                sample.fill(grid, s);
                log_consequences(grid, observed, sample, s, &[], on_event);
            }
            on_step(s);
            true
        })?;
        Ok(())
    }

    /// Evaluates the relays at the current grid point and applies their operations.
    /// Returns whether anything operated.
    fn operate<F: FnMut(&Event)>(
        &mut self,
        sim: &mut Simulation,
        on_event: &mut F,
    ) -> Result<bool, SimError> {
        self.evaluate(sim);
        if self.trips.is_empty() {
            return Ok(false);
        }
        let t = sim.t();
        for trip in &self.trips {
            on_event(&Event {
                t,
                kind: EventKind::RelayOperation,
                element: target_name(&self.grid, &trip.target),
                cause: describe(trip),
            });
        }
        self.build_actions();
        sim.apply_now(&self.actions)?;
        self.sample.fill(&self.grid, sim);
        let (grid, obs) = (&*self.grid, &mut self.state.observed);
        log_consequences(grid, obs, &self.sample, sim, &self.trips, on_event);
        Ok(true)
    }

    /// Turns this grid point's trips into simulator actions (duplicates merged, load
    /// sheds of one load summed and clamped at zero).
    fn build_actions(&mut self) {
        self.actions.clear();
        for trip in &self.trips {
            let action = match trip.target {
                TripTarget::Branch(branch) => ActionKind::Branch {
                    branch,
                    in_service: false,
                },
                TripTarget::Generator(generator) => ActionKind::GenTrip { generator },
                TripTarget::ShedLoad { load, .. } => {
                    let shed: f64 = self
                        .trips
                        .iter()
                        .filter_map(|t| match t.target {
                            TripTarget::ShedLoad { load: l, fraction } if l == load => {
                                Some(fraction)
                            }
                            _ => None,
                        })
                        .sum();
                    let scale = (self.sample.load_scale[load] - shed).max(0.0);
                    ActionKind::LoadScale { load, scale }
                }
            };
            if !self.actions.contains(&action) {
                self.actions.push(action);
            }
        }
    }

    fn collapse<F: FnMut(&Event)>(
        &mut self,
        e: SimError,
        on_event: &mut F,
    ) -> Result<RunEnd, RelayError> {
        let SimError::Collapse { t, cause } = e else {
            return Err(e.into());
        };
        self.state.collapsed_at = Some(t);
        let cause_text = cause.to_string();
        self.state.collapse_cause = Some(cause);
        on_event(&Event {
            t,
            kind: EventKind::Collapse,
            element: "system".into(),
            cause: cause_text,
        });
        Ok(RunEnd::Collapsed(t))
    }
}

/// Per-branch limits from a case rating (MVA).
fn rating_limits(grid: &GridInfo, rating: Rating) -> Vec<f64> {
    let i = match rating {
        Rating::RateA => 0,
        Rating::RateB => 1,
        Rating::RateC => 2,
    };
    grid.branches.iter().map(|b| b.rates[i]).collect()
}

/// Served fraction of every load's initial demand.
fn served_fractions(grid: &GridInfo, s: &Sample) -> Vec<f64> {
    (0..grid.loads.len())
        .map(|k| served_fraction(grid, s, k))
        .collect()
}

fn served_fraction(grid: &GridInfo, s: &Sample, k: usize) -> f64 {
    let l = &grid.loads[k];
    if l.s_mva > 0.0 && s.bus_live[l.bus] {
        s.load_scale[k]
    } else {
        0.0
    }
}

/// Readable name of a trip target.
pub fn target_name(grid: &GridInfo, target: &TripTarget) -> String {
    match *target {
        TripTarget::Branch(k) => format!("branch {}", grid.branches[k].name),
        TripTarget::Generator(g) => {
            let name = grid.machines.iter().find(|m| m.generator == g);
            format!(
                "generator {}",
                name.map_or(String::from("?"), |m| m.name.clone())
            )
        }
        TripTarget::ShedLoad { load, .. } => format!("load {}", grid.loads[load].name),
    }
}

/// The cause of a trip with its measurement.
fn describe(trip: &Trip) -> String {
    let v = trip.value;
    match trip.relay {
        RelayKind::Overcurrent => format!("overcurrent: I = {v:.3} x limit (integral)"),
        RelayKind::InstantaneousOvercurrent => {
            format!("overcurrent: I = {v:.3} x limit (instantaneous)")
        }
        RelayKind::Uvls => match trip.target {
            TripTarget::ShedLoad { fraction, .. } => {
                format!("uvls: V = {v:.4} pu, shed {:.0} %", 100.0 * fraction)
            }
            _ => format!("uvls: V = {v:.4} pu"),
        },
        RelayKind::Ufls => match trip.target {
            TripTarget::ShedLoad { fraction, .. } => {
                format!("ufls: f = {v:.3} Hz, shed {:.0} %", 100.0 * fraction)
            }
            _ => format!("ufls: f = {v:.3} Hz"),
        },
        RelayKind::GenSpeed => format!("gen_speed: f = {v:.3} Hz"),
        RelayKind::LossOfSync => format!("loss_of_sync: delta - delta_coi = {v:.3} rad"),
        RelayKind::GenUndervoltage => format!("gen_undervoltage: V = {v:.4} pu"),
        RelayKind::Distance => format!("distance zone 1: |Z| = {v:.3} x |Z_line|"),
    }
}

/// The relay among `trips` that acted on `target`, if any.
fn cause_of(trips: &[Trip], pred: impl Fn(&TripTarget) -> bool) -> Option<RelayKind> {
    trips.iter().find(|t| pred(&t.target)).map(|t| t.relay)
}

/// Compares the network with what was last observed and logs what changed.
fn log_consequences<F: FnMut(&Event)>(
    grid: &GridInfo,
    obs: &mut Observed,
    s: &Sample,
    sim: &Simulation,
    trips: &[Trip],
    on_event: &mut F,
) {
    let t = sim.t();
    let mut emit = |kind, element: String, cause: String| {
        on_event(&Event {
            t,
            kind,
            element,
            cause,
        })
    };
    let fallback = |relay: Option<RelayKind>, other: &str| {
        relay.map_or_else(|| other.to_string(), |r| r.to_string())
    };
    for (k, br) in grid.branches.iter().enumerate() {
        if obs.branch_on[k] && !s.branch_on[k] {
            let relay = cause_of(trips, |x| *x == TripTarget::Branch(k));
            emit(
                EventKind::BranchLost,
                format!("branch {}", br.name),
                fallback(relay, "event"),
            );
        }
    }
    let islands = sim.dae().islands().count;
    if islands > obs.islands {
        emit(
            EventKind::IslandFormed,
            format!("islands {islands}"),
            "network split".into(),
        );
    }
    for (b, &num) in grid.bus_number.iter().enumerate() {
        if obs.bus_live[b] && !s.bus_live[b] {
            let why = if s.island[b].is_some() {
                "island without generation"
            } else {
                "bus disconnected"
            };
            emit(EventKind::BusDeenergised, format!("bus {num}"), why.into());
        }
    }
    for (i, m) in grid.machines.iter().enumerate() {
        if obs.machine_on[i] && !s.machine_on[i] {
            let relay = cause_of(trips, |x| *x == TripTarget::Generator(m.generator));
            let other = if s.bus_live[m.bus] {
                "event"
            } else {
                "bus de-energised"
            };
            emit(
                EventKind::GeneratorLost,
                format!("generator {}", m.name),
                fallback(relay, other),
            );
        }
    }
    for (k, l) in grid.loads.iter().enumerate() {
        let now = served_fraction(grid, s, k);
        let before = obs.load_served[k];
        if now < before - 1e-12 {
            let relay = cause_of(
                trips,
                |x| matches!(*x, TripTarget::ShedLoad { load, .. } if load == k),
            );
            let other = if s.bus_live[l.bus] {
                "event"
            } else {
                "bus de-energised"
            };
            let (kind, cause) = if now <= 1e-9 {
                (EventKind::LoadLost, fallback(relay, other))
            } else {
                let r = fallback(relay, other);
                (
                    EventKind::LoadShed,
                    format!("{r}: served {:.0} %", 100.0 * now),
                )
            };
            emit(kind, format!("load {}", l.name), cause);
        }
        obs.load_served[k] = now;
    }
    obs.branch_on.clone_from(&s.branch_on);
    obs.bus_live.clone_from(&s.bus_live);
    obs.machine_on.clone_from(&s.machine_on);
    obs.islands = islands;
    obs.generation = sim.dae().generation();
}

/// Runs `sim` (built from `case`) to `t_end` under protection with `settings`, N-1 `limits`
/// if given, and returns the final outcome; every event goes to `on_event`. A numerical
/// collapse ends the run early and shows in [`Outcome::collapsed`].
pub fn run_with_protection<F: FnMut(&Event)>(
    sim: &mut Simulation,
    case: &Case,
    dyn_data: Option<&DynamicData>,
    settings: &Settings,
    limits: Option<&LineLimits>,
    t_end: f64,
    on_event: F,
) -> Result<Outcome, RelayError> {
    let mut prot = Protection::new(case, sim, dyn_data, settings, limits)?;
    prot.run_until(sim, t_end, on_event)?;
    Ok(prot.outcome(sim))
}
