//! Push recovery of the balancing controller against the ankle-strategy
//! bound `m omega d` (issue 15): 0.1 s pushes at the trunk and 0.2 m above
//! it, forward and backward, with and without the sensor noise and 5 %
//! heavier plant of `scenes/push.toml` (and its feedforward: the first
//! `tau_d` derivative only).
//!
//! The quick test (noise-free, at the trunk) runs in CI. The full sweep is
//! heavy in a debug build; run it with
//! `cargo test --release --test control_push_sweep -- --ignored --nocapture`.
use rayon::prelude::*;
use seawalk::control::balance::BalanceSettings;
use seawalk::control::capture::{ankle_strategy_bound, push_height, AnkleBound};
use seawalk::model::Model;
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::Simulation;

/// The feedforward of `scenes/push.toml` (with noise).
const NOISY_FEEDFORWARD: &str =
    "torque_derivative_cutoff_hz = 15.0\ntorque_second_derivative = false\n";

const NOISE: &str = "[robot]\nmass_scale = [1.05]\n[noise]\nseed = 7\nbase_pos = 0.0005\n\
    base_angle = 0.001\nbase_vel = 0.005\nbase_rate = 0.01\njoint_pos = 0.0002\n\
    joint_vel = 0.005\nmotor_pos = 0.0002\nmotor_vel = 0.005\ntorque = 0.5\n";

/// Does the robot survive `impulse` [N s] (negative: backward)?
fn survives(model: &Model, impulse: f64, offset: f64, noisy: bool) -> bool {
    let mut text = format!(
        "[sim]\nduration_s = 3.5\n[controller]\nkind = \"balance\"\n{}\
         [[push]]\nstart_s = 0.5\nduration_s = 0.1\nforce_n = {}\noffset_m = {offset}\n\
         [log]\nanimation = false\nplot = false\n",
        // As in scenes/push.toml: the first tau_d derivative only, at 15 Hz.
        if noisy { NOISY_FEEDFORWARD } else { "" },
        impulse / 0.1
    );
    if noisy {
        text += NOISE;
    }
    let scene = Scene::from_toml(&text, "push_sweep.toml", model).unwrap();
    let mut sim = Simulation::new(&scene, model.clone()).unwrap();
    !sim.run().fell()
}

/// `m omega d`: the bound for a push without angular impulse.
fn bound(model: &Model, noisy: bool) -> AnkleBound {
    let m = model.total_mass() * if noisy { 1.05 } else { 1.0 };
    let lim = BalanceSettings::default().distribution.limits;
    ankle_strategy_bound(model, &model.nominal_posture(), &lim, m)
}

/// The ankle-strategy bound for the push `offset` [m] up the trunk: its
/// angular impulse about the CoM counted (`m omega d h / H`).
fn bound_at(model: &Model, noisy: bool, offset: f64) -> AnkleBound {
    bound(model, noisy).for_push_height(push_height(model, &model.nominal_posture(), offset))
}

/// Pushes at 90 % of the ankle bound are recovered on both sides (forward
/// 26.4 N s fell before the f_z cap fix, see docs/control.md); 1.6 times
/// the bound falls on both sides.
#[test]
fn trunk_pushes_near_the_ankle_bound_are_recovered() {
    let model = Model::bundled();
    let b = bound(&model, false);
    println!(
        "bound: forward {:.1} N s, backward {:.1} N s",
        b.forward_ns, b.backward_ns
    );
    let cases = [
        (0.9 * b.forward_ns, true),
        (-0.9 * b.backward_ns, true),
        (1.6 * b.forward_ns, false),
        (-1.6 * b.backward_ns, false),
    ];
    let got: Vec<bool> = cases
        .par_iter()
        .map(|&(p, _)| survives(&model, p, 0.0, false))
        .collect();
    for ((p, want), ok) in cases.iter().zip(got) {
        assert_eq!(ok, *want, "impulse {p:.1} N s");
    }
}

/// One sweep over `grid` [N s] (magnitudes, `sign` the direction): the
/// survivals, the largest impulse survived, whether survival is monotone,
/// and the survivals as a string of `o` and `x`.
struct Sweep {
    best: f64,
    monotone: bool,
    marks: String,
}

fn sweep(model: &Model, grid: &[f64], sign: f64, offset: f64, noisy: bool) -> Sweep {
    let ok: Vec<bool> = grid
        .par_iter()
        .map(|&p| survives(model, sign * p, offset, noisy))
        .collect();
    Sweep {
        best: grid
            .iter()
            .zip(&ok)
            .filter(|(_, &o)| o)
            .map(|(p, _)| *p)
            .fold(0.0, f64::max),
        monotone: ok.windows(2).all(|w| w[0] || !w[1]),
        marks: ok.iter().map(|&o| if o { 'o' } else { 'x' }).collect(),
    }
}

fn side(sign: f64) -> &'static str {
    if sign > 0.0 {
        "forward "
    } else {
        "backward"
    }
}

/// The 2.5 N s grid of the sweeps.
fn coarse_grid() -> Vec<f64> {
    (0..11).map(|k| 10.0 + 2.5 * k as f64).collect()
}

#[test]
#[ignore = "heavy: 8 sweeps of 11 impulses; run in release"]
fn push_sweeps_are_monotone_and_reach_the_ankle_bound() {
    let model = Model::bundled();
    let grid = coarse_grid();
    let mut short = Vec::new();
    for noisy in [false, true] {
        let plain = bound(&model, noisy);
        for offset in [0.0, 0.2] {
            let b = bound_at(&model, noisy, offset);
            let sides = [
                (1.0, b.forward_ns, plain.forward_ns),
                (-1.0, b.backward_ns, plain.backward_ns),
            ];
            for (sign, limit, lin) in sides {
                let Sweep {
                    best,
                    monotone,
                    marks,
                } = sweep(&model, &grid, sign, offset, noisy);
                println!(
                    "noise {noisy:5} offset {offset:.1} {}: {marks}  best {best:5.1} N s, \
                     ankle bound {limit:5.1} N s ({:3.0} %, push {:.2} m up), \
                     m omega d {lin:5.1} N s ({:3.0} %), monotone {monotone}",
                    side(sign),
                    100.0 * best / limit,
                    b.push_height_m,
                    100.0 * best / lin,
                );
                if best < 0.9 * limit || !monotone {
                    short.push((noisy, offset, sign, monotone));
                }
            }
        }
    }
    // On this grid every sweep is monotone and the four trunk sweeps reach
    // 90 % of their bound on both sides; a 2.5 N s step is a tenth of the
    // 0.2 m bounds, so those are asserted on the fine grid below.
    assert!(
        !short
            .iter()
            .any(|&(_, o, _, monotone)| !monotone || o == 0.0),
        "non-monotone or below 90 % of the bound: {short:?}"
    );
}

/// Survival on a 0.5 N s grid within 5 N s of each sweep's threshold on
/// the 2.5 N s grid (its best): every sweep monotone and at least 90 % of
/// its ankle-strategy bound (the push's angular impulse counted), printed
/// beside `m omega d` (the 0.2 m sweeps stay below 90 % of that, see
/// docs/control.md).
#[test]
#[ignore = "heavy: 8 sweeps of 32 impulses; run in release"]
fn fine_grids_near_the_thresholds() {
    let model = Model::bundled();
    let mut short = Vec::new();
    for noisy in [false, true] {
        let plain = bound(&model, noisy);
        for offset in [0.0, 0.2] {
            let b = bound_at(&model, noisy, offset);
            let sides = [
                (1.0, b.forward_ns, plain.forward_ns),
                (-1.0, b.backward_ns, plain.backward_ns),
            ];
            for (sign, limit, lin) in sides {
                let coarse = sweep(&model, &coarse_grid(), sign, offset, noisy);
                let grid: Vec<f64> = (0..21)
                    .map(|k| coarse.best - 5.0 + 0.5 * k as f64)
                    .collect();
                let fine = sweep(&model, &grid, sign, offset, noisy);
                println!(
                    "noise {noisy:5} offset {offset:.1} {}: {:.1}..{:.1} {}  \
                     best {:.1} N s, ankle bound {limit:.1} ({:.0} %), m omega d {lin:.1} \
                     ({:.0} %), monotone {}",
                    side(sign),
                    grid[0],
                    grid[20],
                    fine.marks,
                    fine.best,
                    100.0 * fine.best / limit,
                    100.0 * fine.best / lin,
                    fine.monotone
                );
                if fine.best < 0.9 * limit || !fine.monotone {
                    short.push((noisy, offset, sign, fine.best, limit));
                }
            }
        }
    }
    assert!(short.is_empty(), "non-monotone or below 90 %: {short:?}");
}
