//! Reusable test problems. Each returns the problem with a consistent initial state or a
//! reference solution (analytic, or RK4 at a tiny step on the reduced ODE).
#![allow(dead_code)]

pub mod grid;

use dae_solver::{DaeProblem, DaeState, Integrator, Options, StateLimit};

/// Classic RK4 on an ODE `x' = rhs(t, x)`, `n` steps of `h`.
pub fn rk4(
    rhs: impl Fn(f64, &[f64], &mut [f64]),
    x0: &[f64],
    t0: f64,
    h: f64,
    n: usize,
) -> Vec<f64> {
    let m = x0.len();
    let mut x = x0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; m],
        vec![0.0; m],
        vec![0.0; m],
        vec![0.0; m],
        vec![0.0; m],
    );
    for s in 0..n {
        let t = t0 + s as f64 * h;
        rhs(t, &x, &mut k1);
        for i in 0..m {
            tmp[i] = x[i] + 0.5 * h * k1[i];
        }
        rhs(t + 0.5 * h, &tmp, &mut k2);
        for i in 0..m {
            tmp[i] = x[i] + 0.5 * h * k2[i];
        }
        rhs(t + 0.5 * h, &tmp, &mut k3);
        for i in 0..m {
            tmp[i] = x[i] + h * k3[i];
        }
        rhs(t + h, &tmp, &mut k4);
        for i in 0..m {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

/// Options with tight Newton tolerances, so that discretisation error dominates.
pub fn tight(options: Options) -> Options {
    Options {
        atol: 1e-12,
        rtol: 1e-12,
        residual_tol: 1e-12,
        ..options
    }
}

/// Integrates from a reinitialised `state` to `t_end` with step `h`.
pub fn run<P: DaeProblem>(
    p: &P,
    options: Options,
    mut state: DaeState,
    t_end: f64,
    h: f64,
) -> DaeState {
    let mut integ = Integrator::new(p, options).expect("integrator");
    integ.reinitialize(p, &mut state).expect("reinitialize");
    integ.advance_to(p, &mut state, t_end, h).expect("advance");
    state
}

/// A dense linear DAE `x' = A x + B y + a(t)`, `0 = C x + D y + e`, with a scalar forcing
/// `a(t) = forcing_slope · t` added to every differential row.
#[derive(Debug, Clone)]
pub struct LinearDae {
    pub nx: usize,
    pub ny: usize,
    /// Row-major `(nx + ny) × (nx + ny)` matrix `[[A, B], [C, D]]`.
    pub m: Vec<f64>,
    pub e: Vec<f64>,
    pub forcing_slope: f64,
}

impl LinearDae {
    /// The scalar ODE `x' = λ x`.
    pub fn scalar(lambda: f64) -> Self {
        Self {
            nx: 1,
            ny: 0,
            m: vec![lambda],
            e: vec![],
            forcing_slope: 0.0,
        }
    }

    fn n(&self) -> usize {
        self.nx + self.ny
    }
}

impl DaeProblem for LinearDae {
    fn n_diff(&self) -> usize {
        self.nx
    }
    fn n_alg(&self) -> usize {
        self.ny
    }
    fn residual(&self, t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
        let n = self.n();
        for r in 0..n {
            let row = &self.m[r * n..(r + 1) * n];
            let mut v: f64 = row[..self.nx].iter().zip(x).map(|(a, b)| a * b).sum();
            v += row[self.nx..]
                .iter()
                .zip(y)
                .map(|(a, b)| a * b)
                .sum::<f64>();
            if r < self.nx {
                f[r] = v + self.forcing_slope * t;
            } else {
                g[r - self.nx] = v + self.e[r - self.nx];
            }
        }
    }
    fn jacobian_pattern(&self, pattern: &mut Vec<(usize, usize)>) {
        let n = self.n();
        pattern.extend((0..n).flat_map(|r| (0..n).map(move |c| (r, c))));
    }
    fn jacobian_values(&self, _t: f64, _x: &[f64], _y: &[f64], values: &mut [f64]) {
        values.copy_from_slice(&self.m);
    }
}

/// Single machine, infinite bus: classical machine (E' behind x'd) on a bus connected to
/// the infinite bus `1∠0` by a reactance `xl`. Unknowns `[δ, ω, Vr, Vi]`; the algebraic
/// equations are the real and imaginary current balance at the bus.
#[derive(Debug, Clone)]
pub struct Smib {
    pub e: f64,
    pub xd: f64,
    pub xl: f64,
    pub h: f64,
    pub d: f64,
    pub pm: f64,
    pub wb: f64,
}

impl Default for Smib {
    fn default() -> Self {
        Self {
            e: 1.1,
            xd: 0.3,
            xl: 0.4,
            h: 3.5,
            d: 2.0,
            pm: 0.8,
            wb: 2.0 * std::f64::consts::PI * 60.0,
        }
    }
}

impl Smib {
    /// Electrical power of the reduced network, `E sin δ / (x'd + xl)`.
    pub fn pe_reduced(&self, delta: f64) -> f64 {
        self.e * delta.sin() / (self.xd + self.xl)
    }

    /// Reduced ODE right-hand side over `[δ, ω]`.
    pub fn reduced_rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = self.wb * (x[1] - 1.0);
        dx[1] = (self.pm - self.pe_reduced(x[0]) - self.d * (x[1] - 1.0)) / (2.0 * self.h);
    }

    /// A disturbed initial state (δ away from equilibrium) with a rough `y` guess.
    pub fn initial_state(&self) -> DaeState {
        DaeState::new(0.0, vec![0.2, 1.0], vec![1.0, 0.0])
    }

    /// Bus voltage of the reduced network at angle δ.
    pub fn bus_voltage(&self, delta: f64) -> (f64, f64) {
        let s = self.xd + self.xl;
        (
            (self.e * delta.cos() * self.xl + self.xd) / s,
            self.e * delta.sin() * self.xl / s,
        )
    }

    /// Reference `[δ, ω]` at `t_end` from RK4 with 20000 steps per second.
    pub fn reference(&self, t_end: f64) -> Vec<f64> {
        let n = (t_end * 20000.0).round() as usize;
        rk4(
            |t, x, dx| self.reduced_rhs(t, x, dx),
            &[0.2, 1.0],
            0.0,
            t_end / n as f64,
            n,
        )
    }
}

impl DaeProblem for Smib {
    fn n_diff(&self) -> usize {
        2
    }
    fn n_alg(&self) -> usize {
        2
    }
    fn residual(&self, _t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
        let (d, w) = (x[0], x[1]);
        let (vr, vi) = (y[0], y[1]);
        let (s, c) = d.sin_cos();
        let pe = self.e * (s * vr - c * vi) / self.xd;
        f[0] = self.wb * (w - 1.0);
        f[1] = (self.pm - pe - self.d * (w - 1.0)) / (2.0 * self.h);
        g[0] = (self.e * s - vi) / self.xd - vi / self.xl;
        g[1] = -(self.e * c - vr) / self.xd + (vr - 1.0) / self.xl;
    }
    fn jacobian_pattern(&self, p: &mut Vec<(usize, usize)>) {
        p.extend_from_slice(&[
            (0, 1),
            (1, 0),
            (1, 1),
            (1, 2),
            (1, 3),
            (2, 0),
            (2, 3),
            (3, 0),
            (3, 2),
        ]);
    }
    fn jacobian_values(&self, _t: f64, x: &[f64], y: &[f64], v: &mut [f64]) {
        let (s, c) = x[0].sin_cos();
        let (vr, vi) = (y[0], y[1]);
        let m = 2.0 * self.h;
        let yy = 1.0 / self.xd + 1.0 / self.xl;
        v[0] = self.wb;
        v[1] = -self.e * (c * vr + s * vi) / self.xd / m;
        v[2] = -self.d / m;
        v[3] = -self.e * s / self.xd / m;
        v[4] = self.e * c / self.xd / m;
        v[5] = self.e * c / self.xd;
        v[6] = -yy;
        v[7] = self.e * s / self.xd;
        v[8] = yy;
    }
}

/// Van der Pol as a DAE: `x1' = x2`, `x2' = y`, `0 = y − μ(1 − x1²)x2 + x1`.
#[derive(Debug, Clone)]
pub struct VanDerPol {
    pub mu: f64,
}

impl VanDerPol {
    pub fn initial_state(&self) -> DaeState {
        DaeState::new(0.0, vec![2.0, 0.0], vec![0.0])
    }

    /// Reference `[x1, x2]` at `t_end` from RK4 with 20000 steps per unit time.
    pub fn reference(&self, t_end: f64) -> Vec<f64> {
        let n = (t_end * 20000.0).round() as usize;
        let mu = self.mu;
        let rhs = move |_t: f64, x: &[f64], dx: &mut [f64]| {
            dx[0] = x[1];
            dx[1] = mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
        };
        rk4(rhs, &[2.0, 0.0], 0.0, t_end / n as f64, n)
    }
}

impl DaeProblem for VanDerPol {
    fn n_diff(&self) -> usize {
        2
    }
    fn n_alg(&self) -> usize {
        1
    }
    fn residual(&self, _t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
        f[0] = x[1];
        f[1] = y[0];
        g[0] = y[0] - self.mu * (1.0 - x[0] * x[0]) * x[1] + x[0];
    }
    fn jacobian_pattern(&self, p: &mut Vec<(usize, usize)>) {
        p.extend_from_slice(&[(0, 1), (1, 2), (2, 0), (2, 1), (2, 2)]);
    }
    fn jacobian_values(&self, _t: f64, x: &[f64], _y: &[f64], v: &mut [f64]) {
        v[0] = 1.0;
        v[1] = 1.0;
        v[2] = 2.0 * self.mu * x[0] * x[1] + 1.0;
        v[3] = -self.mu * (1.0 - x[0] * x[0]);
        v[4] = 1.0;
    }
}

/// Lag with a non-windup upper limit: `T x' = u − x`, `x ≤ hi`, with the input as an
/// algebraic unknown `0 = u − u(t)`, where `u(t) = u0 + slope·t`.
#[derive(Debug, Clone)]
pub struct LimitedLag {
    pub t_lag: f64,
    pub u0: f64,
    pub slope: f64,
    pub limits: [StateLimit; 1],
}

impl LimitedLag {
    pub fn new(t_lag: f64, u0: f64, slope: f64, hi: f64) -> Self {
        Self {
            t_lag,
            u0,
            slope,
            limits: [StateLimit {
                state: 0,
                lo: f64::NEG_INFINITY,
                hi,
            }],
        }
    }
}

impl DaeProblem for LimitedLag {
    fn n_diff(&self) -> usize {
        1
    }
    fn n_alg(&self) -> usize {
        1
    }
    fn residual(&self, t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
        f[0] = (y[0] - x[0]) / self.t_lag;
        g[0] = y[0] - (self.u0 + self.slope * t);
    }
    fn jacobian_pattern(&self, p: &mut Vec<(usize, usize)>) {
        p.extend_from_slice(&[(0, 0), (0, 1), (1, 1)]);
    }
    fn jacobian_values(&self, _t: f64, _x: &[f64], _y: &[f64], v: &mut [f64]) {
        v[0] = -1.0 / self.t_lag;
        v[1] = 1.0 / self.t_lag;
        v[2] = 1.0;
    }
    fn state_limits(&self) -> &[StateLimit] {
        &self.limits
    }
}
