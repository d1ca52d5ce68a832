//! Analytic checks of the contact model and integrator with rigid boxes and
//! the see-saw: the same code path the robot uses.
#![allow(clippy::needless_range_loop)] // small dense algebra reads best indexed
use seawalk::sim::body::Multibody;
use seawalk::sim::contact::ContactParams;
use seawalk::sim::engine::{Engine, EngineSettings, StepStatus};
use seawalk::sim::rigid_box::RigidBox;
use seawalk::sim::seesaw::{Seesaw, SeesawSpec};
use seawalk::sim::terrain::{Profile, Terrain};

const G: f64 = 9.81;

fn run(engine: &mut Engine, bodies: &[&dyn Multibody], seconds: f64) {
    let steps = (seconds / engine.settings().dt).round() as usize;
    for _ in 0..steps {
        assert_eq!(engine.step(bodies), StepStatus::Ok);
    }
}

#[test]
fn dropped_box_rests_at_the_stiffness_penetration() {
    for (stiffness, exponent) in [(2e5, 1.0), (2e6, 1.0), (2e7, 1.5)] {
        let contact = ContactParams {
            stiffness,
            exponent,
            ..Default::default()
        };
        let bx = RigidBox::new(10.0, 0.4, 0.2, 9, G);
        let bodies: [&dyn Multibody; 1] = [&bx];
        // Bottom face 50 mm above the ground, slightly tilted.
        let q0 = [0.0, 0.05 + 0.1, 0.02];
        let mut e = Engine::new(
            &bodies,
            &q0,
            &[0.0; 3],
            Terrain::Flat { height: 0.0 },
            contact,
            EngineSettings::default(),
        )
        .unwrap();
        run(&mut e, &bodies, 3.0);
        // m g = k L δⁿ over the whole face.
        let expect = (10.0 * G / (stiffness * 0.4)).powf(1.0 / exponent);
        let depth = -(e.q()[1] - 0.1);
        eprintln!("box drop k={stiffness:e} n={exponent}: rest depth {depth:.4e} m, analytic {expect:.4e} m");
        assert!(
            (depth - expect).abs() < 0.01 * expect,
            "k={stiffness} n={exponent}: depth {depth} expected {expect}"
        );
        assert!(e.q()[2].abs() < 1e-6, "box levels out");
        assert!(e.v().iter().all(|v| v.abs() < 1e-5));
        // The bottom-face wrench carries the weight.
        let w = e.segment_wrench(0, 0);
        assert!((w.y - 10.0 * G).abs() < 1e-3 * 10.0 * G);
    }
}

#[test]
fn impact_never_pulls_the_box_down() {
    let bx = RigidBox::new(10.0, 0.4, 0.2, 9, G);
    let bodies: [&dyn Multibody; 1] = [&bx];
    let contact = ContactParams {
        damping: 20.0,
        ..Default::default()
    };
    let mut e = Engine::new(
        &bodies,
        &[0.0, 0.1, 0.0],
        &[0.0, -2.0, 0.0],
        Terrain::default(),
        contact,
        EngineSettings::default(),
    )
    .unwrap();
    for _ in 0..2000 {
        e.step(&bodies);
        assert!(e.segment_wrench(0, 0).y >= 0.0);
    }
}

fn slope(alpha: f64) -> Terrain {
    let t = alpha.tan();
    Terrain::Profile(Profile::new(&[[-20.0, 20.0 * t], [20.0, -20.0 * t]]).unwrap())
}

/// Distance travelled down the slope, sampled every 10 ms for `seconds`.
fn slide(alpha: f64, mu: f64, seconds: f64) -> Vec<(f64, f64)> {
    let contact = ContactParams {
        friction: mu,
        ..Default::default()
    };
    let (m, w, h) = (10.0, 0.3, 0.1);
    let bx = RigidBox::new(m, w, h, 7, G);
    let bodies: [&dyn Multibody; 1] = [&bx];
    // Resting on the surface at its equilibrium penetration.
    let d0 = m * G * alpha.cos() / (contact.stiffness * w);
    let c = seawalk::sim::body::rotate(alpha, 0.0, 0.5 * h - d0);
    let q0 = [c.x, c.y, alpha];
    let mut e = Engine::new(
        &bodies,
        &q0,
        &[0.0; 3],
        slope(alpha),
        contact,
        EngineSettings::default(),
    )
    .unwrap();
    let dir = (alpha.cos(), -alpha.sin());
    let mut out = Vec::new();
    let every = (0.01 / e.settings().dt).round() as usize;
    let steps = (seconds / e.settings().dt).round() as usize;
    for k in 0..=steps {
        if k % every == 0 {
            let q = e.q();
            out.push((e.time(), (q[0] - q0[0]) * dir.0 + (q[1] - q0[1]) * dir.1));
        }
        assert_eq!(e.step(&bodies), StepStatus::Ok);
    }
    out
}

#[test]
fn box_below_the_friction_angle_stays() {
    let alpha = 20f64.to_radians();
    let track = slide(alpha, 0.5, 2.0);
    let moved = track.last().unwrap().1.abs();
    eprintln!("slope 20 deg mu=0.5: moved {moved:.3e} m in 2 s");
    assert!(moved < 1e-4, "moved {moved} m on a 20° slope with mu 0.5");
}

#[test]
fn box_above_the_friction_angle_slides_with_the_coulomb_acceleration() {
    let alpha = 20f64.to_radians();
    for mu in [0.1, 0.25] {
        let track = slide(alpha, mu, 1.2);
        // Least-squares fit s = s0 + v0 t + a t²/2 over t in [0.2, 1.2].
        let pts: Vec<_> = track.iter().filter(|(t, _)| *t >= 0.2).collect();
        let mut ata = [[0.0; 3]; 3];
        let mut atb = [0.0; 3];
        for (t, s) in &pts {
            let row = [1.0, *t, 0.5 * t * t];
            for i in 0..3 {
                for j in 0..3 {
                    ata[i][j] += row[i] * row[j];
                }
                atb[i] += row[i] * s;
            }
        }
        let a = solve3(ata, atb)[2];
        let expect = G * (alpha.sin() - mu * alpha.cos());
        eprintln!("slope 20 deg mu={mu}: a = {a:.4} m/s^2, g(sin - mu cos) = {expect:.4} m/s^2");
        assert!(
            (a - expect).abs() < 0.02 * expect,
            "mu={mu}: a = {a}, g(sin - mu cos) = {expect}"
        );
    }
}

fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
    for k in 0..3 {
        for i in k + 1..3 {
            let f = a[i][k] / a[k][k];
            for j in k..3 {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

fn plank(front: f64, back: f64) -> Seesaw {
    Seesaw::new(
        SeesawSpec {
            pivot: [0.0, 0.5],
            back,
            front,
            thickness: 0.04,
            top: 0.02,
            mass: 10.0,
            angle: 0.0,
            damping: 0.0,
        },
        G,
    )
}

#[test]
fn unbalanced_plank_starts_with_the_analytic_angular_acceleration() {
    // Front-heavy plank: com at x = 0.1 in front of the pivot, on its axis.
    let p = plank(0.6, 0.4);
    let bodies: [&dyn Multibody; 1] = [&p];
    let mut e = Engine::new(
        &bodies,
        &[0.0],
        &[0.0],
        Terrain::default(),
        ContactParams::default(),
        EngineSettings::default(),
    )
    .unwrap();
    e.step(&bodies);
    let acc = e.v()[0] / e.settings().dt;
    let inertia = 10.0 * (1.0 + 0.04f64.powi(2)) / 12.0 + 10.0 * 0.1f64.powi(2);
    let expect = 10.0 * G * 0.1 / inertia;
    assert!((p.inertia() - inertia).abs() < 1e-12);
    assert!(acc > 0.0, "front-heavy plank tips forward");
    assert!((acc - expect).abs() < 1e-9 * expect);
}

/// A 5 kg box resting on a balanced plank at `d` from the pivot; returns
/// the measured and analytic initial angular accelerations.
fn loaded_plank(d: f64) -> (f64, f64) {
    let contact = ContactParams::default();
    let p = plank(0.5, 0.5);
    let (m, w, h) = (5.0, 0.1, 0.1);
    let bx = RigidBox::new(m, w, h, 5, G);
    let bodies: [&dyn Multibody; 2] = [&p, &bx];
    let d0 = m * G / (contact.stiffness * w);
    let top = 0.5 + 0.02;
    let zc = top + 0.5 * h - d0;
    let mut e = Engine::new(
        &bodies,
        &[0.0, d, zc, 0.0],
        &[0.0; 4],
        Terrain::default(),
        contact,
        EngineSettings::default(),
    )
    .unwrap();
    // Fit psi = a t²/2 over the first 0.1 s (angles stay below 0.06 rad).
    let (mut num, mut den) = (0.0, 0.0);
    for _ in 0..200 {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        let (t, psi) = (e.time(), e.q()[0]);
        let x = 0.5 * t * t;
        num += x * psi;
        den += x * x;
    }
    let measured = num / den;
    // Rigid plank + box about the pivot.
    let r2 = d * d + (zc - 0.5).powi(2);
    let analytic = m * G * d / (p.inertia() + bx.inertia() + m * r2);
    (measured, analytic)
}

#[test]
fn loaded_seesaw_tips_toward_the_load_with_the_analytic_acceleration() {
    for d in [0.3, -0.2] {
        let (measured, analytic) = loaded_plank(d);
        eprintln!(
            "see-saw load at d={d}: psi_dd {measured:.4} rad/s^2, analytic (rigid) {analytic:.4}"
        );
        assert_eq!(measured.signum(), d.signum(), "tips toward the load");
        assert!(
            (measured - analytic).abs() < 0.02 * analytic.abs(),
            "d={d}: measured {measured}, analytic {analytic}"
        );
    }
}

#[test]
fn tipped_plank_comes_to_rest_on_the_ground() {
    let p = plank(0.6, 0.4);
    let bodies: [&dyn Multibody; 1] = [&p];
    let mut e = Engine::new(
        &bodies,
        &[0.0],
        &[0.0],
        Terrain::default(),
        ContactParams::default(),
        EngineSettings::default(),
    )
    .unwrap();
    run(&mut e, &bodies, 3.0);
    // Front-bottom corner at (0.6, -0.02) in the plank frame touches z = 0:
    // 0.5 - 0.6 sin psi - 0.02 cos psi = 0.
    let mut psi: f64 = 0.8;
    for _ in 0..50 {
        let g = 0.5 - 0.6 * psi.sin() - 0.02 * psi.cos();
        let dg = -0.6 * psi.cos() + 0.02 * psi.sin();
        psi -= g / dg;
    }
    let got = e.q()[0];
    // Within the contact penetration (sub-mm at the corner).
    assert!(
        (got - psi).abs() * 0.6 < 1e-3,
        "rest angle {got}, geometric {psi}"
    );
    assert!(e.v()[0].abs() < 1e-4);
}

#[test]
fn box_sliding_into_a_step_riser_is_stopped_not_lifted() {
    // 50 mm vertical step at x = 0.5; the box slides towards it at 1 m/s.
    let terrain = Terrain::Profile(
        Profile::new(&[[-5.0, 0.0], [0.5, 0.0], [0.5, 0.05], [5.0, 0.05]]).unwrap(),
    );
    let contact = ContactParams {
        friction: 0.1,
        ..Default::default()
    };
    let bx = RigidBox::new(10.0, 0.2, 0.1, 5, G);
    let bodies: [&dyn Multibody; 1] = [&bx];
    let d0 = 10.0 * G / (contact.stiffness * 0.2);
    let mut e = Engine::new(
        &bodies,
        &[0.0, 0.05 - d0, 0.0],
        &[1.0, 0.0, 0.0],
        terrain,
        contact,
        EngineSettings::default(),
    )
    .unwrap();
    run(&mut e, &bodies, 1.5);
    let front = e.q()[0] + 0.1;
    eprintln!(
        "box at the riser: front corner x = {front:.5} m, z = {:.5} m",
        e.q()[1] - 0.05
    );
    assert!(front < 0.5 + 1e-3, "passed the riser: {front}");
    assert!(front > 0.45, "reached the riser: {front}");
    assert!(e.q()[1] < 0.05, "not lifted onto the step");
    assert!(e.v()[0] <= 1e-3, "stopped or bounced back");
}

/// The see-saw of the Fig. 1 obstacle (`scenes/seesaw_obstacle.toml`) on its
/// block, released 0.05 rad front-down with no pivot friction.
fn obstacle_plank() -> (Seesaw, Terrain) {
    let plank = Seesaw::new(
        SeesawSpec {
            pivot: [1.45, 0.075],
            back: 0.55,
            front: 0.45,
            thickness: 0.05,
            top: 0.025,
            mass: 8.0,
            angle: 0.0,
            damping: 0.0,
        },
        G,
    );
    let block = [
        [-5.0, 0.0],
        [0.5, 0.0],
        [0.5, 0.05],
        [1.0, 0.05],
        [1.0, 0.0],
        [8.0, 0.0],
    ];
    (plank, Terrain::Profile(Profile::new(&block).unwrap()))
}

#[test]
fn obstacle_plank_alone_only_loses_energy_and_comes_to_rest_on_its_block() {
    // Its centre of mass is 50 mm behind the pivot: it swings back, strikes
    // the block with its rear end and rests there (bottom face on the
    // block top at psi = 0). The penalty contact may only dissipate: the
    // mechanical energy never rises above its start, the rebounds die out.
    let (p, terrain) = obstacle_plank();
    let bodies: [&dyn Multibody; 1] = [&p];
    let mut e = Engine::new(
        &bodies,
        &[0.05],
        &[0.0],
        terrain,
        ContactParams::default(),
        EngineSettings::default(),
    )
    .unwrap();
    let e0 = e.energy(&bodies).total();
    let (mut worst, mut strikes, mut was_in_contact) = (f64::NEG_INFINITY, 0, false);
    for _ in 0..(2.0 / e.settings().dt).round() as usize {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        worst = worst.max(e.energy(&bodies).total() - e0);
        let touching = e.q()[0] < 1e-4;
        if touching && !was_in_contact {
            strikes += 1;
        }
        was_in_contact = touching;
    }
    let drop = e0 - e.energy(&bodies).total();
    eprintln!(
        "plank: start {e0:.4} J, largest rise {worst:.2e} J, lost {drop:.4} J, \
         {strikes} strikes, end psi {:.2e} rad, rate {:.2e} rad/s",
        e.q()[0],
        e.v()[0]
    );
    assert!(worst < 1e-6, "energy rose by {worst} J");
    // Released 0.05 rad up, it had m g (0.05 m)(sin 0.05) ~ 0.2 J to lose.
    assert!(drop > 0.15, "the impacts dissipate: lost {drop} J");
    assert!(e.q()[0].abs() < 1e-3 && e.v()[0].abs() < 1e-3);
}
