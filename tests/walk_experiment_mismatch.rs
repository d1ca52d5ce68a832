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
        let r = seawalk::walk::run_walk(
            &model,
            &p,
            &s,
            seawalk::sim::simulation::Recording::Off,
            &mut |_| {},
        )
        .unwrap();
        r.outcome.final_y
    };
    let (a, b, c) = (walk(3), walk(3), walk(4));
    assert_eq!(a, b, "the same seed must replay exactly");
    assert_ne!(a, c, "another seed must give other noise");

    // The tick benchmark's replay of a walk allocates nothing.
    let b = seawalk::bench::walk::run(&model, &p, 2).unwrap();
    eprintln!(
        "bench walk (dev profile): walk median {:.2} us, balance {:.2} us, ratio {:.2}",
        b.walk_us.median, b.balance_us.median, b.ratio
    );
    assert_eq!(b.walk_status, "completed");
    assert_eq!(b.walk_allocations, Some(0));
    assert!(b.ticks > 3000 && b.walk_us.median > 0.0 && b.balance_us.median > 0.0);
}
