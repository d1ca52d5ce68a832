//! Optimal cyclic step primitives of the SEA biped (Sec. IV).
//!
//! One primitive is a step of length L: the left foot stands at the origin
//! throughout; the right foot lifts off L behind it, swings for `t_ssp`
//! (single support) and lands L ahead of it, then both stand for `t_dsp`
//! while the weight moves to the right foot by the fixed profile alpha(t)
//! of (9). Mirrored and shifted by L, the end state is the start state
//! (cyclicity), so primitives chain into continuous walking.
//!
//! Decision curves are B-splines of the trunk pose and the swing-sole pose
//! ([`Curves`]); both legs' joints follow by closed-form planar IK inside the
//! generated per-grid-point kernel, so the stance contact (8) and step
//! kinematics (12)-(13) hold exactly and the optimiser's freedom is not used
//! up by contact equalities (docs/architecture.md, "Where the paper lives"). See `docs/gait.md`.
mod constraints;
mod curves;
mod error;
mod initial;
mod ocp;
mod output;
mod point;
mod primitive;
mod settings;
mod verify;
mod warm;

pub use constraints::{Group, Limits, RowSpec};
pub use curves::{Coefficients, Curves, N_END, N_U};
pub use error::GaitError;
pub use initial::initial_guess;
pub use ocp::{CheckPoint, GaitOcp, NlpExport, PointMap, RowExport};
pub use output::{fig5_svg, fig6_svg, trajectory_csv, JointPowers, PowerModel};
pub use point::{
    eval as eval_point, motor_side, FOOT_Z, JAC_NNZ, N_OUT, TAU, TAUD, TAUDD, W, Y, YD, YDD,
};
pub use primitive::{
    optimize, optimize_with_tangent, sqp_settings, Primitive, PrimitiveStatus, Splines, Timing,
};
pub use settings::{Actuation, GaitSettings, HessianModel};
pub use verify::{limit_scale, verify, GroupViolation, Sample, Verification, FINE_DT};
pub use warm::{
    tangent, ActiveRow, OnlineSolve, StartKind, StepSolver, StepTangent, StoredTangent, WarmSolve,
    TANGENT_FILE, TANGENT_FORMAT, TANGENT_VERSION,
};
