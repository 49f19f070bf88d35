//! The time-domain simulation: the grid DAE, its integrator, the integration state and
//! the pending disturbances. Events are applied at exact times (the integrator never steps
//! across one), followed by a re-initialisation of the algebraic variables.

use dae_solver::{DaeError, DaeState, Integrator, Options, Stats};
use faer::c64;

use super::device::{Var, MAX_LOCAL};
use super::event::{Action, ActionKind};
use super::grid::{GridDae, NetworkStatus};
use super::trajectory::Trajectory;

/// Simulation settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Integration step, s. Default 1/120 s (PSS/E's usual half cycle).
    pub h: f64,
    /// Integrator settings.
    pub solver: Options,
    /// An island's reference frame is re-centred on its machines' mean speed when they
    /// differ by more than this, pu. Default 5e-4 pu: the phasors then turn by at most
    /// 1.6 mrad per 1/120 s step, which the integrator's polynomial predictor follows to
    /// ~4e-9. `f64::INFINITY` keeps every island in the synchronous frame (with a
    /// complex-ratio predictor of the voltages instead).
    pub frame_tol: f64,
    /// When a run is declared collapsed before its numerics fail.
    pub collapse: CollapseCriteria,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            h: 1.0 / 120.0,
            solver: Options::default(),
            frame_tol: 5e-4,
            collapse: CollapseCriteria::default(),
        }
    }
}

/// Physical criteria, checked after every step, that declare a run collapsed while the
/// solver still finds (meaningless) solutions, and a budget on the integrator's work. A
/// criterion is off at an infinite (or, for lower bounds, zero) value. The defaults leave
/// every normal run alone: a bolted fault of a few cycles, an island slowing to 48 Hz, a
/// machine slipping poles without generator protection all run to the end. See
/// `docs/grid-dae.md`, section Collapse.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CollapseCriteria {
    /// Highest voltage magnitude of an energised bus, pu. Default 2.
    pub v_max_pu: f64,
    /// Lowest voltage magnitude of an energised bus, pu, when it stays below for
    /// [`CollapseCriteria::v_min_hold_s`]. Default 0.05 (a bolted fault is below it
    /// while it lasts).
    pub v_min_pu: f64,
    /// How long a bus must stay below [`CollapseCriteria::v_min_pu`], s. Default 1.
    pub v_min_hold_s: f64,
    /// Lowest speed of an in-service machine on an energised bus, pu. Default 0.5.
    pub speed_min_pu: f64,
    /// Highest speed of an in-service machine on an energised bus, pu. Default 1.5.
    pub speed_max_pu: f64,
    /// Largest `|δ − δ_COI|` of an in-service machine, in turns (2π rad), with `δ_COI` the
    /// MBASE-weighted mean angle of its island. Default infinite (off): a machine slipping
    /// poles is physics the run should show, and the generator relay trips it.
    pub pole_slip_turns: f64,
    /// Integrator substeps (accepted and rejected) since the last event or the start, as a
    /// multiple of the nominal steps of that interval (`Δt / h`, counted as at least
    /// [`BUDGET_MIN_STEPS`] so that one hard step right after an event may halve a few
    /// times): beyond it the run is declared collapsed. Default 20. A normal run takes
    /// one substep per step.
    pub step_budget: f64,
}

/// The nominal step count [`CollapseCriteria::step_budget`] multiplies is at least this.
pub const BUDGET_MIN_STEPS: f64 = 10.0;

impl Default for CollapseCriteria {
    fn default() -> Self {
        CollapseCriteria {
            v_max_pu: 2.0,
            v_min_pu: 0.05,
            v_min_hold_s: 1.0,
            speed_min_pu: 0.5,
            speed_max_pu: 1.5,
            pole_slip_turns: f64::INFINITY,
            step_budget: 20.0,
        }
    }
}

impl CollapseCriteria {
    /// Every criterion off: only a numerical failure ends a run.
    pub fn off() -> Self {
        CollapseCriteria {
            v_max_pu: f64::INFINITY,
            v_min_pu: 0.0,
            v_min_hold_s: f64::INFINITY,
            speed_min_pu: 0.0,
            speed_max_pu: f64::INFINITY,
            pole_slip_turns: f64::INFINITY,
            step_budget: f64::INFINITY,
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        let c = self;
        let ok = |v: f64| !v.is_nan() && v >= 0.0;
        let checks = [
            ("v_max_pu", c.v_max_pu > 0.0 && ok(c.v_max_pu)),
            ("v_min_pu", ok(c.v_min_pu) && c.v_min_pu < c.v_max_pu),
            ("v_min_hold_s", ok(c.v_min_hold_s)),
            (
                "speed_min_pu",
                ok(c.speed_min_pu) && c.speed_min_pu < c.speed_max_pu,
            ),
            ("speed_max_pu", ok(c.speed_max_pu)),
            (
                "pole_slip_turns",
                c.pole_slip_turns > 0.0 && ok(c.pole_slip_turns),
            ),
            ("step_budget", c.step_budget >= 1.0 && ok(c.step_budget)),
        ];
        match checks.iter().find(|(_, good)| !good) {
            Some((name, _)) => Err(SimError::Invalid(format!(
                "collapse criterion {name} out of range: {c:?}"
            ))),
            None => Ok(()),
        }
    }
}

/// Why a run was declared collapsed. Serialised with a `kind` tag in snake case, e.g.
/// `{"kind": "voltage_out_of_range", "bus": 14, "v": 2.31}`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum CollapseCause {
    /// The integrator failed: Newton divergence, a singular matrix or non-finite values
    /// down to the smallest substep.
    NewtonFailure {
        /// The solver's error.
        error: String,
    },
    /// An energised bus beyond [`CollapseCriteria::v_max_pu`], or below
    /// [`CollapseCriteria::v_min_pu`] for [`CollapseCriteria::v_min_hold_s`].
    VoltageOutOfRange {
        /// External bus number.
        bus: u32,
        /// Voltage magnitude, pu.
        v: f64,
    },
    /// A machine's speed outside [`CollapseCriteria::speed_min_pu`],
    /// [`CollapseCriteria::speed_max_pu`].
    SpeedOutOfRange {
        /// External number of the machine's bus.
        bus: u32,
        /// Speed, pu.
        speed: f64,
    },
    /// A machine more than [`CollapseCriteria::pole_slip_turns`] turns from its island's
    /// centre of angle.
    PoleSlip {
        /// External number of the machine's bus.
        bus: u32,
        /// `δ − δ_COI`, rad.
        angle: f64,
    },
    /// More integrator substeps since the last event than [`CollapseCriteria::step_budget`]
    /// allows.
    StepBudget {
        /// Substeps (accepted and rejected) since the last event.
        substeps: u64,
        /// Nominal steps of that interval.
        nominal: f64,
    },
}

impl std::fmt::Display for CollapseCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CollapseCause::NewtonFailure { error } => write!(f, "numerical failure: {error}"),
            CollapseCause::VoltageOutOfRange { bus, v } => {
                write!(f, "voltage out of range at bus {bus}: |V| = {v:.4} pu")
            }
            CollapseCause::SpeedOutOfRange { bus, speed } => {
                write!(f, "speed out of range of the machine at bus {bus}: {speed:.4} pu")
            }
            CollapseCause::PoleSlip { bus, angle } => write!(
                f,
                "pole slip of the machine at bus {bus}: δ − δ_COI = {:.1} turns",
                angle / std::f64::consts::TAU
            ),
            CollapseCause::StepBudget { substeps, nominal } => write!(
                f,
                "step budget exceeded: {substeps} substeps since the last event for {nominal:.0} nominal steps"
            ),
        }
    }
}

impl From<DaeError> for CollapseCause {
    fn from(e: DaeError) -> Self {
        CollapseCause::NewtonFailure {
            error: e.to_string(),
        }
    }
}

/// Why a run stopped before its end time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The system collapsed: the numerical solution failed, or a
    /// [`CollapseCriteria`] criterion was met. The simulation keeps the cause
    /// ([`Simulation::collapse`]) until a restore.
    #[error("simulation stopped at t = {t:.4} s: {cause}")]
    Collapse {
        /// Last time reached, s.
        t: f64,
        /// Why.
        cause: CollapseCause,
    },
    /// Invalid settings.
    #[error("{0}")]
    Invalid(String),
}

/// One output column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Column {
    /// A global variable times a scale.
    Var(super::device::Var, f64),
    /// A bus voltage magnitude.
    BusVm(usize),
    /// A machine angle (the variable) at a bus, in the synchronous frame.
    Angle(Var, usize),
}

/// Appends rows of the standard columns to a trajectory without allocating per row.
#[derive(Debug, Clone)]
pub struct Recorder {
    cols: Vec<(String, Column)>,
    row: Vec<f64>,
}

impl Recorder {
    /// Appends the state of `sim` as a row of `traj`.
    pub fn record(&mut self, sim: &Simulation, traj: &mut Trajectory) {
        sim.sample(&self.cols, &mut self.row);
        traj.push(sim.t(), &self.row);
    }
}

/// A snapshot from which a run can be resumed or branched: network status plus the
/// integration state. Small and `Clone`.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Network and device status.
    pub status: NetworkStatus,
    /// Integration state.
    pub state: DaeState,
    /// Pending actions.
    pub pending: Vec<Action>,
    /// The collapse detector's state.
    pub watch: CollapseWatch,
}

/// What the collapse detection carries from step to step (part of every snapshot).
#[derive(Debug, Clone, PartialEq)]
pub struct CollapseWatch {
    /// Time of the last event, start or restore, s.
    t_mark: f64,
    /// Integrator substeps (accepted + rejected) since then.
    substeps: u64,
    /// Per bus: since when its voltage has been below the low limit (NaN: it is not).
    low_since: Vec<f64>,
    /// The collapse, once declared.
    collapsed: Option<(f64, CollapseCause)>,
}

impl CollapseWatch {
    fn new(t0: f64, n_bus: usize) -> Self {
        CollapseWatch {
            t_mark: t0,
            substeps: 0,
            low_since: vec![f64::NAN; n_bus],
            collapsed: None,
        }
    }

    /// The collapse, if one was declared: time and cause.
    pub fn collapsed(&self) -> Option<&(f64, CollapseCause)> {
        self.collapsed.as_ref()
    }
}

/// A running simulation.
pub struct Simulation {
    dae: GridDae,
    integ: Integrator,
    state: DaeState,
    pending: Vec<Action>,
    opts: SimOptions,
    /// Per island: (Σ MBASE·ω, Σ MBASE, frame speed), scratch of [`Simulation::recenter_frames`].
    frame_acc: Vec<(f64, f64, f64)>,
    watch: CollapseWatch,
    /// Per island: (Σ MBASE·δ, Σ MBASE), scratch of the pole-slip check.
    coi_acc: Vec<(f64, f64)>,
    /// Devices with discrete memory ([`Simulation::update_discrete`]).
    discrete: Vec<usize>,
    /// Scratch of their new state values.
    discrete_set: Vec<(Var, f64)>,
}

impl Simulation {
    /// Starts a simulation at `t0` from the initial point of a built model.
    pub fn new(
        dae: GridDae,
        x0: Vec<f64>,
        y0: Vec<f64>,
        t0: f64,
        opts: SimOptions,
    ) -> Result<Self, SimError> {
        if !(opts.h.is_finite() && opts.h > 0.0) {
            return Err(SimError::Invalid(format!("step {} must be > 0", opts.h)));
        }
        if opts.frame_tol.is_nan() || opts.frame_tol <= 0.0 {
            return Err(SimError::Invalid(format!(
                "frame tolerance {} must be > 0",
                opts.frame_tol
            )));
        }
        opts.collapse.validate()?;
        let integ = Integrator::new(&dae, opts.solver.clone()).map_err(|e| SimError::Collapse {
            t: t0,
            cause: e.into(),
        })?;
        let watch = CollapseWatch::new(t0, dae.n_bus());
        let discrete = (0..dae.devices().len())
            .filter(|&d| dae.devices()[d].has_discrete_update())
            .collect();
        let mut sim = Simulation {
            dae,
            integ,
            state: DaeState::new(t0, x0, y0),
            pending: Vec::new(),
            opts,
            frame_acc: Vec::new(),
            watch,
            coi_acc: Vec::new(),
            discrete,
            discrete_set: Vec::new(),
        };
        sim.reinitialize()?;
        Ok(sim)
    }

    fn reinitialize(&mut self) -> Result<(), SimError> {
        let t = self.state.t;
        self.watch.t_mark = t;
        self.watch.substeps = 0;
        match self.integ.reinitialize(&self.dae, &mut self.state) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.declare(t, e.into())),
        }
    }

    /// Records a collapse and returns it as the error.
    fn declare(&mut self, t: f64, cause: CollapseCause) -> SimError {
        self.watch.collapsed = Some((t, cause.clone()));
        SimError::Collapse { t, cause }
    }

    /// The collapse, if this run (since its start or last restore) was declared collapsed:
    /// time and cause.
    pub fn collapse(&self) -> Option<&(f64, CollapseCause)> {
        self.watch.collapsed()
    }

    /// Applies the [`CollapseCriteria`] to the state just reached; `substeps` is what the
    /// integrator took for the last step (accepted and rejected). Allocation-free.
    fn check_collapse(&mut self, substeps: u64) -> Option<CollapseCause> {
        let c = &self.opts.collapse;
        let (t, h) = (self.state.t, self.opts.h);
        let w = &mut self.watch;
        w.substeps += substeps;
        let nominal = ((t - w.t_mark) / h).max(BUDGET_MIN_STEPS);
        if w.substeps as f64 > c.step_budget * nominal {
            return Some(CollapseCause::StepBudget {
                substeps: w.substeps,
                nominal,
            });
        }
        let (status, meta) = (self.dae.status(), self.dae.meta());
        let y = &self.state.y;
        // Squared magnitudes: no square root per bus and step.
        let (hi2, lo2) = (c.v_max_pu * c.v_max_pu, c.v_min_pu * c.v_min_pu);
        for (b, since) in w.low_since.iter_mut().enumerate() {
            if !status.bus_live[b] {
                *since = f64::NAN;
                continue;
            }
            let v2 = y[2 * b] * y[2 * b] + y[2 * b + 1] * y[2 * b + 1];
            let cause = || CollapseCause::VoltageOutOfRange {
                bus: meta.bus_number[b],
                v: v2.sqrt(),
            };
            if v2 > hi2 {
                return Some(cause());
            }
            if v2 < lo2 {
                if since.is_nan() {
                    *since = t;
                }
                if t - *since >= c.v_min_hold_s {
                    return Some(cause());
                }
            } else {
                *since = f64::NAN;
            }
        }
        let slips = c.pole_slip_turns.is_finite();
        let (islands, devices) = (self.dae.islands(), self.dae.devices());
        if slips {
            self.coi_acc.clear();
            self.coi_acc.resize(islands.count, (0.0, 0.0));
        }
        let var = |v: Var| match v {
            Var::X(k) => self.state.x[k],
            Var::Y(k) => self.state.y[k],
        };
        for (d, dev) in devices.iter().enumerate() {
            let Some(m) = dev.machine_links() else {
                continue;
            };
            if !(status.device_on[d] && status.bus_live[m.bus]) {
                continue;
            }
            let speed = var(m.omega);
            if !(c.speed_min_pu..=c.speed_max_pu).contains(&speed) {
                return Some(CollapseCause::SpeedOutOfRange {
                    bus: m.bus_number,
                    speed,
                });
            }
            if let (true, Some(i)) = (slips, islands.of_bus[m.bus]) {
                let acc = &mut self.coi_acc[i as usize];
                acc.0 += m.mbase * var(m.delta);
                acc.1 += m.mbase;
            }
        }
        if slips {
            let limit = c.pole_slip_turns * std::f64::consts::TAU;
            for (d, dev) in devices.iter().enumerate() {
                let Some(m) = dev.machine_links() else {
                    continue;
                };
                let (true, true, Some(i)) = (
                    status.device_on[d],
                    status.bus_live[m.bus],
                    islands.of_bus[m.bus],
                ) else {
                    continue;
                };
                let (sum, weight) = self.coi_acc[i as usize];
                let angle = var(m.delta) - sum / weight;
                if angle.abs() > limit {
                    return Some(CollapseCause::PoleSlip {
                        bus: m.bus_number,
                        angle,
                    });
                }
            }
        }
        None
    }

    /// Current time, s.
    pub fn t(&self) -> f64 {
        self.state.t
    }

    /// The grid DAE.
    pub fn dae(&self) -> &GridDae {
        &self.dae
    }

    /// The integration state.
    pub fn state(&self) -> &DaeState {
        &self.state
    }

    /// Work counters of the integrator.
    pub fn stats(&self) -> Stats {
        self.integ.stats()
    }

    /// Schedules actions (kept sorted by time; equal times keep their order).
    pub fn schedule(&mut self, actions: impl IntoIterator<Item = Action>) {
        self.pending.extend(actions);
        self.pending.sort_by(|a, b| a.t.total_cmp(&b.t));
    }

    /// Applies actions now and re-initialises the algebraic variables (which refreshes the
    /// Jacobian; the LU may keep its pivot sequence, so the continuation depends only on
    /// this run since its start or last [`Simulation::restore`]).
    pub fn apply_now(&mut self, kinds: &[ActionKind]) -> Result<(), SimError> {
        for k in kinds {
            self.apply_kind(k);
        }
        self.unify_frames();
        self.reinitialize()?;
        self.update_discrete();
        Ok(())
    }

    /// Writes the discrete memory of the devices that keep some
    /// ([`Device::discrete_update`](super::device::Device::discrete_update))
    /// at the current point into the state.
    fn update_discrete(&mut self) {
        if self.discrete.is_empty() {
            return;
        }
        let t = self.state.t;
        let value = |v: Var| match v {
            Var::X(i) => self.state.x[i],
            Var::Y(i) => self.state.y[i],
        };
        let mut inputs = [0.0; MAX_LOCAL];
        self.discrete_set.clear();
        for &d in &self.discrete {
            if !self.dae.status().device_on[d] {
                continue;
            }
            let dev = &self.dae.devices()[d];
            let ports = &dev.ports().inputs;
            for (slot, &v) in inputs.iter_mut().zip(ports) {
                *slot = value(v);
            }
            dev.discrete_update(t, &inputs[..ports.len()], &mut self.discrete_set);
        }
        for &(v, new) in &self.discrete_set {
            match v {
                Var::X(i) => self.state.x[i] = new,
                Var::Y(i) => self.state.y[i] = new,
            }
        }
    }

    fn apply_kind(&mut self, kind: &ActionKind) {
        match *kind {
            ActionKind::FaultOn { bus, r, x } => {
                self.dae.set_fault(bus, Some(c64::new(r, x).inv()))
            }
            ActionKind::FaultOff { bus } => self.dae.set_fault(bus, None),
            ActionKind::Branch { branch, in_service } => {
                self.dae.set_branch(branch, in_service);
            }
            ActionKind::GenTrip { generator } => {
                if let Some(d) = self.dae.machine_of_generator(generator) {
                    self.dae.trip_device(d);
                }
            }
            ActionKind::LoadScale { load, scale } => self.dae.set_load_scale(load, scale),
            ActionKind::BusDisconnect { bus } => self.dae.disconnect_bus(bus),
        }
    }

    /// Runs to `t_end`, applying scheduled actions at their times. `observer` is called
    /// after every step and, at an event instant, both before and after the event; it
    /// returns `false` to stop. Returns whether the run reached `t_end`.
    pub fn run_until<F>(&mut self, t_end: f64, mut observer: F) -> Result<bool, SimError>
    where
        F: FnMut(&Simulation) -> bool,
    {
        let h = self.opts.h;
        if let Some((t, cause)) = &self.watch.collapsed {
            return Err(SimError::Collapse {
                t: *t,
                cause: cause.clone(),
            });
        }
        loop {
            let next = self.pending.first().map(|a| a.t).filter(|&t| t <= t_end);
            let stop = next.unwrap_or(t_end);
            while self.state.t < stop - 1e-9 * h {
                let t_next = self.state.t + h;
                let t_next = if stop - t_next < 0.1 * h {
                    stop
                } else {
                    t_next
                };
                let t0 = self.state.t;
                self.recenter_frames();
                if self.opts.frame_tol.is_infinite() {
                    self.rotate_voltage_slopes(h);
                }
                let before = self.integ.stats();
                let stepped = self.integ.advance_to(&self.dae, &mut self.state, t_next, h);
                if let Err(e) = stepped {
                    return Err(self.declare(t0, e.into()));
                }
                let after = self.integ.stats();
                let substeps =
                    (after.steps - before.steps) + (after.rejected_steps - before.rejected_steps);
                if let Some(cause) = self.check_collapse(substeps) {
                    let t = self.state.t;
                    return Err(self.declare(t, cause));
                }
                self.update_discrete();
                if !observer(self) {
                    return Ok(false);
                }
            }
            let Some(t_ev) = next else { return Ok(true) };
            let now: Vec<Action> = self
                .pending
                .iter()
                .take_while(|a| a.t <= t_ev)
                .cloned()
                .collect();
            self.pending.drain(..now.len());
            self.state.t = t_ev;
            let kinds: Vec<ActionKind> = now.into_iter().map(|a| a.kind).collect();
            self.apply_now(&kinds)?;
            if !observer(self) {
                return Ok(false);
            }
        }
    }

    /// Re-centres the frame of every island whose machines' MBASE-weighted mean speed has
    /// drifted from its frame speed by more than [`SimOptions::frame_tol`]. Only the angle equations
    /// change (`dδ/dt = ωb·(ω − ω_frame)`), so the Jacobian stays valid; the stored `f` of the
    /// angles is updated so the next trapezoidal step uses the new frame from its start, and
    /// the voltage slopes of the island are reset (its phasors stop turning).
    fn recenter_frames(&mut self) {
        let (islands, status) = (self.dae.islands(), self.dae.status());
        self.frame_acc.clear();
        self.frame_acc.resize(islands.count, (0.0, 0.0, 1.0));
        for (d, dev) in self.dae.devices().iter().enumerate() {
            let Some(m) = dev.machine_links() else {
                continue;
            };
            if let (true, Some(i)) = (status.device_on[d], islands.of_bus[m.bus]) {
                let omega = match m.omega {
                    Var::X(k) => self.state.x[k],
                    Var::Y(k) => self.state.y[k],
                };
                let acc = &mut self.frame_acc[i as usize];
                acc.0 += m.mbase * omega;
                acc.1 += m.mbase;
                acc.2 = status.frame[m.bus].speed;
            }
        }
        let (t, wb) = (self.state.t, self.dae.omega_b());
        for i in 0..self.frame_acc.len() {
            let (sum, weight, old) = self.frame_acc[i];
            let speed = sum / weight;
            if !(weight > 0.0 && speed.is_finite() && (speed - old).abs() > self.opts.frame_tol) {
                continue;
            }
            self.dae.set_island_frame(i as u32, speed, t);
            let (of_bus, on) = (&self.dae.islands().of_bus, &self.dae.status().device_on);
            for (d, dev) in self.dae.devices().iter().enumerate() {
                let Some(m) = dev.machine_links() else {
                    continue;
                };
                if let (true, Var::X(k), Some(j)) = (on[d], m.delta, of_bus[m.bus]) {
                    if j as usize == i {
                        self.state.f_prev[k] -= (speed - old) * wb;
                    }
                }
            }
            let buses: Vec<usize> = (0..of_bus.len())
                .filter(|&b| of_bus[b] == Some(i as u32))
                .collect();
            self.turn_voltage_history(&buses, (speed - old) * wb);
        }
    }

    /// Re-expresses the predictor's history of the voltages of `buses` in a frame whose speed
    /// just rose by `dw` rad/s: the past points turn by `dw·(t_n − t_k)`. The history is
    /// held as divided differences; the step before last is taken equal to the last one.
    fn turn_voltage_history(&mut self, buses: &[usize], dw: f64) {
        let st = &mut self.state;
        let h = st.h_prev;
        if st.history == 0 || h <= 0.0 {
            return;
        }
        let turn = c64::cis(dw * h);
        for &b in buses {
            let k = 2 * b;
            let at = |v: &[f64]| c64::new(v[k], v[k + 1]);
            let (v, dy, ddy) = (at(&st.y), at(&st.dy_prev), at(&st.ddy_prev));
            let v1 = v - dy * h;
            let v2 = v1 - (dy - ddy * (2.0 * h)) * h;
            let (v1, v2) = (v1 * turn, v2 * turn * turn);
            let dy_new = (v - v1) / h;
            let ddy_new = if st.history >= 2 {
                (dy_new - (v1 - v2) / h) / (2.0 * h)
            } else {
                c64::new(0.0, 0.0)
            };
            (st.dy_prev[k], st.dy_prev[k + 1]) = (dy_new.re, dy_new.im);
            (st.ddy_prev[k], st.ddy_prev[k + 1]) = (ddy_new.re, ddy_new.im);
            // The cubic term is dropped for one step; the next steps rebuild it.
            (st.dddy_prev[k], st.dddy_prev[k + 1]) = (0.0, 0.0);
        }
    }

    /// After a topology change that joins islands in different frames: turns the phasors
    /// and machine angles of every bus into the frame of the first bus of its island (the
    /// re-initialisation that follows every event makes the rest consistent).
    fn unify_frames(&mut self) {
        let t = self.state.t;
        let n_bus = self.dae.n_bus();
        let mut reference: Vec<Option<usize>> = vec![None; self.dae.islands().count];
        for b in 0..n_bus {
            let Some(i) = self.dae.islands().of_bus[b] else {
                continue;
            };
            let r = *reference[i as usize].get_or_insert(b);
            let (fr, fb) = (self.dae.status().frame[r], self.dae.status().frame[b]);
            if fr == fb {
                continue;
            }
            let turn = self.dae.frame_angle(b, t) - self.dae.frame_angle(r, t);
            let v = c64::new(self.state.y[2 * b], self.state.y[2 * b + 1]) * c64::cis(turn);
            (self.state.y[2 * b], self.state.y[2 * b + 1]) = (v.re, v.im);
            let deltas: Vec<Var> = self
                .dae
                .devices()
                .iter()
                .filter_map(|d| d.machine_links())
                .filter(|m| m.bus == b)
                .map(|m| m.delta)
                .collect();
            for delta in deltas {
                if let Var::X(k) = delta {
                    self.state.x[k] += turn;
                }
            }
            self.dae.set_bus_frame(b, fr);
        }
    }

    /// A machine angle δ (variable `delta` of a machine at bus `bus`) in the synchronous
    /// frame, rad.
    pub fn machine_angle(&self, delta: Var, bus: usize) -> f64 {
        self.var(delta) + self.dae.frame_angle(bus, self.state.t)
    }

    /// Turns the integrator's linear predictor of the bus voltages into a complex-ratio one:
    /// `V_{n+1} ≈ V_n·(V_n/V_{n−1})` instead of `2·V_n − V_{n−1}`. In the synchronous frame
    /// the phasors of an island off nominal frequency rotate (IEEE 39 paper data after the
    /// N-2: 0.6 rad per step at ω = 0.8 pu), where the linear guess is off by ~θ²/2·|V|; the
    /// ratio is exact for a uniform rotation and equal to second order otherwise. Writes the
    /// slope `dy_prev` the predictor reads (`y_pred = y + h·dy_prev`), bus entries only.
    fn rotate_voltage_slopes(&mut self, h: f64) {
        let n_bus = self.dae.n_bus();
        let (y, dy) = (&self.state.y, &mut self.state.dy_prev);
        // The ratio predictor already carries the curvature of a rotation.
        self.state.ddy_prev[..2 * n_bus].fill(0.0);
        self.state.dddy_prev[..2 * n_bus].fill(0.0);
        for b in 0..n_bus {
            let a = c64::new(y[2 * b], y[2 * b + 1]);
            let d = c64::new(dy[2 * b], dy[2 * b + 1]);
            let prev = a - d * h;
            if d == c64::new(0.0, 0.0) || prev.norm_sqr() < 1e-12 {
                continue;
            }
            let rotated = a * d / prev;
            dy[2 * b] = rotated.re;
            dy[2 * b + 1] = rotated.im;
        }
    }

    /// Runs to `t_end` recording the standard columns (see
    /// [`Simulation::trajectory_columns`]) at every step and event instant.
    pub fn run_recording(&mut self, t_end: f64, traj: &mut Trajectory) -> Result<(), SimError> {
        let mut rec = self.start_recording(traj);
        self.run_until(t_end, |sim| {
            rec.record(sim, traj);
            true
        })
        .map(|_| ())
    }

    /// Names `traj`'s columns if it has none, records the current instant, and returns the
    /// recorder that appends later instants (for callers that drive the run themselves).
    pub fn start_recording(&self, traj: &mut Trajectory) -> Recorder {
        let cols = self.trajectory_columns();
        if traj.names.is_empty() {
            traj.names = cols.iter().map(|(n, _)| n.clone()).collect();
        }
        let mut rec = Recorder {
            row: vec![0.0; cols.len()],
            cols,
        };
        rec.record(self, traj);
        rec
    }

    /// Takes a snapshot.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            status: self.dae.status().clone(),
            state: self.state.clone(),
            pending: self.pending.clone(),
            watch: self.watch.clone(),
        }
    }

    /// Restores a snapshot taken from this simulation (or a clone of it), collapse
    /// detection included. The Ybus is rebuilt from the status and the next factorisation
    /// chooses its pivots afresh, so the continuation does not depend on what ran in
    /// between.
    pub fn restore(&mut self, snap: &Snapshot) {
        self.dae.restore_status(&snap.status);
        self.state.clone_from(&snap.state);
        self.pending.clone_from(&snap.pending);
        self.watch.clone_from(&snap.watch);
        self.integ.invalidate_jacobian();
    }

    /// The standard output columns: per machine `delta_<bus>`, `omega_<bus>`, `efd_<bus>`,
    /// `pm_<bus>` (suffix `_<id>` when the machine ID is not 1; pm on the system base), then
    /// `V_<bus>` per bus.
    pub fn trajectory_columns(&self) -> Vec<(String, Column)> {
        let meta = self.dae.meta();
        let mut machines = Vec::new();
        for dev in self.dae.devices() {
            if let Some(m) = dev.machine_links() {
                let id = meta.gen_id[m.generator].trim();
                let suffix = if id == "1" {
                    m.bus_number.to_string()
                } else {
                    format!("{}_{id}", m.bus_number)
                };
                machines.push((suffix, m));
            }
        }
        let mut cols = Vec::new();
        for (quantity, pick) in [("delta", 0), ("omega", 1), ("efd", 2), ("pm", 3)] {
            for (suffix, m) in &machines {
                let (var, scale) = match pick {
                    0 => (m.delta, f64::NAN),
                    1 => (m.omega, 1.0),
                    2 => (m.efd, 1.0),
                    _ => (m.pm, m.mbase / meta.base_mva),
                };
                let col = if pick == 0 {
                    Column::Angle(var, m.bus)
                } else {
                    Column::Var(var, scale)
                };
                cols.push((format!("{quantity}_{suffix}"), col));
            }
        }
        for (b, n) in meta.bus_number.iter().enumerate() {
            cols.push((format!("V_{n}"), Column::BusVm(b)));
        }
        cols
    }

    /// Evaluates `cols` at the current state into `row`.
    pub fn sample(&self, cols: &[(String, Column)], row: &mut [f64]) {
        for ((_, c), r) in cols.iter().zip(row.iter_mut()) {
            *r = self.column(*c);
        }
    }

    /// The value of one standard column at the current state.
    pub fn column(&self, c: Column) -> f64 {
        match c {
            Column::Var(v, scale) => self.var(v) * scale,
            Column::BusVm(b) => self.bus_vm(b),
            Column::Angle(v, bus) => self.machine_angle(v, bus),
        }
    }

    /// Voltage magnitude of bus index `b`, pu.
    pub fn bus_vm(&self, b: usize) -> f64 {
        // Not `hypot`: voltages are near 1 pu (no overflow to guard against), and the
        // square root is several times faster where every bus is sampled every step.
        let (vr, vi) = (self.state.y[2 * b], self.state.y[2 * b + 1]);
        (vr * vr + vi * vi).sqrt()
    }

    /// Value of a global variable.
    pub fn var(&self, v: super::device::Var) -> f64 {
        match v {
            super::device::Var::X(i) => self.state.x[i],
            super::device::Var::Y(i) => self.state.y[i],
        }
    }
}
