//! Named standing postures (scene files, `seawalk stiffness --posture`):
//! both legs alike, hip and ankle at minus half the knee angle so the trunk
//! stays upright and the soles flat.
use super::{Model, Vec6, Vec9};
use serde::{Deserialize, Serialize};

/// A named posture.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum, Default,
)]
#[serde(rename_all = "snake_case")]
pub enum Posture {
    /// Knees 0.6 rad (hip, ankle -0.3 rad): the standing posture, CoM about 0.94 m.
    #[default]
    Nominal,
    /// Knees 0.9 rad.
    Crouched,
    /// Knees 0.3 rad.
    Extended,
}

impl Posture {
    /// Every named posture.
    pub const ALL: [Posture; 3] = [Posture::Nominal, Posture::Crouched, Posture::Extended];
    /// Name as in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Posture::Nominal => "nominal",
            Posture::Crouched => "crouched",
            Posture::Extended => "extended",
        }
    }
    /// Knee flexion \[rad\].
    pub fn knee(self) -> f64 {
        match self {
            Posture::Nominal => 0.6,
            Posture::Crouched => 0.9,
            Posture::Extended => 0.3,
        }
    }
    /// Joint angles `q` (hip, knee, ankle per leg) \[rad\].
    pub fn joints(self) -> Vec6 {
        let k = self.knee();
        Vec6::from([-0.5 * k, k, -0.5 * k, -0.5 * k, k, -0.5 * k])
    }
    /// The configuration with the trunk upright and the left sole frame at
    /// the origin.
    pub fn configuration(self, model: &Model) -> Vec9 {
        let mut y = Vec9::zeros();
        y.fixed_rows_mut::<6>(3).copy_from(&self.joints());
        let s = model.sole_pose(super::Foot::Left, &y);
        y[0] -= s[0];
        y[1] -= s[1];
        y
    }
}

impl std::fmt::Display for Posture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
