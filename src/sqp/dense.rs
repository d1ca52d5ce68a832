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
    fn symv_matches_the_product() {
        let a = [2.0, 1.0, 1.0, 3.0];
        let x = [1.0, -2.0];
        let mut y = [0.0; 2];
        symv(&a, 2, &x, &mut y);
        assert_eq!(y, [0.0, -5.0]);
    }
}
