//! A synthetic grid-like DAE for benchmarks: a ring of buses with chords (a mesh), a
//! constant-impedance load at every bus, and classical machines (δ, ω behind x'd) on every
//! `machine_every`-th bus. Algebraic unknowns are the bus voltages (Vr, Vi) with the real
//! and imaginary current balance as equations, as in a current-injection grid DAE.
#![allow(dead_code)]

use dae_solver::{DaeProblem, DaeState};

/// Branch `from — to` with series admittance `g + jb`.
#[derive(Debug, Clone, Copy)]
struct Branch {
    from: usize,
    to: usize,
    g: f64,
    b: f64,
}

/// Classical machine at `bus`.
#[derive(Debug, Clone, Copy)]
struct Machine {
    bus: usize,
    e: f64,
    xd: f64,
    h: f64,
    d: f64,
    pm: f64,
}

/// The synthetic grid DAE. Unknowns: `x = [δ_0, ω_0, δ_1, ω_1, …]`,
/// `y = [Vr_0, Vi_0, Vr_1, Vi_1, …]`.
#[derive(Debug, Clone)]
pub struct GridDae {
    n_bus: usize,
    branches: Vec<Branch>,
    machines: Vec<Machine>,
    g_load: f64,
    wb: f64,
}

impl GridDae {
    /// `n_bus` buses in a ring, a chord from every 4th bus to the bus 7 ahead, a machine on
    /// every `machine_every`-th bus. Parameters are deterministic functions of the index.
    pub fn new(n_bus: usize, machine_every: usize) -> Self {
        let mut branches = Vec::new();
        let mut add = |from: usize, to: usize, k: usize| {
            let (r, x) = (0.01 + 0.002 * (k % 5) as f64, 0.08 + 0.01 * (k % 7) as f64);
            let den = r * r + x * x;
            branches.push(Branch {
                from,
                to,
                g: r / den,
                b: -x / den,
            });
        };
        for i in 0..n_bus {
            add(i, (i + 1) % n_bus, i);
            if i % 4 == 0 && n_bus > 8 {
                add(i, (i + 7) % n_bus, i + 3);
            }
        }
        let machines = (0..n_bus)
            .step_by(machine_every.max(1))
            .enumerate()
            .map(|(k, bus)| Machine {
                bus,
                e: 1.05 + 0.01 * (k % 3) as f64,
                xd: 0.25 + 0.05 * (k % 4) as f64,
                h: 3.0 + (k % 5) as f64,
                d: 2.0,
                pm: 0.0,
            })
            .collect();
        Self {
            n_bus,
            branches,
            machines,
            g_load: 0.3,
            wb: 2.0 * std::f64::consts::PI * 60.0,
        }
    }

    /// Number of unknowns `n_x + n_y`.
    pub fn n(&self) -> usize {
        self.n_diff() + self.n_alg()
    }

    /// Sets every Pm to the electrical power at the state (so it is an equilibrium) and
    /// returns that state: δ_k spread over ±0.15 rad, ω = 1, V from a flat start that the
    /// caller must still `reinitialize`.
    pub fn equilibrium_guess(&mut self) -> DaeState {
        let x: Vec<f64> = (0..self.machines.len())
            .flat_map(|k| [0.15 * ((k as f64) * 0.7).sin(), 1.0])
            .collect();
        let y: Vec<f64> = (0..self.n_bus).flat_map(|_| [1.0, 0.0]).collect();
        DaeState::new(0.0, x, y)
    }

    /// Sets Pm of every machine to its electrical power at `state` (consistent `y`).
    pub fn balance_pm(&mut self, state: &DaeState) {
        for (k, m) in self.machines.iter_mut().enumerate() {
            let (s, c) = state.x[2 * k].sin_cos();
            let (vr, vi) = (state.y[2 * m.bus], state.y[2 * m.bus + 1]);
            m.pm = m.e * (s * vr - c * vi) / m.xd;
        }
    }

    /// A disturbance: kicks every third machine's speed by `dw`.
    pub fn kick(state: &mut DaeState, dw: f64) {
        for k in (0..state.x.len() / 2).step_by(3) {
            state.x[2 * k + 1] += dw;
        }
    }

    fn row_re(&self, bus: usize) -> usize {
        2 * self.machines.len() + 2 * bus
    }

    /// Walks every Jacobian entry in a fixed order.
    fn stamps(&self, x: &[f64], y: &[f64], mut emit: impl FnMut(usize, usize, f64)) {
        for br in &self.branches {
            for (i, j, sign) in [
                (br.from, br.from, 1.0),
                (br.to, br.to, 1.0),
                (br.from, br.to, -1.0),
                (br.to, br.from, -1.0),
            ] {
                let (g, b) = (sign * br.g, sign * br.b);
                let (ri, rj) = (self.row_re(i), self.row_re(j));
                emit(ri, rj, g);
                emit(ri, rj + 1, -b);
                emit(ri + 1, rj, b);
                emit(ri + 1, rj + 1, g);
            }
        }
        for i in 0..self.n_bus {
            let r = self.row_re(i);
            emit(r, r, self.g_load);
            emit(r + 1, r + 1, self.g_load);
        }
        for (k, m) in self.machines.iter().enumerate() {
            let (d, w) = (2 * k, 2 * k + 1);
            let (s, c) = x[d].sin_cos();
            let rb = self.row_re(m.bus);
            let (vr, vi) = (y[2 * m.bus], y[2 * m.bus + 1]);
            let two_h = 2.0 * m.h;
            emit(d, w, self.wb);
            emit(w, d, -m.e * (c * vr + s * vi) / m.xd / two_h);
            emit(w, w, -m.d / two_h);
            emit(w, rb, -m.e * s / m.xd / two_h);
            emit(w, rb + 1, m.e * c / m.xd / two_h);
            emit(rb, d, -m.e * c / m.xd);
            emit(rb, rb + 1, 1.0 / m.xd);
            emit(rb + 1, d, -m.e * s / m.xd);
            emit(rb + 1, rb, -1.0 / m.xd);
        }
    }
}

impl DaeProblem for GridDae {
    fn n_diff(&self) -> usize {
        2 * self.machines.len()
    }
    fn n_alg(&self) -> usize {
        2 * self.n_bus
    }
    fn residual(&self, _t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
        for i in 0..self.n_bus {
            g[2 * i] = self.g_load * y[2 * i];
            g[2 * i + 1] = self.g_load * y[2 * i + 1];
        }
        for br in &self.branches {
            let (a, b) = (br.from, br.to);
            let (dr, di) = (y[2 * a] - y[2 * b], y[2 * a + 1] - y[2 * b + 1]);
            let (ir, ii) = (br.g * dr - br.b * di, br.b * dr + br.g * di);
            g[2 * a] += ir;
            g[2 * a + 1] += ii;
            g[2 * b] -= ir;
            g[2 * b + 1] -= ii;
        }
        for (k, m) in self.machines.iter().enumerate() {
            let (s, c) = x[2 * k].sin_cos();
            let w = x[2 * k + 1];
            let (vr, vi) = (y[2 * m.bus], y[2 * m.bus + 1]);
            let pe = m.e * (s * vr - c * vi) / m.xd;
            f[2 * k] = self.wb * (w - 1.0);
            f[2 * k + 1] = (m.pm - pe - m.d * (w - 1.0)) / (2.0 * m.h);
            g[2 * m.bus] -= (m.e * s - vi) / m.xd;
            g[2 * m.bus + 1] += (m.e * c - vr) / m.xd;
        }
    }
    fn jacobian_pattern(&self, pattern: &mut Vec<(usize, usize)>) {
        let (x, y) = (vec![0.0; self.n_diff()], vec![0.0; self.n_alg()]);
        self.stamps(&x, &y, |r, c, _| pattern.push((r, c)));
    }
    fn jacobian_values(&self, _t: f64, x: &[f64], y: &[f64], values: &mut [f64]) {
        let mut k = 0;
        self.stamps(x, y, |_, _, v| {
            values[k] = v;
            k += 1;
        });
    }
}
