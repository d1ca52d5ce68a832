//! Walking in closed loop (Sec. V-VII of the paper put together): the
//! pattern generator that turns step primitives into a walk (start, cyclic
//! mirrored steps, stop), the walking controller behind the simulator's
//! controller interface (the balancing controller with feet switching
//! between balancing and interaction mode on the planned contact sequence,
//! touchdown from the measured contact, the foot-placement heuristic (17)),
//! and a fall detector. See `docs/walking.md`.
mod controller;
mod cot;
mod error;
pub mod experiment;
mod fall;
mod momentum;
mod output;
mod pattern;
mod ramp;
mod record;
mod reference;
mod replan;
mod run;
mod scene;
mod sequence;
mod swing;

pub use controller::{Touchdown, WalkController, WalkSettings, WalkTick};
pub use cot::{Cot, CotAccumulator};
pub use error::WalkError;
pub use fall::{FallDetector, FallLimits, FallState};
pub use momentum::{momentum_velocity, NominalMomentum};
pub use output::{com_svg, fig8_svg, footholds_svg, write_walk};
pub use pattern::{
    integral_smooth_step, PatternGenerator, PatternInput, PatternOutput, PatternSettings, WalkPhase,
};
pub use ramp::{bump, smooth_step, Ramp};
pub use record::{TraceRow, WalkRecord};
pub use reference::{
    mirror, RefSample, StepFrame, StepReference, Warp, BLEND_DEGREE, MIN_KNEE_RAD,
};
pub use replan::{ReplanInput, ReplanSettings, ReplanStats, StepReplanner, SwingRetarget};
pub use run::{
    run_sequence_walk, run_walk, walk_scene, WalkMetrics, WalkResult, WalkSpec, WalkStatus,
};
pub use scene::{place_for_walk, walk_controller, walk_duration, WalkFieldError, WalkSceneSpec};
pub use sequence::{
    blend_margins, library_reference, BlendMargin, LibraryWalkReport, Selection, SequenceRecord,
    SequenceStats, StepSequence,
};
pub use swing::SwingLift;
