//! Small dense kernels on column-major slices (no allocation).

/// `a . b`.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Largest absolute entry (0 for an empty slice).
pub fn norm_inf(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// `y = A x` for the column-major n x n symmetric (full storage) `a`.
pub fn symv(a: &[f64], n: usize, x: &[f64], y: &mut [f64]) {
    y[..n].fill(0.0);
    for j in 0..n {
        let xj = x[j];
        if xj != 0.0 {
            let col = &a[j * n..(j + 1) * n];
            for i in 0..n {
                y[i] += col[i] * xj;
            }
        }
    }
}

/// `x^T A x` for column-major n x n `a`.
pub fn quad(a: &[f64], n: usize, x: &[f64]) -> f64 {
    let mut s = 0.0;
    for j in 0..n {
        let col = &a[j * n..(j + 1) * n];
        s += x[j] * dot(col, &x[..n]);
    }
    s
}

/// In-place Cholesky `A = L L^T` of the column-major n x n `a` (lower
/// triangle read and overwritten). Returns false if a pivot is not
/// positive and finite, i.e. `A` is not (numerically) positive definite.
pub fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j + j * n];
        for k in 0..j {
            let l = a[j + k * n];
            d -= l * l;
        }
        // Relative pivot floor: a pivot lost to cancellation counts as zero.
        if !(d > 1e-14 * a[j + j * n].abs().max(1e-300)) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j + j * n] = d;
        for i in j + 1..n {
            let mut s = a[i + j * n];
            for k in 0..j {
                s -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = s / d;
        }
    }
    true
}

/// Mirror the lower triangle onto the upper one (makes `a` exactly symmetric).
pub fn symmetrize(a: &mut [f64], n: usize) {
    for j in 0..n {
        for i in j + 1..n {
            let v = 0.5 * (a[i + j * n] + a[j + i * n]);
            a[i + j * n] = v;
            a[j + i * n] = v;
        }
    }
}

/// Solve `A y = b` in place by LU with partial pivoting (column-major
/// k x k `a`, overwritten; `b` becomes `y`). Returns false on a pivot below
/// `1e-14 * max|A|` (numerically singular).
pub fn lu_solve(a: &mut [f64], k: usize, b: &mut [f64]) -> bool {
    let amax = norm_inf(&a[..k * k]).max(1e-300);
    for c in 0..k {
        let mut p = c;
        let mut best = a[c + c * k].abs();
        for r in c + 1..k {
            let v = a[r + c * k].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if !(best > 1e-14 * amax) {
            return false;
        }
        if p != c {
            for j in 0..k {
                a.swap(c + j * k, p + j * k);
            }
            b.swap(c, p);
        }
        let piv = a[c + c * k];
        for r in c + 1..k {
            let l = a[r + c * k] / piv;
            if l != 0.0 {
                a[r + c * k] = l;
                for j in c + 1..k {
                    a[r + j * k] -= l * a[c + j * k];
                }
                b[r] -= l * b[c];
            }
        }
    }
    for c in (0..k).rev() {
        let mut s = b[c];
        for j in c + 1..k {
            s -= a[c + j * k] * b[j];
        }
        b[c] = s / a[c + c * k];
    }
    b.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_accepts_spd_and_rejects_indefinite() {
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        assert!(cholesky(&mut a, 2));
        assert!((a[0] - 2.0).abs() < 1e-15 && (a[1] - 1.0).abs() < 1e-15);
        assert!((a[3] - 2f64.sqrt()).abs() < 1e-15);
        let mut b = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky(&mut b, 2));
        let mut c = vec![1.0, 0.0, 0.0, 0.0];
        assert!(!cholesky(&mut c, 2));
    }

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        // [0 1; 2 1] y = [1; 4] -> y = [1.5, 1]
        let mut a = vec![0.0, 2.0, 1.0, 1.0];
        let mut b = vec![1.0, 4.0];
        assert!(lu_solve(&mut a, 2, &mut b));
        assert!((b[0] - 1.5).abs() < 1e-15 && (b[1] - 1.0).abs() < 1e-15);
        let mut s = vec![1.0, 2.0, 2.0, 4.0];
        assert!(!lu_solve(&mut s, 2, &mut [1.0, 1.0]));
    }

    #[test]
    fn symv_and_quad_agree() {
        let a = [2.0, 1.0, 1.0, 3.0];
        let x = [1.0, -2.0];
        let mut y = [0.0; 2];
        symv(&a, 2, &x, &mut y);
        assert_eq!(y, [0.0, -5.0]);
        assert_eq!(quad(&a, 2, &x), dot(&x, &y));
    }
}
