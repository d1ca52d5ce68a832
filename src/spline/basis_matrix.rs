//! Banded sparse map from spline coefficients to values at points.
use clarabel::algebra::CscMatrix;

/// Sparse linear map from the `n_cols` coefficients of a spline to one value
/// (or derivative) per evaluation point. Row `i` has `width = degree + 1`
/// structural entries in the consecutive columns `first(i)..first(i)+width`;
/// entries that happen to be zero (e.g. at the domain ends) stay structural,
/// so the pattern depends only on the points, never on values.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisMatrix {
    n_cols: usize,
    width: usize,
    first: Vec<usize>,
    values: Vec<f64>,
}

impl BasisMatrix {
    pub(super) fn from_parts(
        n_cols: usize,
        width: usize,
        first: Vec<usize>,
        values: Vec<f64>,
    ) -> Self {
        debug_assert_eq!(values.len(), first.len() * width);
        debug_assert!(first.iter().all(|f| f + width <= n_cols));
        Self {
            n_cols,
            width,
            first,
            values,
        }
    }

    /// Number of rows (evaluation points).
    pub fn n_rows(&self) -> usize {
        self.first.len()
    }

    /// Number of columns (spline coefficients).
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// Structural entries per row (`degree + 1`).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of structural nonzeros, `n_rows * width`.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Row `i`: its first column and its `width` values.
    ///
    /// # Panics
    /// If `i >= self.n_rows()`.
    pub fn row(&self, i: usize) -> (usize, &[f64]) {
        let w = self.width;
        (self.first[i], &self.values[i * w..(i + 1) * w])
    }

    /// `out = B coeffs`. Allocation-free.
    ///
    /// # Panics
    /// If `coeffs.len() != n_cols` or `out.len() != n_rows`.
    pub fn mul(&self, coeffs: &[f64], out: &mut [f64]) {
        assert_eq!(coeffs.len(), self.n_cols, "BasisMatrix::mul: coeffs length");
        assert_eq!(out.len(), self.n_rows(), "BasisMatrix::mul: out length");
        for (i, o) in out.iter_mut().enumerate() {
            let (f, v) = self.row(i);
            *o = v.iter().zip(&coeffs[f..]).map(|(a, c)| a * c).sum();
        }
    }

    /// `out += B^T v` (for gradients: pull a per-point sensitivity back onto
    /// the coefficients). Allocation-free.
    ///
    /// # Panics
    /// If `v.len() != n_rows` or `out.len() != n_cols`.
    pub fn mul_transpose_add(&self, v: &[f64], out: &mut [f64]) {
        assert_eq!(
            v.len(),
            self.n_rows(),
            "BasisMatrix::mul_transpose_add: v length"
        );
        assert_eq!(
            out.len(),
            self.n_cols,
            "BasisMatrix::mul_transpose_add: out length"
        );
        for (i, vi) in v.iter().enumerate() {
            let (f, vals) = self.row(i);
            for (o, a) in out[f..].iter_mut().zip(vals) {
                *o += a * vi;
            }
        }
    }

    /// Structural entries as `(row, col, value)`, row-major.
    pub fn to_triplets(&self) -> Vec<(usize, usize, f64)> {
        let mut t = Vec::with_capacity(self.nnz());
        for i in 0..self.n_rows() {
            let (f, v) = self.row(i);
            t.extend(v.iter().enumerate().map(|(j, &a)| (i, f + j, a)));
        }
        t
    }

    /// The same map as a compressed-sparse-column matrix with every
    /// structural entry kept (rows sorted within each column).
    pub fn to_csc(&self) -> CscMatrix<f64> {
        let (m, n) = (self.n_rows(), self.n_cols);
        let mut colptr = vec![0usize; n + 1];
        for &f in &self.first {
            for c in f..f + self.width {
                colptr[c + 1] += 1;
            }
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        let mut next = colptr.clone();
        let mut rowval = vec![0usize; self.nnz()];
        let mut nzval = vec![0.0; self.nnz()];
        // Rows are visited in increasing order, so each column stays sorted.
        for i in 0..m {
            let (f, v) = self.row(i);
            for (j, &a) in v.iter().enumerate() {
                let k = next[f + j];
                rowval[k] = i;
                nzval[k] = a;
                next[f + j] += 1;
            }
        }
        CscMatrix::new(m, n, colptr, rowval, nzval)
    }
}
