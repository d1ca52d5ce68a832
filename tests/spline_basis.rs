//! Clamped B-splines: de Boor vs basis recurrence, finite differences,
//! partition of unity, polynomial reproduction, continuity, sparse maps, errors.
use seawalk::spline::{BSpline, SplineError, MAX_DEGREE};
use seawalk::util::Rng;

/// Random clamped splines of degree 0..=7, some with repeated interior knots.
fn random_splines() -> Vec<BSpline> {
    let mut rng = Rng::new(7);
    let mut out = Vec::new();
    for degree in 0..=7 {
        for n_extra in [0usize, 1, 4, 11] {
            out.push(BSpline::clamped_uniform(degree, degree + 1 + n_extra, -0.3, 0.8).unwrap());
        }
        // Non-uniform breakpoints, with a doubled interior one when degree >= 2.
        let mut bp: Vec<f64> = (0..7).map(|_| rng.range(0.0, 2.0)).collect();
        bp.sort_by(f64::total_cmp);
        if degree >= 2 {
            bp[3] = bp[2];
        }
        out.push(BSpline::clamped(degree, &bp).unwrap());
    }
    out
}

fn random_coeffs(rng: &mut Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.range(-2.0, 2.0)).collect()
}

/// Sample times across the domain, plus the ends and every knot.
fn sample_times(s: &BSpline, rng: &mut Rng) -> Vec<f64> {
    let (t0, t1) = s.domain();
    let mut ts: Vec<f64> = (0..40).map(|_| rng.range(t0, t1)).collect();
    ts.extend_from_slice(s.knots());
    ts
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn de_boor_agrees_with_basis_recurrence_for_every_derivative() {
    let mut rng = Rng::new(1);
    let mut checked = 0;
    for s in random_splines() {
        let c = random_coeffs(&mut rng, s.n_coeffs());
        let ts = sample_times(&s, &mut rng);
        let mut b = vec![0.0; s.degree() + 1];
        for k in 0..=s.degree() {
            let bm = s.basis_matrix(&ts, k);
            let mut via_matrix = vec![0.0; ts.len()];
            bm.mul(&c, &mut via_matrix);
            for (i, &t) in ts.iter().enumerate() {
                let de_boor = s.eval(&c, t, k);
                let first = s.basis(t, k, &mut b);
                let via_basis: f64 = b.iter().zip(&c[first..]).map(|(x, y)| x * y).sum();
                // Derivative magnitudes grow like (p / h)^k; compare relative to that scale.
                let scale = (s.degree() as f64 * s.n_coeffs() as f64).powi(k as i32);
                assert!(
                    close(de_boor, via_basis, 1e-11 * scale)
                        && close(de_boor, via_matrix[i], 1e-11 * scale),
                    "degree {} k {k} t {t}: de Boor {de_boor}, basis {via_basis}, matrix {}",
                    s.degree(),
                    via_matrix[i]
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 5000, "only {checked} comparisons");
}

#[test]
fn derivatives_match_finite_differences_up_to_fourth_order() {
    let mut rng = Rng::new(2);
    for s in random_splines() {
        let c = random_coeffs(&mut rng, s.n_coeffs());
        let (t0, t1) = s.domain();
        let h = 1e-6 * (t1 - t0);
        let knots = s.knots().to_vec();
        let mut b_lo = vec![0.0; s.degree() + 1];
        let mut b_hi = vec![0.0; s.degree() + 1];
        let mut b = vec![0.0; s.degree() + 1];
        for _ in 0..30 {
            let t = rng.range(t0 + 2.0 * h, t1 - 2.0 * h);
            // Central differences are only valid away from knots where the
            // derivative being differenced is continuous.
            if knots.iter().any(|&u| (u - t).abs() < 4.0 * h) {
                continue;
            }
            for k in 0..s.degree().min(4) {
                let fd = (s.eval(&c, t + h, k) - s.eval(&c, t - h, k)) / (2.0 * h);
                let exact = s.eval(&c, t, k + 1);
                let scale = (s.degree() as f64 * s.n_coeffs() as f64).powi(k as i32 + 1);
                assert!(
                    (fd - exact).abs() <= 1e-5 * scale,
                    "degree {} d^{}/dt: fd {fd}, exact {exact} at t {t}",
                    s.degree(),
                    k + 1
                );
                // The same for each basis function's derivative.
                let f = s.basis(t, k + 1, &mut b);
                assert_eq!(s.basis(t - h, k, &mut b_lo), f);
                assert_eq!(s.basis(t + h, k, &mut b_hi), f);
                for j in 0..=s.degree() {
                    let fd = (b_hi[j] - b_lo[j]) / (2.0 * h);
                    assert!(
                        (fd - b[j]).abs() <= 1e-5 * scale,
                        "basis {j} k {k}: fd {fd} vs {}",
                        b[j]
                    );
                }
            }
        }
    }
}

#[test]
fn basis_is_a_partition_of_unity_and_its_derivatives_sum_to_zero() {
    let mut rng = Rng::new(3);
    for s in random_splines() {
        let mut b = vec![0.0; s.degree() + 1];
        for t in sample_times(&s, &mut rng) {
            s.basis(t, 0, &mut b);
            assert!(
                b.iter().all(|&x| x >= -1e-15),
                "negative basis value at {t}"
            );
            assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-13);
            for k in 1..=s.degree() {
                s.basis(t, k, &mut b);
                let scale = (s.degree() as f64 * s.n_coeffs() as f64).powi(k as i32);
                assert!(b.iter().sum::<f64>().abs() < 1e-11 * scale, "k {k}: {b:?}");
            }
        }
    }
}

#[test]
fn greville_coefficients_reproduce_the_identity() {
    // With coefficients at the Greville abscissae (mean of `degree` consecutive
    // interior knots) a spline of degree >= 1 is exactly x(t) = t.
    let mut rng = Rng::new(4);
    for s in random_splines().into_iter().filter(|s| s.degree() >= 1) {
        let p = s.degree();
        let u = s.knots();
        let g: Vec<f64> = (0..s.n_coeffs())
            .map(|i| u[i + 1..=i + p].iter().sum::<f64>() / p as f64)
            .collect();
        for t in sample_times(&s, &mut rng) {
            assert!((s.eval(&g, t, 0) - t).abs() < 1e-12, "degree {p} at {t}");
            assert!((s.eval(&g, t, 1) - 1.0).abs() < 1e-10, "degree {p} at {t}");
            if p >= 2 {
                let scale = (p as f64 * s.n_coeffs() as f64).powi(2);
                assert!(s.eval(&g, t, 2).abs() < 1e-10 * scale);
            }
        }
    }
}

#[test]
fn clamped_ends_interpolate_and_time_is_clamped() {
    let s = BSpline::clamped_uniform(5, 12, 0.0, 0.8).unwrap();
    let c: Vec<f64> = (0..12).map(|i| (i as f64).sin()).collect();
    assert_eq!(s.eval(&c, 0.0, 0), c[0]);
    assert!((s.eval(&c, 0.8, 0) - c[11]).abs() < 1e-14);
    // First derivative at a clamped end: p / (u_{p+1} - u_1) (c1 - c0).
    let h = s.knots()[6] - s.knots()[1];
    assert!((s.eval(&c, 0.0, 1) - 5.0 / h * (c[1] - c[0])).abs() < 1e-10);
    for k in 0..=5 {
        assert_eq!(s.eval(&c, -1.0, k), s.eval(&c, 0.0, k));
        assert_eq!(s.eval(&c, 9.0, k), s.eval(&c, 0.8, k));
    }
    assert_eq!(s.eval(&c, 0.3, 6), 0.0, "derivative above the degree");
    assert!(s.eval(&c, f64::NAN, 0).is_nan());
    assert_eq!(s.domain(), (0.0, 0.8));
    assert_eq!(s.n_coeffs(), 12);
    assert_eq!(s.degree(), 5);
}

#[test]
fn simple_knots_leave_the_curve_degree_minus_one_times_continuous() {
    let mut rng = Rng::new(5);
    let s = BSpline::clamped_uniform(5, 14, 0.0, 1.0).unwrap();
    let c = random_coeffs(&mut rng, 14);
    let eps = 1e-9;
    for &u in &s.knots()[6..14] {
        for k in 0..5 {
            let (l, r) = (s.eval(&c, u - eps, k), s.eval(&c, u, k));
            let scale = (5.0f64 * 14.0).powi(k as i32 + 1);
            assert!(
                (l - r).abs() < 1e-6 * scale,
                "k {k} jumps at {u}: {l} vs {r}"
            );
        }
    }
    // The 5th derivative is piecewise constant and generically jumps.
    let u = s.knots()[8];
    assert!((s.eval(&c, u - eps, 5) - s.eval(&c, u + eps, 5)).abs() > 1e-3);
}

#[test]
fn basis_matrix_csc_triplets_and_transpose_agree() {
    let mut rng = Rng::new(6);
    let s = BSpline::clamped_uniform(5, 20, 0.0, 0.8).unwrap();
    let ts: Vec<f64> = (0..=160).map(|i| i as f64 * 0.005).collect();
    for k in 0..=4 {
        let bm = s.basis_matrix(&ts, k);
        assert_eq!((bm.n_rows(), bm.n_cols(), bm.width()), (161, 20, 6));
        assert_eq!(bm.nnz(), 161 * 6);
        let c = random_coeffs(&mut rng, 20);
        let v = random_coeffs(&mut rng, 161);
        let mut bc = vec![0.0; 161];
        bm.mul(&c, &mut bc);
        for (i, &t) in ts.iter().enumerate() {
            assert!(close(bc[i], s.eval(&c, t, k), 1e-10));
        }
        // <v, B c> = <B^T v, c>.
        let mut btv = vec![0.0; 20];
        bm.mul_transpose_add(&v, &mut btv);
        let lhs: f64 = v.iter().zip(&bc).map(|(a, b)| a * b).sum();
        let rhs: f64 = btv.iter().zip(&c).map(|(a, b)| a * b).sum();
        assert!(close(lhs, rhs, 1e-12));
        // CSC holds every triplet, with sorted rows per column.
        let csc = bm.to_csc();
        assert_eq!((csc.m, csc.n, csc.nnz()), (161, 20, 161 * 6));
        let mut dense = vec![vec![0.0; 20]; 161];
        for (i, j, a) in bm.to_triplets() {
            dense[i][j] = a;
        }
        for (j, w) in csc.colptr.windows(2).enumerate() {
            let rows = &csc.rowval[w[0]..w[1]];
            assert!(rows.windows(2).all(|r| r[0] < r[1]));
            for idx in w[0]..w[1] {
                assert_eq!(csc.nzval[idx], dense[csc.rowval[idx]][j]);
            }
        }
        // The pattern depends only on the points: row i starts where basis() says.
        let mut b = [0.0; 6];
        for (i, &t) in ts.iter().enumerate() {
            assert_eq!(bm.row(i).0, s.basis(t, k, &mut b));
        }
    }
}

#[test]
fn basis_ders_stacks_every_order() {
    let s = BSpline::clamped_uniform(5, 10, 0.0, 1.0).unwrap();
    let mut all = vec![0.0; 5 * 6];
    let mut one = [0.0; 6];
    for t in [0.0, 0.123, 0.5, 0.999, 1.0] {
        let f = s.basis_ders(t, 4, &mut all);
        for k in 0..=4 {
            assert_eq!(s.basis(t, k, &mut one), f);
            assert_eq!(&all[k * 6..(k + 1) * 6], &one);
        }
    }
}

#[test]
fn bad_bases_are_rejected_with_the_reason() {
    assert!(matches!(
        BSpline::clamped_uniform(MAX_DEGREE + 1, 40, 0.0, 1.0),
        Err(SplineError::DegreeTooHigh { .. })
    ));
    assert_eq!(
        BSpline::clamped_uniform(5, 5, 0.0, 1.0),
        Err(SplineError::TooFewCoeffs {
            degree: 5,
            n_coeffs: 5,
            min: 6
        })
    );
    for (t0, t1) in [
        (1.0, 1.0),
        (1.0, 0.0),
        (0.0, f64::INFINITY),
        (f64::NAN, 1.0),
    ] {
        assert!(matches!(
            BSpline::clamped_uniform(3, 8, t0, t1),
            Err(SplineError::BadDomain { .. })
        ));
    }
    let err = BSpline::clamped(3, &[0.0, 0.5, 0.4, 1.0]).unwrap_err();
    assert!(
        matches!(err, SplineError::BadBreakpoint { index: 2, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("decreases"));
    let err = BSpline::clamped(3, &[0.0, 0.5, 0.5, 0.5, 0.5, 1.0]).unwrap_err();
    assert!(err.to_string().contains("repeated 4 times"), "{err}");
    assert!(BSpline::clamped(3, &[0.0, 0.5, 0.5, 0.5, 1.0]).is_ok());
    assert!(BSpline::clamped(3, &[0.0, 0.0, 1.0]).is_err());
    assert!(BSpline::clamped(3, &[0.0, f64::NAN, 1.0]).is_err());
    assert!(BSpline::clamped(3, &[0.0]).is_err());
}
