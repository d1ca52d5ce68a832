//! The structured Lagrangian Hessian of the gait NLP (Gauss-Newton plus a
//! partitioned SR1 block per grid point): at the first call it is exactly
//! Gauss-Newton, after a step every block satisfies its secant equation, so
//! that the assembled correction maps the step to the change of the
//! Lagrangian gradient's second-order part.
use seawalk::gait::{GaitOcp, GaitSettings, HessianModel};
use seawalk::model::Model;
use seawalk::sqp::{CscPattern, Problem};

mod gait_common;

/// Dense column-major matrix of CSC values (`sym`: the lower triangle of a symmetric one).
fn dense(p: &CscPattern, v: &[f64], sym: bool) -> Vec<f64> {
    let (m, n) = (p.nrows(), p.ncols());
    let mut a = vec![0.0; m * n];
    for (i, j, k) in p.entries() {
        a[i + j * m] = v[k];
        if sym {
            a[j + i * m] = v[k];
        }
    }
    a
}

/// `y = A^T x` for a dense column-major m x n matrix.
fn tmul(a: &[f64], m: usize, x: &[f64]) -> Vec<f64> {
    a.chunks_exact(m)
        .map(|c| c.iter().zip(x).map(|(p, q)| p * q).sum())
        .collect()
}

struct At {
    h: Vec<f64>,
    jac: Vec<f64>,
    jr: Vec<f64>,
    r: Vec<f64>,
}

fn at(ocp: &mut GaitOcp, z: &[f64], sigma: f64, lambda: &[f64]) -> At {
    let (hp, jp, rp) = (
        ocp.hessian_pattern(),
        ocp.jacobian_pattern(),
        ocp.residual_jacobian_pattern(),
    );
    let (mut h, mut jac, mut jr) = (
        vec![0.0; hp.nnz()],
        vec![0.0; jp.nnz()],
        vec![0.0; rp.nnz()],
    );
    ocp.jacobian(z, &mut jac);
    ocp.residual_jacobian(z, &mut jr);
    ocp.hessian(z, sigma, lambda, &mut h);
    At {
        h: dense(&hp, &h, true),
        jac: dense(&jp, &jac, false),
        jr: dense(&rp, &jr, false),
        r: ocp.residuals(z).to_vec(),
    }
}

/// The default OCP with the Hessian model `hessian` and, if given, the
/// step below which the curvature starts.
fn ocp_with(model: &Model, hessian: HessianModel, curvature_after_step: Option<f64>) -> GaitOcp {
    let settings = GaitSettings {
        hessian,
        curvature_after_step,
        ..GaitSettings::default()
    };
    GaitOcp::new(model, settings, None).unwrap()
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let d = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
    let s = b.iter().map(|y| y * y).sum::<f64>();
    (d / s).sqrt()
}

#[test]
fn first_hessian_is_gauss_newton_and_every_block_then_satisfies_its_secant() {
    let model = Model::bundled();
    let mut ocp = ocp_with(&model, HessianModel::PartitionedSr1, None);
    let (n, m, nr) = (ocp.n(), ocp.m(), ocp.n_residuals());
    assert!(!ocp.hessian_needs_initial_multipliers());
    let z0 = gait_common::perturbed_guess(&ocp);
    let z1: Vec<f64> = z0
        .iter()
        .enumerate()
        .map(|(k, v)| v + 2e-3 * (0.7 * k as f64).sin())
        .collect();
    let lambda: Vec<f64> = (0..m)
        .map(|i| 0.1 * ((i * 7919 % 13) as f64 - 6.0))
        .collect();
    let sigma = 0.7;
    let gn = |a: &At| -> Vec<f64> {
        let mut g = vec![0.0; n * n];
        for b in 0..n {
            let cb = &a.jr[b * nr..(b + 1) * nr];
            for c in 0..n {
                let cc = &a.jr[c * nr..(c + 1) * nr];
                g[c + b * n] = sigma * cb.iter().zip(cc).map(|(p, q)| p * q).sum::<f64>();
            }
        }
        g
    };
    let a0 = at(&mut ocp, &z0, sigma, &lambda);
    let e0 = rel(&a0.h, &gn(&a0));
    assert!(e0 < 1e-12, "first Hessian vs sigma J_r^T J_r: {e0}");
    let a1 = at(&mut ocp, &z1, sigma, &lambda);
    let (updates, skipped) = ocp.curvature_updates();
    // SR1 may skip a point where `(y - C s)^T s` vanishes against the
    // norms (its guard); its pair then does not enter the secant below.
    assert!(skipped <= 1, "{skipped} skipped, {updates} SR1 updates");
    // An update per grid point, but where `C s = y` already holds.
    let n_grid = ocp.settings().n_grid();
    assert!(
        updates + 2 >= n_grid,
        "{updates} updates on {n_grid} points"
    );
    let s: Vec<f64> = z1.iter().zip(&z0).map(|(a, b)| a - b).collect();
    // (H1 - sigma J_r1^T J_r1) s ...
    let c1: Vec<f64> = a1.h.iter().zip(gn(&a1)).map(|(h, g)| h - g).collect();
    let lhs = tmul(&c1, n, &s);
    // ... = (J1 - J0)^T lambda + sigma (J_r1 - J_r0)^T r1.
    let dj: Vec<f64> = a1.jac.iter().zip(&a0.jac).map(|(a, b)| a - b).collect();
    let djr: Vec<f64> = a1.jr.iter().zip(&a0.jr).map(|(a, b)| a - b).collect();
    let rhs: Vec<f64> = tmul(&dj, m, &lambda)
        .iter()
        .zip(tmul(&djr, nr, &a1.r))
        .map(|(a, b)| a + sigma * b)
        .collect();
    let e1 = rel(&lhs, &rhs);
    assert!(
        e1 < 1e-8,
        "secant equation of the assembled correction: {e1}"
    );
    assert!(rhs.iter().any(|v| v.abs() > 1e-3), "a step with curvature");
}

/// Gradient of `sigma f + lambda^T g` at z.
fn lagrangian_gradient(ocp: &mut GaitOcp, z: &[f64], sigma: f64, lambda: &[f64]) -> Vec<f64> {
    let (n, m) = (ocp.n(), ocp.m());
    let jp = ocp.jacobian_pattern();
    let mut jac = vec![0.0; jp.nnz()];
    ocp.jacobian(z, &mut jac);
    let mut g = vec![0.0; n];
    ocp.gradient(z, &mut g);
    let jd = dense(&jp, &jac, false);
    let jl = tmul(&jd, m, lambda);
    g.iter().zip(jl).map(|(a, b)| sigma * a + b).collect()
}

#[test]
fn finite_difference_curvature_is_the_lagrangian_hessian() {
    let model = Model::bundled();
    let mut ocp = ocp_with(&model, HessianModel::FiniteDifference, None);
    let (n, m) = (ocp.n(), ocp.m());
    let z = gait_common::perturbed_guess(&ocp);
    let lambda: Vec<f64> = (0..m)
        .map(|i| 0.1 * ((i * 7919 % 13) as f64 - 6.0))
        .collect();
    let sigma = 0.7;
    let a = at(&mut ocp, &z, sigma, &lambda);
    // Every column of H against central differences of the Lagrangian gradient.
    let mut worst = 0.0f64;
    for c in 0..n {
        let h = 1e-6 * z[c].abs().max(1.0);
        let (mut zp, mut zm) = (z.clone(), z.clone());
        zp[c] += h;
        zm[c] -= h;
        let gp = lagrangian_gradient(&mut ocp, &zp, sigma, &lambda);
        let gm = lagrangian_gradient(&mut ocp, &zm, sigma, &lambda);
        let fd: Vec<f64> = gp
            .iter()
            .zip(&gm)
            .map(|(p, q)| (p - q) / (2.0 * h))
            .collect();
        let col = &a.h[c * n..(c + 1) * n];
        let scale = fd.iter().fold(1.0f64, |s, v| s.max(v.abs()));
        for (r, (x, y)) in col.iter().zip(&fd).enumerate() {
            let e = (x - y).abs() / scale;
            assert!(
                e < 1e-4,
                "H[{r}, {c}] = {x}, differences {y} (scale {scale})"
            );
            worst = worst.max(e);
        }
    }
    eprintln!("worst relative error of H against differences of the gradient: {worst:.2e}");
}

#[test]
fn curvature_after_step_keeps_gauss_newton_until_the_step_is_small() {
    let model = Model::bundled();
    let mut ocp = ocp_with(&model, HessianModel::FiniteDifference, Some(1e-4));
    let (n, m, nr) = (ocp.n(), ocp.m(), ocp.n_residuals());
    let z0 = gait_common::perturbed_guess(&ocp);
    let lambda: Vec<f64> = (0..m).map(|i| 0.1 * ((i % 5) as f64 - 2.0)).collect();
    let sigma = 0.7;
    let gn = |a: &At| -> Vec<f64> {
        let mut g = vec![0.0; n * n];
        for b in 0..n {
            for c in 0..n {
                let (cb, cc) = (&a.jr[b * nr..(b + 1) * nr], &a.jr[c * nr..(c + 1) * nr]);
                g[c + b * n] = sigma * cb.iter().zip(cc).map(|(p, q)| p * q).sum::<f64>();
            }
        }
        g
    };
    // A large step: still Gauss-Newton.
    let z1: Vec<f64> = z0.iter().map(|v| v + 1e-3).collect();
    for z in [&z0, &z1] {
        let a = at(&mut ocp, z, sigma, &lambda);
        let e = rel(&a.h, &gn(&a));
        assert!(e < 1e-12, "Gauss-Newton before the step is small: {e}");
    }
    // A step of 5e-5: the curvature is on, exactly as without the switch.
    let z2: Vec<f64> = z1.iter().map(|v| v + 5e-5).collect();
    let a = at(&mut ocp, &z2, sigma, &lambda);
    let mut always = ocp_with(&model, HessianModel::FiniteDifference, None);
    let b = at(&mut always, &z2, sigma, &lambda);
    let e = rel(&a.h, &b.h);
    assert!(e < 1e-12, "the curvature after a small step: {e}");
    let e = rel(&b.h, &gn(&b));
    assert!(e > 1e-9, "the curvature is not Gauss-Newton: {e}");
}

/// The compiled curvature kernels (emitted in parts) give CasADi's own
/// values at the generator's check point.
#[test]
fn compiled_curvature_kernels_give_casadis_values() {
    use seawalk_generated::gait as k;
    let (u, w) = (&k::CURV_CHECK_U, &k::CURV_CHECK_W);
    let mut s = vec![0.0; k::GAIT_CURV_SSP_SCRATCH.max(k::GAIT_CURV_DSP_SCRATCH)];
    let mut hs = [0.0; k::CURV_SSP_NNZ];
    let ss = &mut s[..k::GAIT_CURV_SSP_SCRATCH];
    k::gait_curv_ssp(u, w, &mut hs, ss.try_into().unwrap());
    let mut hd = [0.0; k::CURV_DSP_NNZ];
    let sd = &mut s[..k::GAIT_CURV_DSP_SCRATCH];
    k::gait_curv_dsp(u, w, &mut hd, sd.try_into().unwrap());
    for (name, got, want) in [
        ("ssp", &hs[..], &k::CURV_SSP_CHECK[..]),
        ("dsp", &hd[..], &k::CURV_DSP_CHECK[..]),
    ] {
        let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (e, (g, c)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - c).abs() <= 1e-12 * scale,
                "{name} nonzero {e}: compiled {g}, CasADi {c}"
            );
        }
    }
}

/// The exact Hessian with its curvature sweep split over rayon's pool is,
/// bit for bit, the one computed on one thread.
#[test]
fn exact_hessian_on_the_pool_is_the_one_thread_hessian() {
    let model = Model::bundled();
    // Two threads whatever the machine: the sweep is split in two there.
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut ex = two.install(|| ocp_with(&model, HessianModel::Exact, None));
    let z = gait_common::perturbed_guess(&ex);
    let lambda: Vec<f64> = (0..ex.m())
        .map(|i| 0.1 * ((i * 7919 % 13) as f64 - 6.0))
        .collect();
    let nnz = ex.hessian_pattern().nnz();
    let (mut one, mut pool) = (vec![0.0; nnz], vec![0.0; nnz]);
    // Outside any pool the sweep runs on this thread.
    ex.hessian(&z, 0.7, &lambda, &mut one);
    two.install(|| ex.hessian(&z, 0.7, &lambda, &mut pool));
    let differ = one
        .iter()
        .zip(&pool)
        .filter(|(p, q)| p.to_bits() != q.to_bits());
    assert_eq!(
        differ.count(),
        0,
        "entries differ between one thread and the pool"
    );
    assert!(one.iter().any(|v| *v != 0.0));
}

/// The exact mode's Hessian equals the finite-difference curvature's (which
/// the test above checks against differences of the Lagrangian gradient).
#[test]
fn exact_curvature_is_the_finite_difference_curvature() {
    let model = Model::bundled();
    let mut fd = ocp_with(&model, HessianModel::FiniteDifference, None);
    let mut ex = ocp_with(&model, HessianModel::Exact, None);
    let (n, m) = (fd.n(), fd.m());
    let z = gait_common::perturbed_guess(&fd);
    let lambda: Vec<f64> = (0..m)
        .map(|i| 0.1 * ((i * 7919 % 13) as f64 - 6.0))
        .collect();
    let sigma = 0.7;
    let (a, b) = (
        at(&mut ex, &z, sigma, &lambda),
        at(&mut fd, &z, sigma, &lambda),
    );
    let mut worst = 0.0f64;
    for c in 0..n {
        let (x, y) = (&a.h[c * n..(c + 1) * n], &b.h[c * n..(c + 1) * n]);
        let scale = y.iter().fold(1e-300f64, |s, v| s.max(v.abs()));
        for (r, (p, q)) in x.iter().zip(y).enumerate() {
            let e = (p - q).abs() / scale;
            assert!(
                e < 1e-5,
                "H[{r}, {c}]: exact {p}, differences {q} (scale {scale})"
            );
            worst = worst.max(e);
        }
    }
    let e = rel(&a.h, &b.h);
    eprintln!(
        "exact vs finite-difference curvature: worst {worst:.2e} of its column, {e:.2e} overall"
    );
    assert!(e < 1e-6, "relative difference {e}");
}

/// `sigma J_r^T J_r`, dense column-major.
fn gauss_newton(a: &At, n: usize, nr: usize, sigma: f64) -> Vec<f64> {
    let mut g = vec![0.0; n * n];
    for b in 0..n {
        let cb = &a.jr[b * nr..(b + 1) * nr];
        for c in 0..n {
            let cc = &a.jr[c * nr..(c + 1) * nr];
            g[c + b * n] = sigma * cb.iter().zip(cc).map(|(p, q)| p * q).sum::<f64>();
        }
    }
    g
}

/// With `curvature_every = 2` the second Hessian reuses the first one's
/// curvature (Gauss-Newton at the new point), the third evaluates it anew.
#[test]
fn curvature_every_reuses_the_last_curvature_in_between() {
    let model = Model::bundled();
    let settings = GaitSettings {
        hessian: HessianModel::Exact,
        curvature_every: 2,
        ..GaitSettings::default()
    };
    let mut ocp = GaitOcp::new(&model, settings, None).unwrap();
    let mut every = ocp_with(&model, HessianModel::Exact, None);
    let (n, m, nr) = (ocp.n(), ocp.m(), ocp.n_residuals());
    let z0 = gait_common::perturbed_guess(&ocp);
    let z1: Vec<f64> = z0.iter().map(|v| v + 1e-3).collect();
    let lambda: Vec<f64> = (0..m).map(|i| 0.1 * ((i % 5) as f64 - 2.0)).collect();
    let sigma = 0.7;
    let curv = |a: &At| -> Vec<f64> {
        let g = gauss_newton(a, n, nr, sigma);
        a.h.iter().zip(&g).map(|(h, g)| h - g).collect()
    };
    let c0 = curv(&at(&mut ocp, &z0, sigma, &lambda));
    let c1 = curv(&at(&mut ocp, &z1, sigma, &lambda));
    assert!(rel(&c1, &c0) < 1e-10, "reused: {}", rel(&c1, &c0));
    let fresh = curv(&at(&mut every, &z1, sigma, &lambda));
    assert!(rel(&fresh, &c0) > 1e-6, "the curvature moved with z");
    let c2 = curv(&at(&mut ocp, &z1, sigma, &lambda));
    assert!(
        rel(&c2, &fresh) < 1e-12,
        "evaluated anew: {}",
        rel(&c2, &fresh)
    );
}
