//! Small dense linear algebra on flat row-major slices, allocation-free.
//!
//! The simulator's system matrix is at most a few tens of rows (robot 15
//! coordinates, plus a plank or boxes), so a plain in-place Cholesky beats
//! any general-purpose decomposition that would allocate per step.

/// In-place Cholesky factorisation `A = L Lᵀ` of the symmetric positive
/// definite `n × n` row-major matrix `a`; `L` overwrites the lower triangle
/// (the strict upper triangle is left untouched).
///
/// Returns `Err(j)` with the index of the first non-positive (or non-finite)
/// pivot, which for the simulator means a singular mass matrix or a state
/// that has become non-finite.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> Result<(), usize> {
    assert!(a.len() >= n * n);
    for j in 0..n {
        let row_j = &mut a[j * n..(j + 1) * n];
        let d = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if !(d > 0.0 && d.is_finite()) {
            return Err(j);
        }
        let d = d.sqrt();
        row_j[j] = d;
        let inv = 1.0 / d;
        // Rows below j: a[i][j] = (a[i][j] - L_i · L_j) / d.
        let (upper, lower) = a.split_at_mut((j + 1) * n);
        let lj = &upper[j * n..j * n + j];
        for row_i in lower.chunks_exact_mut(n) {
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
/// [`cholesky_in_place`].
pub fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    assert!(l.len() >= n * n && b.len() >= n);
    for i in 0..n {
        let row = &l[i * n..i * n + i + 1];
        b[i] = (b[i] - dot(&row[..i], &b[..i])) / row[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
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
            cholesky_in_place(&mut l, n).unwrap();
            cholesky_solve(&l, n, &mut b);
            for i in 0..n {
                assert!((b[i] - x_true[i]).abs() < 1e-10, "n={n} i={i}");
            }
        }
    }

    #[test]
    fn cholesky_reports_the_failing_pivot() {
        // Second pivot is 1 - 4 = -3 < 0.
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky_in_place(&mut a, 2), Err(1));
        let mut b = vec![f64::NAN];
        assert_eq!(cholesky_in_place(&mut b, 1), Err(0));
    }
}
