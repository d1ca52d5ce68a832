//! The simulation loop allocates nothing after setup: the number of heap
//! allocations of a run does not grow with its length.
use seawalk::bench::alloc_counter::{thread_allocations, CountingAlloc};
use seawalk::model::Model;
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::Simulation;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations_of_run(seconds: f64) -> usize {
    let model = Model::bundled();
    let text = format!(
        "[sim]\nduration_s = {seconds}\n[controller]\nkind = \"stand\"\n\
         [[seesaw]]\npivot = [2.0, 0.08]\nback = 0.5\nfront = 0.5\nthickness = 0.04\ntop = 0.02\nmass = 5.0\n\
         [[push]]\nstart_s = 0.05\nduration_s = 0.05\nforce_n = 50.0\n\
         [noise]\njoint_pos = 0.001\n"
    );
    let scene = Scene::from_toml(&text, "alloc.toml", &model).unwrap();
    let mut sim = Simulation::new(&scene, model).unwrap();
    let before = thread_allocations();
    let out = sim.run();
    let n = (thread_allocations() - before) as usize;
    assert_eq!(out.status.label(), "completed");
    n
}

#[test]
fn run_allocations_do_not_grow_with_duration() {
    // One warm-up run first: process-wide lazy initialisation (std's
    // thread-locals, the first stderr/stdout use, the test harness's own
    // bookkeeping on another thread) lands on whichever run comes first, and
    // how much of it there is differs between machines.
    let _ = allocations_of_run(0.1);
    let short = allocations_of_run(0.1);
    let long = allocations_of_run(1.0);
    eprintln!("allocations during run: 0.1 s -> {short}, 1.0 s -> {long}");
    assert_eq!(short, long, "the step loop allocates");
}
