//! Closed-loop simulator: rigid bodies, SEA motors, compliant contacts,
//! terrain (steps, slopes, see-saw), pushes, sensor noise and model
//! mismatch. See `docs/sim.md` for the models and measured checks.
//!
//! Layers, bottom up: [`body`] (the [`body::Multibody`] trait every body
//! implements), [`contact`] (the point contact law), [`terrain`],
//! [`engine`] (the stiff-stable fixed-step integrator over any set of
//! bodies, with its force evaluation in a private `assembly` module),
//! concrete bodies ([`rigid_box`], [`seesaw`], [`robot`] with
//! [`actuator`] and [`joint_stop`]); then the closed loop: [`controller`] (the trait the
//! simulator calls at 1 kHz, `passive`, `stand`), [`balance_stand`] (the
//! balancing controller behind that trait), [`sensor`] noise, [`scene`]
//! files, [`simulation`] (the run), [`record`], [`output`], [`anim`],
//! [`plot`].
pub mod actuator;
pub mod anim;
mod assembly;
pub mod balance_stand;
pub mod body;
pub mod contact;
pub mod controller;
pub mod engine;
pub mod joint_stop;
pub mod output;
pub mod plot;
pub mod record;
pub mod rigid_box;
pub mod robot;
pub mod scene;
pub mod seesaw;
pub mod sensor;
pub mod simulation;
pub mod terrain;
