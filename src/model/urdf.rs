//! What the Rust side needs from the URDF at run time — joint limits and
//! foot geometry — read from the file with `urdf-rs` and checked against
//! the numbers the codegen compiled into the kernels, so a URDF edited
//! after generation is reported by field, not silently ignored.
//!
//! Foot geometry follows the codegen's rule (`codegen/urdf.py`,
//! `foot_extent`): the heel/toe extent of each sole frame is the x range of
//! the collision boxes of the sole's parent link (and of the links fixed to
//! it), relative to the sole frame's origin.
use super::ModelError;
use seawalk_generated::model as k;
use std::path::Path;

/// The sole frames, left then right (as the kernels).
pub const SOLE_FRAMES: [&str; 2] = ["l_sole", "r_sole"];

/// Joint limits and foot geometry of one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfFacts {
    /// Lower joint limits, in the order of `q` \[rad\].
    pub joint_lower: [f64; 6],
    /// Upper joint limits \[rad\].
    pub joint_upper: [f64; 6],
    /// Link-side torque limits \[Nm\].
    pub joint_effort: [f64; 6],
    /// Joint speed limits \[rad/s\].
    pub joint_velocity: [f64; 6],
    /// (heel, toe) of the [left, right] foot along its sole x axis \[m\].
    pub foot_extent: [[f64; 2]; 2],
}

impl UrdfFacts {
    /// The numbers compiled into the kernels.
    pub fn compiled() -> UrdfFacts {
        UrdfFacts {
            joint_lower: k::JOINT_LOWER,
            joint_upper: k::JOINT_UPPER,
            joint_effort: k::JOINT_EFFORT,
            joint_velocity: k::JOINT_VELOCITY,
            foot_extent: k::FOOT_EXTENT,
        }
    }

    /// Read them from the URDF at `path` (joints named as the kernels').
    pub fn read(path: &Path) -> Result<UrdfFacts, ModelError> {
        let file = path.display().to_string();
        let bad = |field: String, reason: String| ModelError::Urdf {
            file: file.clone(),
            field,
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        let robot = urdf_rs::read_from_string(&text).map_err(|e| {
            let msg = e.to_string();
            bad("XML".into(), msg.lines().next().unwrap_or("").to_string())
        })?;
        let mut f = UrdfFacts::compiled();
        for (i, name) in k::JOINT_NAMES.iter().enumerate() {
            let j = robot
                .joints
                .iter()
                .find(|j| j.name == *name)
                .ok_or_else(|| bad(format!("joint '{name}'"), "missing".into()))?;
            f.joint_lower[i] = j.limit.lower;
            f.joint_upper[i] = j.limit.upper;
            f.joint_effort[i] = j.limit.effort;
            f.joint_velocity[i] = j.limit.velocity;
        }
        for (s, sole) in SOLE_FRAMES.iter().enumerate() {
            let pj = robot
                .joints
                .iter()
                .find(|j| j.child.link == *sole)
                .ok_or_else(|| bad(format!("link '{sole}'"), "no joint leads to it".into()))?;
            let foot = &pj.parent.link;
            let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
            collision_x_range(&robot, foot, 0.0, &mut x0, &mut x1);
            if x0 >= x1 || !x0.is_finite() {
                return Err(bad(
                    format!("link '{foot}' <collision>"),
                    format!("no box giving the heel/toe extent of '{sole}'"),
                ));
            }
            f.foot_extent[s] = [x0 - pj.origin.xyz[0], x1 - pj.origin.xyz[0]];
        }
        Ok(f)
    }

    /// Every number of `self` (the URDF) that differs from `kernels` beyond
    /// round-off, one "what: URDF a, kernels b" each.
    pub fn differences(&self, kernels: &UrdfFacts) -> Vec<String> {
        let mut out = Vec::new();
        let mut cmp = |what: String, a: f64, b: f64| {
            if (a - b).abs() > 1e-12 * (1.0 + b.abs()) {
                out.push(format!("{what}: URDF {a}, kernels {b}"));
            }
        };
        for (i, name) in k::JOINT_NAMES.iter().enumerate() {
            cmp(
                format!("joint '{name}' lower"),
                self.joint_lower[i],
                kernels.joint_lower[i],
            );
            cmp(
                format!("joint '{name}' upper"),
                self.joint_upper[i],
                kernels.joint_upper[i],
            );
            cmp(
                format!("joint '{name}' effort"),
                self.joint_effort[i],
                kernels.joint_effort[i],
            );
            cmp(
                format!("joint '{name}' velocity"),
                self.joint_velocity[i],
                kernels.joint_velocity[i],
            );
        }
        for (s, sole) in SOLE_FRAMES.iter().enumerate() {
            for (e, end) in ["heel", "toe"].iter().enumerate() {
                cmp(
                    format!("foot '{sole}' {end}"),
                    self.foot_extent[s][e],
                    kernels.foot_extent[s][e],
                );
            }
        }
        out
    }
}

/// Widen `[x0, x1]` by the x range of the collision boxes of `link`
/// (shifted by `dx`) and of the links fixed to it.
fn collision_x_range(robot: &urdf_rs::Robot, link: &str, dx: f64, x0: &mut f64, x1: &mut f64) {
    if let Some(l) = robot.links.iter().find(|l| l.name == link) {
        for c in &l.collision {
            if let urdf_rs::Geometry::Box { size } = &c.geometry {
                let cx = dx + c.origin.xyz[0];
                *x0 = x0.min(cx - 0.5 * size[0]);
                *x1 = x1.max(cx + 0.5 * size[0]);
            }
        }
    }
    for j in &robot.joints {
        if j.parent.link == link && matches!(j.joint_type, urdf_rs::JointType::Fixed) {
            collision_x_range(robot, &j.child.link, dx + j.origin.xyz[0], x0, x1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bundled() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/c_runner.urdf")
    }

    #[test]
    fn the_bundled_urdf_agrees_with_the_kernels() {
        let f = UrdfFacts::read(&bundled()).unwrap();
        assert_eq!(f.differences(&UrdfFacts::compiled()), Vec::<String>::new());
        // The foot is longer in front of the sole origin than behind it.
        assert!(f.foot_extent[0][0] < 0.0 && f.foot_extent[0][1] > -f.foot_extent[0][0]);
    }

    #[test]
    fn an_edited_limit_and_foot_are_named() {
        let text = std::fs::read_to_string(bundled()).unwrap();
        let edited = text
            .replacen(
                r#"<limit lower="-0.9" upper="0.9""#,
                r#"<limit lower="-0.7" upper="0.9""#,
                1,
            )
            .replacen(
                r#"<box size="0.26 0.10 0.02"/>"#,
                r#"<box size="0.30 0.10 0.02"/>"#,
                1,
            );
        assert_ne!(edited, text);
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("edited.urdf");
        std::fs::write(&p, edited).unwrap();
        let diffs = UrdfFacts::read(&p)
            .unwrap()
            .differences(&UrdfFacts::compiled());
        assert!(
            diffs.iter().any(|s| s.contains("lower: URDF -0.7")),
            "{diffs:?}"
        );
        assert!(
            diffs.iter().any(|s| s.starts_with("foot 'l_sole' heel")),
            "{diffs:?}"
        );
        assert!(
            diffs.iter().any(|s| s.starts_with("foot 'l_sole' toe")),
            "{diffs:?}"
        );
    }
}
