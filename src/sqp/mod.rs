//! Ipopt-free SQP for `min f(x) s.t. gl <= g(x) <= gu, xl <= x <= xu`.
//!
//! Each iteration solves a convex QP with clarabel (one solver kept alive,
//! data updated in place), with the exact Lagrangian Hessian convexified on
//! the QP, Gauss-Newton, or damped BFGS; globalises with an l1 merit line
//! search (adaptive penalty) plus a second-order correction; falls back to
//! an elastic QP when the linearisation is inconsistent; stops on Ipopt's
//! scaled KKT tests. See `docs/sqp.md`.
//!
//! ```
//! use seawalk::sqp::{FnProblem, Solver, SqpSettings, SqpStatus, HessianMode};
//! // min (x0 - 1)^2 + (x1 - 2)^2  s.t.  x0 + x1 = 1
//! let p = FnProblem::new(2, 1)
//!     .objective(|x| (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2))
//!     .gradient(|x, g| { g[0] = 2.0 * (x[0] - 1.0); g[1] = 2.0 * (x[1] - 2.0); })
//!     .constraints(|x, g| g[0] = x[0] + x[1])
//!     .jacobian(|_, j| { j[0] = 1.0; j[1] = 1.0; })
//!     .constraint_bounds(vec![1.0], vec![1.0]);
//! let mut s = Solver::new(p, SqpSettings::default().hessian(HessianMode::Bfgs)).unwrap();
//! let r = s.solve();
//! assert_eq!(r.status, SqpStatus::Solved);
//! assert!((r.x[0] - 0.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6);
//! ```
// `!(a > b)` deliberately rejects NaN as well; index loops mirror the math.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]
mod clarabel_qp;
mod dense;
mod dense_active_set;
mod elastic;
mod error;
mod fn_problem;
mod generated;
mod hessian;
mod info;
mod kkt;
mod lbfgs;
mod line_search;
mod noise;
mod pattern;
mod problem;
mod qp;
mod qp_method;
mod scaling;
mod settings;
mod setup;
mod solver;
mod sparse_qp;
mod status;
mod step;
mod subproblem;
mod workspace;

pub use dense_active_set::DenseActiveSet;
pub use error::{Callback, SqpError};
pub use fn_problem::FnProblem;
pub use generated::{
    find_generated, generated_problems, matches_optimum, solve_generated, GeneratedProblem,
};
pub use info::{IterRecord, Kkt, QpInfo, SqpResult, Timings};
pub use noise::{ecnoise, NoiseFloor, NoiseLevel, NoiseSettings};
pub use pattern::RowView;
pub use pattern::{CscPattern, PatternError};
pub use problem::Problem;
pub use qp_method::{
    certify, ActiveSetQp, ActiveSetReport, ActiveSetStatus, QpData, AUTO_DENSE_MAX_N,
    AUTO_DENSE_MIN_FILL, CERTIFY_TOL,
};
pub use settings::{HessianMode, QpMethod, SqpSettings};
pub use setup::DENSE_MAX_N;
pub use solver::Solver;
pub use sparse_qp::{SparseQp, SparseQpError, SparseQpInfo, SparseQpSettings, SparseQpStatus};
pub use status::SqpStatus;
