//! Sparse LU without pivoting, in a fixed elimination order, for a structurally
//! symmetric matrix (the Newton power-flow Jacobian numbered in AMD order of the bus graph).
//!
//! The symbolic pass computes the exact fill pattern once: the elimination tree, the row
//! patterns of L, and U with the transposed pattern, all in one row-wise (CSR) array with
//! sorted columns. For a matrix of dense blocks (the θ/|V| unknowns of a bus) it works on
//! the block graph and expands the result. Each numeric factorisation is an in-place
//! row-by-row (IKJ) elimination over that pattern, without allocation. A pivot that is small against its row, or a
//! large multiplier, is reported so the caller can fall back to a pivoting LU.

const NONE: usize = usize::MAX;

/// A pivot is rejected below this fraction of the largest entry of its original row.
const PIVOT_REL: f64 = 1e-6;
/// A multiplier |l_ik| above this signals element growth.
const MAX_MULTIPLIER: f64 = 1e6;

/// LU factors L (unit lower) and U sharing one CSR pattern. Column indices are 32-bit
/// (half the index traffic of the elimination); [`StaticLu::new`] refuses larger orders.
#[derive(Debug, Clone)]
pub(super) struct StaticLu {
    row_ptr: Vec<usize>,
    col_idx: Vec<u32>,
    /// Position of the diagonal in each row.
    diag: Vec<usize>,
    val: Vec<f64>,
    /// Reciprocal of each accepted pivot (multipliers are products, not quotients).
    inv_pivot: Vec<f64>,
    /// Scratch: position of each column within the row being eliminated.
    pos: Vec<u32>,
    /// Whether row i + 1 has the same columns as row i (the two rows of a PQ bus), for
    /// the first row of each such pair.
    twin: Vec<bool>,
}

impl StaticLu {
    /// Symbolic factorisation of the n×n pattern given as CSR rows (any order, duplicates
    /// allowed); the pattern is symmetrised and the diagonal added. `None` when `n` does
    /// not fit the 32-bit column indices.
    #[cfg(test)]
    pub(super) fn new(n: usize, row_ptr: &[usize], col_idx: &[usize]) -> Option<Self> {
        let (low_ptr, low_idx) = lower_adjacency(n, row_ptr, col_idx);
        let mut lu = Self::of_blocks(&vec![1; n], &low_ptr, &low_idx)?;
        lu.twin = twin_rows(&lu.row_ptr, &lu.col_idx);
        Some(lu)
    }

    /// Symbolic factorisation of a matrix of dense blocks: block `b` (in elimination
    /// order) holds `size[b]` (1 or 2) consecutive unknowns, and the blocks are coupled
    /// as the lower block pattern says (CSR: for each block row k, the blocks j < k it is
    /// coupled to, in any order, duplicates allowed; the upper part is its transpose and
    /// the diagonal is added). The fill is found on the block graph and expanded to the
    /// unknowns: the pattern [`StaticLu::new`] finds on the expanded matrix, for less
    /// work. The rows of a block share their columns. `None` for a block of another size,
    /// or when the unknowns do not fit the 32-bit column indices.
    pub(super) fn of_blocks(size: &[u8], low_ptr: &[usize], low_idx: &[usize]) -> Option<Self> {
        let nb = size.len();
        if size.iter().any(|&s| !(1..=2).contains(&s)) {
            return None;
        }
        let mut first = Vec::with_capacity(nb + 1);
        first.push(0usize);
        for &s in size {
            first.push(first[first.len() - 1] + usize::from(s));
        }
        let n = first[nb];
        u32::try_from(n + 1).ok()?;
        let (l_ptr, l_idx) = row_patterns(nb, low_ptr, low_idx);
        let (u_ptr, u_idx) = transpose(nb, &l_ptr, &l_idx);
        // Each block row's columns once (L's blocks, its own, U's: sorted), copied to its
        // second row. Two columns are written per block and the cursor moves by its size:
        // one spare entry at the end takes a last block's second write.
        let mut rp = Vec::with_capacity(n + 1);
        rp.push(0usize);
        let mut diag = Vec::with_capacity(n);
        let mut ci = vec![0u32; expanded_len(size, &l_ptr, &l_idx) + 1];
        let put = |ci: &mut [u32], p: &mut usize, j: usize| {
            // In range: n + 1 fits u32 (checked above).
            ci[*p] = first[j] as u32;
            ci[*p + 1] = first[j] as u32 + 1;
            *p += usize::from(size[j]);
        };
        for b in 0..nb {
            let start = rp[rp.len() - 1];
            let mut p = start;
            for &j in &l_idx[l_ptr[b]..l_ptr[b + 1]] {
                put(&mut ci, &mut p, j);
            }
            let n_low = p - start;
            put(&mut ci, &mut p, b);
            for &j in &u_idx[u_ptr[b]..u_ptr[b + 1]] {
                put(&mut ci, &mut p, j);
            }
            let len = p - start;
            diag.push(start + n_low);
            rp.push(p);
            if size[b] == 2 {
                ci.copy_within(start..p, p);
                diag.push(p + n_low + 1);
                rp.push(p + len);
            }
        }
        ci.truncate(rp[n]);
        let mut twin = vec![false; n];
        for b in (0..nb).filter(|&b| size[b] == 2) {
            twin[first[b]] = true;
        }
        Some(Self::with_pattern(rp, ci, diag, twin))
    }

    /// The factors on a pattern, with sorted columns, the diagonal at `diag` and the
    /// `twin` rows marked.
    fn with_pattern(
        row_ptr: Vec<usize>,
        col_idx: Vec<u32>,
        diag: Vec<usize>,
        twin: Vec<bool>,
    ) -> Self {
        let (n, nnz) = (diag.len(), col_idx.len());
        StaticLu {
            twin,
            row_ptr,
            col_idx,
            diag,
            val: vec![0.0; nnz + 1],
            inv_pivot: vec![0.0; n],
            pos: vec![0; n],
        }
    }

    /// Number of stored entries of L + U.
    pub(super) fn nnz(&self) -> usize {
        self.col_idx.len()
    }

    /// The CSR pattern (row pointers, column indices).
    pub(super) fn pattern(&self) -> (&[usize], &[u32]) {
        (&self.row_ptr, &self.col_idx)
    }

    /// Value position of entry (r, c), if it is in the pattern.
    pub(super) fn slot(&self, r: usize, c: usize) -> Option<usize> {
        let (s, e) = (self.row_ptr[r], self.row_ptr[r + 1]);
        let c = u32::try_from(c).ok()?;
        self.col_idx[s..e].binary_search(&c).ok().map(|p| s + p)
    }

    /// Factors the matrix whose values (on this pattern, zero at fill positions) are `a`.
    /// Errors with the row of a rejected pivot or multiplier.
    #[cfg(test)]
    pub(super) fn factor(&mut self, a: &[f64]) -> Result<(), usize> {
        self.val[..a.len()].copy_from_slice(a);
        self.factor_in_place()
    }

    /// The values on this pattern: the matrix's before [`StaticLu::factor_in_place`]
    /// (zero at fill positions), L's and U's after; then one spare value, for writes that
    /// belong nowhere (never read).
    pub(super) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.val
    }

    /// Factors the matrix held in [`StaticLu::values_mut`] in place. Errors with the row
    /// of a rejected pivot or multiplier (the values are then spoilt).
    pub(super) fn factor_in_place(&mut self) -> Result<(), usize> {
        let mut i = 0;
        while i < self.diag.len() {
            if self.twin[i] {
                self.factor_rows::<2>(i)?;
                i += 2;
            } else {
                self.factor_rows::<1>(i)?;
                i += 1;
            }
        }
        Ok(())
    }

    /// Eliminates rows i..i + R (R = 2 for twin rows, which share their columns) with the
    /// final rows above them, in place through `pos`: one scatter of positions, and each
    /// loaded U entry updates every row. The arithmetic is row i's and row i + 1's own,
    /// in the order of a row-by-row elimination.
    fn factor_rows<const R: usize>(&mut self, i: usize) -> Result<(), usize> {
        let (start, len) = (self.row_ptr[i], self.row_ptr[i + 1] - self.row_ptr[i]);
        let vals: [&[f64]; R] = std::array::from_fn(|r| {
            let at = start + r * len;
            &self.val[at..at + len]
        });
        let mut row_max = [0.0f64; R];
        for (q, &c) in self.col_idx[start..start + len].iter().enumerate() {
            self.pos[c as usize] = q as u32;
            for (row, m) in vals.iter().zip(&mut row_max) {
                // Not `f64::max`: its NaN handling costs; a NaN never compares greater.
                if row[q].abs() > *m {
                    *m = row[q].abs();
                }
            }
        }
        let n_low = self.diag[i] - start;
        let (e, rest) = self.split_at(start);
        let mut rows: [&mut [f64]; R] = split_rows(&mut rest[..R * len], len);
        let cols = &e.ci[start..start + len];
        let mut q = 0;
        while q < n_low {
            let k = cols[q] as usize;
            if e.twin[k] && q + 1 < n_low && cols[q + 1] as usize == k + 1 {
                e.by_pivot_pair(k, &mut rows, q).ok_or(i)?;
                q += 2;
            } else {
                e.by_pivot(k, e.inv[k], &mut rows, q).ok_or(i)?;
                q += 1;
            }
        }
        let inv_i = accept_pivot(rows[0][n_low], row_max[0]).ok_or(i)?;
        if R == 2 {
            // Row i + 1 has column i left in its lower part: row i, now final.
            let (e, rest) = self.split_at(start + len);
            let mut second = [&mut rest[..len]];
            e.by_pivot(i, inv_i, &mut second, n_low).ok_or(i + 1)?;
            let inv_next = accept_pivot(second[0][n_low + 1], row_max[1]).ok_or(i + 1)?;
            self.inv_pivot[i + 1] = inv_next;
        }
        self.inv_pivot[i] = inv_i;
        Ok(())
    }

    /// The final rows before value position `at`, to eliminate with, and the values from
    /// `at` on.
    fn split_at(&mut self, at: usize) -> (Elim<'_>, &mut [f64]) {
        let (done, rest) = self.val.split_at_mut(at);
        let e = Elim {
            rp: &self.row_ptr,
            ci: &self.col_idx,
            dg: &self.diag,
            done,
            pos: &self.pos,
            inv: &self.inv_pivot,
            twin: &self.twin,
        };
        (e, rest)
    }

    /// Solves L·U·x = b in place (after a successful [`StaticLu::factor_in_place`]).
    pub(super) fn solve(&self, b: &mut [f64]) {
        let (rp, ci, dg, val) = (&self.row_ptr, &self.col_idx, &self.diag, &self.val);
        let n = dg.len();
        assert_eq!(b.len(), n);
        // The b entry of column c; every column of the pattern is below its order n.
        let at = |b: &[f64], c: u32| {
            debug_assert!((c as usize) < n);
            // SAFETY: c < n = b.len().
            unsafe { *b.get_unchecked(c as usize) }
        };
        // Twin rows share their lower columns but the last of the second row's (column
        // i): one pass for both, each sum in the order of its own row.
        let mut i = 0;
        while i < n {
            let (a, nl) = (rp[i], dg[i] - rp[i]);
            let cols = &ci[a..a + nl];
            if self.twin[i] {
                let (r0, r1) = (&val[a..a + nl], &val[rp[i + 1]..rp[i + 1] + nl]);
                let (mut s0, mut s1) = (b[i], b[i + 1]);
                for ((&c, &v0), &v1) in cols.iter().zip(r0).zip(r1) {
                    let x = at(b, c);
                    s0 -= v0 * x;
                    s1 -= v1 * x;
                }
                b[i] = s0;
                b[i + 1] = s1 - val[rp[i + 1] + nl] * s0;
                i += 2;
            } else {
                let mut s = b[i];
                for (&v, &c) in val[a..a + nl].iter().zip(cols) {
                    s -= v * at(b, c);
                }
                b[i] = s;
                i += 1;
            }
        }
        // Backwards, twin rows again in one pass over the columns past both (the first
        // row's term in column i + 1 is taken last, once that unknown is known).
        let mut end = n;
        while end > 0 {
            let i = end - 1;
            if i > 0 && self.twin[i - 1] {
                let u1 = dg[i] + 1..rp[i + 1];
                let u0 = dg[i - 1] + 2..rp[i];
                let (mut s0, mut s1) = (b[i - 1], b[i]);
                for ((&c, &v0), &v1) in ci[u1.clone()].iter().zip(&val[u0]).zip(&val[u1]) {
                    let x = at(b, c);
                    s0 -= v0 * x;
                    s1 -= v1 * x;
                }
                let x1 = s1 / val[dg[i]];
                b[i] = x1;
                b[i - 1] = (s0 - val[dg[i - 1] + 1] * x1) / val[dg[i - 1]];
                end -= 2;
            } else {
                let mut s = b[i];
                let u = dg[i] + 1..rp[i + 1];
                for (&v, &c) in val[u.clone()].iter().zip(&ci[u]) {
                    s -= v * at(b, c);
                }
                b[i] = s / val[dg[i]];
                end -= 1;
            }
        }
    }
}

/// `R` consecutive rows of `len` entries each.
fn split_rows<const R: usize>(vals: &mut [f64], len: usize) -> [&mut [f64]; R] {
    let mut it = vals.chunks_exact_mut(len);
    std::array::from_fn(|_| it.next().unwrap_or_default())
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

/// The final rows above the rows being eliminated, and the scatter of their columns.
#[derive(Clone, Copy)]
struct Elim<'a> {
    rp: &'a [usize],
    ci: &'a [u32],
    dg: &'a [usize],
    done: &'a [f64],
    pos: &'a [u32],
    inv: &'a [f64],
    twin: &'a [bool],
}

impl Elim<'_> {
    /// Where column `c` of a pivot row's U part sits in the row being eliminated.
    ///
    /// The symbolic pass makes every column of U(k, ·), for k in a row's lower pattern, a
    /// column of that row (the pattern is closed under fill), so `pos` holds its position,
    /// set for this row: indexing without bounds checks keeps the elimination's inner
    /// loops to their loads, products and stores.
    #[inline(always)]
    fn at(&self, c: u32, row_len: usize) -> usize {
        debug_assert!((c as usize) < self.pos.len());
        // SAFETY: `c` is a column of the pattern, less than its order, `pos.len()`.
        let p = unsafe { *self.pos.get_unchecked(c as usize) } as usize;
        debug_assert!(p < row_len);
        p
    }

    /// Subtracts `l` times U(k, ·) from `u_from` on (the first U entry is column k + 1).
    fn sub_row(&self, k: usize, u_from: usize, l: f64, row: &mut [f64]) {
        let u = self.dg[k] + 1 + u_from..self.rp[k + 1];
        let len = row.len();
        for (&c, &ukc) in self.ci[u.clone()].iter().zip(&self.done[u]) {
            let p = self.at(c, len);
            // SAFETY: `p < row.len()` ([`Elim::at`]).
            unsafe { *row.get_unchecked_mut(p) -= l * ukc };
        }
    }

    /// Eliminates column k (lower position q) of each row with pivot row k, whose
    /// reciprocal pivot is `inv_k`.
    fn by_pivot<const R: usize>(
        &self,
        k: usize,
        inv_k: f64,
        rows: &mut [&mut [f64]; R],
        q: usize,
    ) -> Option<()> {
        let mut l = [0.0; R];
        for (row, l) in rows.iter_mut().zip(&mut l) {
            *l = multiplier(row[q], inv_k)?;
            row[q] = *l;
        }
        if l.contains(&0.0) {
            for (row, &l) in rows.iter_mut().zip(&l).filter(|(_, &l)| l != 0.0) {
                self.sub_row(k, 0, l, row);
            }
            return Some(());
        }
        let u = self.dg[k] + 1..self.rp[k + 1];
        let len = rows[0].len();
        for (&c, &ukc) in self.ci[u.clone()].iter().zip(&self.done[u]) {
            let p = self.at(c, len);
            for (row, &l) in rows.iter_mut().zip(&l) {
                // SAFETY: `p < len`, the length of every row ([`Elim::at`]).
                unsafe { *row.get_unchecked_mut(p) -= l * ukc };
            }
        }
        Some(())
    }

    /// Eliminates columns k and k + 1 (lower positions q, q + 1) of each row with the
    /// twin pivot rows k and k + 1, whose U parts past column k + 1 share their columns.
    fn by_pivot_pair<const R: usize>(
        &self,
        k: usize,
        rows: &mut [&mut [f64]; R],
        q: usize,
    ) -> Option<()> {
        let (mut l0, mut l1) = ([0.0; R], [0.0; R]);
        let u01 = self.done[self.dg[k] + 1];
        for ((row, l0), l1) in rows.iter_mut().zip(&mut l0).zip(&mut l1) {
            *l0 = multiplier(row[q], self.inv[k])?;
            row[q] = *l0;
            if *l0 != 0.0 {
                row[q + 1] -= *l0 * u01;
            }
            *l1 = multiplier(row[q + 1], self.inv[k + 1])?;
            row[q + 1] = *l1;
        }
        if l0.contains(&0.0) || l1.contains(&0.0) {
            for ((row, &l0), &l1) in rows.iter_mut().zip(&l0).zip(&l1) {
                if l0 != 0.0 {
                    self.sub_row(k, 1, l0, row);
                }
                if l1 != 0.0 {
                    self.sub_row(k + 1, 0, l1, row);
                }
            }
            return Some(());
        }
        let (u0, u1) = (self.dg[k] + 2, self.dg[k + 1] + 1);
        let m = self.rp[k + 2] - u1;
        let cols = &self.ci[u1..u1 + m];
        let (a0, a1) = (&self.done[u0..u0 + m], &self.done[u1..u1 + m]);
        let len = rows[0].len();
        for ((&c, &x0), &x1) in cols.iter().zip(a0).zip(a1) {
            let p = self.at(c, len);
            for ((row, &l0), &l1) in rows.iter_mut().zip(&l0).zip(&l1) {
                // SAFETY: `p < len`, the length of every row ([`Elim::at`]).
                let x = unsafe { row.get_unchecked_mut(p) };
                *x = *x - l0 * x0 - l1 * x1;
            }
        }
        Some(())
    }
}

/// For each row, whether it starts a pair of consecutive rows with the same columns
/// (pairs do not overlap: a row is in at most one).
#[cfg(test)]
fn twin_rows(rp: &[usize], ci: &[u32]) -> Vec<bool> {
    let n = rp.len() - 1;
    let mut twin = vec![false; n];
    let mut i = 0;
    while i + 1 < n {
        if ci[rp[i]..rp[i + 1]] == ci[rp[i + 1]..rp[i + 2]] {
            twin[i] = true;
            i += 2;
        } else {
            i += 1;
        }
    }
    twin
}

/// For each row k, the columns i < k of the symmetrised pattern (CSR, may repeat).
#[cfg(test)]
fn lower_adjacency(n: usize, row_ptr: &[usize], col_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut low: Vec<Vec<usize>> = vec![Vec::new(); n];
    for r in 0..n {
        for &c in &col_idx[row_ptr[r]..row_ptr[r + 1]] {
            if c != r {
                low[r.max(c)].push(r.min(c));
            }
        }
    }
    let mut ptr = vec![0];
    for row in &low {
        ptr.push(ptr[ptr.len() - 1] + row.len());
    }
    (ptr, low.concat())
}

/// Entries of the expanded pattern of a block pattern with lower part (`l_ptr`, `l_idx`):
/// each lower block (k, j) and its transpose hold size[k]·size[j] entries, and each
/// diagonal block size[b]².
fn expanded_len(size: &[u8], l_ptr: &[usize], l_idx: &[usize]) -> usize {
    let mut len = 0;
    for k in 0..size.len() {
        let sk = usize::from(size[k]);
        let low: usize = l_idx[l_ptr[k]..l_ptr[k + 1]]
            .iter()
            .map(|&j| usize::from(size[j]))
            .sum();
        len += sk * (2 * low + sk);
    }
    len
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A = tridiagonal plus a corner coupling (fill in the last row/column), unsymmetric values.
    fn example() -> (usize, Vec<Vec<(usize, f64)>>) {
        let n = 6;
        let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for i in 0..n {
            rows[i].push((i, 4.0 + i as f64));
            if i + 1 < n {
                rows[i].push((i + 1, -1.0 - 0.1 * i as f64));
                rows[i + 1].push((i, -0.5));
            }
        }
        rows[0].push((n - 1, 0.7));
        rows[n - 1].push((0, -0.3));
        (n, rows)
    }

    #[test]
    fn solves_with_fill_against_dense_product() {
        let (n, rows) = example();
        let (rp, ci) = csr(&rows);
        let mut lu = StaticLu::new(n, &rp, &ci).unwrap();
        assert!(lu.nnz() > ci.len(), "the corner coupling must create fill");
        let x_true: Vec<f64> = (0..n).map(|i| 1.0 + i as f64 * 0.25).collect();
        assert_solves(&mut lu, &rows, &x_true);
    }

    /// Buses on a ring with a chord, PQ (two unknowns) or PV (one), like the Jacobian: the
    /// twin-row elimination solves it and detects the pairs.
    #[test]
    fn twin_rows_solve_against_dense_product() {
        let vars: [usize; 7] = [2, 2, 1, 2, 2, 1, 2];
        let first: Vec<usize> = vars
            .iter()
            .scan(0, |acc, &v| {
                *acc += v;
                Some(*acc - v)
            })
            .collect();
        let n: usize = vars.iter().sum();
        let nb = vars.len();
        let mut edges: Vec<(usize, usize)> = (0..nb).map(|b| (b, (b + 1) % nb)).collect();
        edges.push((0, 3));
        let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut add = |a: usize, b: usize, scale: f64| {
            for r in first[a]..first[a] + vars[a] {
                for c in first[b]..first[b] + vars[b] {
                    rows[r].push((c, scale * (1.0 + 0.1 * r as f64 - 0.05 * c as f64)));
                }
            }
        };
        for b in 0..nb {
            add(b, b, 2.0);
        }
        for &(a, b) in &edges {
            add(a, b, -1.0);
            add(b, a, -0.7);
        }
        for (r, row) in rows.iter_mut().enumerate() {
            row.push((r, 20.0));
        }
        let (rp, ci) = csr(&rows);
        let mut lu = StaticLu::new(n, &rp, &ci).unwrap();
        assert!(lu.twin.iter().filter(|&&t| t).count() >= 4, "{:?}", lu.twin);
        let x_true: Vec<f64> = (0..n).map(|i| 0.5 + i as f64 * 0.3).collect();
        assert_solves(&mut lu, &rows, &x_true);
    }

    /// The CSR pattern of `rows` of (column, value).
    fn csr(rows: &[Vec<(usize, f64)>]) -> (Vec<usize>, Vec<usize>) {
        let mut rp = vec![0];
        let mut ci = Vec::new();
        for r in rows {
            ci.extend(r.iter().map(|e| e.0));
            rp.push(ci.len());
        }
        (rp, ci)
    }

    /// Factors `rows` on `lu`'s pattern and checks that it solves `A·x = A·x_true`.
    fn assert_solves(lu: &mut StaticLu, rows: &[Vec<(usize, f64)>], x_true: &[f64]) {
        let mut a = vec![0.0; lu.nnz()];
        for (r, row) in rows.iter().enumerate() {
            for &(c, v) in row {
                a[lu.slot(r, c).unwrap()] += v;
            }
        }
        lu.factor(&a).unwrap();
        let mut b: Vec<f64> = rows
            .iter()
            .map(|row| row.iter().map(|&(c, v)| v * x_true[c]).sum())
            .collect();
        lu.solve(&mut b);
        for (x, t) in b.iter().zip(x_true) {
            assert!((x - t).abs() < 1e-12, "{x} vs {t}");
        }
    }

    #[test]
    fn zero_pivot_is_rejected() {
        let rp = [0, 2, 4];
        let ci = [0, 1, 0, 1];
        let mut lu = StaticLu::new(2, &rp, &ci).unwrap();
        let mut a = vec![0.0; lu.nnz()];
        a[lu.slot(0, 1).unwrap()] = 1.0;
        a[lu.slot(1, 0).unwrap()] = 1.0;
        assert_eq!(lu.factor(&a), Err(0));
    }
}
