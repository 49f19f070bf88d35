//! Sparse LU without pivoting, in a fixed elimination order, of a matrix of dense 2×2
//! blocks whose block pattern is structurally symmetric: the Newton power-flow Jacobian,
//! one block per bus (its θ and |V| unknowns; a PV bus's |V| row and column are padded
//! with the identity), the buses in AMD order of the bus graph.
//!
//! The symbolic pass computes the exact block fill once: the elimination tree, the block
//! row patterns of L, and U with the transposed pattern, in one row-wise (CSR) array with
//! sorted block columns. Each numeric factorisation is an in-place row-by-row (IKJ)
//! elimination over that pattern, without allocation: both rows of a block row at once,
//! with both rows of each pivot block, one column index per block. The arithmetic is that
//! of the scalar row-by-row elimination in the same order; a padded row or column only
//! adds exact zeros. A pivot that is small against its row, or a large multiplier, is
//! reported so the caller can fall back to a pivoting LU.

const NONE: usize = usize::MAX;

/// A pivot is rejected below this fraction of the largest entry of its original row.
const PIVOT_REL: f64 = 1e-6;
/// A multiplier |l_ik| above this signals element growth.
const MAX_MULTIPLIER: f64 = 1e6;

/// LU factors L (unit lower) and U of a 2×2-block matrix, sharing one block CSR pattern.
/// Block columns are 32-bit (half the index traffic of the elimination);
/// [`StaticLu::of_blocks`] refuses larger orders.
///
/// Block row `b` holds the blocks `ptr[b]..ptr[b + 1]`, in columns `col` (sorted). Its
/// values start at `4·ptr[b]`: its first row (two values per block, for the block's two
/// columns), then its second row. That is also the CSR layout of the scalar matrix, in
/// which block `b` is rows and columns `2b` and `2b + 1`.
#[derive(Debug, Clone)]
pub(super) struct StaticLu {
    ptr: Vec<usize>,
    col: Vec<u32>,
    /// Position of the diagonal block in each block row.
    diag: Vec<usize>,
    val: Vec<f64>,
    /// Reciprocal of each accepted (scalar) pivot: multipliers are products, not quotients.
    inv_pivot: Vec<f64>,
    /// Scratch: position of each block column within the block row being eliminated.
    pos: Vec<u32>,
}

impl StaticLu {
    /// Symbolic factorisation of the 2×2-block matrix whose lower block pattern is given
    /// (CSR: for each block row k, the blocks j < k it is coupled to, in any order,
    /// duplicates allowed); the upper part is its transpose and the diagonal is added.
    /// `None` when the scalar order does not fit the 32-bit indices.
    pub(super) fn of_blocks(low_ptr: &[usize], low_idx: &[usize]) -> Option<Self> {
        let nb = low_ptr.len() - 1;
        u32::try_from(2 * nb + 1).ok()?;
        let (l_ptr, l_idx) = row_patterns(nb, low_ptr, low_idx);
        let (u_ptr, u_idx) = transpose(nb, &l_ptr, &l_idx);
        let blocks = 2 * l_idx.len() + nb;
        let mut ptr = Vec::with_capacity(nb + 1);
        ptr.push(0usize);
        let mut col = Vec::with_capacity(blocks);
        let mut diag = Vec::with_capacity(nb);
        // In range: every block index is below nb, which fits u32 (checked above).
        for b in 0..nb {
            col.extend(l_idx[l_ptr[b]..l_ptr[b + 1]].iter().map(|&j| j as u32));
            diag.push(col.len());
            col.push(b as u32);
            col.extend(u_idx[u_ptr[b]..u_ptr[b + 1]].iter().map(|&j| j as u32));
            ptr.push(col.len());
        }
        Some(StaticLu {
            ptr,
            col,
            diag,
            val: vec![0.0; 4 * blocks + 1],
            inv_pivot: vec![0.0; 2 * nb],
            pos: vec![0; nb],
        })
    }

    /// Number of stored (scalar) entries of L + U.
    pub(super) fn nnz(&self) -> usize {
        4 * self.col.len()
    }

    /// The block pattern: block row pointers and block columns.
    pub(super) fn blocks(&self) -> (&[usize], &[u32]) {
        (&self.ptr, &self.col)
    }

    /// The scalar CSR pattern (row pointers, column indices), in the order of the values.
    pub(super) fn pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let mut rp = Vec::with_capacity(2 * self.diag.len() + 1);
        rp.push(0);
        let mut ci = Vec::with_capacity(self.nnz());
        for b in 0..self.diag.len() {
            for _ in 0..2 {
                for &j in &self.col[self.ptr[b]..self.ptr[b + 1]] {
                    ci.extend([2 * j as usize, 2 * j as usize + 1]);
                }
                rp.push(ci.len());
            }
        }
        (rp, ci)
    }

    /// Value position of scalar entry (r, c), if it is in the pattern.
    #[cfg(test)]
    pub(super) fn slot(&self, r: usize, c: usize) -> Option<usize> {
        let b = r / 2;
        let (s, e) = (*self.ptr.get(b)?, self.ptr[b + 1]);
        let j = u32::try_from(c / 2).ok()?;
        let q = self.col[s..e].binary_search(&j).ok()?;
        Some(4 * s + (r % 2) * 2 * (e - s) + 2 * q + c % 2)
    }

    /// Value position of the diagonal entry of scalar row `r`.
    pub(super) fn diag_slot(&self, r: usize) -> usize {
        let b = r / 2;
        let (s, e) = (self.ptr[b], self.ptr[b + 1]);
        4 * s + (r % 2) * (2 * (e - s) + 1) + 2 * (self.diag[b] - s)
    }

    /// Factors the matrix whose values (on this pattern, zero at fill positions) are `a`.
    /// Errors with the row of a rejected pivot or multiplier.
    #[cfg(test)]
    pub(super) fn factor(&mut self, a: &[f64]) -> Result<(), usize> {
        let ptr = self.ptr.clone();
        let n = 2 * self.diag.len();
        let copy = |b: usize, val: &mut [f64]| {
            let rows = 4 * ptr[b]..4 * ptr[b + 1];
            val[rows.clone()].copy_from_slice(&a[rows]);
        };
        self.factor_with(copy, &vec![0.0; n], &mut vec![0.0; n])
    }

    /// The values on this pattern: the matrix's after [`StaticLu::assemble`], L's and U's
    /// after [`StaticLu::factor_with`]; then one spare value, for writes that belong
    /// nowhere (never read).
    pub(super) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.val
    }

    /// Factors the matrix whose block rows `row` writes, in place, and solves L·y = `rhs`
    /// into `y`: each block row's values are zeroed, written by `row(b, values)` (into
    /// that row, or the spare value), eliminated and used for its forward substitution
    /// while they are in cache. [`StaticLu::solve_upper`] on `y` then completes the solve.
    /// Errors with the (scalar) row of a rejected pivot or multiplier (the values are then
    /// spoilt; `rhs` is untouched).
    #[inline(never)]
    pub(super) fn factor_with(
        &mut self,
        mut row: impl FnMut(usize, &mut [f64]),
        rhs: &[f64],
        y: &mut [f64],
    ) -> Result<(), usize> {
        let nb = self.diag.len();
        assert!(rhs.len() == 2 * nb && y.len() == 2 * nb);
        for b in 0..nb {
            self.val[4 * self.ptr[b]..4 * self.ptr[b + 1]].fill(0.0);
            row(b, &mut self.val);
            self.factor_block_row(b).map_err(|h| 2 * b + h)?;
            self.forward_row(b, [rhs[2 * b], rhs[2 * b + 1]], y);
        }
        Ok(())
    }

    /// Writes the matrix's values as [`StaticLu::factor_with`] does, without factoring.
    pub(super) fn assemble(&mut self, mut row: impl FnMut(usize, &mut [f64])) {
        self.val.fill(0.0);
        for b in 0..self.diag.len() {
            row(b, &mut self.val);
        }
    }

    /// Eliminates block row `b` with the final block rows above it, in place through
    /// `pos`; errors with the row (0 or 1) of the block that failed.
    fn factor_block_row(&mut self, b: usize) -> Result<(), usize> {
        let (s, e) = (self.ptr[b], self.ptr[b + 1]);
        let len = e - s;
        let cols = &self.col[s..e];
        for (q, &j) in cols.iter().enumerate() {
            // In range: a row has at most nb blocks, which fits u32.
            self.pos[j as usize] = q as u32;
        }
        let (done, rest) = self.val.split_at_mut(4 * s);
        let (r0, r1) = rest[..4 * len].split_at_mut(2 * len);
        let row_max = [abs_max(r0), abs_max(r1)];
        let n_low = self.diag[b] - s;
        let pivots = Pivots {
            ptr: &self.ptr,
            col: &self.col,
            diag: &self.diag,
            done,
            inv: &self.inv_pivot,
            pos: &self.pos,
        };
        for (q, &k) in cols[..n_low].iter().enumerate() {
            pivots.eliminate(k as usize, q, r0, r1)?;
        }
        // The diagonal block: its second row is eliminated with its first.
        let d = 2 * n_low;
        let inv0 = accept_pivot(r0[d], row_max[0]).ok_or(0usize)?;
        let l = multiplier(r1[d], inv0).ok_or(1usize)?;
        r1[d] = l;
        for (x, &u) in r1[d + 1..].iter_mut().zip(&r0[d + 1..]) {
            *x -= l * u;
        }
        let inv1 = accept_pivot(r1[d + 1], row_max[1]).ok_or(1usize)?;
        self.inv_pivot[2 * b] = inv0;
        self.inv_pivot[2 * b + 1] = inv1;
        Ok(())
    }

    /// Solves L·U·x = b in place (after a successful factorisation).
    #[cfg(test)]
    pub(super) fn solve(&self, x: &mut [f64]) {
        assert_eq!(x.len(), 2 * self.diag.len());
        for b in 0..self.diag.len() {
            let rhs = [x[2 * b], x[2 * b + 1]];
            self.forward_row(b, rhs, x);
        }
        self.solve_upper(x);
    }

    /// Forward substitution with block row `b` of L: y_b = rhs − Σ L_bk·y_k over the
    /// earlier blocks k of its row, into y[2b], y[2b + 1].
    fn forward_row(&self, b: usize, rhs: [f64; 2], y: &mut [f64]) {
        let s = self.ptr[b];
        let (r0, r1) = self.rows(b);
        let n_low = self.diag[b] - s;
        let [mut s0, mut s1] = rhs;
        let low = r0[..2 * n_low].chunks_exact(2).zip(r1.chunks_exact(2));
        for (&j, (v0, v1)) in self.col[s..s + n_low].iter().zip(low) {
            let (ya, yb) = pair(y, j);
            s0 = s0 - v0[0] * ya - v0[1] * yb;
            s1 = s1 - v1[0] * ya - v1[1] * yb;
        }
        y[2 * b] = s0;
        y[2 * b + 1] = s1 - r1[2 * n_low] * s0;
    }

    /// Solves U·x = y in place (y from the forward substitution of
    /// [`StaticLu::factor_with`]).
    #[inline(never)]
    pub(super) fn solve_upper(&self, x: &mut [f64]) {
        let nb = self.diag.len();
        assert_eq!(x.len(), 2 * nb);
        for b in (0..nb).rev() {
            let (s, e) = (self.ptr[b], self.ptr[b + 1]);
            let (r0, r1) = self.rows(b);
            let dq = self.diag[b] - s;
            let d = 2 * dq;
            let (mut s0, mut s1) = (x[2 * b], x[2 * b + 1]);
            let up = r0[d + 2..].chunks_exact(2).zip(r1[d + 2..].chunks_exact(2));
            for (&j, (u0, u1)) in self.col[s + dq + 1..e].iter().zip(up) {
                let (xa, xb) = pair(x, j);
                s0 = s0 - u0[0] * xa - u0[1] * xb;
                s1 = s1 - u1[0] * xa - u1[1] * xb;
            }
            let x1 = s1 / r1[d + 1];
            x[2 * b + 1] = x1;
            x[2 * b] = (s0 - r0[d + 1] * x1) / r0[d];
        }
    }

    /// The two rows of values of block row `b`.
    fn rows(&self, b: usize) -> (&[f64], &[f64]) {
        let (s, e) = (self.ptr[b], self.ptr[b + 1]);
        self.val[4 * s..4 * e].split_at(2 * (e - s))
    }
}

/// The pair of unknowns of block column `j` (below the order, half of `x.len()`).
#[inline(always)]
fn pair(x: &[f64], j: u32) -> (f64, f64) {
    let p = 2 * j as usize;
    debug_assert!(p + 1 < x.len());
    // SAFETY: every block column of the pattern is below its order, so 2j + 1 < x.len().
    unsafe { (*x.get_unchecked(p), *x.get_unchecked(p + 1)) }
}

/// The largest |entry| of a row. Not `f64::max`: its NaN handling costs; a NaN never
/// compares greater.
fn abs_max(row: &[f64]) -> f64 {
    let mut m = 0.0f64;
    for &x in row {
        if x.abs() > m {
            m = x.abs();
        }
    }
    m
}

/// The reciprocal of a pivot that is finite and not small against its row.
fn accept_pivot(u: f64, row_max: f64) -> Option<f64> {
    (u.is_finite() && u.abs() > PIVOT_REL * row_max).then(|| 1.0 / u)
}

/// The multiplier of a lower entry, unless it is NaN or signals growth.
fn multiplier(a: f64, inv_pivot: f64) -> Option<f64> {
    let l = a * inv_pivot;
    (!l.is_nan() && l.abs() <= MAX_MULTIPLIER).then_some(l)
}

/// The final block rows above the block row being eliminated, and the scatter of its
/// columns.
struct Pivots<'a> {
    ptr: &'a [usize],
    col: &'a [u32],
    diag: &'a [usize],
    done: &'a [f64],
    inv: &'a [f64],
    pos: &'a [u32],
}

impl Pivots<'_> {
    /// Eliminates the lower block at position `q` of rows `r0`, `r1` with pivot block row
    /// `k`: the block becomes L's, and L(·, k)·U(k, ·) is subtracted past it. Errors with
    /// the row of a rejected multiplier.
    fn eliminate(&self, k: usize, q: usize, r0: &mut [f64], r1: &mut [f64]) -> Result<(), usize> {
        let (s, e) = (self.ptr[k], self.ptr[k + 1]);
        let len = e - s;
        let dq = self.diag[k] - s;
        let (u0, u1) = self.done[4 * s..4 * e].split_at(2 * len);
        let inv = [self.inv[2 * k], self.inv[2 * k + 1]];
        let u01 = u0[2 * dq + 1];
        let l0 = lower(r0, q, inv, u01).ok_or(0usize)?;
        let l1 = lower(r1, q, inv, u01).ok_or(1usize)?;
        let u = u0[2 * dq + 2..]
            .chunks_exact(2)
            .zip(u1[2 * dq + 2..].chunks_exact(2));
        let row_len = r0.len();
        let (r0, r1) = (r0.as_mut_ptr(), r1.as_mut_ptr());
        for (&j, (x0, x1)) in self.col[s + dq + 1..e].iter().zip(u) {
            debug_assert!((j as usize) < self.pos.len());
            // SAFETY: `j` is a block column, below the order, `pos.len()`.
            let p = 2 * unsafe { *self.pos.get_unchecked(j as usize) } as usize;
            // The symbolic pass makes every block column of U(k, ·) a column of this row
            // (the pattern is closed under fill), so `pos` holds its position, set for
            // this row: indexing without bounds checks keeps the loop to its loads,
            // products and stores.
            debug_assert!(p + 1 < row_len);
            let (x0a, x0b, x1a, x1b) = (x0[0], x0[1], x1[0], x1[1]);
            // SAFETY: p + 1 < row_len, the length of both rows, which do not overlap.
            unsafe {
                *r0.add(p) = *r0.add(p) - l0[0] * x0a - l0[1] * x1a;
                *r0.add(p + 1) = *r0.add(p + 1) - l0[0] * x0b - l0[1] * x1b;
                *r1.add(p) = *r1.add(p) - l1[0] * x0a - l1[1] * x1a;
                *r1.add(p + 1) = *r1.add(p + 1) - l1[0] * x0b - l1[1] * x1b;
            }
        }
        Ok(())
    }
}

/// The multipliers of a row's lower block (positions 2q, 2q + 1) with a pivot block
/// whose reciprocal pivots are `inv` and whose U entry right of its first pivot is `u01`,
/// written in place of the block.
fn lower(row: &mut [f64], q: usize, inv: [f64; 2], u01: f64) -> Option<[f64; 2]> {
    let l0 = multiplier(row[2 * q], inv[0])?;
    let l1 = multiplier(row[2 * q + 1] - l0 * u01, inv[1])?;
    row[2 * q] = l0;
    row[2 * q + 1] = l1;
    Some([l0, l1])
}

/// Row patterns of L (columns sorted): the reach of each row's lower entries in the
/// elimination tree, which is built as the rows are (the parent of a column is the first
/// row whose reach finds it without one).
fn row_patterns(n: usize, low_ptr: &[usize], low_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut l_ptr = Vec::with_capacity(n + 1);
    l_ptr.push(0);
    let mut l_idx = Vec::with_capacity(2 * low_idx.len());
    let mut parent = vec![NONE; n];
    let mut mark = vec![NONE; n];
    for k in 0..n {
        mark[k] = k;
        let start = l_idx.len();
        for &i0 in &low_idx[low_ptr[k]..low_ptr[k + 1]] {
            let mut i = i0;
            while mark[i] != k {
                mark[i] = k;
                l_idx.push(i);
                if parent[i] == NONE {
                    parent[i] = k;
                }
                i = parent[i];
            }
        }
        l_idx[start..].sort_unstable();
        l_ptr.push(l_idx.len());
    }
    (l_ptr, l_idx)
}

/// The transposed pattern (CSR of the columns) of a lower CSR pattern: for each j, the
/// rows k > j with an entry (k, j), ascending.
fn transpose(n: usize, l_ptr: &[usize], l_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut u_ptr = vec![0usize; n + 1];
    for &j in l_idx {
        u_ptr[j + 1] += 1;
    }
    for j in 0..n {
        u_ptr[j + 1] += u_ptr[j];
    }
    let mut next = u_ptr[..n].to_vec();
    let mut u_idx = vec![0usize; l_idx.len()];
    for k in 0..n {
        for &j in &l_idx[l_ptr[k]..l_ptr[k + 1]] {
            u_idx[next[j]] = k;
            next[j] += 1;
        }
    }
    (u_ptr, u_idx)
}

/// The block pattern of L + U by the elimination game (eliminating block k joins all its
/// later neighbours), as CSR with sorted columns: the plain reference the symbolic pass
/// is tested against.
#[cfg(test)]
pub(super) fn filled_by_elimination(
    low_ptr: &[usize],
    low_idx: &[usize],
) -> (Vec<usize>, Vec<u32>) {
    use std::collections::BTreeSet;
    let nb = low_ptr.len() - 1;
    let mut adj: Vec<BTreeSet<usize>> = (0..nb).map(|b| BTreeSet::from([b])).collect();
    for k in 0..nb {
        for &j in &low_idx[low_ptr[k]..low_ptr[k + 1]] {
            adj[k].insert(j);
            adj[j].insert(k);
        }
    }
    for k in 0..nb {
        let later: Vec<usize> = adj[k].range(k + 1..).copied().collect();
        for &a in &later {
            adj[a].extend(later.iter().copied());
        }
    }
    let mut ptr = vec![0];
    let mut col = Vec::new();
    for row in &adj {
        col.extend(row.iter().map(|&j| j as u32));
        ptr.push(col.len());
    }
    (ptr, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2×2-block test matrix on a block graph: every block dense with distinct,
    /// unsymmetric values, except `padded` blocks, whose second row and column are the
    /// identity's (a PV bus's |V|).
    struct Example {
        nb: usize,
        low_ptr: Vec<usize>,
        low_idx: Vec<usize>,
        /// Scalar entries (row, column, value).
        entries: Vec<(usize, usize, f64)>,
    }

    impl Example {
        fn new(nb: usize, edges: &[(usize, usize)], padded: &[usize]) -> Self {
            let mut low: Vec<Vec<usize>> = vec![Vec::new(); nb];
            for &(a, b) in edges {
                low[a.max(b)].push(a.min(b));
            }
            let low_ptr = std::iter::once(0)
                .chain(low.iter().scan(0, |n, row| {
                    *n += row.len();
                    Some(*n)
                }))
                .collect();
            let low_idx = low.concat();
            let mut entries = Vec::new();
            let mut block = |a: usize, b: usize, scale: f64| {
                for (h, g) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                    let (r, c) = (2 * a + h, 2 * b + g);
                    if (h == 1 && padded.contains(&a)) || (g == 1 && padded.contains(&b)) {
                        continue;
                    }
                    entries.push((r, c, scale * (1.0 + 0.1 * r as f64 - 0.05 * c as f64)));
                }
            };
            for b in 0..nb {
                block(b, b, 2.0);
            }
            for &(a, b) in edges {
                block(a, b, -1.0);
                block(b, a, -0.7);
            }
            for r in 0..2 * nb {
                let pad = r % 2 == 1 && padded.contains(&(r / 2));
                entries.push((r, r, if pad { 1.0 } else { 20.0 }));
            }
            Example {
                nb,
                low_ptr,
                low_idx,
                entries,
            }
        }

        /// Factors the matrix on its symbolic LU and checks that it solves A·x = A·x_true,
        /// with x = 0 on padded unknowns.
        fn assert_solves(&self) -> StaticLu {
            let mut lu = StaticLu::of_blocks(&self.low_ptr, &self.low_idx).unwrap();
            let mut a = vec![0.0; lu.nnz()];
            for &(r, c, v) in &self.entries {
                a[lu.slot(r, c).unwrap()] += v;
            }
            lu.factor(&a).unwrap();
            let n = 2 * self.nb;
            let pad: Vec<bool> = (0..n)
                .map(|r| r % 2 == 1 && !self.entries.iter().any(|e| e.0 == r && e.1 != r))
                .collect();
            let x_true: Vec<f64> = (0..n)
                .map(|i| if pad[i] { 0.0 } else { 0.5 + i as f64 * 0.3 })
                .collect();
            let mut x = vec![0.0; n];
            for &(r, c, v) in &self.entries {
                x[r] += v * x_true[c];
            }
            lu.solve(&mut x);
            for (i, (x, t)) in x.iter().zip(&x_true).enumerate() {
                assert!((x - t).abs() < 1e-12, "unknown {i}: {x} vs {t}");
            }
            lu
        }
    }

    /// A chain of blocks with a corner coupling, which fills the last block row and column.
    #[test]
    fn solves_with_fill_against_dense_product() {
        let edges: Vec<(usize, usize)> = (0..5).map(|b| (b, b + 1)).chain([(0, 5)]).collect();
        let ex = Example::new(6, &edges, &[]);
        let lu = ex.assert_solves();
        assert!(lu.nnz() > 4 * (6 + 2 * edges.len()), "the corner must fill");
    }

    /// Buses on a ring with a chord, some PV (padded): the factors solve the system and
    /// leave the padded unknowns at zero.
    #[test]
    fn padded_blocks_solve_against_dense_product() {
        let mut edges: Vec<(usize, usize)> = (0..7).map(|b| (b, (b + 1) % 7)).collect();
        edges.push((0, 3));
        Example::new(7, &edges, &[2, 5]).assert_solves();
        Example::new(7, &edges, &[0, 1, 6]).assert_solves();
    }

    /// The symbolic pass finds the fill of the elimination game, on graphs with and
    /// without fill, and its scalar pattern is the blocks' expansion.
    #[test]
    fn symbolic_equals_elimination_game() {
        let mut state = 12345u64;
        let mut next = |m: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize % m
        };
        for nb in [1, 2, 5, 17, 40] {
            let edges: Vec<(usize, usize)> = (0..2 * nb)
                .map(|_| (next(nb), next(nb)))
                .filter(|(a, b)| a != b)
                .collect();
            let ex = Example::new(nb, &edges, &[]);
            let lu = StaticLu::of_blocks(&ex.low_ptr, &ex.low_idx).unwrap();
            let (ptr, col) = filled_by_elimination(&ex.low_ptr, &ex.low_idx);
            assert_eq!(lu.blocks(), (&ptr[..], &col[..]), "{nb} blocks");
            let (rp, ci) = lu.pattern();
            for r in 0..2 * nb {
                for (p, &c) in ci.iter().enumerate().take(rp[r + 1]).skip(rp[r]) {
                    assert_eq!(lu.slot(r, c), Some(p));
                }
                assert_eq!(ci[lu.diag_slot(r)], r);
            }
        }
    }

    #[test]
    fn zero_pivot_is_rejected() {
        let mut lu = StaticLu::of_blocks(&[0, 0, 1], &[0]).unwrap();
        let mut a = vec![0.0; lu.nnz()];
        for r in 0..4 {
            a[lu.diag_slot(r)] = 1.0;
        }
        a[lu.diag_slot(2)] = 0.0;
        assert_eq!(lu.factor(&a), Err(2));
        a[lu.diag_slot(2)] = 1.0;
        assert_eq!(lu.factor(&a), Ok(()));
    }
}
