//! The one dense Cholesky of the crate, on flat row-major slices,
//! allocation-free: the simulator's system matrix (a few tens of rows:
//! robot, plank, boxes) and the control QP's Hessian (6 x 6, in a fixed
//! `[[f64; N]; N]` array, hence the row stride) both use it. A plain
//! in-place factorisation beats any general-purpose decomposition that
//! would allocate per step.

/// In-place Cholesky factorisation `A = L Lᵀ` of the symmetric positive
/// definite `n × n` matrix stored row-major in `a` with row stride `stride`
/// (`>= n`; element `(i, j)` at `a[i * stride + j]`); `L` overwrites the
/// lower triangle (the strict upper triangle is left untouched).
///
/// Returns `Err(j)` with the index of the first non-positive (or non-finite)
/// pivot: a matrix that is not positive definite (for the simulator a
/// singular mass matrix or a state that has become non-finite).
pub fn cholesky_in_place(a: &mut [f64], n: usize, stride: usize) -> Result<(), usize> {
    assert!(stride >= n && (n == 0 || a.len() >= (n - 1) * stride + n));
    for j in 0..n {
        let row_j = &mut a[j * stride..j * stride + n];
        let d = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if !(d > 0.0 && d.is_finite()) {
            return Err(j);
        }
        let d = d.sqrt();
        row_j[j] = d;
        let inv = 1.0 / d;
        // Rows below j: a[i][j] = (a[i][j] - L_i · L_j) / d.
        let (upper, lower) = a.split_at_mut((j + 1) * stride);
        let lj = &upper[j * stride..j * stride + j];
        for i in j + 1..n {
            let row_i = &mut lower[(i - j - 1) * stride..(i - j - 1) * stride + n];
            row_i[j] = (row_i[j] - dot(&row_i[..j], lj)) * inv;
        }
    }
    Ok(())
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solve `L Lᵀ x = b` in place (`b` becomes `x`) with the factor from
/// [`cholesky_in_place`] (same `n` and `stride`).
pub fn cholesky_solve(l: &[f64], n: usize, stride: usize, b: &mut [f64]) {
    assert!(stride >= n && (n == 0 || l.len() >= (n - 1) * stride + n) && b.len() >= n);
    for i in 0..n {
        let row = &l[i * stride..i * stride + i + 1];
        b[i] = (b[i] - dot(&row[..i], &b[..i])) / row[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * stride + i] * b[k];
        }
        b[i] = s / l[i * stride + i];
    }
}

/// Envelope (profile) variant of [`cholesky_in_place`]: skips the leading
/// zeros of every row of the lower triangle, which the factor inherits.
/// `first[i]` receives the first structurally non-zero column of row `i`,
/// `inv[i]` the reciprocal of the pivot `L_ii` (multiplications instead of
/// divisions in the solve). Same result and errors as the dense one.
pub fn envelope_cholesky(
    a: &mut [f64],
    n: usize,
    first: &mut [usize],
    inv: &mut [f64],
) -> Result<(), usize> {
    assert!(a.len() >= n * n && first.len() >= n && inv.len() >= n);
    for i in 0..n {
        let row = &a[i * n..i * n + i + 1];
        first[i] = row.iter().position(|x| *x != 0.0).unwrap_or(i);
    }
    for i in 0..n {
        let fi = first[i];
        let (head, tail) = a.split_at_mut(i * n);
        let row_i = &mut tail[..n];
        for j in fi..i {
            let lo = fi.max(first[j]);
            let row_j = &head[j * n..j * n + j];
            row_i[j] = (row_i[j] - dot(&row_i[lo..j], &row_j[lo..j])) * inv[j];
        }
        let d = row_i[i] - dot(&row_i[fi..i], &row_i[fi..i]);
        if !(d > 0.0 && d.is_finite()) {
            return Err(i);
        }
        let d = d.sqrt();
        row_i[i] = d;
        inv[i] = 1.0 / d;
    }
    Ok(())
}

/// Solve with the factor of [`envelope_cholesky`] and its `first`, `inv`.
pub fn envelope_solve(l: &[f64], n: usize, first: &[usize], inv: &[f64], b: &mut [f64]) {
    assert!(l.len() >= n * n && b.len() >= n && first.len() >= n && inv.len() >= n);
    for i in 0..n {
        let f = first[i];
        let row = &l[i * n + f..i * n + i];
        b[i] = (b[i] - dot(row, &b[f..i])) * inv[i];
    }
    for i in (0..n).rev() {
        b[i] *= inv[i];
        let bi = b[i];
        // Column i of Lᵀ x: subtract L_ik x_i from the rows above.
        let f = first[i];
        for (bk, lik) in b[f..i].iter_mut().zip(&l[i * n + f..i * n + i]) {
            *bk -= lik * bi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::Rng;

    #[test]
    fn cholesky_solves_random_spd_systems() {
        let mut rng = Rng::new(3);
        for n in [1usize, 2, 5, 15, 16] {
            // A = G Gᵀ + n I is SPD.
            let g: Vec<f64> = (0..n * n).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    let mut s = if i == j { n as f64 } else { 0.0 };
                    for k in 0..n {
                        s += g[i * n + k] * g[j * n + k];
                    }
                    a[i * n + j] = s;
                }
            }
            let x_true: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
            let mut b: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| a[i * n + j] * x_true[j]).sum())
                .collect();
            let mut l = a.clone();
            cholesky_in_place(&mut l, n, n).unwrap();
            // The same in a wider array (row stride n + 3), as the QP stores it.
            let w = n + 3;
            let mut wide = vec![7.0; n * w];
            for i in 0..n {
                wide[i * w..i * w + n].copy_from_slice(&a[i * n..(i + 1) * n]);
            }
            cholesky_in_place(&mut wide, n, w).unwrap();
            let mut b2 = b.clone();
            cholesky_solve(&l, n, n, &mut b);
            cholesky_solve(&wide, n, w, &mut b2);
            for i in 0..n {
                assert!((b[i] - x_true[i]).abs() < 1e-10, "n={n} i={i}");
                assert_eq!(b[i], b2[i]);
                // The padding is never touched.
                assert!(wide[i * w + n..(i + 1) * w].iter().all(|v| *v == 7.0));
            }
        }
    }

    #[test]
    fn envelope_cholesky_matches_the_dense_one_on_banded_systems() {
        let mut rng = Rng::new(5);
        let n = 15;
        // SPD with a profile: row i couples only to columns >= i - 4.
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                if i - j <= 4 && (i + j) % 3 != 1 {
                    let x = rng.range(-1.0, 1.0);
                    a[i * n + j] = x;
                    a[j * n + i] = x;
                }
            }
            a[i * n + i] = 6.0;
        }
        let b0: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let (mut l1, mut l2) = (a.clone(), a.clone());
        let mut first = vec![0; n];
        let mut inv = vec![0.0; n];
        cholesky_in_place(&mut l1, n, n).unwrap();
        envelope_cholesky(&mut l2, n, &mut first, &mut inv).unwrap();
        let (mut x1, mut x2) = (b0.clone(), b0.clone());
        cholesky_solve(&l1, n, n, &mut x1);
        envelope_solve(&l2, n, &first, &inv, &mut x2);
        for i in 0..n {
            assert!((x1[i] - x2[i]).abs() < 1e-12);
            let ax: f64 = (0..n).map(|j| a[i * n + j] * x2[j]).sum();
            assert!((ax - b0[i]).abs() < 1e-12);
        }
        assert!(first[n - 1] > 0, "the profile was used");
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(envelope_cholesky(&mut bad, 2, &mut first, &mut inv), Err(1));
    }

    #[test]
    fn cholesky_reports_the_failing_pivot() {
        // Second pivot is 1 - 4 = -3 < 0.
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky_in_place(&mut a, 2, 2), Err(1));
        let mut b = vec![f64::NAN];
        assert_eq!(cholesky_in_place(&mut b, 1, 1), Err(0));
    }
}
