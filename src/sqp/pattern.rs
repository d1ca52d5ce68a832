//! Sparsity patterns in compressed sparse column (CSC) form, the layout of
//! every matrix the SQP exchanges with a [`Problem`](super::Problem): the
//! constraint Jacobian (m x n), the lower triangle of the Lagrangian
//! Hessian (n x n) and the residual Jacobian (nr x n). Values travel as a
//! plain `&[f64]` in the pattern's order: column by column, rows increasing
//! within a column (CasADi's and clarabel's order). A dense pattern's order
//! is therefore the column-major dense layout.
use thiserror::Error;

/// Why a pattern was rejected.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("pattern entry ({row}, {col}): {reason}")]
pub struct PatternError {
    /// Row of the offending entry (or 0 for a malformed column pointer).
    pub row: usize,
    /// Column of the offending entry.
    pub col: usize,
    /// What is wrong.
    pub reason: &'static str,
}

/// Structural nonzeros of an `nrows x ncols` matrix in CSC form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CscPattern {
    nrows: usize,
    ncols: usize,
    colptr: Vec<usize>,
    rowval: Vec<usize>,
}

impl CscPattern {
    /// A pattern from CSC arrays: `colptr` (length `ncols + 1`, starting at
    /// 0, nondecreasing, ending at `rowval.len()`) and `rowval` (strictly
    /// increasing row indices below `nrows` within each column).
    pub fn new(
        nrows: usize,
        ncols: usize,
        colptr: Vec<usize>,
        rowval: Vec<usize>,
    ) -> Result<Self, PatternError> {
        let bad = |row, col, reason| Err(PatternError { row, col, reason });
        if colptr.len() != ncols + 1 || colptr[0] != 0 || colptr[ncols] != rowval.len() {
            return bad(0, 0, "colptr must have ncols + 1 entries from 0 to nnz");
        }
        for j in 0..ncols {
            if colptr[j] > colptr[j + 1] {
                return bad(0, j, "colptr decreases");
            }
            let col = &rowval[colptr[j]..colptr[j + 1]];
            for (k, &i) in col.iter().enumerate() {
                if i >= nrows {
                    return bad(i, j, "row index outside the matrix");
                }
                if k > 0 && col[k - 1] >= i {
                    return bad(i, j, "rows not strictly increasing in the column");
                }
            }
        }
        Ok(CscPattern {
            nrows,
            ncols,
            colptr,
            rowval,
        })
    }

    /// A pattern from `(row, col)` entries in any order; duplicates merge.
    pub fn from_entries(
        nrows: usize,
        ncols: usize,
        entries: &[(usize, usize)],
    ) -> Result<Self, PatternError> {
        if let Some(&(row, col)) = entries.iter().find(|(i, j)| *i >= nrows || *j >= ncols) {
            return Err(PatternError {
                row,
                col,
                reason: "lies outside the matrix",
            });
        }
        let mut e: Vec<(usize, usize)> = entries.iter().map(|&(i, j)| (j, i)).collect();
        e.sort_unstable();
        e.dedup();
        let mut colptr = vec![0; ncols + 1];
        for &(j, _) in &e {
            colptr[j + 1] += 1;
        }
        for j in 0..ncols {
            colptr[j + 1] += colptr[j];
        }
        let rowval = e.into_iter().map(|(_, i)| i).collect();
        Ok(CscPattern {
            nrows,
            ncols,
            colptr,
            rowval,
        })
    }

    /// Every entry of an `nrows x ncols` matrix (values in column-major order).
    pub fn dense(nrows: usize, ncols: usize) -> Self {
        let colptr = (0..=ncols).map(|j| j * nrows).collect();
        let rowval = (0..ncols).flat_map(|_| 0..nrows).collect();
        CscPattern {
            nrows,
            ncols,
            colptr,
            rowval,
        }
    }

    /// The lower triangle (with the diagonal) of a dense `n x n` matrix.
    pub fn dense_lower(n: usize) -> Self {
        let mut colptr = vec![0; n + 1];
        let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
        for j in 0..n {
            rowval.extend(j..n);
            colptr[j + 1] = rowval.len();
        }
        CscPattern {
            nrows: n,
            ncols: n,
            colptr,
            rowval,
        }
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Number of structural nonzeros.
    pub fn nnz(&self) -> usize {
        self.rowval.len()
    }
    /// Column pointers (length `ncols + 1`).
    pub fn colptr(&self) -> &[usize] {
        &self.colptr
    }
    /// Row index of each nonzero.
    pub fn rowval(&self) -> &[usize] {
        &self.rowval
    }
    /// Index range of column `j`'s nonzeros.
    pub fn col(&self, j: usize) -> std::ops::Range<usize> {
        self.colptr[j]..self.colptr[j + 1]
    }
    /// Position of entry `(i, j)` among the nonzeros, if structural.
    pub fn find(&self, i: usize, j: usize) -> Option<usize> {
        let r = self.col(j);
        let s = r.start;
        self.rowval[r].binary_search(&i).ok().map(|k| s + k)
    }
    /// First entry above the diagonal, if any (a lower-triangle pattern has none).
    pub fn first_above_diagonal(&self) -> Option<(usize, usize)> {
        (0..self.ncols).find_map(|j| {
            self.col(j)
                .map(|k| self.rowval[k])
                .find(|&i| i < j)
                .map(|i| (i, j))
        })
    }
    /// Every nonzero as `(row, col, position)`.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        (0..self.ncols).flat_map(move |j| self.col(j).map(move |k| (self.rowval[k], j, k)))
    }

    /// `y += A x` for values `v` in this pattern.
    pub fn mul_add(&self, v: &[f64], x: &[f64], y: &mut [f64]) {
        for j in 0..self.ncols {
            let xj = x[j];
            if xj != 0.0 {
                for k in self.col(j) {
                    y[self.rowval[k]] += v[k] * xj;
                }
            }
        }
    }

    /// `y[j] += (A^T x)[j]` for values `v` in this pattern.
    pub fn tmul_add(&self, v: &[f64], x: &[f64], y: &mut [f64]) {
        for j in 0..self.ncols {
            let mut s = 0.0;
            for k in self.col(j) {
                s += v[k] * x[self.rowval[k]];
            }
            y[j] += s;
        }
    }

    /// `x^T A x` for a symmetric matrix stored as one triangle (either) in
    /// this pattern.
    pub fn sym_quad(&self, v: &[f64], x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (i, j, k) in self.entries() {
            let t = v[k] * x[i] * x[j];
            s += if i == j { t } else { 2.0 * t };
        }
        s
    }

    /// The transposed pattern and, for each of its nonzeros, the position of
    /// the same entry in `self` (so `vt[k] = v[map[k]]`).
    pub fn transpose(&self) -> (CscPattern, Vec<usize>) {
        let mut colptr = vec![0; self.nrows + 1];
        for &i in &self.rowval {
            colptr[i + 1] += 1;
        }
        for i in 0..self.nrows {
            colptr[i + 1] += colptr[i];
        }
        let mut next = colptr.clone();
        let mut rowval = vec![0; self.nnz()];
        let mut map = vec![0; self.nnz()];
        for (i, j, k) in self.entries() {
            let p = next[i];
            rowval[p] = j;
            map[p] = k;
            next[i] += 1;
        }
        (
            CscPattern {
                nrows: self.ncols,
                ncols: self.nrows,
                colptr,
                rowval,
            },
            map,
        )
    }
}

/// Row-wise view of a CSC pattern (compressed rows): for each row, its
/// columns and the positions of those entries in the CSC values.
#[derive(Debug, Clone)]
pub struct RowView {
    /// Row pointers (length `nrows + 1`).
    pub ptr: Vec<usize>,
    /// Column of each entry.
    pub col: Vec<usize>,
    /// Position of each entry in the CSC values.
    pub pos: Vec<usize>,
}

impl RowView {
    /// Build the view of `p`.
    pub fn new(p: &CscPattern) -> Self {
        let (t, pos) = p.transpose();
        RowView {
            ptr: t.colptr,
            col: t.rowval,
            pos,
        }
    }
    /// Entry range of row `i`.
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.ptr[i]..self.ptr[i + 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_sort_and_merge_and_products_match_dense() {
        let p = CscPattern::from_entries(3, 2, &[(2, 1), (0, 0), (1, 1), (2, 1)]).unwrap();
        assert_eq!(p.colptr(), &[0, 1, 3]);
        assert_eq!(p.rowval(), &[0, 1, 2]);
        assert_eq!(p.find(2, 1), Some(2));
        assert_eq!(p.find(1, 0), None);
        let v = [1.0, 2.0, 3.0];
        let mut y = [0.0; 3];
        p.mul_add(&v, &[1.0, 10.0], &mut y);
        assert_eq!(y, [1.0, 20.0, 30.0]);
        let mut z = [0.0; 2];
        p.tmul_add(&v, &[1.0, 1.0, 1.0], &mut z);
        assert_eq!(z, [1.0, 5.0]);
        let (t, map) = p.transpose();
        assert_eq!((t.nrows(), t.ncols()), (2, 3));
        assert_eq!(t.find(1, 2).map(|k| map[k]), Some(2));
        assert!(CscPattern::from_entries(3, 2, &[(3, 0)]).is_err());
        assert!(CscPattern::new(2, 1, vec![0, 2], vec![1, 0]).is_err());
    }

    #[test]
    fn dense_patterns_are_column_major_and_lower() {
        let d = CscPattern::dense(2, 3);
        assert_eq!(d.find(1, 2), Some(1 + 2 * 2));
        let l = CscPattern::dense_lower(3);
        assert_eq!(l.nnz(), 6);
        assert_eq!(l.first_above_diagonal(), None);
        assert_eq!(d.first_above_diagonal(), Some((0, 1)));
        // x^T A x with A = [[2, 1], [1, 3]] stored lower.
        let a = CscPattern::dense_lower(2);
        assert_eq!(a.sym_quad(&[2.0, 1.0, 3.0], &[1.0, -2.0]), 2.0 - 4.0 + 12.0);
        let r = RowView::new(&d);
        assert_eq!(
            r.row(1).map(|e| r.col[e]).collect::<Vec<_>>(),
            vec![0, 1, 2]
        );
    }
}
