//! Balancing control (Sec. VI) and SEA motor control (Sec. VII).
//!
//! * [`balance`]: the controller a simulator calls once per tick:
//!   impedance (18), force distribution (20)-(21), torque mapping (22), SEA
//!   cascade; smooth SSP/DSP ramps.
//! * [`qp`]: small allocation-free dense QP solver (dual active set) with a
//!   clarabel reference; [`distribution`]: the force-distribution QP with its
//!   soft fallback; [`contact`]: the contact model (6) as linear rows, with
//!   separate control and planning margins.
//! * [`stiffness`]: constrained Jacobians and (25)-(29) as linear algebra;
//!   [`intrinsic`]: the same from the model; [`damping`]: generalized
//!   eigenvalue damping design.
//! * [`design`]: `K_x,opt` (33)-(34); [`stiffness_fit`] with [`fit`]: the
//!   constrained fits (35)-(36); [`report`]: `seawalk stiffness`.
//! * [`capture`]: the ankle-strategy bound `m omega d` on a push.
//! * [`sea`]: motor position cascade (30)-(31) with saturation;
//!   [`motor_model`]: the motor-side model (4) for tests.
//!
//! `seawalk bench control` (the tick and the QP timed) lives in `crate::bench::control`.
pub mod balance;
pub mod capture;
pub mod contact;
pub mod damping;
pub mod design;
pub mod distribution;
pub mod error;
pub mod fit;
pub mod intrinsic;
pub mod motor_model;
pub mod qp;
pub mod report;
pub mod sea;
pub mod stiffness;
pub mod stiffness_fit;

pub use error::ControlError;
