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
    fn symv_and_quad_agree() {
        let a = [2.0, 1.0, 1.0, 3.0];
        let x = [1.0, -2.0];
        let mut y = [0.0; 2];
        symv(&a, 2, &x, &mut y);
        assert_eq!(y, [0.0, -5.0]);
        assert_eq!(quad(&a, 2, &x), dot(&x, &y));
    }
}
