//! Newton–Raphson AC power flow in polar coordinates (MATPOWER's `newtonpf` formulation).
//!
//! Unknowns: the angle of every PV and PQ bus and the magnitude of every PQ bus;
//! equations: the active mismatch at PV/PQ buses and the reactive mismatch at PQ buses.
//! The sparse Jacobian has a fixed pattern per set of bus roles, with the variables
//! numbered in AMD order of the bus graph, one 2×2 block per bus. Its fill pattern is
//! computed once; each iteration stamps each block row into the factors just before it
//! is eliminated, without pivoting and without allocation (see `lu`). A rejected pivot
//! switches that solve to faer's partially pivoted sparse LU; the Newton iterate
//! converges to the same tolerance either way.

mod lu;
mod outage;

use faer::c64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::mat::MatMut;
use faer::sparse::linalg::lu::{self as splu, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::linalg::{amd, SupernodalThreshold};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Par};

use super::roles::{BusData, BusRole};
use super::solution::PowerFlowSolution;
use crate::case::Case;
use crate::error::GridError;
use crate::network::{BranchFlow, Topology, Ybus};
use lu::StaticLu;
pub use outage::OutageSolver;

const NONE: usize = usize::MAX;

/// Options of the Newton power flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PfOptions {
    /// Convergence when the largest |P| or |Q| mismatch is below this, pu. Default 1e-8.
    pub tolerance: f64,
    /// Newton iterations per solve (per Q-limit round). Default 20 (MATPOWER uses 10).
    pub max_iterations: usize,
    /// Start from Vm = 1, Va = the island slack's angle (default false: start from the
    /// case's Vm/Va, with PV and slack magnitudes set to the machines' VG, as MATPOWER does).
    pub flat_start: bool,
    /// Switch PV buses to PQ at their reactive limits and re-solve, like MATPOWER's
    /// `pf.enforce_q_lims = 1` (all violations at once per round). Default false.
    pub enforce_q_limits: bool,
    /// With `enforce_q_limits`: also return a limited bus to PV at its set-point when its
    /// voltage has moved to the side where it needs less reactive output than the limit
    /// (held at QMAX with |V| above the set-point, or at QMIN with |V| below), as PSS/E and
    /// PowerWorld do; each bus returns at most twice. Default false (MATPOWER never
    /// switches back).
    pub q_limit_recovery: bool,
    /// Factorisation kind of faer's pivoting LU, when it is used. Default: simplicial.
    pub supernodal: bool,
    /// Always factor the Jacobian with faer's partially pivoted LU (COLAMD order)
    /// instead of the static-pivot LU in AMD order. Default false: faer's LU is used
    /// only after a pivot of the static LU is rejected.
    pub pivoting: bool,
}

impl Default for PfOptions {
    fn default() -> Self {
        PfOptions {
            tolerance: 1e-8,
            max_iterations: 20,
            flat_start: false,
            enforce_q_limits: false,
            q_limit_recovery: false,
            supernodal: false,
            pivoting: false,
        }
    }
}

/// How far past its set-point a limited bus's voltage must be to return to PV, pu.
const V_RECOVERY: f64 = 1e-6;

/// A reactive-limit violation tolerance, pu (MATPOWER uses 5e-6 MVAr on a 100 MVA base).
const Q_VIOLATION: f64 = 1e-7;

/// Power-flow result with the details the solution type does not carry.
#[derive(Debug, Clone)]
pub struct PfReport {
    /// The operating point.
    pub solution: PowerFlowSolution,
    /// Role each bus had in the final solve (PV buses switched at a limit are `Pq`).
    pub roles: Vec<BusRole>,
    /// Bus indices switched from PV to PQ at a reactive limit.
    pub q_limited: Vec<usize>,
    /// Bus indices de-energised (out of service, or in an island without generation).
    pub deenergised: Vec<usize>,
}

/// Solves the AC power flow of `case`.
pub fn solve_ac(case: &Case, opts: &PfOptions) -> Result<PowerFlowSolution, GridError> {
    solve_ac_report(case, opts).map(|r| r.solution)
}

/// Solves the AC power flow of `case` and reports bus roles and de-energised buses.
pub fn solve_ac_report(case: &Case, opts: &PfOptions) -> Result<PfReport, GridError> {
    let ybus = Ybus::new(case)?;
    let topo = Topology::new(case);
    solve_ac_with(case, &ybus, &topo, opts)
}

/// Solves the AC power flow with a prebuilt (possibly switched) Ybus and topology.
/// Branch in-service status is taken from `ybus`.
pub fn solve_ac_with(
    case: &Case,
    ybus: &Ybus,
    topo: &Topology,
    opts: &PfOptions,
) -> Result<PfReport, GridError> {
    if case.buses.is_empty() {
        return Err(GridError::InvalidCase("no buses".into()));
    }
    let mut data = BusData::new(case, ybus, topo);
    if !data.role.contains(&BusRole::Slack) {
        return Err(GridError::NoGeneration {
            buses: case.buses.len(),
            in_service: data.gen_on.iter().filter(|on| **on).count(),
        });
    }
    let (mut vm, mut va) = initial_voltage(case, &data, opts.flat_start);
    let order = bus_order(ybus);
    let mut solver = NewtonSolver::new(ybus, &data.role, &order, opts)?;
    let net = Net::of(ybus);
    let done = solve_rounds(net, &mut data, &mut solver, &order, &mut vm, &mut va, opts)?;
    Ok(report(case, net, &data, &vm, &va, done))
}

/// The Ybus pattern with a value array: the Ybus's own, or a switched copy of it.
#[derive(Clone, Copy)]
struct Net<'a> {
    ybus: &'a Ybus,
    val: &'a [c64],
}

impl<'a> Net<'a> {
    fn of(ybus: &'a Ybus) -> Self {
        Net {
            ybus,
            val: ybus.matrix().parts().1,
        }
    }

    /// `out = Y·v` (the loop of [`Ybus::mul_into`] on these values).
    fn mul_into(&self, v: &[c64], out: &mut [c64]) {
        out.iter_mut().for_each(|o| *o = c64::new(0.0, 0.0));
        let sym = self.ybus.matrix().symbolic();
        let (cp, ri) = (sym.col_ptr(), sym.row_idx());
        for (j, vj) in v.iter().enumerate() {
            for p in cp[j]..cp[j + 1] {
                out[ri[p]] += self.val[p] * vj;
            }
        }
    }

    fn mul(&self, v: &[c64]) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); v.len()];
        self.mul_into(v, &mut out);
        out
    }
}

/// What the Newton rounds of one power flow end with.
struct Rounds {
    mismatch: f64,
    iterations: usize,
    q_limited: Vec<usize>,
}

/// Newton from (vm, va), with Q-limit rounds when enabled. `solver` must be the solver of
/// `data.role`; a round that switches PV buses builds its own solver (same bus order).
fn solve_rounds(
    net: Net,
    data: &mut BusData,
    solver: &mut NewtonSolver,
    order: &[usize],
    vm: &mut [f64],
    va: &mut [f64],
    opts: &PfOptions,
) -> Result<Rounds, GridError> {
    let mut iterations = 0;
    // Reactive output fixed at a limit for buses switched to PQ.
    let mut q_fixed: Vec<Option<f64>> = vec![None; data.role.len()];
    let mut returns = vec![0u8; data.role.len()];
    let mut rebuilt: Option<NewtonSolver> = None;
    let mismatch = loop {
        let s = match rebuilt.as_mut() {
            Some(s) => s,
            None => &mut *solver,
        };
        let max_mis = s.run(net, data, &q_fixed, vm, va, opts, &mut iterations)?;
        if !opts.enforce_q_limits {
            break max_mis;
        }
        let mut switched = check_q_limits(net, data, &mut q_fixed, vm, va);
        if opts.q_limit_recovery {
            switched |= recover_q_limited(data, &mut q_fixed, &mut returns, vm);
        }
        if !switched {
            break max_mis;
        }
        rebuilt = Some(NewtonSolver::new(net.ybus, &data.role, order, opts)?);
    };
    let q_limited = (0..q_fixed.len())
        .filter(|&b| q_fixed[b].is_some())
        .collect();
    Ok(Rounds {
        mismatch,
        iterations,
        q_limited,
    })
}

/// The report of a solved power flow.
fn report(case: &Case, net: Net, data: &BusData, vm: &[f64], va: &[f64], done: Rounds) -> PfReport {
    let solution = finish(case, net, data, vm, va, done.iterations, done.mismatch);
    let deenergised = (0..data.role.len())
        .filter(|&b| data.role[b] == BusRole::Off)
        .collect();
    PfReport {
        solution,
        roles: data.role.clone(),
        q_limited: done.q_limited,
        deenergised,
    }
}

/// Start from given voltages (radians), with PV and slack magnitudes at their set-points
/// and de-energised buses at 0 (the non-flat start of [`initial_voltage`]).
fn warm_voltage(data: &BusData, vm0: &[f64], va0: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = data.role.len();
    let (mut vm, mut va) = (vec![0.0; n], vec![0.0; n]);
    for b in 0..n {
        match data.role[b] {
            BusRole::Off => continue,
            BusRole::Slack | BusRole::Pv => vm[b] = data.vset[b],
            BusRole::Pq => vm[b] = vm0[b],
        }
        va[b] = va0[b];
    }
    (vm, va)
}

fn initial_voltage(case: &Case, data: &BusData, flat: bool) -> (Vec<f64>, Vec<f64>) {
    let n = case.buses.len();
    let mut vm = vec![0.0; n];
    let mut va = vec![0.0; n];
    let slack_angle = case
        .buses
        .iter()
        .zip(&data.role)
        .find(|(_, r)| **r == BusRole::Slack)
        .map_or(0.0, |(b, _)| b.va_deg.to_radians());
    for (b, bus) in case.buses.iter().enumerate() {
        let role = data.role[b];
        if role == BusRole::Off {
            continue;
        }
        if flat && role != BusRole::Slack {
            vm[b] = 1.0;
            va[b] = slack_angle;
        } else {
            vm[b] = bus.vm;
            va[b] = bus.va_deg.to_radians();
        }
        if matches!(role, BusRole::Slack | BusRole::Pv) {
            vm[b] = data.vset[b];
        }
    }
    (vm, va)
}

/// Switches PV buses whose machines' reactive output is outside their summed limits to PQ
/// (output fixed at the limit). Returns whether any bus switched.
fn check_q_limits(
    net: Net,
    data: &mut BusData,
    q_fixed: &mut [Option<f64>],
    vm: &[f64],
    va: &[f64],
) -> bool {
    let v = polar(vm, va);
    let i = net.mul(&v);
    let mut switched = false;
    for b in 0..v.len() {
        if data.role[b] != BusRole::Pv {
            continue;
        }
        let qg = (v[b] * i[b].conj()).im + q_demand(&data.sd[b], vm[b]);
        let (qmin, qmax) = data.qlim[b];
        let limit = if qg > qmax + Q_VIOLATION {
            qmax
        } else if qg < qmin - Q_VIOLATION {
            qmin
        } else {
            continue;
        };
        data.role[b] = BusRole::Pq;
        q_fixed[b] = Some(limit);
        switched = true;
    }
    switched
}

/// Returns limited buses to PV at their set-point where the voltage shows they need less
/// reactive output than the limit held ([`PfOptions::q_limit_recovery`]). Returns whether
/// any bus switched.
fn recover_q_limited(
    data: &mut BusData,
    q_fixed: &mut [Option<f64>],
    returns: &mut [u8],
    vm: &mut [f64],
) -> bool {
    let mut switched = false;
    for b in 0..vm.len() {
        let (Some(limit), BusRole::Pq) = (q_fixed[b], data.role[b]) else {
            continue;
        };
        let (qmin, qmax) = data.qlim[b];
        let vset = data.vset[b];
        let back = (limit == qmax && vm[b] > vset + V_RECOVERY)
            || (limit == qmin && vm[b] < vset - V_RECOVERY);
        if back && returns[b] < 2 {
            returns[b] += 1;
            data.role[b] = BusRole::Pv;
            q_fixed[b] = None;
            vm[b] = vset;
            switched = true;
        }
    }
    switched
}

fn polar(vm: &[f64], va: &[f64]) -> Vec<c64> {
    vm.iter()
        .zip(va)
        .map(|(&m, &a)| c64::from_polar(m, a))
        .collect()
}

fn p_demand(d: &[f64; 6], vm: f64) -> f64 {
    d[0] + d[2] * vm + d[4] * vm * vm
}

fn q_demand(d: &[f64; 6], vm: f64) -> f64 {
    d[1] + d[3] * vm + d[5] * vm * vm
}

/// The Newton iteration for one set of bus roles.
struct NewtonSolver {
    /// Variable index of each bus's angle and magnitude (`NONE` when fixed).
    th: Vec<usize>,
    vv: Vec<usize>,
    /// Where the Jacobian's values go, by LU block row.
    rows: JacobianRows,
    lu: StaticLu,
    /// faer's partially pivoted LU, built when the static pivots are rejected.
    pivoting: Option<PivotingLu>,
    use_pivoting: bool,
    supernodal: bool,
    f: Vec<f64>,
    /// The forward substitution's result (scratch, then swapped with `f`).
    y: Vec<f64>,
    /// Bus voltages, currents and voltage directions (e^jθ) of the last mismatch.
    v: Vec<c64>,
    i: Vec<c64>,
    e: Vec<c64>,
}

/// No Jacobian value (a `map` entry).
const SLOT_NONE: u32 = u32::MAX;

fn singular(context: &str) -> GridError {
    GridError::Singular {
        context: context.into(),
    }
}

/// Bus elimination order: first the trees hanging from the network, peeled leaf first
/// (a bus with at most one neighbour left adds no fill), then AMD on the rest of the Ybus
/// pattern (natural order if AMD fails). Peeling is what minimum degree starts with;
/// done first, it leaves AMD a smaller graph.
fn bus_order(ybus: &Ybus) -> Vec<usize> {
    let n = ybus.n_bus();
    let sym = ybus.matrix().symbolic();
    let (cp, ri) = (sym.col_ptr(), sym.row_idx());
    let (mut order, gone) = peel_trees(n, cp, ri);
    // The rest, renumbered in their own order (so the rows stay sorted).
    let mut local = vec![NONE; n];
    let mut rest = Vec::with_capacity(n - order.len());
    for b in (0..n).filter(|&b| !gone[b]) {
        local[b] = rest.len();
        rest.push(b);
    }
    let m = rest.len();
    let mut col_ptr = Vec::with_capacity(m + 1);
    col_ptr.push(0);
    let mut row_idx = Vec::with_capacity(ri.len());
    for &b in &rest {
        row_idx.extend(
            ri[cp[b]..cp[b + 1]]
                .iter()
                .map(|&i| local[i])
                .filter(|&i| i != NONE),
        );
        col_ptr.push(row_idx.len());
    }
    let pattern = SymbolicSparseColMat::new_checked(m, m, col_ptr, None, row_idx);
    let mut perm = vec![0usize; m];
    let mut perm_inv = vec![0usize; m];
    let req = amd::order_scratch::<usize>(m, pattern.compute_nnz());
    let ok = MemBuffer::try_new(req).is_ok_and(|mut mem| {
        amd::order(
            &mut perm,
            &mut perm_inv,
            pattern.as_ref(),
            amd::Control::default(),
            MemStack::new(&mut mem),
        )
        .is_ok()
    });
    if ok {
        order.extend(perm.iter().map(|&k| rest[k]));
    } else {
        order.extend(rest);
    }
    order
}

/// The buses removed by peeling, in order, and which they are: repeatedly a bus with at
/// most one neighbour not yet removed (pattern: symmetric CSC, diagonal allowed).
fn peel_trees(n: usize, cp: &[usize], ri: &[usize]) -> (Vec<usize>, Vec<bool>) {
    let mut degree: Vec<usize> = (0..n)
        .map(|j| ri[cp[j]..cp[j + 1]].iter().filter(|&&i| i != j).count())
        .collect();
    let mut order: Vec<usize> = (0..n).filter(|&j| degree[j] <= 1).collect();
    let mut gone = vec![false; n];
    for &j in &order {
        gone[j] = true;
    }
    let mut k = 0;
    while k < order.len() {
        let j = order[k];
        k += 1;
        for &i in &ri[cp[j]..cp[j + 1]] {
            if i != j && !gone[i] {
                degree[i] -= 1;
                if degree[i] <= 1 {
                    gone[i] = true;
                    order.push(i);
                }
            }
        }
    }
    (order, gone)
}

/// faer's LU (COLAMD order, partial pivoting) of Jᵀ, whose CSC is the Jacobian's CSR.
struct PivotingLu {
    jt: SparseColMat<usize, f64>,
    sym: SymbolicLu<usize>,
    num: NumericLu<usize, f64>,
    fmem: MemBuffer,
    smem: MemBuffer,
}

impl PivotingLu {
    fn new(lu: &StaticLu, supernodal: bool) -> Result<Self, GridError> {
        let (rp, ci) = lu.pattern();
        let n = rp.len() - 1;
        let nnz = ci.len();
        let pattern = SymbolicSparseColMat::new_checked(n, n, rp, None, ci);
        let jt = SparseColMat::new(pattern, vec![0.0; nnz]);
        let threshold = if supernodal {
            SupernodalThreshold::FORCE_SUPERNODAL
        } else {
            SupernodalThreshold::FORCE_SIMPLICIAL
        };
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let sym = splu::factorize_symbolic_lu(jt.symbolic(), params)
            .map_err(|_| singular("power-flow Jacobian (symbolic)"))?;
        let fmem =
            MemBuffer::new(sym.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()));
        let smem = MemBuffer::new(sym.solve_transpose_in_place_scratch::<f64>(1, Par::Seq));
        Ok(PivotingLu {
            jt,
            sym,
            num: NumericLu::new(),
            fmem,
            smem,
        })
    }

    /// The Jacobian's values on the static LU's pattern (Jᵀ's CSC is J's CSR).
    fn values_mut(&mut self) -> &mut [f64] {
        self.jt.val_mut()
    }

    /// Solves J·x = f in place for the Jacobian values stamped in.
    fn solve(&mut self, f: &mut [f64]) -> Result<(), GridError> {
        self.sym
            .factorize_numeric_lu(
                &mut self.num,
                self.jt.as_ref(),
                Par::Seq,
                MemStack::new(&mut self.fmem),
                Default::default(),
            )
            .map_err(|_| singular("power-flow Jacobian"))?;
        let lu = splu::LuRef::new_unchecked(&self.sym, &self.num);
        let n = f.len();
        let rhs = MatMut::from_column_major_slice_mut(f, n, 1);
        lu.solve_transpose_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut self.smem),
        );
        Ok(())
    }
}

impl Clone for NewtonSolver {
    /// A copy without faer's pivoting LU (rebuilt on demand: same pattern, same factors).
    fn clone(&self) -> Self {
        NewtonSolver {
            th: self.th.clone(),
            vv: self.vv.clone(),
            rows: self.rows.clone(),
            lu: self.lu.clone(),
            pivoting: None,
            use_pivoting: self.use_pivoting,
            supernodal: self.supernodal,
            f: self.f.clone(),
            y: self.y.clone(),
            v: self.v.clone(),
            i: self.i.clone(),
            e: self.e.clone(),
        }
    }
}

impl NewtonSolver {
    /// Back to the state `new` leaves for a new power flow (the static LU first unless
    /// `opts.pivoting`); the symbolic work is kept.
    fn reset(&mut self, opts: &PfOptions) {
        self.use_pivoting = opts.pivoting;
    }

    fn new(
        ybus: &Ybus,
        role: &[BusRole],
        order: &[usize],
        opts: &PfOptions,
    ) -> Result<Self, GridError> {
        let n = role.len();
        // Unknowns numbered in elimination order, two per bus: θ, then |V|. A PV bus's
        // second unknown is padding (an identity row and column, a zero mismatch), so
        // that every bus is one 2×2 block of the LU.
        let (mut th, mut vv) = (vec![NONE; n], vec![NONE; n]);
        let mut nvar = 0;
        for &b in order {
            if matches!(role[b], BusRole::Pv | BusRole::Pq) {
                th[b] = nvar;
                if role[b] == BusRole::Pq {
                    vv[b] = nvar + 1;
                }
                nvar += 2;
            }
        }
        let (ysym, _) = ybus.matrix().parts();
        let (ycp, yri) = (ysym.col_ptr(), ysym.row_idx());
        let lu = jacobian_lu(&th, ycp, yri)
            .filter(|lu| u32::try_from(lu.nnz().max(yri.len())).is_ok_and(|n| n < SLOT_NONE))
            .ok_or_else(|| {
                GridError::InvalidCase(format!("{nvar} power-flow unknowns: too many"))
            })?;
        let rows = JacobianRows::new(&lu, ycp, yri, &th, &vv);
        Ok(NewtonSolver {
            th,
            vv,
            rows,
            lu,
            pivoting: None,
            use_pivoting: opts.pivoting,
            supernodal: opts.supernodal,
            f: vec![0.0; nvar],
            y: vec![0.0; nvar],
            v: vec![c64::new(0.0, 0.0); n],
            i: vec![c64::new(0.0, 0.0); n],
            e: vec![c64::new(0.0, 0.0); n],
        })
    }

    /// Stamps the Jacobian at the voltages `mismatch` left and solves J·x = F in place in
    /// `self.f`: the static-pivot LU (each block row stamped straight into its values just
    /// before it is eliminated), or faer's pivoting LU from the first rejected pivot on.
    fn solve_step(&mut self, vm: &[f64]) -> Result<(), GridError> {
        let stamp = Stamp {
            rows: &self.rows,
            vm,
            v: &self.v,
            i: &self.i,
            e: &self.e,
        };
        if !self.use_pivoting {
            let stamp_row = |b, jv: &mut [f64]| stamp.row(b, jv);
            if self.lu.factor_with(stamp_row, &self.f, &mut self.y).is_ok() {
                self.lu.solve_upper(&mut self.y);
                std::mem::swap(&mut self.f, &mut self.y);
                return Ok(());
            }
            self.use_pivoting = true;
        }
        let lu = match &mut self.pivoting {
            Some(lu) => lu,
            None => self
                .pivoting
                .insert(PivotingLu::new(&self.lu, self.supernodal)?),
        };
        self.lu.assemble(|b, jv| stamp.row(b, jv));
        let jv = lu.values_mut();
        let n = jv.len();
        jv.copy_from_slice(&self.lu.values_mut()[..n]);
        lu.solve(&mut self.f)
    }

    /// Fills `self.f` with the mismatch at (vm, va), with the Ybus values
    /// [`JacobianRows::gather`] took; returns (max |F|, bus of the max).
    fn mismatch(
        &mut self,
        data: &BusData,
        q_fixed: &[Option<f64>],
        vm: &[f64],
        va: &[f64],
    ) -> (f64, usize) {
        for (b, v) in self.v.iter_mut().enumerate() {
            let (sin, cos) = va[b].sin_cos();
            self.e[b] = c64::new(cos, sin);
            *v = c64::new(vm[b] * cos, vm[b] * sin);
        }
        self.rows.currents(&self.v, &mut self.i);
        let (mut worst, mut at) = (0.0f64, 0);
        for b in 0..self.v.len() {
            if self.th[b] == NONE {
                continue;
            }
            let s = self.v[b] * self.i[b].conj();
            let d = &data.sd[b];
            let qg = q_fixed[b].unwrap_or(data.sg[b].1);
            let fp = s.re - data.sg[b].0 + p_demand(d, vm[b]);
            self.f[self.th[b]] = fp;
            let mut m = fp.abs();
            // A PV bus's padded unknown has a zero mismatch.
            let mut fq = 0.0;
            if self.vv[b] != NONE {
                fq = s.im - qg + q_demand(d, vm[b]);
                m = m.max(fq.abs());
            }
            self.f[self.th[b] + 1] = fq;
            if m > worst || m.is_nan() {
                // Also catches NaN, which then stays the worst.
                worst = m;
                at = b;
                if m.is_nan() {
                    return (f64::NAN, b);
                }
            }
        }
        (worst, at)
    }

    /// Newton iterations from (vm, va); returns the final max mismatch.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        net: Net,
        data: &BusData,
        q_fixed: &[Option<f64>],
        vm: &mut [f64],
        va: &mut [f64],
        opts: &PfOptions,
        iterations: &mut usize,
    ) -> Result<f64, GridError> {
        self.rows.gather(net.val, &data.sd);
        let mut it = 0;
        loop {
            let (worst, at) = self.mismatch(data, q_fixed, vm, va);
            if worst <= opts.tolerance {
                return Ok(worst);
            }
            if it >= opts.max_iterations || worst.is_nan() {
                return Err(GridError::PowerFlowDiverged {
                    iterations: *iterations,
                    max_mismatch: worst,
                    worst_bus: data.number.get(at).copied().unwrap_or(0),
                });
            }
            self.solve_step(vm)?;
            if self.f.iter().any(|x| !x.is_finite()) {
                return Err(singular("power-flow Jacobian"));
            }
            for b in 0..vm.len() {
                if self.th[b] != NONE {
                    va[b] -= self.f[self.th[b]];
                }
                if self.vv[b] != NONE {
                    vm[b] -= self.f[self.vv[b]];
                }
            }
            it += 1;
            *iterations += 1;
        }
    }
}

/// What the Jacobian is stamped from: where its values go with the Ybus values and
/// demand coefficients, and the bus voltages, currents and voltage directions of the last
/// mismatch.
#[derive(Clone, Copy)]
struct Stamp<'a> {
    rows: &'a JacobianRows,
    vm: &'a [f64],
    v: &'a [c64],
    i: &'a [c64],
    e: &'a [c64],
}

impl Stamp<'_> {
    /// Writes the Jacobian's values of block row `b` into `jv` (the LU pattern's values,
    /// zero in that row, and its spare): one pass over the Ybus row of its bus without a
    /// branch (a value that belongs nowhere goes to the spare), then the diagonal terms and
    /// the padded diagonal of a PV bus.
    fn row(self, b: usize, jv: &mut [f64]) {
        let rows = self.rows;
        let i = rows.bus[b] as usize;
        let vi = self.v[i];
        let k = rows.ptr[b]..rows.ptr[b + 1];
        let ent = rows.col[k.clone()]
            .iter()
            .zip(&rows.slot[k.clone()])
            .zip(&rows.y[k]);
        for ((&j, &[pt, qt, pv, qv]), &y) in ent {
            let j = j as usize;
            // ∂S_i/∂|V_j| = V_i·conj(Y_ij·e_j), and ∂S_i/∂θ_j = −j·V_i·conj(Y_ij·V_j), which is
            // −j·|V_j| times the first (V_j = |V_j|·e_j).
            let ds_dvm = vi * (y * self.e[j]).conj();
            let vm_j = self.vm[j];
            jv[pt as usize] = vm_j * ds_dvm.im;
            jv[qt as usize] = -(vm_j * ds_dvm.re);
            jv[pv as usize] = ds_dvm.re;
            jv[qv as usize] = ds_dvm.im;
        }
        // Diagonal terms: current injection and voltage-dependent load.
        let [pt, qt, pv, qv] = rows.slot[rows.diag[b] as usize];
        let ii = self.i[i];
        let d_th = c64::new(0.0, 1.0) * vi * ii.conj();
        let ([p1, p2, q1, q2], vm) = (rows.load[b], self.vm[i]);
        let d_vm = ii.conj() * self.e[i] + c64::new(p1 + p2 * vm, q1 + q2 * vm);
        jv[pt as usize] += d_th.re;
        jv[qt as usize] += d_th.im;
        jv[pv as usize] += d_vm.re;
        jv[qv as usize] += d_vm.im;
        jv[rows.unit[b] as usize] = 1.0;
    }
}

/// The Jacobian's entries by LU block row: the Ybus entries (i, j) of the row of its
/// bus i, columns ascending, and where their values go.
#[derive(Debug, Clone)]
struct JacobianRows {
    /// The entries of block row b are `ptr[b]..ptr[b + 1]`.
    ptr: Vec<usize>,
    /// Per entry: the position of Y_ij among the Ybus values, the column j, and the
    /// positions (Pθ, Qθ, PV, QV) of ∂S_i/∂θ_j and ∂S_i/∂|V_j| among the LU's values (the
    /// LU's spare value past the pattern's for none).
    ypos: Vec<u32>,
    col: Vec<u32>,
    slot: Vec<[u32; 4]>,
    /// The bus of each block row.
    bus: Vec<u32>,
    /// For each block row: its bus's diagonal entry (the Ybus stores every diagonal),
    /// and the position of its padded diagonal (a PV bus's |V|) or the spare.
    diag: Vec<u32>,
    unit: Vec<u32>,
    /// Gathered for each power flow ([`JacobianRows::gather`]): the Ybus value of each
    /// entry, and the derivative coefficients of the block row's bus's demand,
    /// ∂Sd/∂|V| = (p1 + p2·|V|) + j(q1 + q2·|V|), as [p1, p2, q1, q2].
    y: Vec<c64>,
    load: Vec<[f64; 4]>,
}

impl JacobianRows {
    /// The entries of the Ybus pattern (`ycp`, `yri`) by row, columns ascending, with
    /// their positions on the LU pattern, found through a scatter of each block row's
    /// columns. Every Ybus entry between buses with unknowns has its block in the LU
    /// (its pattern is the symmetrised Ybus's, and more).
    fn new(lu: &StaticLu, ycp: &[usize], yri: &[usize], th: &[usize], vv: &[usize]) -> Self {
        let n = th.len();
        let (bp, bc) = lu.blocks();
        let nb = bp.len() - 1;
        // In range: positions and bus numbers are below the LU's or the Ybus's entry
        // counts, which fit u32 (`NewtonSolver::new`).
        let spare = lu.nnz() as u32;
        let mut bus = vec![0u32; nb];
        for i in (0..n).filter(|&i| th[i] != NONE) {
            bus[th[i] / 2] = i as u32;
        }
        let mut ptr = vec![0usize; nb + 1];
        for &i in yri.iter().filter(|&&i| th[i] != NONE) {
            ptr[th[i] / 2 + 1] += 1;
        }
        for r in 0..nb {
            ptr[r + 1] += ptr[r];
        }
        let mut next = ptr.clone();
        let (mut ypos, mut col) = (vec![0u32; ptr[nb]], vec![0u32; ptr[nb]]);
        for j in 0..n {
            for (p, &i) in yri.iter().enumerate().take(ycp[j + 1]).skip(ycp[j]) {
                if th[i] != NONE {
                    let r = th[i] / 2;
                    (ypos[next[r]], col[next[r]]) = (p as u32, j as u32);
                    next[r] += 1;
                }
            }
        }
        // at[J]: the offset of block column J in the rows of the block row. Left stale for
        // the next row: every block read is in its rows.
        let mut at = vec![0u32; nb];
        let mut slot = vec![[spare; 4]; ptr[nb]];
        let mut diag = vec![0u32; nb];
        let mut unit = vec![spare; nb];
        for r in 0..nb {
            let (s, e) = (bp[r], bp[r + 1]);
            for (o, &c) in bc[s..e].iter().enumerate() {
                at[c as usize] = 2 * o as u32;
            }
            let i = bus[r] as usize;
            let p_row = Some(4 * s as u32);
            let q_row = (vv[i] != NONE).then_some(4 * s as u32 + 2 * (e - s) as u32);
            // Unknown c is column c % 2 of block column c / 2.
            let at_col = |row: Option<u32>, c: usize| match row {
                Some(row) if c != NONE => row + at[c / 2] + (c % 2) as u32,
                _ => spare,
            };
            for k in ptr[r]..ptr[r + 1] {
                let j = col[k] as usize;
                if j == i {
                    diag[r] = k as u32;
                }
                slot[k] = [
                    at_col(p_row, th[j]),
                    at_col(q_row, th[j]),
                    at_col(p_row, vv[j]),
                    at_col(q_row, vv[j]),
                ];
            }
            if vv[i] == NONE {
                unit[r] = lu.diag_slot(2 * r + 1) as u32;
            }
        }
        JacobianRows {
            y: vec![c64::new(0.0, 0.0); ypos.len()],
            load: vec![[0.0; 4]; nb],
            ptr,
            ypos,
            col,
            slot,
            bus,
            diag,
            unit,
        }
    }

    /// The bus currents I = Y·V at the buses with unknowns, by rows: the sums of
    /// [`Net::mul_into`], in the same order (the rows' columns ascend); the other buses'
    /// are left as they are.
    fn currents(&self, v: &[c64], i: &mut [c64]) {
        for (r, &bus) in self.bus.iter().enumerate() {
            let k = self.ptr[r]..self.ptr[r + 1];
            let mut sum = c64::new(0.0, 0.0);
            for (&j, y) in self.col[k.clone()].iter().zip(&self.y[k]) {
                sum += y * v[j as usize];
            }
            i[bus as usize] = sum;
        }
    }

    /// Gathers the Ybus values (`yval`) and demand coefficients (`sd`, by bus) in the
    /// order of the block rows, where [`Stamp::row`] reads them.
    fn gather(&mut self, yval: &[c64], sd: &[[f64; 6]]) {
        for (y, &p) in self.y.iter_mut().zip(&self.ypos) {
            *y = yval[p as usize];
        }
        for (load, &i) in self.load.iter_mut().zip(&self.bus) {
            let d = &sd[i as usize];
            *load = [d[2], 2.0 * d[4], d[3], 2.0 * d[5]];
        }
    }
}

/// The static LU of the Jacobian, whose unknowns (θ at `th`, |V| next, for each bus with
/// unknowns) form one 2×2 block per bus, coupled as the buses are in the Ybus pattern
/// (`ycp`, `yri`; structurally symmetric).
fn jacobian_lu(th: &[usize], ycp: &[usize], yri: &[usize]) -> Option<StaticLu> {
    let block: Vec<usize> = th
        .iter()
        .map(|&t| if t == NONE { NONE } else { t / 2 })
        .collect();
    let nb = th.iter().filter(|&&t| t != NONE).count();
    let (low_ptr, low_idx) = lower_blocks(nb, &block, ycp, yri);
    StaticLu::of_blocks(&low_ptr, &low_idx)
}

/// The lower block pattern of the Ybus pattern (`ycp`, `yri`; either triangle or both)
/// on the buses with a `block`: for each block row, the lower blocks coupled to it (CSR;
/// an entry given in both triangles appears twice). The diagonal is counted and written
/// without a branch, to a spare entry past the end, which is then dropped.
fn lower_blocks(
    nb: usize,
    block: &[usize],
    ycp: &[usize],
    yri: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    let n = block.len();
    let mut ptr = vec![0usize; nb + 1];
    for j in (0..n).filter(|&j| block[j] != NONE) {
        for &i in &yri[ycp[j]..ycp[j + 1]] {
            let (bi, bj) = (block[i], block[j]);
            if bi != NONE {
                ptr[bi.max(bj) + 1] += usize::from(bi != bj);
            }
        }
    }
    for k in 0..nb {
        ptr[k + 1] += ptr[k];
    }
    let spare = ptr[nb];
    let mut next = ptr.clone();
    let mut idx = vec![0usize; spare + 1];
    for j in (0..n).filter(|&j| block[j] != NONE) {
        for &i in &yri[ycp[j]..ycp[j + 1]] {
            let (bi, bj) = (block[i], block[j]);
            if bi != NONE {
                let hi = bi.max(bj);
                let at = if bi != bj { next[hi] } else { spare };
                idx[at] = bi.min(bj);
                next[hi] += usize::from(bi != bj);
            }
        }
    }
    idx.truncate(spare);
    (ptr, idx)
}

/// The Jacobian value positions (Pθ, Qθ, PV, QV) of every Ybus position, by a binary
/// search per entry: the reference for [`JacobianRows::new`].
#[cfg(test)]
fn slot_by_search(
    lu: &StaticLu,
    ycp: &[usize],
    yri: &[usize],
    th: &[usize],
    vv: &[usize],
    map: &mut [[u32; 4]],
) {
    let n = th.len();
    for j in 0..n {
        for p in ycp[j]..ycp[j + 1] {
            let i = yri[p];
            let slot = |r: usize, c: usize| match (r, c) {
                (NONE, _) | (_, NONE) => SLOT_NONE,
                _ => lu.slot(r, c).map_or(SLOT_NONE, |p| p as u32),
            };
            map[p] = [
                slot(th[i], th[j]),
                slot(vv[i], th[j]),
                slot(th[i], vv[j]),
                slot(vv[i], vv[j]),
            ];
        }
    }
}

/// Builds the solution: voltages, and machine outputs by MATPOWER's `pfsoln` rules.
fn finish(
    case: &Case,
    net: Net,
    data: &BusData,
    vm: &[f64],
    va: &[f64],
    iterations: usize,
    max_mismatch: f64,
) -> PowerFlowSolution {
    let n = case.buses.len();
    let v = polar(vm, va);
    let i = net.mul(&v);
    // Generation needed at each bus: injection plus demand.
    let sgen: Vec<(f64, f64)> = (0..n)
        .map(|b| {
            let s = v[b] * i[b].conj();
            (
                s.re + p_demand(&data.sd[b], vm[b]),
                s.im + q_demand(&data.sd[b], vm[b]),
            )
        })
        .collect();
    let ng = case.generators.len();
    let mut pg = vec![0.0; ng];
    let mut qg = vec![0.0; ng];
    let mut count = vec![0usize; n];
    let mut first = vec![NONE; n];
    let mut p_others = vec![0.0; n];
    for (g, gen) in case.generators.iter().enumerate() {
        if !data.gen_on[g] || data.role[gen.bus] == BusRole::Off {
            continue;
        }
        let b = gen.bus;
        count[b] += 1;
        pg[g] = gen.pg;
        if first[b] == NONE {
            first[b] = g;
        } else {
            p_others[b] += gen.pg;
        }
    }
    for (g, gen) in case.generators.iter().enumerate() {
        if count.get(gen.bus).copied().unwrap_or(0) == 0 || !data.gen_on[g] {
            continue;
        }
        let b = gen.bus;
        if data.role[b] == BusRole::Slack && first[b] == g {
            pg[g] = sgen[b].0 - p_others[b];
        }
        let (qmin_t, qmax_t) = data.qlim[b];
        let range = qmax_t - qmin_t;
        qg[g] = if range.is_finite() && range > 1e-12 && (gen.qmax - gen.qmin).is_finite() {
            gen.qmin + (sgen[b].1 - qmin_t) / range * (gen.qmax - gen.qmin)
        } else {
            sgen[b].1 / count[b] as f64
        };
    }
    PowerFlowSolution {
        converged: true,
        iterations,
        max_mismatch_pu: max_mismatch,
        vm: vm.to_vec(),
        va: va.to_vec(),
        pg,
        qg,
    }
}

/// Branch flows at a solved operating point (uses the case's branch status).
pub fn solution_branch_flows(
    case: &Case,
    sol: &PowerFlowSolution,
) -> Result<Vec<BranchFlow>, GridError> {
    let ybus = Ybus::new(case)?;
    if sol.vm.len() != case.buses.len() || sol.va.len() != case.buses.len() {
        return Err(GridError::InvalidCase(
            "solution does not match the case's bus count".into(),
        ));
    }
    let v = polar(&sol.vm, &sol.va);
    Ok(crate::network::branch_flows(&ybus, &v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::matpower::read_matpower;

    fn case(name: &str) -> Case {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../cases/matpower")
            .join(format!("{name}.m"));
        read_matpower(&path).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The fill the symbolic pass finds is the elimination game's on the graph of the
    /// buses with unknowns, in the solver's order, for all-PQ, PV/PQ and all-PV roles;
    /// each such bus is one block, θ first.
    #[test]
    fn block_symbolic_equals_elimination_game() {
        for name in ["case9", "case118", "case300", "case2383wp"] {
            let case = case(name);
            let ybus = Ybus::new(&case).unwrap();
            let topo = Topology::new(&case);
            let data = BusData::new(&case, &ybus, &topo);
            let order = bus_order(&ybus);
            let swap = |from, to| -> Vec<BusRole> {
                let r = data.role.iter();
                r.map(|&r| if r == from { to } else { r }).collect()
            };
            let roles = [
                data.role.clone(),
                swap(BusRole::Pv, BusRole::Pq),
                swap(BusRole::Pq, BusRole::Pv),
            ];
            for role in roles {
                let opts = PfOptions::default();
                let solver = NewtonSolver::new(&ybus, &role, &order, &opts).unwrap();
                let (th, vv) = (&solver.th, &solver.vv);
                let nb = th.iter().filter(|&&t| t != NONE).count();
                let mut low = vec![Vec::new(); nb];
                let (ysym, _) = ybus.matrix().parts();
                for j in 0..case.buses.len() {
                    for &i in &ysym.row_idx()[ysym.col_ptr()[j]..ysym.col_ptr()[j + 1]] {
                        if th[i] != NONE && th[j] != NONE && th[i] > th[j] {
                            low[th[i] / 2].push(th[j] / 2);
                        }
                    }
                }
                let mut low_ptr = vec![0];
                for row in &low {
                    low_ptr.push(low_ptr[low_ptr.len() - 1] + row.len());
                }
                let (ptr, col) = lu::filled_by_elimination(&low_ptr, &low.concat());
                assert_eq!(solver.lu.blocks(), (&ptr[..], &col[..]), "{name}");
                for b in (0..th.len()).filter(|&b| th[b] != NONE) {
                    assert_eq!(th[b] % 2, 0);
                    let pq = role[b] == BusRole::Pq;
                    assert_eq!(vv[b], if pq { th[b] + 1 } else { NONE });
                }
            }
        }
    }

    /// Peeling takes the trees hanging from a ring (and a whole tree component) leaf
    /// first, and leaves the ring; the order is a permutation of the buses.
    #[test]
    fn trees_are_peeled_before_the_ring() {
        // Ring 0-1-2-3; the chain 3-4-5 hangs from 3; 6-7 is a separate tree.
        let edges = [(0, 1), (1, 2), (2, 3), (3, 0), (3, 4), (4, 5), (6, 7)];
        let n = 8;
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for &(a, b) in &edges {
            cols[a].push(b);
            cols[b].push(a);
        }
        let mut cp = vec![0];
        let mut ri = Vec::new();
        for c in &mut cols {
            c.sort_unstable();
            ri.extend_from_slice(c);
            cp.push(ri.len());
        }
        let (order, gone) = peel_trees(n, &cp, &ri);
        assert_eq!(order, vec![5, 6, 7, 4]);
        assert_eq!(gone, [false, false, false, false, true, true, true, true]);
        let case = case("case2383wp");
        let ybus = Ybus::new(&case).unwrap();
        let mut all = bus_order(&ybus);
        all.sort_unstable();
        assert_eq!(all, (0..case.buses.len()).collect::<Vec<_>>());
    }

    /// The row-wise scatter gives the Jacobian positions the binary search gives, for
    /// every Ybus entry of a bus with unknowns, each once and in its bus's block row; the
    /// padded diagonals are the PV buses'.
    #[test]
    fn row_slots_equal_searched_slots() {
        let case = case("case300");
        let ybus = Ybus::new(&case).unwrap();
        let topo = Topology::new(&case);
        let data = BusData::new(&case, &ybus, &topo);
        let order = bus_order(&ybus);
        let solver = NewtonSolver::new(&ybus, &data.role, &order, &PfOptions::default()).unwrap();
        let (ysym, _) = ybus.matrix().parts();
        let (ycp, yri) = (ysym.col_ptr(), ysym.row_idx());
        let (th, vv) = (&solver.th, &solver.vv);
        let mut searched = vec![[SLOT_NONE; 4]; yri.len()];
        slot_by_search(&solver.lu, ycp, yri, th, vv, &mut searched);
        let spare = solver.lu.nnz() as u32;
        let rows = &solver.rows;
        let mut seen = vec![false; yri.len()];
        for r in 0..rows.bus.len() {
            let i = rows.bus[r] as usize;
            assert_eq!(th[i], 2 * r);
            for k in rows.ptr[r]..rows.ptr[r + 1] {
                let (p, j) = (rows.ypos[k] as usize, rows.col[k] as usize);
                assert!(!seen[p] && yri[p] == i && (ycp[j]..ycp[j + 1]).contains(&p));
                seen[p] = true;
                let want = searched[p].map(|s| if s == SLOT_NONE { spare } else { s });
                assert_eq!(rows.slot[k], want);
            }
            assert_eq!(rows.col[rows.diag[r] as usize] as usize, i);
            let pv = data.role[i] == BusRole::Pv;
            let unit = solver.lu.diag_slot(2 * r + 1) as u32;
            assert_eq!(rows.unit[r], if pv { unit } else { spare });
        }
        assert!((0..yri.len()).all(|p| seen[p] == (th[yri[p]] != NONE)));
        // No two values share a position.
        let mut owner = vec![false; solver.lu.nnz()];
        for &p in searched.iter().flatten().filter(|&&p| p != SLOT_NONE) {
            assert!(!owner[p as usize]);
            owner[p as usize] = true;
        }
        assert!(owner.contains(&false), "the LU has fill");
    }

    /// The static-pivot LU keeps its pivots on case300 and lands on the same
    /// operating point as faer's pivoting LU.
    #[test]
    fn static_lu_matches_pivoting_lu_on_case300() {
        let case = case("case300");
        let ybus = Ybus::new(&case).unwrap();
        let topo = Topology::new(&case);
        let data = BusData::new(&case, &ybus, &topo);
        let opts = PfOptions::default();
        let order = bus_order(&ybus);
        let mut solver = NewtonSolver::new(&ybus, &data.role, &order, &opts).unwrap();
        let (mut vm, mut va) = initial_voltage(&case, &data, false);
        let q_fixed = vec![None; case.buses.len()];
        let mut its = 0;
        let mis = solver
            .run(
                Net::of(&ybus),
                &data,
                &q_fixed,
                &mut vm,
                &mut va,
                &opts,
                &mut its,
            )
            .unwrap();
        assert!(mis <= opts.tolerance);
        assert!(!solver.use_pivoting, "a static pivot was rejected");
        let piv = solve_ac(
            &case,
            &PfOptions {
                pivoting: true,
                ..opts
            },
        )
        .unwrap();
        assert_eq!(piv.iterations, its);
        for b in 0..vm.len() {
            assert!((vm[b] - piv.vm[b]).abs() < 1e-9, "vm at bus {b}");
            assert!((va[b] - piv.va[b]).abs() < 1e-9, "va at bus {b}");
        }
    }
}
