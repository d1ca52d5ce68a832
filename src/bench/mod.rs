//! Benchmark plumbing shared by `seawalk bench ...`: timing loops and the
//! external baselines (Pinocchio C++, Ipopt through CasADi) built or called
//! in the same run.
pub mod external;
pub mod model;
pub mod stats;
