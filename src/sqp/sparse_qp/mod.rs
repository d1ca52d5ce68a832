//! A sparse, warm-startable convex QP solver for large SQP subproblems:
//! a primal-dual active-set method on a KKT system whose sparsity pattern
//! never changes (inactive rows are switched off by values), so AMD and the
//! symbolic factorisation happen once and each iteration is one numeric
//! QDLDL refactorisation plus a refined solve. Warm-started from the
//! previous solve's active set; every answer is certified on the QP's own
//! KKT conditions, and clarabel (interior point) takes over when the
//! certificate fails or the iteration limit is hit. See `docs/sqp.md`.
//!
//! ```
//! use seawalk::sqp::{CscPattern, SparseQp, SparseQpSettings, SparseQpStatus};
//! // min 0.5 (x0^2 + x1^2) - x0 - x1  s.t.  x0 + x1 <= 1,  0 <= x0 <= 0.2
//! let p = CscPattern::from_entries(2, 2, &[(0, 0), (1, 1)]).unwrap();
//! let a = CscPattern::from_entries(2, 2, &[(0, 0), (0, 1), (1, 0)]).unwrap();
//! let inf = f64::INFINITY;
//! let mut qp = SparseQp::new(p, a, &[-inf, 0.0], &[1.0, 0.2], SparseQpSettings::default()).unwrap();
//! qp.update_p(&[1.0, 1.0]);
//! qp.update_q(&[-1.0, -1.0]);
//! qp.update_a(&[1.0, 1.0, 1.0]); // CSC order: (0,0) (1,0) (0,1)
//! assert_eq!(qp.solve(), SparseQpStatus::Solved);
//! assert!((qp.x()[0] - 0.2).abs() < 1e-12 && (qp.x()[1] - 0.8).abs() < 1e-12);
//! assert!((qp.y()[0] - 0.2).abs() < 1e-12); // x1 - 1 + y0 = 0
//! ```
mod fallback;
mod kkt;
mod settings;
mod solver;
mod sqp_step;
mod status;

pub use settings::SparseQpSettings;
pub use solver::SparseQp;
pub use sqp_step::SparseActiveSet;
pub use status::{SparseQpError, SparseQpInfo, SparseQpStatus};
