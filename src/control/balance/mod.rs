//! Passivity-based multi-contact balancing (18)-(22) on the intrinsic
//! stiffness (23)-(29), followed by the SEA motor cascade (30)-(31).
//!
//! Once per tick [`BalanceController::tick`] takes the sensed state, the
//! desired trajectory sample with planned wrenches and contact flags, and
//! returns the desired link torque `tau_d` (22) and the motor torque `tau_m`
//! (30). No allocation after [`BalanceController::new`].
mod controller;
mod io;
mod ramp;
mod settings;

pub use controller::BalanceController;
pub use io::{ControlOutput, DesiredSample, OutputFlags, SensedState};
pub use ramp::ContactRamp;
pub use settings::{BalanceSettings, TaskStiffness};
