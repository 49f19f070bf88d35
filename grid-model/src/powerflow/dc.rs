//! DC power flow (MATPOWER `makeBdc` / `dcpf`): lossless, |V| = 1, small angles.
//!
//! Each in-service branch has susceptance `b = 1/(x·tap)`; a phase shifter of angle φ
//! injects `−b·φ` at its from bus and `+b·φ` at its to bus. Bus conductances (shunt G)
//! consume P. Each island's slack buses (chosen as in the AC power flow) hold their case
//! angle; de-energised islands get angle 0 and their branches carry 0.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::mat::MatMut;
use faer::sparse::linalg::lu::{self as splu, NumericLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Par};

use super::roles::{BusData, BusRole};
use crate::case::Case;
use crate::error::GridError;
use crate::network::{Topology, Ybus};

/// Result of a DC power flow.
#[derive(Debug, Clone, PartialEq)]
pub struct DcSolution {
    /// Bus voltage angles, radians.
    pub va: Vec<f64>,
    /// Active flow per branch, from end to to end, pu (0 when out of service).
    pub p_from: Vec<f64>,
    /// Slack-bus balancing injection per bus (0 elsewhere), pu.
    pub p_slack: Vec<f64>,
}

fn singular() -> GridError {
    GridError::Singular {
        context: "DC power flow B matrix".into(),
    }
}

/// Solves the DC power flow with the case's branch statuses.
pub fn solve_dc(case: &Case) -> Result<DcSolution, GridError> {
    let ybus = Ybus::new(case)?;
    let topo = Topology::new(case);
    solve_dc_with(case, &ybus, &topo)
}

/// Solves the DC power flow with the branch statuses stamped in `ybus` (e.g. after a trip).
pub fn solve_dc_with(case: &Case, ybus: &Ybus, topo: &Topology) -> Result<DcSolution, GridError> {
    let n = case.buses.len();
    let data = BusData::new(case, ybus, topo);
    let mut var = vec![usize::MAX; n];
    let mut nvar = 0;
    for (v, role) in var.iter_mut().zip(&data.role) {
        if matches!(role, BusRole::Pv | BusRole::Pq) {
            *v = nvar;
            nvar += 1;
        }
    }
    let mut va: Vec<f64> = (0..n)
        .map(|b| match data.role[b] {
            BusRole::Off => 0.0,
            _ => case.buses[b].va_deg.to_radians(),
        })
        .collect();
    // Net injection at every bus (generation − load at 1 pu − shunt G).
    let mut p: Vec<f64> = (0..n)
        .map(|b| data.sg[b].0 - (data.sd[b][0] + data.sd[b][2] + data.sd[b][4]))
        .collect();
    for sh in case.shunts.iter().filter(|s| s.in_service && s.bus < n) {
        p[sh.bus] -= sh.g;
    }
    let susceptance = |k: usize| {
        let br = &case.branches[k];
        let tap = if br.tap == 0.0 { 1.0 } else { br.tap };
        1.0 / (br.x * tap)
    };
    let mut trip = Vec::new();
    let mut rhs = p.clone();
    for (k, br) in case.branches.iter().enumerate() {
        if !ybus.branch_status(k) || data.role[br.from] == BusRole::Off {
            continue;
        }
        let b = susceptance(k);
        let phi = br.shift_deg.to_radians();
        rhs[br.from] += b * phi;
        rhs[br.to] -= b * phi;
        for (i, j, v) in [
            (br.from, br.from, b),
            (br.to, br.to, b),
            (br.from, br.to, -b),
            (br.to, br.from, -b),
        ] {
            if var[i] == usize::MAX {
                continue;
            }
            if var[j] == usize::MAX {
                // Known (slack) angle: move to the right-hand side.
                rhs[i] -= v * va[j];
            } else {
                trip.push(Triplet::new(var[i], var[j], v));
            }
        }
    }
    if !rhs.iter().all(|x| x.is_finite()) || !trip.iter().all(|t| t.val.is_finite()) {
        return Err(GridError::InvalidCase(
            "branch with zero reactance in DC power flow".into(),
        ));
    }
    if nvar > 0 {
        let mut x: Vec<f64> = (0..n)
            .filter(|&b| var[b] != usize::MAX)
            .map(|b| rhs[b])
            .collect();
        let bmat = SparseColMat::<usize, f64>::try_new_from_triplets(nvar, nvar, &trip)
            .map_err(|_| singular())?;
        let sym = splu::factorize_symbolic_lu(bmat.symbolic(), Default::default())
            .map_err(|_| singular())?;
        let mut num = NumericLu::<usize, f64>::new();
        let mut fmem =
            MemBuffer::new(sym.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()));
        let mut smem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
        let lu = sym
            .factorize_numeric_lu(
                &mut num,
                bmat.as_ref(),
                Par::Seq,
                MemStack::new(&mut fmem),
                Default::default(),
            )
            .map_err(|_| singular())?;
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut x, nvar, 1),
            Par::Seq,
            MemStack::new(&mut smem),
        );
        if !x.iter().all(|v| v.is_finite()) {
            return Err(singular());
        }
        for b in 0..n {
            if var[b] != usize::MAX {
                va[b] = x[var[b]];
            }
        }
    }
    let mut p_from = vec![0.0; case.branches.len()];
    let mut p_slack = vec![0.0; n];
    for (k, br) in case.branches.iter().enumerate() {
        if !ybus.branch_status(k) || data.role[br.from] == BusRole::Off {
            continue;
        }
        let f = susceptance(k) * (va[br.from] - va[br.to] - br.shift_deg.to_radians());
        p_from[k] = f;
        for (bus, flow) in [(br.from, f), (br.to, -f)] {
            if data.role[bus] == BusRole::Slack {
                p_slack[bus] += flow;
            }
        }
    }
    for b in 0..n {
        if data.role[b] == BusRole::Slack {
            p_slack[b] -= p[b];
        }
    }
    Ok(DcSolution {
        va,
        p_from,
        p_slack,
    })
}
