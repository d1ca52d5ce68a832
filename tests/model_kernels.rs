//! Generated kernels against finite differences, energy balance and the
//! structural properties of M. Every check here can fail.
use seawalk::model::kernels as k;
use seawalk::model::{Foot, Model, SeaSample, Vec6, Vec9};
use seawalk::util::Rng;

fn random_state(rng: &mut Rng) -> [f64; 9] {
    Model::bundled().random_configuration(rng).into()
}

fn random_vec(rng: &mut Rng, s: f64) -> [f64; 9] {
    std::array::from_fn(|_| rng.range(-s, s))
}

/// Max-norm relative error of an analytic Jacobian (column-major, `rows` x
/// `x.len()`) against central differences of `f`.
fn fd_check(name: &str, f: &dyn Fn(&[f64]) -> Vec<f64>, jac: &[f64], x: &[f64], rows: usize) {
    let n = x.len();
    assert_eq!(jac.len(), rows * n, "{name}: jacobian size");
    let mut worst: f64 = 0.0;
    let scale = jac.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    for j in 0..n {
        let h = 1e-6 * (1.0 + x[j].abs());
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        for i in 0..rows {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            worst = worst.max((fd - jac[i + j * rows]).abs() / scale);
        }
    }
    assert!(worst < 1e-6, "{name}: relative FD error {worst:e}");
}

fn a9(s: &[f64]) -> &[f64; 9] {
    s.try_into().unwrap()
}

macro_rules! kernel_vec {
    ($kern:path, $n_out:expr, $n_in:tt) => {
        |x: &[f64]| {
            let mut o = [0.0; $n_out];
            kernel_vec!(@call $kern, x, o, $n_in);
            o.to_vec()
        }
    };
    (@call $kern:path, $x:ident, $o:ident, 1) => { $kern(a9(&$x[0..9]), &mut $o) };
    (@call $kern:path, $x:ident, $o:ident, 2) => { $kern(a9(&$x[0..9]), a9(&$x[9..18]), &mut $o) };
    (@call $kern:path, $x:ident, $o:ident, 3) => { $kern(a9(&$x[0..9]), a9(&$x[9..18]), a9(&$x[18..27]), &mut $o) };
    (@call $kern:path, $x:ident, $o:ident, 4) => { $kern(a9(&$x[0..9]), a9(&$x[9..18]), a9(&$x[18..27]), a9(&$x[27..36]), &mut $o) };
    (@call $kern:path, $x:ident, $o:ident, 5) => { $kern(a9(&$x[0..9]), a9(&$x[9..18]), a9(&$x[18..27]), a9(&$x[27..36]), a9(&$x[36..45]), &mut $o) };
}

fn stacked(rng: &mut Rng, n_in: usize) -> Vec<f64> {
    let mut x = random_state(rng).to_vec();
    for d in 1..n_in {
        x.extend(random_vec(rng, 2.0 * d as f64));
    }
    x
}

macro_rules! check_jac {
    ($rng:expr, $name:literal, $parent:path, $jac:path, $n_out:expr, $n_in:tt) => {{
        for _ in 0..3 {
            let x = stacked($rng, $n_in);
            let f = kernel_vec!($parent, $n_out, $n_in);
            let mut j = [0.0f64; $n_out * 9 * $n_in];
            kernel_vec!(@call $jac, x, j, $n_in);
            fd_check($name, &f, &j, &x, $n_out);
        }
    }};
}

#[test]
fn jacobian_kernels_match_finite_differences() {
    let rng = &mut Rng::new(11);
    check_jac!(
        rng,
        "mass_matrix_jac",
        k::mass_matrix,
        k::mass_matrix_jac,
        81,
        1
    );
    check_jac!(rng, "bias_jac", k::bias, k::bias_jac, 9, 2);
    check_jac!(rng, "gravity_jac", k::gravity, k::gravity_jac, 9, 1);
    check_jac!(rng, "com_jacobian", k::com, k::com_jacobian, 2, 1);
    check_jac!(
        rng,
        "com_jacobian_jac",
        k::com_jacobian,
        k::com_jacobian_jac,
        18,
        1
    );
    check_jac!(
        rng,
        "sole_jacobian_l",
        k::sole_pose_l,
        k::sole_jacobian_l,
        3,
        1
    );
    check_jac!(
        rng,
        "sole_jacobian_r",
        k::sole_pose_r,
        k::sole_jacobian_r,
        3,
        1
    );
    check_jac!(
        rng,
        "sole_jacobian_l_jac",
        k::sole_jacobian_l,
        k::sole_jacobian_l_jac,
        27,
        1
    );
    check_jac!(
        rng,
        "sole_jacobian_r_jac",
        k::sole_jacobian_r,
        k::sole_jacobian_r_jac,
        27,
        1
    );
    check_jac!(
        rng,
        "sole_jd_yd_l_jac",
        k::sole_jd_yd_l,
        k::sole_jd_yd_l_jac,
        3,
        2
    );
    check_jac!(
        rng,
        "sole_jd_yd_r_jac",
        k::sole_jd_yd_r,
        k::sole_jd_yd_r_jac,
        3,
        2
    );
    check_jac!(rng, "sole_jd_l_jac", k::sole_jd_l, k::sole_jd_l_jac, 27, 2);
    check_jac!(rng, "sole_jd_r_jac", k::sole_jd_r, k::sole_jd_r_jac, 27, 2);
    check_jac!(
        rng,
        "sole_jdd_l_jac",
        k::sole_jdd_l,
        k::sole_jdd_l_jac,
        27,
        3
    );
    check_jac!(
        rng,
        "sole_jdd_r_jac",
        k::sole_jdd_r,
        k::sole_jdd_r_jac,
        27,
        3
    );
    check_jac!(
        rng,
        "inverse_dynamics_jac",
        k::inverse_dynamics,
        k::inverse_dynamics_jac,
        9,
        3
    );
    check_jac!(
        rng,
        "inverse_dynamics_d_jac",
        k::inverse_dynamics_d,
        k::inverse_dynamics_d_jac,
        9,
        4
    );
    check_jac!(
        rng,
        "inverse_dynamics_dd_jac",
        k::inverse_dynamics_dd,
        k::inverse_dynamics_dd_jac,
        9,
        5
    );
}

/// A smooth test trajectory y(t) = a + b sin(w t + c) per coordinate and its
/// exact derivatives up to the 4th.
struct Traj {
    a: [f64; 9],
    b: [f64; 9],
    w: [f64; 9],
    c: [f64; 9],
}

impl Traj {
    fn new(rng: &mut Rng) -> Self {
        let mut a = random_state(rng);
        a[3..].iter_mut().for_each(|v| *v *= 0.5);
        Traj {
            a,
            b: std::array::from_fn(|_| rng.range(0.05, 0.3)),
            w: std::array::from_fn(|_| rng.range(1.0, 6.0)),
            c: std::array::from_fn(|_| rng.range(0.0, 6.0)),
        }
    }
    /// k-th derivative at t.
    fn d(&self, k: usize, t: f64) -> Vec9 {
        Vec9::from_fn(|i, _| {
            let (b, w, p) = (self.b[i], self.w[i], self.w[i] * t + self.c[i]);
            let v = match k % 4 {
                0 => p.sin(),
                1 => p.cos(),
                2 => -p.sin(),
                _ => -p.cos(),
            } * b
                * w.powi(k as i32);
            if k == 0 {
                self.a[i] + v
            } else {
                v
            }
        })
    }
    fn all(&self, t: f64) -> [Vec9; 5] {
        std::array::from_fn(|k| self.d(k, t))
    }
}

fn rel(a: &Vec9, b: &Vec9) -> f64 {
    (a - b).amax() / a.amax().max(b.amax()).max(1.0)
}

#[test]
fn time_derivatives_of_inverse_dynamics_match_finite_differences() {
    let m = Model::bundled();
    let rng = &mut Rng::new(5);
    for _ in 0..5 {
        let tr = Traj::new(rng);
        let t = rng.range(0.0, 2.0);
        let h = 1e-5;
        let o = |t: f64| {
            let d = tr.all(t);
            m.inverse_dynamics(&d[0], &d[1], &d[2])
        };
        let od = |t: f64| {
            let d = tr.all(t);
            m.inverse_dynamics_d(&d[0], &d[1], &d[2], &d[3])
        };
        let d = tr.all(t);
        let odd = m.inverse_dynamics_dd(&d[0], &d[1], &d[2], &d[3], &d[4]);
        let fd1 = (o(t + h) - o(t - h)) / (2.0 * h);
        let fd2 = (od(t + h) - od(t - h)) / (2.0 * h);
        assert!(rel(&od(t), &fd1) < 1e-6, "Od: {}", rel(&od(t), &fd1));
        assert!(rel(&odd, &fd2) < 1e-6, "Odd: {}", rel(&odd, &fd2));
        // Jacobian time derivatives along the same trajectory.
        for f in Foot::ALL {
            let jd = m.sole_jd(f, &d[0], &d[1]);
            let fdj = (m.sole_jacobian(f, &tr.d(0, t + h)) - m.sole_jacobian(f, &tr.d(0, t - h)))
                / (2.0 * h);
            assert!((jd - fdj).amax() < 1e-6 * jd.amax().max(1.0), "{f:?} Jd");
            let jdd = m.sole_jdd(f, &d[0], &d[1], &d[2]);
            let fdjd = (m.sole_jd(f, &tr.d(0, t + h), &tr.d(1, t + h))
                - m.sole_jd(f, &tr.d(0, t - h), &tr.d(1, t - h)))
                / (2.0 * h);
            assert!(
                (jdd - fdjd).amax() < 1e-6 * jdd.amax().max(1.0),
                "{f:?} Jdd"
            );
            let jdyd = m.sole_jd_yd(f, &d[0], &d[1]);
            assert!((jdyd - jd * d[1]).amax() < 1e-10 * jdyd.amax().max(1.0));
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let m = Model::bundled();
    let rng = &mut Rng::new(3);
    for _ in 0..200 {
        let y = Vec9::from(random_state(rng));
        let mm = m.mass_matrix(&y);
        assert!((mm - mm.transpose()).amax() < 1e-12 * mm.amax());
        let eig = mm.symmetric_eigenvalues();
        assert!(eig.min() > 0.0, "{eig}");
        // Translational block is the total mass.
        assert!((mm[(0, 0)] - m.total_mass()).abs() < 1e-12);
        assert!((mm[(1, 1)] - m.total_mass()).abs() < 1e-12);
    }
}

#[test]
fn com_jacobian_and_gravity_agree() {
    // g = dV/dy with V = m g z_com, so g = m g J_com[z row]^T.
    let m = Model::bundled();
    let rng = &mut Rng::new(4);
    for _ in 0..50 {
        let y = Vec9::from(random_state(rng));
        let jc = m.com_jacobian(&y);
        let g = m.gravity(&y);
        let expect = jc.row(1).transpose() * (m.total_mass() * m.gravity_accel());
        assert!(rel(&g, &expect) < 1e-12);
        assert!(rel(&m.bias(&y, &Vec9::zeros()), &g) < 1e-12);
    }
}

#[test]
fn power_balance_of_free_motion() {
    // d/dt (T + V) = yd^T [0; tau] along any trajectory, with
    // [0; tau] + (nothing else) = O(y, yd, ydd) for a free-floating robot:
    // then yd^T O must equal d/dt(T + V) = yd^T M ydd + 1/2 yd^T Md yd + yd^T g.
    let m = Model::bundled();
    let rng = &mut Rng::new(8);
    for _ in 0..10 {
        let tr = Traj::new(rng);
        let t = rng.range(0.0, 2.0);
        let h = 1e-5;
        let energy = |t: f64| {
            let (y, yd) = (tr.d(0, t), tr.d(1, t));
            0.5 * (yd.transpose() * m.mass_matrix(&y) * yd)[0]
                + m.total_mass() * m.gravity_accel() * m.com(&y)[1]
        };
        let d = tr.all(t);
        let power = d[1].dot(&m.inverse_dynamics(&d[0], &d[1], &d[2]));
        let fd = (energy(t + h) - energy(t - h)) / (2.0 * h);
        assert!(
            (power - fd).abs() < 1e-6 * power.abs().max(1.0),
            "{power} vs {fd}"
        );
    }
}

#[test]
fn coriolis_factorization_is_consistent_and_skew() {
    // C yd = h - g; Mdot - 2C skew-symmetric with Mdot = d vec(M)/dy . yd
    // (from the Jacobian kernel); the product kernel equals C v.
    let m = Model::bundled();
    let rng = &mut Rng::new(21);
    for _ in 0..50 {
        let y = Vec9::from(random_state(rng));
        let yd = Vec9::from(random_vec(rng, 2.0));
        let v = Vec9::from(random_vec(rng, 2.0));
        let c = m.coriolis_matrix(&y, &yd);
        assert!(rel(&(c * yd), &(m.bias(&y, &yd) - m.gravity(&y))) < 1e-12);
        assert!(rel(&m.coriolis_product(&y, &yd, &v), &(c * v)) < 1e-12);
        let mut dm = [0.0; 729];
        k::mass_matrix_jac(y.as_slice().try_into().unwrap(), &mut dm);
        let mdot = seawalk::model::Mat9::from_fn(|i, j| {
            (0..9)
                .map(|l| dm[(i + 9 * j) + 81 * l] * yd[l])
                .sum::<f64>()
        });
        let n = mdot - 2.0 * c;
        assert!(
            (n + n.transpose()).amax() < 1e-10 * n.amax().max(1.0),
            "not skew"
        );
        // And it is not trivially skew: C is not symmetric in general.
        assert!((c - c.transpose()).amax() > 1e-6);
    }
}

#[test]
fn fused_kernel_equals_the_separate_ones() {
    let m = Model::bundled();
    let rng = &mut Rng::new(9);
    let y = Vec9::from(random_state(rng));
    let yd = Vec9::from(random_vec(rng, 2.0));
    let (mm, h, j) = m.mass_bias_sole_jacobians(&y, &yd);
    assert!((mm - m.mass_matrix(&y)).amax() < 1e-12);
    assert!((h - m.bias(&y, &yd)).amax() < 1e-9);
    assert!((j[0] - m.sole_jacobian(Foot::Left, &y)).amax() < 1e-12);
    assert!((j[1] - m.sole_jacobian(Foot::Right, &y)).amax() < 1e-12);
}

#[test]
fn scaled_kernels_scale_linearly() {
    let m = Model::bundled();
    let rng = &mut Rng::new(10);
    let y = Vec9::from(random_state(rng));
    let yd = Vec9::from(random_vec(rng, 2.0));
    let ones = [1.0; seawalk::model::N_LINKS];
    assert!((m.mass_matrix_scaled(&y, &ones) - m.mass_matrix(&y)).amax() < 1e-12);
    assert!(rel(&m.bias_scaled(&y, &yd, &ones), &m.bias(&y, &yd)) < 1e-12);
    let s = [1.1; seawalk::model::N_LINKS];
    assert!((m.mass_matrix_scaled(&y, &s) - 1.1 * m.mass_matrix(&y)).amax() < 1e-10);
    // A heavier trunk alone changes M.
    let mut t = ones;
    t[0] = 1.2;
    assert!((m.mass_matrix_scaled(&y, &t) - m.mass_matrix(&y)).amax() > 1.0);
}

#[test]
fn single_support_chain_and_sea_state() {
    // tau, W from the 9x9 solve satisfy (2) exactly, their derivatives match
    // finite differences along a trajectory, and the SEA map is consistent
    // with (3)-(4): B thetadd = tau_m - tau, tau = K (theta - q).
    let m = Model::bundled();
    let rng = &mut Rng::new(12);
    let tr = Traj::new(rng);
    let t = 0.3;
    let h = 1e-5;
    let st = |t: f64| m.single_support_torques(Foot::Left, &tr.all(t)).unwrap();
    let s0 = st(t);
    let d = tr.all(t);
    let j = m.sole_jacobian(Foot::Left, &d[0]);
    let mut rhs = j.transpose() * s0.wrench[0];
    for i in 0..6 {
        rhs[3 + i] += s0.tau[0][i];
    }
    assert!(rel(&rhs, &m.inverse_dynamics(&d[0], &d[1], &d[2])) < 1e-10);
    for (k, name) in [(1, "taud"), (2, "taudd")] {
        let fd = (st(t + h).tau[k - 1] - st(t - h).tau[k - 1]) / (2.0 * h);
        let e = (fd - s0.tau[k]).amax() / s0.tau[k].amax().max(1.0);
        assert!(e < 1e-5, "{name}: {e}");
        let fdw = (st(t + h).wrench[k - 1] - st(t - h).wrench[k - 1]) / (2.0 * h);
        assert!((fdw - s0.wrench[k]).amax() / s0.wrench[k].amax().max(1.0) < 1e-5);
    }
    let q = |k: usize| Vec6::from_fn(|i, _| d[k][3 + i]);
    let sample = SeaSample {
        q: q(0),
        qd: q(1),
        qdd: q(2),
        tau: s0.tau[0],
        taud: s0.tau[1],
        taudd: s0.tau[2],
    };
    let s = m.sea_state(&sample);
    let kk = m.sea().K;
    assert!((kk * (s.theta - sample.q) - sample.tau).amax() < 1e-9);
    assert!((kk * (s.thetad - sample.qd) - sample.taud).amax() < 1e-8);
    assert!((m.sea().B * s.thetadd - (s.tau_m - sample.tau)).amax() < 1e-9);
}

#[test]
fn generated_kernels_match_the_urdf() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let paths = seawalk::model::stamp::CheckPaths {
        urdf: root.join("urdf/c_runner.urdf"),
        root: root.to_path_buf(),
    };
    match seawalk::model::stamp::check(&paths) {
        // URDF (hash and urdf-rs numbers), generator sources and the
        // binary were all compared.
        Ok(compared) => assert_eq!(compared.len(), 4, "{compared:?}"),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn stale_check_names_the_regeneration_command() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("changed.urdf");
    let mut text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/c_runner.urdf"),
    )
    .unwrap();
    text = text.replace("37.0", "38.0");
    std::fs::write(&p, text).unwrap();
    let paths = seawalk::model::stamp::CheckPaths {
        urdf: p,
        root: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf(),
    };
    let e = seawalk::model::stamp::check(&paths)
        .unwrap_err()
        .to_string();
    assert!(e.contains("changed.urdf changed"), "{e}");
    assert!(e.contains("python3 -m codegen model"), "{e}");
    assert!(e.contains("stale"), "{e}");
}
