//! Balancing control (Sec. VI) and SEA motor control (Sec. VII).
//!
//! * [`qp`]: small allocation-free dense QP solver for the force
//!   distribution (20)-(21), with a clarabel reference.
//! * [`contact`]: the contact model (6) as linear rows, with separate
//!   control and planning margins.
//! * [`sea`]: motor position cascade (30)-(31) with saturation;
//!   [`motor_model`]: the motor-side model (4) for tests.
pub mod contact;
pub mod error;
pub mod motor_model;
pub mod qp;
pub mod sea;

pub use error::ControlError;
pub mod alloc_counter;
pub mod balance;
pub mod bench;
pub mod damping;
pub mod design;
pub mod distribution;
pub mod fit;
pub mod intrinsic;
pub mod report;
pub mod stiffness;
pub mod stiffness_fit;
