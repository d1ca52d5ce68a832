//! The walking closed loop allocates nothing per tick: the allocations of a
//! simulated walk (the calling thread's, after a warm-up run) do not grow
//! with the number of ticks and steps.
use seawalk::bench::alloc_counter::{thread_allocations, CountingAlloc};
use seawalk::model::Model;
use seawalk::sim::simulation::Simulation;
use seawalk::walk::{walk_scene, StepReference, WalkController, WalkSettings, WalkSpec};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

mod walk_common;

fn allocations_of_walk(model: &Model, p: &seawalk::gait::Primitive, seconds: f64) -> u64 {
    let spec = WalkSpec::flat("alloc", 6);
    let (mut scene, pattern) = walk_scene(model, StepReference::new(p).unwrap(), &spec).unwrap();
    scene.sim.duration_s = seconds;
    let ctl = WalkController::new(model, pattern, WalkSettings::default()).unwrap();
    let rec = ctl.record();
    let mut sim = Simulation::with_controller(&scene, model.clone(), Box::new(ctl)).unwrap();
    sim.set_recording(seawalk::sim::simulation::Recording::Off)
        .unwrap();
    let before = thread_allocations();
    let out = sim.run();
    let n = thread_allocations() - before;
    assert_eq!(out.status.label(), "completed", "{}", out.status.reason());
    assert!(rec.borrow().ticks > 0);
    n
}

#[test]
fn walking_ticks_do_not_allocate() {
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let _ = allocations_of_walk(&model, &p, 0.2);
    // 1.0 s: standing and the start; 3.0 s: three more steps with touchdowns.
    let short = allocations_of_walk(&model, &p, 1.0);
    let long = allocations_of_walk(&model, &p, 3.0);
    eprintln!("allocations during the walk: 1 s -> {short}, 3 s -> {long}");
    assert_eq!(short, long, "a walking tick allocates");
}
