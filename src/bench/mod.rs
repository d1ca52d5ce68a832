//! Every benchmark of `seawalk bench ...`, one file each, with one
//! statistics helper ([`stats`]: median, p99, min) and the external
//! baselines (Pinocchio C++, Ipopt through CasADi) built or called in the
//! same run. Domain modules carry no timing code; the CLI only parses and
//! prints.
pub mod alloc_counter;
pub mod control;
pub mod external;
pub mod gait;
pub mod gait_warm;
pub mod library;
pub mod model;
pub mod nlp;
pub mod planner;
pub mod sim;
pub mod sim_output;
pub mod stats;
pub mod walk;
