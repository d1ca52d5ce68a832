//! The Goldfarb-Idnani factorisation of the working set: with `P = L L^T`
//! and `N` the working set's constraint normals (columns),
//! `L^-1 N = Q [R; 0]`, kept as `J = L^-T Q` (n x n) and `R` (upper
//! triangular, q x q). Then `J^T N = [R; 0]`, `P^-1 = J J^T`, the primal
//! step direction for a new normal `n_p` is `z = J_2 J_2^T n_p` and the dual
//! one `r = R^-1 J_1^T n_p`. Adding or removing a normal is a sequence of
//! Givens rotations (O(n^2)), which keeps `J` numerically orthogonal in the
//! `P` metric: no refactorisation from scratch.
//!
//! ## Memory allocation
//! [`Factor::new`] allocates `J`, `R` and the working-set arrays for up to
//! `cap` variables; nothing else allocates. A problem of `n <= cap`
//! variables uses the first `n * n` entries (row stride `n`).

/// Working-set factorisation (see the module doc).
#[derive(Debug, Clone)]
pub struct Factor {
    /// Variables of the current problem (`<= cap`).
    n: usize,
    /// Row `i` holds column `i` of `J` (so `J[k][i] = jt[i * n + k]`).
    pub jt: Vec<f64>,
    /// `R` column-major: `R[i][k] = r[k * n + i]`, `i <= k < q`.
    r: Vec<f64>,
    /// Working-set size.
    pub q: usize,
    /// Constraint id of each working-set position.
    pub active: Vec<usize>,
    /// Multiplier of each working-set position (`>= 0` for inequalities).
    pub u: Vec<f64>,
}

/// A plane rotation `(c, s)` that maps `(a, b)` to `(hypot(a, b), 0)`.
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let h = a.hypot(b);
    if h == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (a / h, b / h, h)
    }
}

/// Apply the rotation to the pair `(x, y)` of equal-length slices.
fn rotate(x: &mut [f64], y: &mut [f64], c: f64, s: f64) {
    for (a, b) in x.iter_mut().zip(y.iter_mut()) {
        let (u, v) = (*a, *b);
        *a = c * u + s * v;
        *b = c * v - s * u;
    }
}

impl Factor {
    /// Buffers for up to `cap` variables.
    pub fn new(cap: usize) -> Self {
        Factor {
            n: cap,
            jt: vec![0.0; cap * cap],
            r: vec![0.0; cap * cap],
            q: 0,
            active: vec![0; cap],
            u: vec![0.0; cap],
        }
    }

    /// Variables of the current problem.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Start from the empty working set of an `n`-variable problem with
    /// `J = L^-T`, given `L^-1` row-major `n x n` (row i of `L^-1` is
    /// column i of `L^-T`).
    pub fn reset(&mut self, n: usize, linv: &[f64]) {
        self.n = n;
        self.jt[..n * n].copy_from_slice(&linv[..n * n]);
        self.q = 0;
    }

    /// Column `i` of `J`.
    pub fn col(&self, i: usize) -> &[f64] {
        &self.jt[i * self.n..(i + 1) * self.n]
    }

    /// `|J_2^T n_p|^2` and `|J^T n_p|^2` for `dv = J^T n_p`.
    pub fn split_norms(&self, dv: &[f64]) -> (f64, f64) {
        let tail: f64 = dv[self.q..self.n].iter().map(|v| v * v).sum();
        let head: f64 = dv[..self.q].iter().map(|v| v * v).sum();
        (tail, tail + head)
    }

    /// Primal direction `z = J_2 dv_2` (length n).
    pub fn primal_dir(&self, dv: &[f64], z: &mut [f64]) {
        z.fill(0.0);
        for i in self.q..self.n {
            let di = dv[i];
            if di != 0.0 {
                for (zk, jk) in z.iter_mut().zip(self.col(i)) {
                    *zk += di * jk;
                }
            }
        }
    }

    /// Dual direction `r = R^-1 dv_1` (length q, written to `out[..q]`).
    pub fn dual_dir(&self, dv: &[f64], out: &mut [f64]) {
        let (n, q) = (self.n, self.q);
        for i in (0..q).rev() {
            let mut s = dv[i];
            for k in i + 1..q {
                s -= self.r[k * n + i] * out[k];
            }
            out[i] = s / self.r[i * n + i];
        }
    }

    /// `out[..q] = R^-T b[..q]` (forward substitution).
    pub fn solve_rt(&self, b: &[f64], out: &mut [f64]) {
        let (n, q) = (self.n, self.q);
        for i in 0..q {
            let col = &self.r[i * n..i * n + i];
            let s: f64 = col.iter().zip(&out[..i]).map(|(r, v)| r * v).sum();
            out[i] = (b[i] - s) / self.r[i * n + i];
        }
    }

    /// Append constraint `id` with multiplier `u` to the working set, given
    /// `dv = J^T n_id` (destroyed): rotations zero `dv[q+1..]` and become
    /// `R`'s new column.
    pub fn add(&mut self, id: usize, u: f64, dv: &mut [f64]) {
        let (n, q) = (self.n, self.q);
        for j in (q + 1..n).rev() {
            if dv[j] == 0.0 {
                continue;
            }
            let (c, s, h) = givens(dv[j - 1], dv[j]);
            dv[j - 1] = h;
            dv[j] = 0.0;
            let (a, b) = self.jt.split_at_mut(j * n);
            rotate(&mut a[(j - 1) * n..], &mut b[..n], c, s);
        }
        self.r[q * n..q * n + q + 1].copy_from_slice(&dv[..q + 1]);
        self.active[q] = id;
        self.u[q] = u;
        self.q = q + 1;
    }

    /// Remove working-set position `k`; returns the constraint id removed.
    pub fn drop(&mut self, k: usize) -> usize {
        let (n, q) = (self.n, self.q);
        let id = self.active[k];
        for c in k..q - 1 {
            self.active[c] = self.active[c + 1];
            self.u[c] = self.u[c + 1];
            self.r.copy_within((c + 1) * n..(c + 1) * n + c + 2, c * n);
        }
        // Column c now has a subdiagonal entry at row c + 1: rotate it away.
        for c in k..q - 1 {
            let (cs, sn, h) = givens(self.r[c * n + c], self.r[c * n + c + 1]);
            self.r[c * n + c] = h;
            self.r[c * n + c + 1] = 0.0;
            for col in c + 1..q - 1 {
                let (a, b) = (self.r[col * n + c], self.r[col * n + c + 1]);
                self.r[col * n + c] = cs * a + sn * b;
                self.r[col * n + c + 1] = cs * b - sn * a;
            }
            let (a, b) = self.jt.split_at_mut((c + 1) * n);
            rotate(&mut a[c * n..], &mut b[..n], cs, sn);
        }
        self.q = q - 1;
        id
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `J^T N = [R; 0]` and `J J^T = P^-1` after adds and a drop (P = I).
    #[test]
    fn rotations_keep_the_invariants() {
        let n = 4;
        let mut eye = vec![0.0; n * n];
        for i in 0..n {
            eye[i * n + i] = 1.0;
        }
        let mut f = Factor::new(n + 2);
        f.reset(n, &eye);
        let normals = [
            [1.0, 2.0, 0.0, -1.0],
            [0.0, 1.0, 1.0, 3.0],
            [2.0, 0.0, -1.0, 1.0],
        ];
        let jtn = |f: &Factor, v: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| f.col(i).iter().zip(v).map(|(a, b)| a * b).sum())
                .collect()
        };
        for (k, v) in normals.iter().enumerate() {
            let mut dv = jtn(&f, v);
            f.add(k, 0.0, &mut dv);
        }
        f.drop(0);
        assert_eq!(f.q, 2);
        assert_eq!(&f.active[..2], &[1, 2]);
        for (pos, v) in normals[1..].iter().enumerate() {
            let dv = jtn(&f, v);
            for i in 0..n {
                let want = if i <= pos { f.r[pos * n + i] } else { 0.0 };
                assert!((dv[i] - want).abs() < 1e-12, "pos {pos} row {i}");
            }
        }
        for a in 0..n {
            for b in 0..n {
                let s: f64 = (0..n).map(|i| f.col(i)[a] * f.col(i)[b]).sum();
                assert!((s - eye[a * n + b]).abs() < 1e-12);
            }
        }
    }
}
