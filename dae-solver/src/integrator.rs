//! The implicit-trapezoidal / backward-Euler integrator with Newton on a sparse Jacobian.

use crate::error::DaeError;
use crate::linsolve::{CscPattern, SparseLu};
use crate::options::{Method, NewtonPolicy, Options};
use crate::problem::DaeProblem;
use crate::state::{Clamp, DaeState};

/// Work counters, accumulated until [`Integrator::reset_stats`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted (sub)steps.
    pub steps: u64,
    /// Rejected step attempts (Newton failures followed by halving).
    pub rejected_steps: u64,
    /// Newton iterations (linear solves of the Newton system, restarts included).
    pub newton_iterations: u64,
    /// Calls of [`DaeProblem::jacobian_values`].
    pub jacobian_evaluations: u64,
    /// Numeric LU factorisations.
    pub factorizations: u64,
    /// Of those, the ones that kept the previous pivot sequence ([`SparseLu::refactor`]).
    pub pivot_reuses: u64,
    /// Triangular solves with the LU factors.
    pub linear_solves: u64,
    /// Calls of [`DaeProblem::residual`].
    pub residual_evaluations: u64,
    /// Symbolic factorisations (one per sparsity pattern version).
    pub symbolic_factorizations: u64,
}

/// What one [`Integrator::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Time reached (`t + h` exactly as computed in floating point).
    pub t: f64,
    /// Accepted substeps (1 unless Newton failures forced halving).
    pub substeps: usize,
    /// Rejected attempts.
    pub rejected: usize,
    /// Newton iterations over all attempts.
    pub newton_iterations: usize,
    /// Formula of the last substep.
    pub method: Method,
    /// Whether a limiter was engaged or released during the step.
    pub limiter_changed: bool,
}

/// What one [`Integrator::advance_to`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdvanceInfo {
    /// Steps taken.
    pub steps: usize,
    /// `true` if the observer asked to stop before `t_stop` was reached.
    pub stopped_early: bool,
}

/// Iteration cap of the re-initialisation Newton (at least [`Options::max_iterations`]).
const REINIT_MAX_ITERATIONS: usize = 50;
/// Step halvings per re-initialisation iteration.
const REINIT_BACKTRACKS: usize = 8;

/// The equations Newton solves, fixing the differential rows.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// `x` fixed: rows `Δx = 0`, only `g = 0` is solved.
    Reinit,
    /// `x − x_n − c·(f + f_n) = 0` with `c = h/2`.
    Trapezoidal { c: f64 },
    /// `x − x_n − c·f = 0` with `c = h`.
    BackwardEuler { c: f64 },
}

impl Mode {
    /// Coefficient of `∂f/∂z` in the Newton matrix (`None` in re-initialisation).
    fn coeff(self) -> Option<f64> {
        match self {
            Mode::Reinit => None,
            Mode::Trapezoidal { c } | Mode::BackwardEuler { c } => Some(c),
        }
    }
}

/// The integrator: owns the Jacobian pattern, the LU factorisation and every scratch
/// vector, so stepping never allocates. It is reused across runs and rollouts; the
/// per-trajectory data is the separate [`DaeState`].
pub struct Integrator {
    opts: Options,
    n_x: usize,
    n_y: usize,
    pattern_version: u64,
    pairs: Vec<(usize, usize)>,
    slots: Vec<usize>,
    diag_slots: Vec<usize>,
    jac: Vec<f64>,
    lu: SparseLu,
    /// Newton-matrix coefficient of the held factorisation (`None` for re-initialisation).
    lu_coeff: Option<f64>,
    lu_valid: bool,
    /// The next factorisation must choose its pivots afresh (set by
    /// [`Integrator::invalidate_jacobian`]), so results do not depend on earlier runs.
    lu_fresh: bool,
    /// Accepted steps since the held factorisation was made.
    lu_age: usize,
    /// Last contraction rate measured with the held factorisation (NaN if none yet): the
    /// first update of the next solve is judged with it.
    lu_rate: f64,
    z: Vec<f64>,
    res: Vec<f64>,
    dz: Vec<f64>,
    /// `1 / (atol + rtol·|z_i|)` at the start of the current Newton solve.
    weight: Vec<f64>,
    fbuf: Vec<f64>,
    clamp_backup: Vec<Clamp>,
    stats: Stats,
}

impl Integrator {
    /// Builds the Jacobian pattern of `problem` (plus the diagonal of the differential
    /// rows) and its symbolic factorisation, and allocates all scratch space.
    pub fn new<P: DaeProblem + ?Sized>(problem: &P, options: Options) -> Result<Self, DaeError> {
        options.validate()?;
        let (n_x, n_y) = (problem.n_diff(), problem.n_alg());
        let n = n_x + n_y;
        let mut pairs = Vec::new();
        problem.jacobian_pattern(&mut pairs);
        let (lu, slots, diag_slots) = build_lu(n_x, n, &pairs, &options)?;
        let mut this = Self {
            n_x,
            n_y,
            pattern_version: problem.pattern_version(),
            jac: vec![0.0; pairs.len()],
            pairs,
            slots,
            diag_slots,
            lu,
            lu_coeff: None,
            lu_valid: false,
            lu_fresh: true,
            lu_age: 0,
            lu_rate: f64::NAN,
            z: vec![0.0; n],
            res: vec![0.0; n],
            dz: vec![0.0; n],
            weight: vec![0.0; n],
            fbuf: vec![0.0; n_x],
            clamp_backup: vec![Clamp::Free; n_x],
            stats: Stats::default(),
            opts: options,
        };
        this.stats.symbolic_factorizations = 1;
        this.check_limits(problem)?;
        Ok(this)
    }

    /// The settings in use.
    pub fn options(&self) -> &Options {
        &self.opts
    }

    /// Replaces the settings (the factorisation is invalidated).
    pub fn set_options(&mut self, options: Options) -> Result<(), DaeError> {
        options.validate()?;
        self.opts = options;
        self.lu_valid = false;
        self.lu_fresh = true;
        Ok(())
    }

    /// Work counters since construction or the last [`Integrator::reset_stats`].
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Zeroes the work counters.
    pub fn reset_stats(&mut self) {
        self.stats = Stats::default();
    }

    /// Forces a Jacobian evaluation and a factorisation with freshly chosen pivots at the
    /// next Newton iteration. Call it when starting from a restored snapshot, so results do
    /// not depend on which factorisation happened to be cached. Other refactorisations
    /// (events through [`Integrator::reinitialize`], slow Newton, limiters) keep the held
    /// pivot sequence while it stays acceptable ([`SparseLu::refactor`]): a run's results
    /// are a function of its inputs since the last invalidation.
    pub fn invalidate_jacobian(&mut self) {
        self.lu_valid = false;
        self.lu_fresh = true;
    }

    /// Makes `state` consistent after `t0` or any change to the problem: holds `x` fixed
    /// (clamping limited states that lie beyond a bound), solves `g(t, x, y) = 0` for `y`
    /// by Newton with a fresh Jacobian at every iteration, recomputes `f_prev`, releases
    /// clamped states whose derivative now points inward, and schedules
    /// [`Options::damping_steps`] backward-Euler steps. Returns the Newton iterations used.
    pub fn reinitialize<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &mut DaeState,
    ) -> Result<usize, DaeError> {
        self.prepare(p, state)?;
        for l in p.state_limits() {
            let x = &mut state.x[l.state];
            if *x > l.hi {
                *x = l.hi;
                state.clamp[l.state] = Clamp::Hi;
            } else if *x < l.lo {
                *x = l.lo;
                state.clamp[l.state] = Clamp::Lo;
            }
        }
        self.load(state);
        self.lu_valid = false;
        let iters = self.newton(p, state, state.t, Mode::Reinit, true)?;
        self.clamp_backup.copy_from_slice(&state.clamp);
        self.release_clamps(p, state);
        self.clamp_at_bound_pushing_out(p, state);
        state.y.copy_from_slice(&self.z[self.n_x..]);
        state.f_prev.copy_from_slice(&self.fbuf);
        state.clear_history();
        state.damping_steps = self.opts.damping_steps;
        self.lu_valid = false;
        Ok(iters)
    }

    /// Advances `state` by exactly `h` (it lands on `state.t + h`). Uses the trapezoidal
    /// rule, or backward Euler if configured or while damping steps are pending. A Newton
    /// failure halves the substep (and the remaining interval is covered by substeps of
    /// that size) down to [`Options::h_min`]; past the floor the last failure is returned.
    /// On error `state` holds the last accepted substep.
    pub fn step<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &mut DaeState,
        h: f64,
    ) -> Result<StepInfo, DaeError> {
        let t_end = state.t + h;
        self.step_to(p, state, t_end)
    }

    /// Fixed steps of `h` up to `t_stop`, never stepping across it: the last step lands
    /// exactly on `t_stop`; a remainder below `1e-9·h` counts as reached (`t` is set to
    /// `t_stop`), and a last step that would be a sliver below `0.1·h` is avoided by
    /// splitting the last two steps evenly.
    pub fn advance_to<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &mut DaeState,
        t_stop: f64,
        h: f64,
    ) -> Result<AdvanceInfo, DaeError> {
        self.advance_to_with(p, state, t_stop, h, |_| true)
    }

    /// [`Integrator::advance_to`] calling `observer` after every step; the observer returns
    /// `false` to stop early.
    pub fn advance_to_with<P, F>(
        &mut self,
        p: &P,
        state: &mut DaeState,
        t_stop: f64,
        h: f64,
        mut observer: F,
    ) -> Result<AdvanceInfo, DaeError>
    where
        P: DaeProblem + ?Sized,
        F: FnMut(&DaeState) -> bool,
    {
        if !(h.is_finite() && h > 0.0) {
            return Err(DaeError::StepTooSmall { t: state.t, h });
        }
        let mut info = AdvanceInfo {
            steps: 0,
            stopped_early: false,
        };
        loop {
            let remaining = t_stop - state.t;
            if remaining <= 1e-9 * h {
                if remaining.abs() <= 1e-9 * h {
                    state.t = t_stop;
                }
                return Ok(info);
            }
            if remaining <= h * (1.0 + 1e-9) {
                self.step_to(p, state, t_stop)?;
            } else if remaining < 1.1 * h {
                let t_mid = state.t + 0.5 * remaining;
                self.step_to(p, state, t_mid)?;
            } else {
                self.step(p, state, h)?;
            }
            info.steps += 1;
            if !observer(state) {
                info.stopped_early = state.t != t_stop;
                return Ok(info);
            }
        }
    }

    fn step_to<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &mut DaeState,
        t_end: f64,
    ) -> Result<StepInfo, DaeError> {
        let h = t_end - state.t;
        if !(h.is_finite() && h > 0.0) {
            return Err(DaeError::StepTooSmall { t: state.t, h });
        }
        self.prepare(p, state)?;
        let mut info = StepInfo {
            t: t_end,
            substeps: 0,
            rejected: 0,
            newton_iterations: 0,
            method: self.opts.method,
            limiter_changed: false,
        };
        let mut hs = h;
        while state.t < t_end {
            let remaining = t_end - state.t;
            let (t1, h_try) = if hs >= remaining * (1.0 - 1e-9) {
                (t_end, remaining)
            } else {
                (state.t + hs, hs)
            };
            match self.substep(p, state, t1, h_try, &mut info) {
                Ok(()) => {
                    info.substeps += 1;
                    self.stats.steps += 1;
                }
                Err(e) if is_recoverable(&e) => {
                    info.rejected += 1;
                    self.stats.rejected_steps += 1;
                    self.lu_valid = false;
                    hs = 0.5 * h_try;
                    if hs < self.opts.h_min {
                        return Err(e);
                    }
                }
                Err(e) => return Err(e),
            }
        }
        Ok(info)
    }

    /// One attempt from `state.t` to `t1`; `state` is only written on success.
    fn substep<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &mut DaeState,
        t1: f64,
        h: f64,
        info: &mut StepInfo,
    ) -> Result<(), DaeError> {
        let damping = state.damping_steps > 0;
        let method = if damping {
            Method::BackwardEuler
        } else {
            self.opts.method
        };
        let mode = match method {
            Method::Trapezoidal => Mode::Trapezoidal { c: 0.5 * h },
            Method::BackwardEuler => Mode::BackwardEuler { c: h },
        };
        info.method = method;
        self.load(state);
        self.predict(state, h);
        self.clamp_backup.copy_from_slice(&state.clamp);
        let honest = self.opts.policy == NewtonPolicy::Honest;
        let result = self.solve_with_limits(p, state, t1, mode, honest, info);
        if let Err(e) = result {
            state.clamp.copy_from_slice(&self.clamp_backup);
            return Err(e);
        }
        if self.release_clamps(p, state) {
            info.limiter_changed = true;
        }
        state.t = t1;
        self.lu_age += 1;
        self.record_history(state, h);
        state.x.copy_from_slice(&self.z[..self.n_x]);
        state.y.copy_from_slice(&self.z[self.n_x..]);
        state.f_prev.copy_from_slice(&self.fbuf);
        if damping {
            state.damping_steps -= 1;
        }
        Ok(())
    }

    /// Newton, then re-solves while newly violated limits get clamped.
    fn solve_with_limits<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &mut DaeState,
        t1: f64,
        mode: Mode,
        honest: bool,
        info: &mut StepInfo,
    ) -> Result<(), DaeError> {
        // Each pass clamps at least one more state, so this terminates.
        for _ in 0..=p.state_limits().len() {
            info.newton_iterations += self.newton(p, state, t1, mode, honest)?;
            if !self.clamp_violations(p, state) {
                return Ok(());
            }
            info.limiter_changed = true;
            self.lu_valid = false;
        }
        Ok(())
    }

    /// Clamps free states of the current iterate that lie beyond a bound. Returns whether
    /// any was clamped.
    fn clamp_violations<P: DaeProblem + ?Sized>(&mut self, p: &P, state: &mut DaeState) -> bool {
        let mut changed = false;
        for l in p.state_limits() {
            let i = l.state;
            if state.clamp[i] != Clamp::Free {
                continue;
            }
            if self.z[i] > l.hi {
                state.clamp[i] = Clamp::Hi;
                self.z[i] = l.hi;
                changed = true;
            } else if self.z[i] < l.lo {
                state.clamp[i] = Clamp::Lo;
                self.z[i] = l.lo;
                changed = true;
            }
        }
        changed
    }

    /// Clamps free states sitting exactly on a bound whose derivative points outward.
    fn clamp_at_bound_pushing_out<P: DaeProblem + ?Sized>(&mut self, p: &P, state: &mut DaeState) {
        for l in p.state_limits() {
            let i = l.state;
            if state.clamp[i] == Clamp::Free {
                if state.x[i] == l.hi && self.fbuf[i] > 0.0 {
                    state.clamp[i] = Clamp::Hi;
                } else if state.x[i] == l.lo && self.fbuf[i] < 0.0 {
                    state.clamp[i] = Clamp::Lo;
                }
            }
        }
    }

    /// Releases states that were clamped before this solve and whose derivative at the
    /// converged point (`fbuf`) points back inside. Pins the others exactly to their bound.
    fn release_clamps<P: DaeProblem + ?Sized>(&mut self, p: &P, state: &mut DaeState) -> bool {
        let mut changed = false;
        for l in p.state_limits() {
            let i = l.state;
            let inward = match state.clamp[i] {
                Clamp::Free => continue,
                Clamp::Hi => {
                    self.z[i] = l.hi;
                    self.fbuf[i] < 0.0
                }
                Clamp::Lo => {
                    self.z[i] = l.lo;
                    self.fbuf[i] > 0.0
                }
            };
            if inward && self.clamp_backup[i] != Clamp::Free {
                state.clamp[i] = Clamp::Free;
                changed = true;
            }
        }
        if changed {
            self.lu_valid = false;
        }
        changed
    }

    /// Newton's method on the current `z`; returns the iterations used. On success `z` is
    /// the solution and `fbuf` holds `f` there.
    fn newton<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &DaeState,
        t1: f64,
        mode: Mode,
        honest: bool,
    ) -> Result<usize, DaeError> {
        let o = &self.opts;
        let reinit = matches!(mode, Mode::Reinit);
        let (max_iter, max_stale) = (o.max_iterations, o.max_stale_iterations);
        // Re-initialisation starts from the pre-event network, possibly far from the
        // solution (a fault cleared next to a converter at its current limit): damped
        // Newton with more iterations instead of the step's divergence test.
        let max_iter = if reinit {
            max_iter.max(REINIT_MAX_ITERATIONS)
        } else {
            max_iter
        };
        let (contraction, divergence, res_tol) =
            (o.contraction_threshold, o.divergence_rate, o.residual_tol);
        if !same_coeff(self.lu_coeff, mode.coeff()) {
            self.lu_valid = false;
        }
        self.set_weights();
        let mut rnorm = self.eval_residual(p, state, t1, mode)?;
        let mut prev_norm = f64::NAN;
        let mut uses = if self.lu_valid { 1 } else { 0 };
        let mut iters = 0;
        while iters < max_iter {
            if honest || !self.lu_valid || uses >= max_stale {
                self.refactor(p, state, t1, mode)?;
                uses = 0;
            }
            iters += 1;
            self.stats.newton_iterations += 1;
            for (d, r) in self.dz.iter_mut().zip(&self.res) {
                *d = -r;
            }
            self.stats.linear_solves += 1;
            if let Err(e) = self.lu.solve_in_place(&mut self.dz) {
                if uses == 0 {
                    return Err(e);
                }
                self.lu_valid = false;
                continue;
            }
            let norm = self.scaled_norm();
            // NaN (no comparison holds) until two updates are known.
            let rate = if prev_norm.is_finite() {
                norm / prev_norm
            } else {
                f64::NAN
            };
            if uses > 0 && norm > 1.0 && rate > contraction {
                // Reused factorisation contracts too slowly: refresh and restart from here.
                self.lu_valid = false;
                continue;
            }
            if !reinit && uses == 0 && iters > 1 && rate > divergence {
                return Err(self.diverged(state, t1, iters, rnorm));
            }
            for (z, d) in self.z.iter_mut().zip(&self.dz) {
                *z += d;
            }
            uses += 1;
            prev_norm = norm;
            if reinit {
                rnorm = self.damped_reinit_residual(p, state, t1, mode, rnorm)?;
            } else {
                rnorm = self.eval_residual(p, state, t1, mode)?;
            }
            if rate.is_finite() {
                self.lu_rate = rate;
            }
            let remaining =
                remaining_error(norm, rate, (iters == 1 && uses > 1).then_some(self.lu_rate));
            if norm.min(remaining) <= 1.0 && rnorm <= res_tol {
                self.retire_slow_factorisation(uses, rate);
                return Ok(iters);
            }
        }
        Err(self.diverged(state, t1, iters, rnorm))
    }

    /// After a full re-initialisation step `dz` was added to `z`: the residual max-norm
    /// there, halving the step (up to [`REINIT_BACKTRACKS`] times) while the residual is
    /// not finite or larger than `before`. Keeps the last step tried when none reduces it
    /// (the next iteration starts from there with a fresh Jacobian).
    fn damped_reinit_residual<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &DaeState,
        t1: f64,
        mode: Mode,
        before: f64,
    ) -> Result<f64, DaeError> {
        let mut scale = 1.0;
        let mut last = self.eval_residual(p, state, t1, mode);
        for _ in 0..REINIT_BACKTRACKS {
            match &last {
                Ok(r) if *r <= before => break,
                _ => {}
            }
            scale *= 0.5;
            for (z, d) in self.z.iter_mut().zip(&self.dz) {
                *z -= scale * d;
            }
            last = self.eval_residual(p, state, t1, mode);
        }
        last
    }

    /// A factorisation held for [`Options::refresh_age`] steps that still contracts slower
    /// than [`Options::refresh_rate`] is retired after the solve: the state has moved away
    /// from where it was made, and a fresh one saves an iteration per step from here on.
    fn retire_slow_factorisation(&mut self, uses: usize, rate: f64) {
        let o = &self.opts;
        if uses > 1 && rate > o.refresh_rate && self.lu_age >= o.refresh_age {
            self.lu_valid = false;
        }
    }

    fn diverged(&self, state: &DaeState, t1: f64, iterations: usize, residual: f64) -> DaeError {
        DaeError::NewtonDiverged {
            t: state.t,
            h: t1 - state.t,
            iterations,
            residual,
        }
    }

    /// Sets the norm weights `1 / (atol + rtol·|z_i|)` from the iterate a solve starts from
    /// (the predictor), so the update norms of the solve need no division.
    fn set_weights(&mut self) {
        let (atol, rtol) = (self.opts.atol, self.opts.rtol);
        for (w, z) in self.weight.iter_mut().zip(&self.z) {
            *w = 1.0 / (atol + rtol * z.abs());
        }
    }

    /// `max_i |Δz_i|·weight_i`.
    fn scaled_norm(&self) -> f64 {
        let mut lanes = [0.0f64; 4];
        let (dz, w) = (self.dz.chunks_exact(4), self.weight.chunks_exact(4));
        let tail = dz.remainder().iter().zip(w.remainder());
        for (cd, cw) in dz.zip(w) {
            for ((m, &d), &w) in lanes.iter_mut().zip(cd).zip(cw) {
                let v = d.abs() * w;
                *m = if v > *m { v } else { *m };
            }
        }
        let head = lanes.iter().fold(0.0, |m: f64, &l| m.max(l));
        tail.fold(head, |m, (&d, &w)| m.max(d.abs() * w))
    }

    /// Newton residual at `z` into `res` (and `f` into `fbuf`); returns its max-norm.
    fn eval_residual<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &DaeState,
        t1: f64,
        mode: Mode,
    ) -> Result<f64, DaeError> {
        let n_x = self.n_x;
        let (x, y) = self.z.split_at(n_x);
        let (res_x, res_g) = self.res.split_at_mut(n_x);
        p.residual(t1, x, y, &mut self.fbuf, res_g);
        self.stats.residual_evaluations += 1;
        // One pass per part; non-finite values are flagged without branching and located
        // only on failure.
        let mut finite = true;
        match mode {
            Mode::Reinit => {
                res_x.fill(0.0);
                finite = self.fbuf.iter().all(|v| v.is_finite());
            }
            Mode::Trapezoidal { c } => {
                for ((((r, &f), &fp), &xi), &x0) in res_x
                    .iter_mut()
                    .zip(&self.fbuf)
                    .zip(&state.f_prev)
                    .zip(x)
                    .zip(&state.x)
                {
                    finite &= f.is_finite();
                    *r = xi - x0 - c * (f + fp);
                }
            }
            Mode::BackwardEuler { c } => {
                for (((r, &f), &xi), &x0) in res_x.iter_mut().zip(&self.fbuf).zip(x).zip(&state.x) {
                    finite &= f.is_finite();
                    *r = xi - x0 - c * f;
                }
            }
        }
        if !finite {
            let index = self.fbuf.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(DaeError::NonFinite { t: t1, index });
        }
        for l in p.state_limits() {
            match state.clamp[l.state] {
                Clamp::Free => {}
                Clamp::Hi => res_x[l.state] = x[l.state] - l.hi,
                Clamp::Lo => res_x[l.state] = x[l.state] - l.lo,
            }
        }
        match max_abs(&self.res) {
            Some(norm) => Ok(norm),
            None => {
                let index = self.res.iter().position(|v| !v.is_finite()).unwrap_or(0);
                Err(DaeError::NonFinite { t: t1, index })
            }
        }
    }

    /// Evaluates the Jacobian at `z`, assembles the Newton matrix and factorises it.
    fn refactor<P: DaeProblem + ?Sized>(
        &mut self,
        p: &P,
        state: &DaeState,
        t1: f64,
        mode: Mode,
    ) -> Result<(), DaeError> {
        let n_x = self.n_x;
        let (x, y) = self.z.split_at(n_x);
        p.jacobian_values(t1, x, y, &mut self.jac);
        self.stats.jacobian_evaluations += 1;
        if let Some(k) = self.jac.iter().position(|v| !v.is_finite()) {
            return Err(DaeError::NonFinite {
                t: t1,
                index: self.pairs[k].0,
            });
        }
        let coeff = mode.coeff();
        let vals = self.lu.values_mut();
        vals.fill(0.0);
        for (k, &(row, _)) in self.pairs.iter().enumerate() {
            let v = self.jac[k];
            if row >= n_x {
                vals[self.slots[k]] += v;
            } else if let (Some(c), Clamp::Free) = (coeff, state.clamp[row]) {
                vals[self.slots[k]] -= c * v;
            }
        }
        for &s in &self.diag_slots {
            vals[s] += 1.0;
        }
        self.lu_valid = false;
        self.stats.factorizations += 1;
        if self.lu_fresh {
            self.lu.factor()?;
        } else if self.lu.refactor()? {
            self.stats.pivot_reuses += 1;
        }
        self.lu_fresh = false;
        self.lu_valid = true;
        self.lu_age = 0;
        self.lu_rate = f64::NAN;
        self.lu_coeff = coeff;
        Ok(())
    }

    /// Updates the divided differences the predictor reads, from the accepted iterate `z`
    /// (with `f` in `fbuf`) and the previous point still in `state`.
    fn record_history(&self, state: &mut DaeState, h: f64) {
        let (second, third) = (state.history >= 1, state.history >= 2);
        let span2 = h + state.h_prev;
        let (inv_h, inv_span2, inv_span3) = (1.0 / h, 1.0 / span2, 1.0 / (span2 + state.h_prev2));
        for ((((dy, ddy), dddy), y_new), y_old) in state
            .dy_prev
            .iter_mut()
            .zip(state.ddy_prev.iter_mut())
            .zip(state.dddy_prev.iter_mut())
            .zip(&self.z[self.n_x..])
            .zip(&state.y)
        {
            let slope = (y_new - y_old) * inv_h;
            let curve = if second {
                (slope - *dy) * inv_span2
            } else {
                0.0
            };
            *dddy = if third {
                (curve - *ddy) * inv_span3
            } else {
                0.0
            };
            *ddy = curve;
            *dy = slope;
        }
        for (((df, ddf), f_new), f_old) in state
            .df_prev
            .iter_mut()
            .zip(state.ddf_prev.iter_mut())
            .zip(&self.fbuf)
            .zip(&state.f_prev)
        {
            let slope = (f_new - f_old) * inv_h;
            *ddf = if second {
                (slope - *df) * inv_span2
            } else {
                0.0
            };
            *df = slope;
        }
        state.h_prev2 = state.h_prev;
        state.h_prev = h;
        state.history = (state.history + 1).min(3);
    }

    /// Explicit predictor from the step history. Free differential states get the
    /// trapezoidal step with `f_{n+1}` extrapolated by the Newton polynomial through the
    /// last three values of `f`, `x_n + (h/2)·(f_n + f̂_{n+1})` (clamped states stay at
    /// their bound); algebraic ones the Newton polynomial through the last four points.
    /// Right after a reinitialisation the history is shorter and so are the polynomials.
    fn predict(&mut self, state: &DaeState, h: f64) {
        let w1 = h;
        let w2 = w1 * (h + state.h_prev);
        let w3 = w2 * (h + state.h_prev + state.h_prev2);
        for i in 0..self.n_x {
            if state.clamp[i] == Clamp::Free {
                let f_next = state.f_prev[i] + w1 * state.df_prev[i] + w2 * state.ddf_prev[i];
                self.z[i] = state.x[i] + 0.5 * h * (state.f_prev[i] + f_next);
            }
        }
        for ((((z, y), dy), ddy), dddy) in self.z[self.n_x..]
            .iter_mut()
            .zip(&state.y)
            .zip(&state.dy_prev)
            .zip(&state.ddy_prev)
            .zip(&state.dddy_prev)
        {
            *z = y + w1 * dy + w2 * ddy + w3 * dddy;
        }
    }

    /// Copies `[x; y]` into the Newton iterate.
    fn load(&mut self, state: &DaeState) {
        self.z[..self.n_x].copy_from_slice(&state.x);
        self.z[self.n_x..].copy_from_slice(&state.y);
    }

    /// Checks dimensions and redoes the symbolic factorisation if the pattern changed.
    fn prepare<P: DaeProblem + ?Sized>(&mut self, p: &P, state: &DaeState) -> Result<(), DaeError> {
        let dims = [
            ("n_diff", self.n_x, p.n_diff()),
            ("n_alg", self.n_y, p.n_alg()),
            ("state.x", self.n_x, state.x.len()),
            ("state.y", self.n_y, state.y.len()),
            ("state.f_prev", self.n_x, state.f_prev.len()),
            ("state.dy_prev", self.n_y, state.dy_prev.len()),
            ("state.ddy_prev", self.n_y, state.ddy_prev.len()),
            ("state.dddy_prev", self.n_y, state.dddy_prev.len()),
            ("state.df_prev", self.n_x, state.df_prev.len()),
            ("state.ddf_prev", self.n_x, state.ddf_prev.len()),
            ("state.clamp", self.n_x, state.clamp.len()),
        ];
        for (what, expected, found) in dims {
            if expected != found {
                return Err(DaeError::DimensionMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        if p.pattern_version() != self.pattern_version {
            self.pairs.clear();
            p.jacobian_pattern(&mut self.pairs);
            let (lu, slots, diag_slots) =
                build_lu(self.n_x, self.n_x + self.n_y, &self.pairs, &self.opts)?;
            self.lu = lu;
            self.slots = slots;
            self.diag_slots = diag_slots;
            self.jac = vec![0.0; self.pairs.len()];
            self.pattern_version = p.pattern_version();
            self.lu_valid = false;
            self.stats.symbolic_factorizations += 1;
            self.check_limits(p)?;
        }
        Ok(())
    }

    fn check_limits<P: DaeProblem + ?Sized>(&self, p: &P) -> Result<(), DaeError> {
        match p.state_limits().iter().find(|l| l.state >= self.n_x) {
            Some(l) => Err(DaeError::IndexOutOfRange {
                row: l.state,
                col: l.state,
                n: self.n_x,
            }),
            None => Ok(()),
        }
    }
}

/// Pattern of the problem plus the differential diagonal, and its symbolic LU.
/// `max_i |v_i|`, or `None` if any value is not finite. Four independent lanes, so the
/// comparisons do not wait on each other.
fn max_abs(v: &[f64]) -> Option<f64> {
    let mut lanes = [0.0f64; 4];
    let mut finite = true;
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for (m, &x) in lanes.iter_mut().zip(c) {
            let a = x.abs();
            finite &= a <= f64::MAX;
            *m = if a > *m { a } else { *m };
        }
    }
    for &x in tail {
        finite &= x.is_finite();
        lanes[0] = lanes[0].max(x.abs());
    }
    finite.then(|| lanes.iter().fold(0.0, |m: f64, &l| m.max(l)))
}

/// Hairer–Wanner estimate of the error left after an update of scaled size `norm`:
/// `η·norm` with `η = θ/(1−θ)` for the rate `θ` measured in this solve, or, for the first
/// update with a held factorisation, `η_prev^0.8` from the rate last measured with it (the
/// rate changes little from step to step; the power errs on the large side). `norm` when
/// no rate below 1 is known.
fn remaining_error(norm: f64, rate: f64, held_rate: Option<f64>) -> f64 {
    let eta = |theta: f64| theta / (1.0 - theta);
    match held_rate {
        Some(theta) if theta < 1.0 => eta(theta).powf(0.8) * norm,
        None if rate < 1.0 => eta(rate) * norm,
        _ => norm,
    }
}

fn build_lu(
    n_x: usize,
    n: usize,
    pairs: &[(usize, usize)],
    opts: &Options,
) -> Result<(SparseLu, Vec<usize>, Vec<usize>), DaeError> {
    let mut all = Vec::with_capacity(pairs.len() + n_x);
    all.extend_from_slice(pairs);
    all.extend((0..n_x).map(|i| (i, i)));
    let (pattern, mut slots) = CscPattern::from_pairs(n, &all)?;
    let diag_slots = slots.split_off(pairs.len());
    let lu = SparseLu::new(&pattern, opts.lu_kind)?;
    Ok((lu, slots, diag_slots))
}

fn is_recoverable(e: &DaeError) -> bool {
    matches!(
        e,
        DaeError::NewtonDiverged { .. }
            | DaeError::NonFinite { .. }
            | DaeError::SingularJacobian { .. }
    )
}

/// Whether a held factorisation's Newton-matrix coefficient still serves: equal up to the
/// rounding of `h = t_end − t` (a step recomputed from times can differ from the nominal
/// step in its last bits, which must not force a refactorisation).
fn same_coeff(held: Option<f64>, wanted: Option<f64>) -> bool {
    match (held, wanted) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * a.abs().max(b.abs()),
        (None, None) => true,
        _ => false,
    }
}
