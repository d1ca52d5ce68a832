//! Balancing control (Sec. VI) and SEA motor control (Sec. VII).
//!
//! * [`qp`]: small allocation-free dense QP solver for the force
//!   distribution (20)-(21).
pub mod qp;
