//! seawalk: optimal and robust walking for series-elastic (SEA) bipeds.
//!
//! The crate follows the data flow of `docs/architecture.md` (which also
//! maps the paper's sections to modules and says how generated code is
//! checked): generated kernels
//! (`seawalk-generated`, produced by `python3 -m codegen` from the URDF) are
//! wrapped by [`model`]; [`sqp`] is a general nonlinear programming solver;
//! [`control`] is the balancing controller and SEA motor control; [`sim`]
//! is the closed-loop simulator; [`spline`] holds the clamped B-splines
//! that trajectories are parameterised by; [`gait`] optimises step
//! primitives, [`planner`] plans steps; [`bench`] holds every benchmark.
//! Each stage uses the one above it only through its small typed API.
#![deny(missing_docs)]
// Units are written in brackets (`[Nm]`, `[rad/s]`), which rustdoc would take for links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod bench;
pub mod cli;
pub mod control;
pub mod demo;
pub mod gait;
pub mod library;
pub mod model;
pub mod planner;
pub mod sim;
pub mod spline;
pub mod sqp;
pub mod util;
pub mod walk;
