//! `experiment mismatch` (shortened to 1 m per run): every case runs into
//! its own subdirectory with a row of figures, the nominal case walks, the
//! noise is the seed's (the same seed replays exactly, another one does
//! not), and the walking-tick benchmark's replay allocates nothing.
use seawalk::bench::alloc_counter::CountingAlloc;
use seawalk::model::Model;
use seawalk::walk::experiment::{self, ExperimentOptions, CASES};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

mod walk_common;

#[test]
fn mismatch_runs_every_case_deterministically_by_seed() {
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let d = tempfile::tempdir().unwrap();
    let o = ExperimentOptions {
        quick: true,
        seed: 3,
        adaptation: true,
    };
    let m = experiment::mismatch_over(&model, &p, &o, 1.0, d.path(), &mut |_| {}).unwrap();
    let rows = m["rows"].as_array().unwrap();
    assert_eq!(rows.len(), CASES.len());
    for (r, (name, mass, noise)) in rows.iter().zip(CASES) {
        eprintln!(
            "{name}: {} {:.3} m cot_elec {}",
            r["status"], r["distance_m"], r["cot_elec"]
        );
        assert_eq!(r["case"], name);
        assert_eq!(r["mass_scale"], mass);
        assert_eq!(r["noise"], noise);
        assert!(r["distance_m"].as_f64().unwrap().is_finite());
        for f in ["metrics.json", "log.csv", "walk.csv", "footholds.svg"] {
            assert!(d.path().join(name).join(f).is_file(), "{name}/{f}");
        }
    }
    assert_eq!(rows[0]["status"], "completed", "{:#}", rows[0]);
    assert!(rows[0]["distance_m"].as_f64().unwrap() >= 1.0);
    let c = rows[0]["cot_elec"].as_f64().unwrap();
    assert!(c.is_finite() && c > 0.0);
    for f in ["mismatch_distance.svg", "mismatch_cot.svg", "log.csv"] {
        assert!(d.path().join(f).is_file(), "{f}");
    }
    // The noisy run replays exactly with its seed and differs with another.
    let walk = |seed: u64| {
        let mut s = seawalk::walk::WalkSpec::flat("noise", 4);
        s.scene_toml = experiment::noise_toml(seed);
        let r = walk_common::walk_unrecorded(&model, &p, &s);
        r.outcome.final_y
    };
    let (a, b, c) = (walk(3), walk(3), walk(4));
    assert_eq!(a, b, "the same seed must replay exactly");
    assert_ne!(a, c, "another seed must give other noise");

    // The tick benchmark's replay of a walk allocates nothing.
    let b = seawalk::bench::walk::run(&model, seawalk::bench::walk::WalkSource::Primitive(&p), 2)
        .unwrap();
    eprintln!(
        "bench walk (dev profile): walk median {:.2} us, balance {:.2} us, ratio {:.2}",
        b.walk_us.median, b.balance_us.median, b.ratio
    );
    assert_eq!(b.walk_status, "completed");
    assert_eq!(b.walk_allocations, Some(0));
    assert!(b.ticks > 3000 && b.walk_us.median > 0.0 && b.balance_us.median > 0.0);
}

/// Mean measured-minus-desired CoM height over the second half of the
/// walking steps \[m\].
fn steady_height_error(r: &seawalk::walk::WalkResult) -> f64 {
    let rows: Vec<_> = r
        .record
        .trace
        .iter()
        .filter(|t| {
            matches!(
                t.phase,
                seawalk::walk::WalkPhase::Ssp | seawalk::walk::WalkPhase::Dsp
            )
        })
        .collect();
    let tail = &rows[rows.len() / 2..];
    tail.iter()
        .map(|t| t.com_measured[1] - t.com_desired[1])
        .sum::<f64>()
        / tail.len() as f64
}

#[test]
fn a_lighter_plant_is_carried_by_the_weight_estimate_without_a_height_error() {
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let walk = |estimate_s: f64| {
        let mut s = seawalk::walk::WalkSpec::flat("mass_minus10", 12);
        s.mass_scale = Some(vec![1.0 - experiment::MASS_ERROR]);
        s.walk.weight_estimate_s = estimate_s;
        walk_common::walk_unrecorded(&model, &p, &s)
    };
    // Proportional CoM feedback alone leaves the plant high by about
    // 0.1 m g / K_z (K_z = 1e4 N/m).
    let without = walk(0.0);
    let e0 = steady_height_error(&without);
    let expected = experiment::MASS_ERROR * model.total_mass() * model.gravity_accel() / 1e4;
    eprintln!(
        "without estimate: {:?} {:.2} m, height error {:.2} mm (0.1 m g / K_z = {:.2} mm)",
        without.metrics.status,
        without.metrics.distance_m,
        e0 * 1e3,
        expected * 1e3
    );
    assert!(e0 > 0.5 * expected, "{e0} vs {expected}");
    // With the integral weight estimate (integral time 1 s here, so that
    // it settles within the short walk; the default is slower) the error
    // goes and the walk completes.
    let with = walk(1.0);
    let e1 = steady_height_error(&with);
    eprintln!(
        "with estimate: {:?} {:.2} m, height error {:.2} mm",
        with.metrics.status,
        with.metrics.distance_m,
        e1 * 1e3
    );
    assert_eq!(with.metrics.status, seawalk::walk::WalkStatus::Completed);
    assert!(with.metrics.distance_m > 1.5);
    assert!(e1.abs() < 0.25 * expected, "{e1} vs {expected}");
}
