//! Constraint rows `a_i^T x >= b_i`: a contiguous band of spline
//! coefficients plus up to three scattered entries (two footholds and the
//! fallback's slack).
//!
//! A row of the planner touches only the `degree + 1` spline coefficients
//! nonzero at its time point, so the band is stored densely at its first
//! column and the dot product reads `x` contiguously; the few scattered
//! entries keep their column. Every active-set iteration scans all rows,
//! so this layout is the solver's hot loop.

/// Scattered entries per row at most.
pub const MAX_EXTRA: usize = 3;

/// Constraint rows `a_i^T x >= b_i` of band width `width`.
///
/// ## Memory allocation
/// [`SparseRows::with_capacity`] allocates every buffer; [`SparseRows::clear`]
/// and [`SparseRows::push`] never do.
#[derive(Debug, Clone)]
pub struct SparseRows {
    width: usize,
    n_rows: usize,
    first: Vec<usize>,
    band: Vec<f64>,
    ex_cols: Vec<usize>,
    ex_vals: Vec<f64>,
    ex_len: Vec<usize>,
    b: Vec<f64>,
}

impl SparseRows {
    /// Room for `max_rows` rows with bands of `width` entries.
    pub fn with_capacity(max_rows: usize, width: usize) -> Self {
        SparseRows {
            width,
            n_rows: 0,
            first: vec![0; max_rows],
            band: vec![0.0; max_rows * width],
            ex_cols: vec![0; max_rows * MAX_EXTRA],
            ex_vals: vec![0.0; max_rows * MAX_EXTRA],
            ex_len: vec![0; max_rows],
            b: vec![0.0; max_rows],
        }
    }

    /// Remove all rows (keeps the buffers).
    pub fn clear(&mut self) {
        self.n_rows = 0;
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.n_rows
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.n_rows == 0
    }

    /// Row capacity.
    pub fn capacity(&self) -> usize {
        self.b.len()
    }

    /// Band width.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Append `sign * (band . x[first..first+width] + sum extra) >= b`. A
    /// band shorter than the width is padded with zeros; exact zeros in
    /// `extra` are dropped. Returns the row index, or `None` when full.
    pub fn push(
        &mut self,
        first: usize,
        band: &[f64],
        sign: f64,
        extra: &[(usize, f64)],
        b: f64,
    ) -> Option<usize> {
        let i = self.n_rows;
        if i >= self.b.len() || band.len() > self.width {
            return None;
        }
        let w = self.width;
        let dst = &mut self.band[i * w..(i + 1) * w];
        for (k, d) in dst.iter_mut().enumerate() {
            *d = band.get(k).map_or(0.0, |v| sign * v);
        }
        self.first[i] = first;
        let mut len = 0;
        for &(c, v) in extra {
            if v == 0.0 {
                continue;
            }
            if len >= MAX_EXTRA {
                return None;
            }
            self.ex_cols[i * MAX_EXTRA + len] = c;
            self.ex_vals[i * MAX_EXTRA + len] = sign * v;
            len += 1;
        }
        self.ex_len[i] = len;
        self.b[i] = b;
        self.n_rows += 1;
        Some(i)
    }

    /// Right-hand side of row `i`.
    pub fn rhs(&self, i: usize) -> f64 {
        self.b[i]
    }

    /// Call `f(column, value)` for every stored entry of row `i` (band zeros
    /// included).
    #[inline]
    pub fn for_each(&self, i: usize, mut f: impl FnMut(usize, f64)) {
        let w = self.width;
        let first = self.first[i];
        for (k, &v) in self.band[i * w..(i + 1) * w].iter().enumerate() {
            f(first + k, v);
        }
        for k in 0..self.ex_len[i] {
            f(
                self.ex_cols[i * MAX_EXTRA + k],
                self.ex_vals[i * MAX_EXTRA + k],
            );
        }
    }

    /// `a_i^T x`.
    #[inline]
    pub fn dot(&self, i: usize, x: &[f64]) -> f64 {
        let w = self.width;
        let first = self.first[i];
        let band = &self.band[i * w..(i + 1) * w];
        let xs = &x[first..first + w];
        let mut s: f64 = band.iter().zip(xs).map(|(a, b)| a * b).sum();
        for k in 0..self.ex_len[i] {
            s += self.ex_vals[i * MAX_EXTRA + k] * x[self.ex_cols[i * MAX_EXTRA + k]];
        }
        s
    }

    /// Euclidean norm of row `i`.
    pub fn norm(&self, i: usize) -> f64 {
        let mut s = 0.0;
        self.for_each(i, |_, v| s += v * v);
        s.sqrt()
    }

    /// Largest violation `max(b_i - a_i^T x, 0)` over all rows.
    pub fn max_violation(&self, x: &[f64]) -> f64 {
        (0..self.n_rows)
            .map(|i| (self.b[i] - self.dot(i, x)).max(0.0))
            .fold(0.0, f64::max)
    }
}
