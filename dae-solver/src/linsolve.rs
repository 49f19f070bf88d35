//! A thin wrapper around faer's sparse LU: symbolic factorisation once per sparsity
//! pattern, numeric refactorisation into a reused [`NumericLu`], allocation-free solves.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::lu::simplicial::{self, SimplicialLu};
use faer::sparse::linalg::lu::{self as splu, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::linalg::{LuError, SupernodalThreshold};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par};

use crate::error::DaeError;

/// Which numeric factorisation faer uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LuKind {
    /// Left-looking simplicial LU. The default: fastest for grid Jacobians of a few
    /// thousand unknowns (see `docs/BENCHMARKS.md`, section dae-solver).
    #[default]
    Simplicial,
    /// Supernodal LU (dense kernels on column blocks).
    Supernodal,
    /// faer's own flop-ratio heuristic.
    Auto,
}

/// A square sparse pattern in compressed-column form, plus the map from the caller's
/// `(row, col)` list to value slots (duplicates share a slot, so their values add up).
#[derive(Debug, Clone)]
pub struct CscPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl CscPattern {
    /// Builds the pattern of an `n × n` matrix from `(row, col)` pairs and returns it with
    /// the slot of every pair (`slots[k]` is where pair `k`'s value goes).
    pub fn from_pairs(n: usize, pairs: &[(usize, usize)]) -> Result<(Self, Vec<usize>), DaeError> {
        if let Some(&(row, col)) = pairs.iter().find(|(r, c)| *r >= n || *c >= n) {
            return Err(DaeError::IndexOutOfRange { row, col, n });
        }
        let mut order: Vec<usize> = (0..pairs.len()).collect();
        order.sort_unstable_by_key(|&k| (pairs[k].1, pairs[k].0));
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(pairs.len());
        let mut slots = vec![0usize; pairs.len()];
        let mut last: Option<(usize, usize)> = None;
        for &k in &order {
            let (r, c) = pairs[k];
            if last != Some((r, c)) {
                row_idx.push(r);
                col_ptr[c + 1] += 1;
                last = Some((r, c));
            }
            slots[k] = row_idx.len() - 1;
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        Ok((
            Self {
                n,
                col_ptr,
                row_idx,
            },
            slots,
        ))
    }

    /// Matrix dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }
}

/// Sparse LU of a matrix with a fixed pattern. Values are written into
/// [`SparseLu::values_mut`] (compressed-column order, see [`CscPattern::from_pairs`]),
/// then [`SparseLu::factor`] and [`SparseLu::solve_in_place`] run without allocating
/// (after the first factorisation has sized faer's internal storage).
pub struct SparseLu {
    pattern: SymbolicSparseColMat<u32>,
    values: Vec<f64>,
    symbolic: SymbolicLu<u32>,
    numeric: Numeric,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    factored: bool,
}

/// The numeric factors: simplicial ones held directly (so the solve reads them with
/// its own loops), other kinds through faer's wrapper.
enum Numeric {
    Simplicial(Box<Simplicial>),
    Faer(Box<NumericLu<u32, f64>>),
}

/// `P·A·Q = L·U` from faer's left-looking factorisation, copied into `l` and `u`: `L`
/// unit lower with the unit diagonal stored first in each column, `U` upper with the
/// diagonal stored last and the rows above it in the order the factorisation eliminated
/// them (a topological order), both in the pivoted row numbering.
struct Simplicial {
    lu: SimplicialLu<u32, f64>,
    row_perm: Vec<u32>,
    row_perm_inv: Vec<u32>,
    l: Factor,
    u: Factor,
    /// `1 / U[j, j]`.
    u_diag_inv: Vec<f64>,
    /// Solve and refactorisation workspace (all zero between uses in refactorisation).
    work: Vec<f64>,
    /// Whether `l`, `u` and the permutations hold a factorisation to refactor along.
    has_pivots: bool,
}

/// One compressed-column factor.
#[derive(Default)]
struct Factor {
    ptr: Vec<u32>,
    row: Vec<u32>,
    val: Vec<f64>,
}

impl Factor {
    fn copy_from(&mut self, m: SparseColMatRef<'_, u32, f64>) {
        // Room for twice the first fill, as faer's own vectors grow: a later pivot sequence
        // with somewhat more fill then does not allocate on the step path.
        fn copy<T: Copy>(dst: &mut Vec<T>, src: &[T]) {
            dst.clear();
            if src.len() > dst.capacity() {
                dst.reserve_exact(2 * src.len());
            }
            dst.extend_from_slice(src);
        }
        copy(&mut self.ptr, m.symbolic().col_ptr());
        copy(&mut self.row, m.symbolic().row_idx());
        copy(&mut self.val, m.val());
    }

    fn col(&self, j: usize) -> std::ops::Range<usize> {
        self.ptr[j] as usize..self.ptr[j + 1] as usize
    }
}

/// A held pivot is kept in a refactorisation while it is at least this fraction of the
/// largest entry below it (threshold partial pivoting, as UMFPACK's default).
const PIVOT_TOL: f64 = 0.1;

impl SparseLu {
    /// Symbolic factorisation of `pattern` (COLAMD ordering, elimination tree) and scratch
    /// allocation. All values start at zero.
    pub fn new(pattern: &CscPattern, kind: LuKind) -> Result<Self, DaeError> {
        let n = pattern.n;
        let sym_pattern = SymbolicSparseColMat::new_checked(
            n,
            n,
            to_u32(&pattern.col_ptr)?,
            None,
            to_u32(&pattern.row_idx)?,
        );
        let threshold = match kind {
            LuKind::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
            LuKind::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
            LuKind::Auto => SupernodalThreshold::AUTO,
        };
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let symbolic = splu::factorize_symbolic_lu(sym_pattern.as_ref(), params)
            .map_err(|e| DaeError::Backend(format!("{e:?}")))?;
        let (numeric, factor_req) = match kind {
            LuKind::Simplicial => (
                Numeric::Simplicial(Box::new(Simplicial {
                    lu: SimplicialLu::new(),
                    row_perm: vec![0; n],
                    row_perm_inv: vec![0; n],
                    l: Factor::default(),
                    u: Factor::default(),
                    u_diag_inv: vec![0.0; n],
                    work: vec![0.0; n],
                    has_pivots: false,
                })),
                simplicial::factorize_simplicial_numeric_lu_scratch::<u32, f64>(n, n),
            ),
            _ => (
                Numeric::Faer(Box::new(NumericLu::new())),
                symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
            ),
        };
        let factor_mem = MemBuffer::try_new(factor_req)
            .map_err(|_| DaeError::Backend("out of memory for LU scratch".into()))?;
        let solve_mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|_| DaeError::Backend("out of memory for solve scratch".into()))?;
        Ok(Self {
            values: vec![0.0; pattern.nnz()],
            pattern: sym_pattern,
            symbolic,
            numeric,
            factor_mem,
            solve_mem,
            factored: false,
        })
    }

    /// Matrix dimension.
    pub fn n(&self) -> usize {
        self.pattern.nrows()
    }

    /// The matrix values in compressed-column order. Changing them invalidates the
    /// factorisation until the next [`SparseLu::factor`].
    pub fn values_mut(&mut self) -> &mut [f64] {
        self.factored = false;
        &mut self.values
    }

    /// Whether a valid factorisation of the current values is held.
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Numeric LU of the current values (partial pivoting, reusing all storage).
    /// A column without any usable pivot gives [`DaeError::SingularJacobian`] naming that
    /// column (in the original, unpermuted numbering).
    pub fn factor(&mut self) -> Result<(), DaeError> {
        self.factor_with(false).map(|_| ())
    }

    /// Like [`SparseLu::factor`], but first tries to keep the pivot sequence of the last
    /// factorisation (simplicial only): the same elimination over the same fill pattern
    /// without the symbolic search or the pivot choice, accepted while every held pivot is
    /// at least 0.1 of the largest entry below it, else a full factorisation. Returns
    /// whether the pivots were kept. The result then depends on the factorisation held
    /// before, so callers that need reproducible results start from [`SparseLu::factor`].
    pub fn refactor(&mut self) -> Result<bool, DaeError> {
        self.factor_with(true)
    }

    fn factor_with(&mut self, keep_pivots: bool) -> Result<bool, DaeError> {
        self.factored = false;
        let a = SparseColMatRef::new(self.pattern.as_ref(), &self.values);
        let col_perm = self.symbolic.col_perm();
        if let Numeric::Simplicial(s) = &mut self.numeric {
            if keep_pivots && s.refactor(a, col_perm.arrays().0) {
                self.factored = true;
                return Ok(true);
            }
        }
        let stack = MemStack::new(&mut self.factor_mem);
        let result = match &mut self.numeric {
            Numeric::Simplicial(s) => s.factor(a, col_perm, stack),
            Numeric::Faer(numeric) => self
                .symbolic
                .factorize_numeric_lu(numeric, a, Par::Seq, stack, Default::default())
                .map(|_| ()),
        };
        match result {
            Ok(()) => {
                self.factored = true;
                Ok(false)
            }
            Err(e) => Err(lu_error(e, Some(&self.symbolic))),
        }
    }

    /// Solves `A u = rhs` in place with the last factorisation. A non-finite solution (a
    /// numerically zero pivot) gives [`DaeError::SingularJacobian`] naming the first
    /// non-finite unknown. Calling it before a successful [`SparseLu::factor`] gives
    /// `SingularJacobian { index: 0 }`.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), DaeError> {
        if !self.factored {
            return Err(DaeError::SingularJacobian { index: 0 });
        }
        if rhs.len() != self.n() {
            return Err(DaeError::DimensionMismatch {
                what: "right-hand side",
                expected: self.n(),
                found: rhs.len(),
            });
        }
        match &mut self.numeric {
            Numeric::Simplicial(s) => s.solve(rhs, self.symbolic.col_perm().arrays().0),
            Numeric::Faer(numeric) => {
                let n = rhs.len();
                let lu = splu::LuRef::new_unchecked(&self.symbolic, numeric);
                let rhs_mat = MatMut::from_column_major_slice_mut(rhs, n, 1);
                lu.solve_in_place_with_conj(
                    Conj::No,
                    rhs_mat,
                    Par::Seq,
                    MemStack::new(&mut self.solve_mem),
                );
            }
        }
        match rhs.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(DaeError::SingularJacobian { index }),
            None => Ok(()),
        }
    }
}

impl Simplicial {
    fn factor(
        &mut self,
        a: SparseColMatRef<'_, u32, f64>,
        col_perm: PermRef<'_, u32>,
        stack: &mut MemStack,
    ) -> Result<(), LuError> {
        self.has_pivots = false;
        simplicial::factorize_simplicial_numeric_lu(
            &mut self.row_perm,
            &mut self.row_perm_inv,
            &mut self.lu,
            a,
            col_perm,
            stack,
        )?;
        let n = self.work.len();
        let (l, u) = (self.lu.l_factor_unsorted(), self.lu.u_factor_unsorted());
        // The sweeps index the workspace by these rows without bounds checks.
        let in_range = |m: SparseColMatRef<'_, u32, f64>| {
            m.nrows() == n
                && m.ncols() == n
                && m.symbolic().row_idx().iter().all(|&i| (i as usize) < n)
        };
        assert!(
            in_range(l) && in_range(u),
            "faer LU factor indices out of range"
        );
        self.l.copy_from(l);
        self.u.copy_from(u);
        for (j, d) in self.u_diag_inv.iter_mut().enumerate() {
            *d = 1.0 / self.u.val[self.u.ptr[j + 1] as usize - 1];
        }
        self.has_pivots = true;
        Ok(())
    }

    /// Left-looking elimination of `a` along the held pivots and fill pattern (the same
    /// operations in the same order as the factorisation that chose them). Returns false,
    /// leaving the workspace zeroed and the factors to be recomputed, when a held pivot
    /// falls below [`PIVOT_TOL`] of its column or is not finite.
    fn refactor(&mut self, a: SparseColMatRef<'_, u32, f64>, col_perm: &[u32]) -> bool {
        if !self.has_pivots {
            return false;
        }
        self.has_pivots = false;
        let (ap, ai, ax) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
        let x = &mut self.work;
        for (j, &c) in col_perm.iter().enumerate() {
            let c = c as usize;
            for k in ap[c] as usize..ap[c + 1] as usize {
                x[self.row_perm_inv[ai[k] as usize] as usize] = ax[k];
            }
            let u_col = self.u.col(j);
            let diag = u_col.end - 1;
            for p in u_col.start..diag {
                let k = self.u.row[p] as usize;
                let ukj = std::mem::take(&mut x[k]);
                self.u.val[p] = ukj;
                let below = self.l.col(k);
                let below = below.start + 1..below.end;
                axpy_scatter(x, &self.l.row[below.clone()], &self.l.val[below], ukj);
            }
            let pivot = std::mem::take(&mut x[j]);
            let l_col = self.l.col(j);
            let below = l_col.start + 1..l_col.end;
            let largest = self.l.row[below.clone()]
                .iter()
                .fold(0.0f64, |m, &i| m.max(x[i as usize].abs()));
            if !(pivot.is_finite() && pivot != 0.0 && pivot.abs() >= PIVOT_TOL * largest) {
                for &i in &self.l.row[below] {
                    x[i as usize] = 0.0;
                }
                return false;
            }
            self.u.val[diag] = pivot;
            let inv = 1.0 / pivot;
            self.u_diag_inv[j] = inv;
            for q in below {
                let i = self.l.row[q] as usize;
                self.l.val[q] = std::mem::take(&mut x[i]) * inv;
            }
        }
        self.has_pivots = true;
        true
    }

    /// `x = Q·U⁻¹·L⁻¹·P·b` with column sweeps over the stored factors.
    fn solve(&mut self, b: &mut [f64], col_perm: &[u32]) {
        let w = &mut self.work;
        for (wi, &p) in w.iter_mut().zip(&self.row_perm) {
            *wi = b[p as usize];
        }
        for j in 0..w.len() {
            let col = self.l.col(j);
            let below = col.start + 1..col.end;
            let xj = w[j];
            axpy_scatter(w, &self.l.row[below.clone()], &self.l.val[below], xj);
        }
        for j in (0..w.len()).rev() {
            let xj = w[j] * self.u_diag_inv[j];
            w[j] = xj;
            let col = self.u.col(j);
            let above = col.start..col.end - 1;
            axpy_scatter(w, &self.u.row[above.clone()], &self.u.val[above], xj);
        }
        for (&q, &wj) in col_perm.iter().zip(w.iter()) {
            b[q as usize] = wj;
        }
    }
}

/// `w[rows[k]] −= vals[k]·x` for every k.
#[inline]
fn axpy_scatter(w: &mut [f64], rows: &[u32], vals: &[f64], x: f64) {
    for (&i, &v) in rows.iter().zip(vals) {
        // SAFETY: `Simplicial::factor` checked every row index of both factors against
        // `w.len()` (the matrix dimension) after the factorisation that wrote them.
        unsafe { *w.get_unchecked_mut(i as usize) -= v * x };
    }
}

/// 32-bit indices: a quarter less memory traffic in the triangular solves than `usize`.
fn to_u32(v: &[usize]) -> Result<Vec<u32>, DaeError> {
    v.iter()
        .map(|&i| u32::try_from(i))
        .collect::<Result<_, _>>()
        .map_err(|_| DaeError::Backend("matrix too large for 32-bit sparse indices".into()))
}

fn lu_error(e: LuError, symbolic: Option<&SymbolicLu<u32>>) -> DaeError {
    match e {
        LuError::SymbolicSingular { index } => {
            // `index` counts columns in the fill-reducing order; map back to the original.
            let col = symbolic
                .and_then(|s| s.col_perm().arrays().0.get(index).map(|&c| c as usize))
                .unwrap_or(index);
            DaeError::SingularJacobian { index: col }
        }
        LuError::Generic(g) => DaeError::Backend(format!("{g:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tridiag(n: usize) -> (CscPattern, Vec<usize>, Vec<f64>) {
        let mut pairs = Vec::new();
        let mut vals = Vec::new();
        for i in 0..n {
            pairs.push((i, i));
            vals.push(4.0);
            if i > 0 {
                pairs.push((i, i - 1));
                vals.push(-1.0);
                pairs.push((i - 1, i));
                vals.push(-2.0);
            }
        }
        // A duplicate entry: must add up.
        pairs.push((0, 0));
        vals.push(1.0);
        let (p, slots) = CscPattern::from_pairs(n, &pairs).unwrap();
        (p, slots, vals)
    }

    #[test]
    fn solves_tridiagonal_with_every_kind() {
        let n = 30;
        for kind in [LuKind::Simplicial, LuKind::Supernodal, LuKind::Auto] {
            let (p, slots, vals) = tridiag(n);
            let mut lu = SparseLu::new(&p, kind).unwrap();
            let v = lu.values_mut();
            for (k, &s) in slots.iter().enumerate() {
                v[s] += vals[k];
            }
            lu.factor().unwrap();
            let xs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            // b = A xs computed from the pair list.
            let (pairs, _) = (tridiag_pairs(n), ());
            let mut b = vec![0.0; n];
            for (k, &(r, c)) in pairs.iter().enumerate() {
                b[r] += vals[k] * xs[c];
            }
            lu.solve_in_place(&mut b).unwrap();
            for i in 0..n {
                assert!((b[i] - xs[i]).abs() < 1e-12, "{kind:?} {i}");
            }
        }
    }

    fn tridiag_pairs(n: usize) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for i in 0..n {
            pairs.push((i, i));
            if i > 0 {
                pairs.push((i, i - 1));
                pairs.push((i - 1, i));
            }
        }
        pairs.push((0, 0));
        pairs
    }

    /// Solves with the held factorisation and returns `max |A·u − b|` for `b = 1..n`.
    fn residual_of_solve(lu: &mut SparseLu, p: &CscPattern, vals: &[f64]) -> f64 {
        let n = p.n();
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut u = b.clone();
        lu.solve_in_place(&mut u).unwrap();
        let mut r = b;
        for (c, &uc) in u.iter().enumerate() {
            for k in p.col_ptr[c]..p.col_ptr[c + 1] {
                r[p.row_idx[k]] -= vals[k] * uc;
            }
        }
        r.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    #[test]
    fn refactor_keeps_pivots_while_they_hold_and_falls_back_otherwise() {
        let n = 40;
        let (p, slots, base) = tridiag(n);
        let mut lu = SparseLu::new(&p, LuKind::Simplicial).unwrap();
        let mut csc = vec![0.0; p.nnz()];
        for (k, &s) in slots.iter().enumerate() {
            csc[s] += base[k];
        }
        lu.values_mut().copy_from_slice(&csc);
        assert!(!lu.refactor().unwrap(), "nothing to refactor along yet");
        // New values on the same pattern: the held pivots still dominate.
        let scaled: Vec<f64> = csc
            .iter()
            .enumerate()
            .map(|(k, v)| v * (1.0 + 0.1 * ((k % 7) as f64)))
            .collect();
        lu.values_mut().copy_from_slice(&scaled);
        assert!(lu.refactor().unwrap());
        assert!(residual_of_solve(&mut lu, &p, &scaled) < 1e-12);
        // The same elimination as a full factorisation with those pivots.
        let mut full = SparseLu::new(&p, LuKind::Simplicial).unwrap();
        full.values_mut().copy_from_slice(&scaled);
        full.factor().unwrap();
        let (mut a, mut b) = (vec![1.0; n], vec![1.0; n]);
        lu.solve_in_place(&mut a).unwrap();
        full.solve_in_place(&mut b).unwrap();
        assert_eq!(a, b);
        // Shrink every diagonal: the held diagonal pivots fail the threshold and a full
        // factorisation (with new pivots) takes over.
        let weak: Vec<f64> = (0..p.nnz())
            .map(|k| {
                let c = (0..n).find(|&c| k < p.col_ptr[c + 1]).unwrap();
                if p.row_idx[k] == c {
                    1e-6
                } else {
                    scaled[k]
                }
            })
            .collect();
        lu.values_mut().copy_from_slice(&weak);
        assert!(!lu.refactor().unwrap());
        full.values_mut().copy_from_slice(&weak);
        full.factor().unwrap();
        let (mut a, mut b) = (vec![1.0; n], vec![1.0; n]);
        lu.solve_in_place(&mut a).unwrap();
        full.solve_in_place(&mut b).unwrap();
        assert_eq!(a, b, "the fallback is a fresh factorisation");
    }

    /// A `k × k` grid's five-point stencil (`k²` unknowns), unsymmetric values: any
    /// elimination order fills in (pairs and values).
    fn grid(k: usize) -> (Vec<(usize, usize)>, Vec<f64>) {
        let mut pairs = Vec::new();
        let mut vals = Vec::new();
        for r in 0..k {
            for c in 0..k {
                let i = r * k + c;
                pairs.push((i, i));
                vals.push(4.0 + (i as f64).cos());
                let mut link = |j: usize, v: f64| {
                    pairs.push((i, j));
                    vals.push(v);
                };
                if c + 1 < k {
                    link(i + 1, -1.0 - 0.01 * i as f64);
                }
                if c > 0 {
                    link(i - 1, -0.7);
                }
                if r + 1 < k {
                    link(i + k, -0.9 + 0.02 * (i as f64).sin());
                }
                if r > 0 {
                    link(i - k, -1.1);
                }
            }
        }
        (pairs, vals)
    }

    #[test]
    fn refactor_after_a_solve_equals_a_fresh_factorisation() {
        // The solve leaves its result in the workspace the refactorisation accumulates in;
        // the elimination must not start from it.
        let n = 36;
        let (pairs, vals) = grid(6);
        let (p, slots) = CscPattern::from_pairs(n, &pairs).unwrap();
        let mut csc = vec![0.0; p.nnz()];
        for (k, &s) in slots.iter().enumerate() {
            csc[s] += vals[k];
        }
        let mut lu = SparseLu::new(&p, LuKind::Simplicial).unwrap();
        lu.values_mut().copy_from_slice(&csc);
        lu.factor().unwrap();
        let mut dirty: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        lu.solve_in_place(&mut dirty).unwrap();
        let scaled: Vec<f64> = csc.iter().map(|v| v * 1.01).collect();
        lu.values_mut().copy_from_slice(&scaled);
        assert!(lu.refactor().unwrap(), "the pivots hold");
        let mut full = SparseLu::new(&p, LuKind::Simplicial).unwrap();
        full.values_mut().copy_from_slice(&scaled);
        full.factor().unwrap();
        let (mut a, mut b) = (vec![1.0; n], vec![1.0; n]);
        lu.solve_in_place(&mut a).unwrap();
        full.solve_in_place(&mut b).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn structurally_singular_names_a_column() {
        // Column 1 has no entries.
        let pairs = [(0, 0), (1, 0), (2, 2)];
        let (p, _) = CscPattern::from_pairs(3, &pairs).unwrap();
        let mut lu = SparseLu::new(&p, LuKind::Simplicial).unwrap();
        lu.values_mut().fill(1.0);
        match lu.factor() {
            Err(DaeError::SingularJacobian { .. }) => {}
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn numerically_singular_is_an_error() {
        let pairs = [(0, 0), (0, 1), (1, 0), (1, 1)];
        let (p, _) = CscPattern::from_pairs(2, &pairs).unwrap();
        let mut lu = SparseLu::new(&p, LuKind::Simplicial).unwrap();
        lu.values_mut().fill(1.0);
        let r = lu.factor().and_then(|_| lu.solve_in_place(&mut [1.0, 2.0]));
        assert!(matches!(r, Err(DaeError::SingularJacobian { .. })), "{r:?}");
    }

    #[test]
    fn out_of_range_pair_is_rejected() {
        let r = CscPattern::from_pairs(2, &[(0, 2)]);
        assert!(matches!(
            r,
            Err(DaeError::IndexOutOfRange {
                row: 0,
                col: 2,
                n: 2
            })
        ));
    }
}
