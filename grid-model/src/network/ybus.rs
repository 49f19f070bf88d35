//! The bus admittance matrix Ybus with a switching-stable sparsity pattern.
//!
//! The pattern holds every diagonal and the four entries of EVERY branch, in service or
//! not, so opening or closing a branch, or adding a shunt or fault admittance at a bus,
//! changes values in place and never the pattern (a symbolic factorisation survives).
//!
//! Branch model (MATPOWER `makeYbus`): with `y_s = 1/(r + jx)` and the complex ratio
//! `t = tap·e^{j·shift}` on the from side,
//! `Ytt = y_s + j b/2 + (g_to + j b_to)`, `Yff = (y_s + j b/2 + g_from + j b_from)/(t·t*)`,
//! `Yft = −y_s/t*`, `Ytf = −y_s/t`. Fixed bus shunts `G + jB` go on the diagonal.

use faer::c64;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use crate::case::{Branch, BusType, Case};
use crate::error::GridError;

/// The four admittances a branch adds to Ybus, pu.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchStamp {
    /// From–from entry.
    pub ff: c64,
    /// From–to entry.
    pub ft: c64,
    /// To–from entry.
    pub tf: c64,
    /// To–to entry.
    pub tt: c64,
}

impl BranchStamp {
    /// The π-model stamp of `br`; `None` when its series impedance is zero.
    pub fn of(br: &Branch) -> Option<Self> {
        let z = c64::new(br.r, br.x);
        if z.norm_sqr() == 0.0 || !z.re.is_finite() || !z.im.is_finite() {
            return None;
        }
        let ys = z.inv();
        let tap = if br.tap == 0.0 { 1.0 } else { br.tap };
        let charging = c64::new(0.0, br.b / 2.0);
        let tt = ys + charging + c64::new(br.g_to, br.b_to);
        let ff = ys + charging + c64::new(br.g_from, br.b_from);
        if tap == 1.0 && br.shift_deg == 0.0 {
            // A line: the divisions by t = 1 below would give these values (up to the sign
            // of a zero part), without their cost.
            return Some(BranchStamp {
                ff,
                ft: -ys,
                tf: -ys,
                tt,
            });
        }
        let t = c64::from_polar(tap, br.shift_deg.to_radians());
        Some(BranchStamp {
            ff: ff / (tap * tap),
            ft: -ys / t.conj(),
            tf: -ys / t,
            tt,
        })
    }
}

/// Sparse Ybus (faer CSC, complex) with per-branch and per-bus value slots.
#[derive(Debug, Clone)]
pub struct Ybus {
    y: SparseColMat<usize, c64>,
    /// Per branch: value positions of (ff, ft, tf, tt).
    slots: Vec<[usize; 4]>,
    /// Per bus: value position of the diagonal.
    diag: Vec<usize>,
    stamps: Vec<BranchStamp>,
    ends: Vec<(usize, usize)>,
    status: Vec<bool>,
}

/// Position of row `i` in column `j` of a CSC pattern with sorted rows.
fn find_slot(col_ptr: &[usize], row_idx: &[usize], i: usize, j: usize) -> usize {
    let start = col_ptr[j];
    let rows = &row_idx[start..col_ptr[j + 1]];
    // The pattern was built to contain (i, j): the search cannot miss.
    start + rows.binary_search(&i).unwrap_or_else(|p| p)
}

impl Ybus {
    /// Builds Ybus for `case`. A branch counts as in service when its status is on and
    /// neither end bus is [`BusType::Isolated`]. Bus shunts in service go on the diagonal.
    /// Errors on a branch with zero series impedance or a bus index out of range.
    pub fn new(case: &Case) -> Result<Self, GridError> {
        let n = case.buses.len();
        let mut stamps = Vec::with_capacity(case.branches.len());
        // Entries per column: the diagonal and both ends of every branch (then deduplicated).
        let mut next = vec![1usize; n];
        for (k, br) in case.branches.iter().enumerate() {
            if br.from >= n || br.to >= n {
                return Err(GridError::InvalidCase(format!(
                    "branch {k} refers to a bus index out of range"
                )));
            }
            let stamp = BranchStamp::of(br).ok_or_else(|| {
                GridError::InvalidCase(format!(
                    "branch {}–{} ckt {} has zero series impedance",
                    case.buses[br.from].number, case.buses[br.to].number, br.ckt
                ))
            })?;
            stamps.push(stamp);
            next[br.to] += 1;
            next[br.from] += 1;
        }
        // Exclusive prefix sums: `next[j]` becomes the start of column j.
        let mut total = 0;
        for c in next.iter_mut() {
            let len = *c;
            *c = total;
            total += len;
        }
        let mut raw = vec![0usize; total];
        for (j, &start) in next.iter().enumerate() {
            raw[start] = j;
        }
        let mut fill: Vec<usize> = next.iter().map(|&s| s + 1).collect();
        for br in &case.branches {
            raw[fill[br.to]] = br.from;
            fill[br.to] += 1;
            raw[fill[br.from]] = br.to;
            fill[br.from] += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(total);
        col_ptr.push(0);
        for j in 0..n {
            let c = &mut raw[next[j]..fill[j]];
            c.sort_unstable();
            let first = row_idx.len();
            for &i in c.iter() {
                if row_idx.len() == first || row_idx.last() != Some(&i) {
                    row_idx.push(i);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let diag: Vec<usize> = (0..n)
            .map(|i| find_slot(&col_ptr, &row_idx, i, i))
            .collect();
        let slots = case
            .branches
            .iter()
            .map(|br| {
                let (f, t) = (br.from, br.to);
                [
                    find_slot(&col_ptr, &row_idx, f, f),
                    find_slot(&col_ptr, &row_idx, f, t),
                    find_slot(&col_ptr, &row_idx, t, f),
                    find_slot(&col_ptr, &row_idx, t, t),
                ]
            })
            .collect();
        let nnz = row_idx.len();
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let mut ybus = Ybus {
            y: SparseColMat::new(symbolic, vec![c64::new(0.0, 0.0); nnz]),
            slots,
            diag,
            stamps,
            ends: case.branches.iter().map(|b| (b.from, b.to)).collect(),
            status: vec![false; case.branches.len()],
        };
        for sh in case.shunts.iter().filter(|s| s.in_service && s.bus < n) {
            ybus.add_diag(sh.bus, c64::new(sh.g, sh.b));
        }
        for (k, br) in case.branches.iter().enumerate() {
            let live = |b: usize| case.buses[b].kind != BusType::Isolated;
            if br.in_service && live(br.from) && live(br.to) {
                ybus.set_branch_status(k, true);
            }
        }
        Ok(ybus)
    }

    /// Number of buses.
    pub fn n_bus(&self) -> usize {
        self.diag.len()
    }

    /// The matrix.
    pub fn matrix(&self) -> &SparseColMat<usize, c64> {
        &self.y
    }

    /// Whether branch `k` is currently stamped in.
    pub fn branch_status(&self, k: usize) -> bool {
        self.status[k]
    }

    /// The admittances branch `k` contributes when in service.
    pub fn branch_stamp(&self, k: usize) -> &BranchStamp {
        &self.stamps[k]
    }

    /// Value positions `[ff, ft, tf, tt]` of branch `k` in [`Ybus::matrix`]'s values.
    pub fn branch_slots(&self, k: usize) -> [usize; 4] {
        self.slots[k]
    }

    /// Value position of the diagonal of `bus`.
    pub fn diag_slot(&self, bus: usize) -> usize {
        self.diag[bus]
    }

    /// Switches branch `k` in or out by adding or subtracting its stamp (no pattern change).
    /// Returns whether the status changed. Panics if `k` is out of range.
    pub fn set_branch_status(&mut self, k: usize, in_service: bool) -> bool {
        if self.status[k] == in_service {
            return false;
        }
        let s = self.stamps[k];
        let sign = if in_service { 1.0 } else { -1.0 };
        let vals = self.y.val_mut();
        let [ff, ft, tf, tt] = self.slots[k];
        vals[ff] += s.ff * sign;
        vals[ft] += s.ft * sign;
        vals[tf] += s.tf * sign;
        vals[tt] += s.tt * sign;
        self.status[k] = in_service;
        true
    }

    /// Resets the values and branch statuses to those of `base`, a Ybus of the same case
    /// (e.g. a copy taken before any switching): floating-point additions do not undo
    /// exactly, so this is how a status is re-applied without depending on the history.
    /// Panics if `base` has another pattern.
    pub fn reset_to(&mut self, base: &Ybus) {
        assert_eq!(
            self.y.val().len(),
            base.y.val().len(),
            "Ybus of another case"
        );
        self.y.val_mut().copy_from_slice(base.y.val());
        self.status.copy_from_slice(&base.status);
    }

    /// Adds admittance `y` (pu) to the diagonal of `bus` (shunt, fault; subtract to remove).
    pub fn add_diag(&mut self, bus: usize, y: c64) {
        let p = self.diag[bus];
        self.y.val_mut()[p] += y;
    }

    /// Current injections `I = Ybus·V` into `out` (no allocation).
    pub fn mul_into(&self, v: &[c64], out: &mut [c64]) {
        out.iter_mut().for_each(|o| *o = c64::new(0.0, 0.0));
        let (sym, vals) = self.y.parts();
        let (cp, ri) = (sym.col_ptr(), sym.row_idx());
        for (j, vj) in v.iter().enumerate() {
            for p in cp[j]..cp[j + 1] {
                out[ri[p]] += vals[p] * vj;
            }
        }
    }

    /// Current injections `I = Ybus·V`.
    pub fn mul(&self, v: &[c64]) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); v.len()];
        self.mul_into(v, &mut out);
        out
    }

    /// Complex power flows into branch `k` at its two ends for bus voltages `v`
    /// (zero when out of service).
    pub fn branch_flow(&self, k: usize, v: &[c64]) -> BranchFlow {
        if !self.status[k] {
            return BranchFlow::default();
        }
        let (f, t) = self.ends[k];
        let s = &self.stamps[k];
        let i_from = s.ff * v[f] + s.ft * v[t];
        let i_to = s.tf * v[f] + s.tt * v[t];
        BranchFlow {
            s_from: v[f] * i_from.conj(),
            s_to: v[t] * i_to.conj(),
        }
    }
}

/// Complex power entering a branch at each end, pu.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BranchFlow {
    /// Power into the branch at the from end.
    pub s_from: c64,
    /// Power into the branch at the to end.
    pub s_to: c64,
}

/// Flows of every branch for bus voltages `v` (pu, complex).
pub fn branch_flows(ybus: &Ybus, v: &[c64]) -> Vec<BranchFlow> {
    (0..ybus.stamps.len())
        .map(|k| ybus.branch_flow(k, v))
        .collect()
}
