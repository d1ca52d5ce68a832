//! SEA cascade (30)-(31) on the motor model (4): torque tracking with the
//! paper's gains, bandwidth, saturation, typed errors.
use nalgebra::{Matrix6, Vector6};
use seawalk::control::motor_model::{LinkLoad, SeaPlant};
use seawalk::control::sea::{SeaController, SeaGains, SeaInput, SeaLimits};
use seawalk::control::ControlError;
use std::f64::consts::TAU;

const DT: f64 = 1e-3;

fn k_paper() -> Matrix6<f64> {
    Matrix6::from_diagonal(&Vector6::new(451.0, 560.0, 423.0, 451.0, 560.0, 423.0))
}
fn b_paper() -> Matrix6<f64> {
    Matrix6::identity() * 1.62
}

/// The cascade's input for a constant `tau_d` on every joint, derivatives
/// zero, state from the plant.
fn input(plant: &SeaPlant, td: f64) -> SeaInput {
    SeaInput {
        tau_d: Vector6::repeat(td),
        taud_d: Vector6::zeros(),
        taudd_d: Vector6::zeros(),
        q: plant.q,
        qd: plant.qd,
        qdd: Vector6::zeros(),
        theta: plant.theta,
        thetad: plant.thetad,
    }
}

struct Run {
    /// Amplitude ratio |tau| / |tau_d| at the drive frequency (hip joint).
    gain: f64,
    /// Phase of tau relative to tau_d [rad] (negative = lag).
    phase: f64,
    /// RMS tracking error over the evaluated periods, relative to amplitude.
    rel_rms: f64,
    max_tau_m: f64,
    max_thetad: f64,
}

/// Drive all joints with `amp sin(2 pi f t)` for `periods`, evaluate the last
/// half. `feedforward` supplies the exact torque derivatives.
fn run(f: f64, amp: f64, load: LinkLoad, feedforward: bool, friction: bool) -> Run {
    let (k, b) = (k_paper(), b_paper());
    let mut ctl =
        SeaController::new(&k, &b, SeaGains::default(), SeaLimits::default(), DT).unwrap();
    let mut plant = SeaPlant::new(k, b, load);
    if friction {
        plant.viscous = 2.0;
        plant.coulomb = 3.0;
    }
    let w = TAU * f;
    let periods = f.ceil().max(6.0);
    let ticks = (periods / f / DT).round() as usize;
    let start = ticks / 2;
    let (mut s_sin, mut s_cos, mut e2, mut a2, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut max_tm, mut max_v): (f64, f64) = (0.0, 0.0);
    for t in 0..ticks {
        let time = t as f64 * DT;
        let td = amp * (w * time).sin();
        let mut u = input(&plant, td);
        if feedforward {
            u.taud_d = Vector6::repeat(amp * w * (w * time).cos());
            u.taudd_d = Vector6::repeat(-amp * w * w * (w * time).sin());
            if let LinkLoad::Inertia(j) = load {
                u.qdd = Vector6::from_fn(|i, _| td / j[i]);
            }
        }
        let out = ctl.step(&u).unwrap();
        max_tm = max_tm.max(out.tau_m.abs().max());
        plant.advance(&out.tau_m, DT, 10);
        max_v = max_v.max(plant.thetad.abs().max());
        if t >= start {
            // tau after the tick is the response to the command at `time`.
            let tau = plant.tau()[0];
            let tn = time + DT;
            s_sin += tau * (w * tn).sin();
            s_cos += tau * (w * tn).cos();
            let e = tau - amp * (w * tn).sin();
            e2 += e * e;
            a2 += (amp * (w * tn).sin()).powi(2);
            n += 1.0;
        }
    }
    let (c_s, c_c) = (2.0 * s_sin / n, 2.0 * s_cos / n);
    let _ = a2;
    Run {
        gain: c_s.hypot(c_c) / amp,
        phase: c_c.atan2(c_s),
        rel_rms: (e2 / n).sqrt() / amp,
        max_tau_m: max_tm,
        max_thetad: max_v,
    }
}

/// First frequency on a log sweep where the response leaves the
/// -3 dB band or lags by more than 45 degrees.
fn bandwidth(load: LinkLoad, feedforward: bool) -> f64 {
    let mut f = 2.0;
    while f < 200.0 {
        let r = run(f, 1.0, load, feedforward, true);
        if r.gain < 0.5f64.sqrt() || r.gain > 2f64.sqrt() || r.phase < -TAU / 8.0 {
            return f;
        }
        f *= 1.12;
    }
    f
}

#[test]
fn tracks_5hz_torque_sine_with_paper_gains() {
    let locked = run(5.0, 30.0, LinkLoad::Locked, true, true);
    println!(
        "5 Hz, 30 Nm, locked link: gain {:.4}, phase {:.2} deg, rel rms {:.4}",
        locked.gain,
        locked.phase.to_degrees(),
        locked.rel_rms
    );
    assert!(locked.rel_rms < 0.05, "{}", locked.rel_rms);
    assert!((locked.gain - 1.0).abs() < 0.05);
    let hip = run(5.0, 30.0, LinkLoad::Inertia([2.7; 6]), true, true);
    println!(
        "5 Hz, 30 Nm, 2.7 kg m^2 link: gain {:.4}, phase {:.2} deg, rel rms {:.4}",
        hip.gain,
        hip.phase.to_degrees(),
        hip.rel_rms
    );
    assert!(hip.rel_rms < 0.1, "{}", hip.rel_rms);
    // Without the derivative feedforward the cascade alone lags clearly.
    let fb = run(5.0, 30.0, LinkLoad::Locked, false, true);
    println!(
        "5 Hz feedback only: gain {:.4}, phase {:.2} deg, rel rms {:.4}",
        fb.gain,
        fb.phase.to_degrees(),
        fb.rel_rms
    );
    assert!(fb.rel_rms > locked.rel_rms);
}

#[test]
fn reports_bandwidth() {
    let full = bandwidth(LinkLoad::Locked, true);
    let fb = bandwidth(LinkLoad::Locked, false);
    println!("torque bandwidth (locked link, friction): with feedforward {full:.1} Hz, feedback only {fb:.1} Hz");
    assert!(full > 5.0 && fb > 1.0 && full > fb);
}

#[test]
fn saturation_is_respected() {
    // 150 Nm at 5 Hz needs ~10 rad/s motor speed: beyond 5.2 rad/s.
    let r = run(5.0, 150.0, LinkLoad::Locked, true, false);
    println!(
        "150 Nm at 5 Hz: max |tau_m| {:.1} Nm, max |thetad| {:.3} rad/s, gain {:.3}",
        r.max_tau_m, r.max_thetad, r.gain
    );
    assert!(r.max_tau_m <= 400.0 + 1e-9);
    assert!(r.max_thetad <= 5.2 * 1.01, "{}", r.max_thetad);
    assert!(r.gain < 0.9, "saturated drive cannot reach full amplitude");
}

#[test]
fn bad_input_gives_typed_errors() {
    let mut k = k_paper();
    k[(2, 2)] = 0.0;
    let e = SeaController::new(
        &k,
        &b_paper(),
        SeaGains::default(),
        SeaLimits::default(),
        DT,
    );
    assert!(matches!(
        e,
        Err(ControlError::NotPositiveDefinite {
            what: "joint stiffness K",
            ..
        })
    ));
    let mut c = SeaController::new(
        &k_paper(),
        &b_paper(),
        SeaGains::default(),
        SeaLimits::default(),
        DT,
    )
    .unwrap();
    let mut u = SeaInput {
        tau_d: Vector6::zeros(),
        taud_d: Vector6::zeros(),
        taudd_d: Vector6::zeros(),
        q: Vector6::zeros(),
        qd: Vector6::zeros(),
        qdd: Vector6::zeros(),
        theta: Vector6::zeros(),
        thetad: Vector6::zeros(),
    };
    u.theta[4] = f64::NAN;
    assert_eq!(
        c.step(&u),
        Err(ControlError::NonFinite {
            field: "theta",
            index: 4
        })
    );
    let e = SeaController::new(
        &k_paper(),
        &b_paper(),
        SeaGains::default(),
        SeaLimits::default(),
        0.0,
    );
    assert!(matches!(
        e,
        Err(ControlError::BadSetting { field: "dt", .. })
    ));
}

/// Anti-windup: one joint pressed beyond its motor for a second
/// (`tau_d` = 100 Nm on a 60 Nm motor, locked link), then asked for 30 Nm.
/// The integral part stays within the torque limit and the torque settles
/// on 30 Nm: an integrator winding up at `K_V,I thetad_max` = 135 Nm/s
/// while saturated would hold the torque off its target for seconds.
#[test]
fn a_saturated_motor_stores_no_excess() {
    let (k, b) = (k_paper(), b_paper());
    let limits = SeaLimits {
        tau_m_max: 60.0,
        thetad_max: 5.2,
    };
    let mut ctl = SeaController::new(&k, &b, SeaGains::default(), limits, DT).unwrap();
    let mut plant = SeaPlant::new(k, b, LinkLoad::Locked);
    let (mut dev, mut max_integral, mut sat_ticks) = (0.0f64, 0.0f64, 0);
    for t in 0..2000 {
        let td = if t < 1000 { 100.0 } else { 30.0 };
        let u = input(&plant, td);
        let out = ctl.step(&u).unwrap();
        if (200..1000).contains(&t) {
            sat_ticks += usize::from(out.saturated & 1 == 1);
        }
        max_integral = max_integral.max(ctl.integral().abs().max());
        plant.advance(&out.tau_m, DT, 10);
        if t >= 1300 {
            dev = dev.max((plant.tau()[0] - 30.0).abs());
        }
    }
    println!(
        "hip saturated in {sat_ticks} of 800 ticks asked for 100 Nm; max |integral| \
         {max_integral:.2} Nm; max |tau - 30| from 0.3 s after the release {dev:.3} Nm"
    );
    assert!(sat_ticks > 700, "{sat_ticks}");
    assert!(max_integral <= 60.0 + 1e-9);
    assert!(dev < 0.5, "{dev}");
}
