//! Scene files (TOML): everything a simulation run needs, checked up front
//! so that a bad file fails with its name, the field and the reason.
//!
//! ```toml
//! [sim]        # duration_s, dt_s (0.5 ms), control_dt_s (1 ms), integrator, max_penetration
//! [robot]      # posture ("nominal" | "crouched" | "extended") or q [6], feet_x: placed by its
//!              # feet on the surface below them; or y [9] explicit. yd [9], theta [6],
//!              # thetad [6], mass_scale [1 or 7], points_per_foot, joint_stops
//! [actuator]   # motor_viscous, motor_coulomb, coulomb_speed, damping [1 or 6], saturate
//! [controller] # kind = "passive" | "stand" | "balance" | "walk"; kp, kd, motor_kp, motor_kd (stand);
//!              # torque_derivative_cutoff_hz, torque_second_derivative (balance); primitive, steps, heuristic (walk, see walk::WalkSceneSpec)
//! [contact]    # stiffness, exponent, damping, friction, stick_stiffness, stick_damping
//! [terrain]    # height (flat) or points = [[x, z], ...] (profile)
//! [[seesaw]]   # pivot, back, front, thickness, top, mass, angle, damping
//! [[push]]     # start_s, duration_s, force_n, force_z_n, offset_m
//! [noise]      # seed and standard deviations
//! [fall]       # min_trunk_height, max_trunk_pitch, knee_clearance, stop
//! [log]        # rate_hz, digits, animation, animation_fps, plot
//! ```
//!
//! Each table is checked by its own `TryFrom` into its typed spec; the
//! defaults are the named constants below (the integrator's are shared
//! with [`EngineSettings`](super::engine::EngineSettings)). Every number is
//! checked finite by name (TOML allows `nan` and `inf`).
use super::actuator::ActuatorParams;
use super::contact::ContactParams;
use super::controller::StandGains;
use super::engine::{Integrator, DEFAULT_DT_S, DEFAULT_MAX_PENETRATION_M, MAX_DT_S};
use super::record::Digits;
use super::seesaw::{Seesaw, SeesawSpec};
use super::sensor::NoiseSpec;
use super::terrain::{Profile, Terrain};
use crate::model::{Foot, Mat6, Model, Posture, SeaParams, Vec6, Vec9, JOINT_NAMES, N_LINKS};
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// Default simulated duration \[s\].
pub const DEFAULT_DURATION_S: f64 = 5.0;
/// Longest accepted duration \[s\] (logs are streamed: memory does not grow with it).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Default controller period \[s\] (1 kHz).
pub const DEFAULT_CONTROL_DT_S: f64 = 1e-3;
/// Default contact points per foot.
pub const DEFAULT_POINTS_PER_FOOT: usize = 10;
/// Default `log.csv` rate \[Hz\].
pub const DEFAULT_LOG_RATE_HZ: f64 = 1000.0;
/// Default significant digits per logged number (relative 5e-10, about
/// half the bytes of the exact form).
pub const DEFAULT_LOG_DIGITS: u32 = 9;
/// Default animation frame rate \[1/s\].
pub const DEFAULT_ANIMATION_FPS: f64 = 50.0;
/// Default fall thresholds: hip height \[m\], trunk pitch \[rad\], knee clearance \[m\].
pub const DEFAULT_FALL: (f64, f64, f64) = (0.45, 1.0, 0.02);
/// Explicit `robot.y` leaving a sole more than this off its surface \[m\] gets a warning.
pub const SOLE_GAP_WARNING_M: f64 = 0.003;
/// A start with a sole point deeper than this in a surface \[m\] is rejected.
pub const MAX_START_PENETRATION_M: f64 = 0.01;

/// A scene file that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// The file cannot be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// File name.
        file: String,
        /// OS error.
        reason: String,
    },
    /// TOML syntax or type error.
    #[error("{file}:{line}: {field}: {reason}")]
    Parse {
        /// File name.
        file: String,
        /// 1-based line of the error (0 if unknown).
        line: usize,
        /// `table.key` at that line, as far as it can be told.
        field: String,
        /// The parser's message.
        reason: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{file}: {field}: {reason}")]
    Invalid {
        /// File name.
        file: String,
        /// `table.key` of the offending value.
        field: String,
        /// What is required.
        reason: String,
    },
}

/// A rejected value inside one table: `table.key` and why.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// `table.key`.
    pub field: String,
    /// What is required.
    pub reason: String,
}

fn bad(field: impl Into<String>, reason: impl Into<String>) -> FieldError {
    FieldError {
        field: field.into(),
        reason: reason.into(),
    }
}

/// `Ok` if every entry is finite, else the field (with the index for arrays).
fn finite(field: &str, x: &[f64]) -> Result<(), FieldError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) if x.len() == 1 => Err(bad(field, format!("must be finite, got {}", x[i]))),
        Some(i) => Err(bad(
            format!("{field}[{i}]"),
            format!("must be finite, got {}", x[i]),
        )),
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default)]
    sim: RawSim,
    #[serde(default)]
    robot: RawRobot,
    #[serde(default)]
    actuator: RawActuator,
    controller: Option<ControllerSpec>,
    #[serde(default)]
    contact: RawContact,
    #[serde(default)]
    terrain: RawTerrain,
    #[serde(default)]
    seesaw: Vec<SeesawSpec>,
    #[serde(default)]
    push: Vec<Push>,
    #[serde(default)]
    noise: NoiseSpec,
    #[serde(default)]
    fall: RawFall,
    #[serde(default)]
    log: RawLog,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSim {
    duration_s: Option<f64>,
    dt_s: Option<f64>,
    control_dt_s: Option<f64>,
    integrator: Option<Integrator>,
    max_penetration: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    y: Option<[f64; 9]>,
    posture: Option<Posture>,
    q: Option<[f64; 6]>,
    feet_x: Option<f64>,
    yd: Option<[f64; 9]>,
    theta: Option<[f64; 6]>,
    thetad: Option<[f64; 6]>,
    mass_scale: Option<Vec<f64>>,
    points_per_foot: Option<usize>,
    joint_stops: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActuator {
    motor_viscous: Option<f64>,
    motor_coulomb: Option<f64>,
    coulomb_speed: Option<f64>,
    damping: Option<Vec<f64>>,
    saturate: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    stiffness: Option<f64>,
    exponent: Option<f64>,
    damping: Option<f64>,
    friction: Option<f64>,
    stick_stiffness: Option<f64>,
    stick_damping: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTerrain {
    height: Option<f64>,
    points: Option<Vec<[f64; 2]>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFall {
    min_trunk_height: Option<f64>,
    max_trunk_pitch: Option<f64>,
    knee_clearance: Option<f64>,
    stop: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLog {
    rate_hz: Option<f64>,
    animation: Option<bool>,
    animation_fps: Option<f64>,
    plot: Option<bool>,
    digits: Option<u32>,
}

/// A horizontal (optionally also vertical) push at the trunk.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Start time \[s\].
    pub start_s: f64,
    /// Duration \[s\].
    pub duration_s: f64,
    /// Horizontal force \[N\] (positive forward).
    pub force_n: f64,
    /// Vertical force \[N\].
    #[serde(default)]
    pub force_z_n: f64,
    /// Point of application above the hip axis along the trunk \[m\].
    #[serde(default)]
    pub offset_m: f64,
}

impl Push {
    fn validate(&self) -> Result<(), FieldError> {
        if !(self.start_s >= 0.0 && self.start_s.is_finite()) {
            return Err(bad("start_s", "must be >= 0 and finite"));
        }
        if !(self.duration_s > 0.0 && self.duration_s.is_finite()) {
            return Err(bad("duration_s", "must be > 0 and finite"));
        }
        finite("force_n", &[self.force_n])?;
        finite("force_z_n", &[self.force_z_n])?;
        finite("offset_m", &[self.offset_m])
    }
}

/// Which controller drives the robot (`[controller] kind = ...`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// Zero motor torque (an empty struct variant, so that gains given to
    /// it are rejected as unknown fields).
    Passive {},
    /// Joint PD at the initial posture with gravity feed-forward.
    Stand(StandGains),
    /// The balancing controller of `src/control` holding the initial posture.
    Balance {
        /// Cut-off of the filtered tau_d derivatives in the SEA feedforward
        /// [Hz]; 0 turns that feedforward off (advisable with sensor noise:
        /// the second derivative amplifies it). Default: the controller's.
        #[serde(default)]
        torque_derivative_cutoff_hz: Option<f64>,
        /// Feed the second derivative as well (the term that amplifies
        /// sensor noise most). Default: the controller's (true).
        #[serde(default)]
        torque_second_derivative: Option<bool>,
    },
    /// The walking controller of `src/walk` on a step primitive
    /// ([`WalkSceneSpec`](crate::walk::WalkSceneSpec)).
    Walk(crate::walk::WalkSceneSpec),
}

impl ControllerSpec {
    fn validate(&self) -> Result<(), FieldError> {
        match self {
            ControllerSpec::Passive {} => Ok(()),
            ControllerSpec::Stand(g) => g
                .validate()
                .map_err(|f| bad(format!("controller.{f}"), "must be >= 0 and finite")),
            ControllerSpec::Balance {
                torque_derivative_cutoff_hz: Some(fc),
                ..
            } if !(*fc >= 0.0 && fc.is_finite()) => Err(bad(
                "controller.torque_derivative_cutoff_hz",
                "must be >= 0 and finite (0 = no derivative feedforward)",
            )),
            ControllerSpec::Balance { .. } => Ok(()),
            ControllerSpec::Walk(w) => w
                .validate()
                .map_err(|(f, why)| bad(format!("controller.{f}"), why)),
        }
    }
}

/// When a run counts as fallen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FallSpec {
    /// Hip axis height above the ground below it \[m\] under which the robot
    /// has fallen. Default 0.45.
    pub min_trunk_height: f64,
    /// Trunk pitch magnitude \[rad\] beyond which it has fallen. Default 1.0.
    pub max_trunk_pitch: f64,
    /// A knee closer than this to the ground \[m\] is a knee contact.
    /// Default 0.02.
    pub knee_clearance: f64,
    /// End the run at the fall. Default true.
    pub stop: bool,
}

/// Logging options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogSpec {
    /// Rows per second of `log.csv`. Default 1000.
    pub rate_hz: f64,
    /// Write `animation.html`. Default true.
    pub animation: bool,
    /// Frames per second of the animation. Default 50.
    pub animation_fps: f64,
    /// Write `summary.svg`. Default true.
    pub plot: bool,
    /// Significant digits per number in `log.csv` and `extra.csv`: 1..=15,
    /// or 16/17 for the exact shortest round-trip form. Default 9.
    pub digits: u32,
}

/// Simulation timing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimSpec {
    /// Simulated duration \[s\].
    pub duration_s: f64,
    /// Integrator step \[s\]. Default 0.5 ms.
    pub dt_s: f64,
    /// Controller period \[s\], a whole multiple of `dt_s`. Default 1 ms.
    pub control_dt_s: f64,
    /// Integrator. Default semi-implicit Euler.
    pub integrator: Integrator,
    /// Penetration \[m\] counted as divergence. Default 0.05.
    pub max_penetration: f64,
}

/// A checked scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Source name (for messages and the summary).
    pub file: String,
    /// Timing.
    pub sim: SimSpec,
    /// Initial `y`.
    pub y: Vec9,
    /// Initial `ẏ`.
    pub yd: Vec9,
    /// Initial motor positions.
    pub theta: Vec6,
    /// Initial motor velocities.
    pub thetad: Vec6,
    /// Plant mass scale per link (model mismatch), `None` for the exact model.
    pub mass_scale: Option<[f64; N_LINKS]>,
    /// Contact points per foot.
    pub points_per_foot: usize,
    /// Mechanical hard stops at the URDF joint limits (`[robot]
    /// joint_stops`, default true; false only to compare with a plant whose
    /// joints pass their limits freely).
    pub joint_stops: bool,
    /// Actuator data of the plant.
    pub actuator: ActuatorParams,
    /// The controller.
    pub controller: ControllerSpec,
    /// Contact model.
    pub contact: ContactParams,
    /// Static terrain.
    pub terrain: Terrain,
    /// See-saws.
    pub seesaws: Vec<SeesawSpec>,
    /// Pushes.
    pub pushes: Vec<Push>,
    /// Sensor noise.
    pub noise: NoiseSpec,
    /// Fall detection.
    pub fall: FallSpec,
    /// Logging.
    pub log: LogSpec,
    /// Things the user should know (e.g. soles off the surface), one line each.
    pub warnings: Vec<String>,
}

impl Scene {
    /// Reads and checks a scene file.
    pub fn from_file(path: &Path, model: &Model) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        Scene::from_toml(&text, &file, model)
    }

    /// Parses and checks scene text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str, model: &Model) -> Result<Scene, SceneError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
                .unwrap_or(0);
            SceneError::Parse {
                file: file.to_string(),
                line,
                field: field_at(text, line),
                reason: e.message().trim().to_string(),
            }
        })?;
        build(raw, file, model).map_err(|e| SceneError::Invalid {
            file: file.to_string(),
            field: e.field,
            reason: e.reason,
        })
    }
}

/// `table.key` written at 1-based `line` (the innermost header above it).
fn field_at(text: &str, line: usize) -> String {
    if line == 0 {
        return "toml".into();
    }
    let lines: Vec<&str> = text.lines().collect();
    let here = lines.get(line - 1).copied().unwrap_or("").trim();
    let key = here.split('=').next().unwrap_or("").trim();
    let table = lines[..line.min(lines.len())]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').to_string());
    let key_ok = !key.is_empty() && !here.starts_with('[') && here.contains('=');
    match (table, key_ok) {
        (Some(t), true) => format!("{t}.{key}"),
        (Some(t), false) => t,
        (None, true) => key.to_string(),
        (None, false) => "toml".into(),
    }
}

impl TryFrom<RawSim> for SimSpec {
    type Error = FieldError;
    fn try_from(s: RawSim) -> Result<SimSpec, FieldError> {
        let sim = SimSpec {
            duration_s: s.duration_s.unwrap_or(DEFAULT_DURATION_S),
            dt_s: s.dt_s.unwrap_or(DEFAULT_DT_S),
            control_dt_s: s.control_dt_s.unwrap_or(DEFAULT_CONTROL_DT_S),
            integrator: s.integrator.unwrap_or(Integrator::SemiImplicitEuler),
            max_penetration: s.max_penetration.unwrap_or(DEFAULT_MAX_PENETRATION_M),
        };
        if !(sim.duration_s > 0.0 && sim.duration_s <= MAX_DURATION_S) {
            return Err(bad(
                "sim.duration_s",
                format!("must be in (0, {MAX_DURATION_S}] s, got {}", sim.duration_s),
            ));
        }
        if !(sim.dt_s > 0.0 && sim.dt_s <= MAX_DT_S) {
            return Err(bad(
                "sim.dt_s",
                format!("must be in (0, {MAX_DT_S}] s, got {}", sim.dt_s),
            ));
        }
        let ratio = sim.control_dt_s / sim.dt_s;
        if !(sim.control_dt_s > 0.0 && ratio >= 0.999 && (ratio - ratio.round()).abs() < 1e-6) {
            return Err(bad(
                "sim.control_dt_s",
                "must be a positive whole multiple of sim.dt_s",
            ));
        }
        if !(sim.max_penetration > 0.0 && sim.max_penetration.is_finite()) {
            return Err(bad("sim.max_penetration", "must be > 0 and finite"));
        }
        Ok(sim)
    }
}

impl TryFrom<(RawActuator, &SeaParams)> for ActuatorParams {
    type Error = FieldError;
    fn try_from((a, sea): (RawActuator, &SeaParams)) -> Result<ActuatorParams, FieldError> {
        let mut act = ActuatorParams::from_sea(sea);
        act.viscous = a.motor_viscous.unwrap_or(act.viscous);
        act.coulomb = a.motor_coulomb.unwrap_or(act.coulomb);
        act.coulomb_speed = a.coulomb_speed.unwrap_or(act.coulomb_speed);
        act.saturate = a.saturate.unwrap_or(true);
        act.damper = match a.damping.as_deref() {
            None => Mat6::zeros(),
            Some([d]) => Mat6::identity() * *d,
            Some(v) if v.len() == 6 => Mat6::from_diagonal(&Vec6::from_column_slice(v)),
            Some(v) => {
                return Err(bad(
                    "actuator.damping",
                    format!("needs 1 or 6 entries [N m s/rad], got {}", v.len()),
                ))
            }
        };
        finite("actuator.damping", act.damper.diagonal().as_slice())?;
        act.validate()
            .map_err(|(f, why)| bad(format!("actuator.{f}"), why))?;
        Ok(act)
    }
}

impl TryFrom<RawContact> for ContactParams {
    type Error = FieldError;
    fn try_from(k: RawContact) -> Result<ContactParams, FieldError> {
        let d = ContactParams::default();
        let contact = ContactParams {
            stiffness: k.stiffness.unwrap_or(d.stiffness),
            exponent: k.exponent.unwrap_or(d.exponent),
            damping: k.damping.unwrap_or(d.damping),
            friction: k.friction.unwrap_or(d.friction),
            stick_stiffness: k.stick_stiffness.unwrap_or(d.stick_stiffness),
            stick_damping: k.stick_damping.unwrap_or(d.stick_damping),
        };
        contact
            .validate()
            .map_err(|e| bad(format!("contact.{}", e.field), e.reason))?;
        Ok(contact)
    }
}

impl TryFrom<RawTerrain> for Terrain {
    type Error = FieldError;
    fn try_from(t: RawTerrain) -> Result<Terrain, FieldError> {
        match (t.height, t.points) {
            (Some(_), Some(_)) => Err(bad(
                "terrain",
                "give either height (flat) or points (profile), not both",
            )),
            (Some(h), None) => {
                finite("terrain.height", &[h])?;
                Ok(Terrain::Flat { height: h })
            }
            (None, Some(p)) => {
                for (i, q) in p.iter().enumerate() {
                    finite(&format!("terrain.points[{i}]"), q)?;
                }
                Ok(Terrain::Profile(
                    Profile::new(&p).map_err(|e| bad("terrain.points", e.to_string()))?,
                ))
            }
            (None, None) => Ok(Terrain::Flat { height: 0.0 }),
        }
    }
}

impl TryFrom<RawFall> for FallSpec {
    type Error = FieldError;
    fn try_from(f: RawFall) -> Result<FallSpec, FieldError> {
        let (h, p, k) = DEFAULT_FALL;
        let fall = FallSpec {
            min_trunk_height: f.min_trunk_height.unwrap_or(h),
            max_trunk_pitch: f.max_trunk_pitch.unwrap_or(p),
            knee_clearance: f.knee_clearance.unwrap_or(k),
            stop: f.stop.unwrap_or(true),
        };
        finite("fall.min_trunk_height", &[fall.min_trunk_height])?;
        finite("fall.max_trunk_pitch", &[fall.max_trunk_pitch])?;
        finite("fall.knee_clearance", &[fall.knee_clearance])?;
        if fall.max_trunk_pitch <= 0.0 {
            return Err(bad("fall.max_trunk_pitch", "must be > 0"));
        }
        Ok(fall)
    }
}

impl TryFrom<(RawLog, &SimSpec)> for LogSpec {
    type Error = FieldError;
    fn try_from((l, sim): (RawLog, &SimSpec)) -> Result<LogSpec, FieldError> {
        let log = LogSpec {
            rate_hz: l.rate_hz.unwrap_or(DEFAULT_LOG_RATE_HZ),
            animation: l.animation.unwrap_or(true),
            animation_fps: l.animation_fps.unwrap_or(DEFAULT_ANIMATION_FPS),
            plot: l.plot.unwrap_or(true),
            digits: l.digits.unwrap_or(DEFAULT_LOG_DIGITS),
        };
        if Digits::from_count(log.digits).is_none() {
            return Err(bad("log.digits", "must be in 1..=17 (16 and 17: exact)"));
        }
        if !(log.rate_hz > 0.0 && log.rate_hz * sim.dt_s <= 1.0 + 1e-9) {
            return Err(bad("log.rate_hz", "must be in (0, 1/dt_s]"));
        }
        if !(log.animation_fps > 0.0 && log.animation_fps <= 200.0) {
            return Err(bad("log.animation_fps", "must be in (0, 200]"));
        }
        Ok(log)
    }
}

/// The robot's initial state and plant options, placed against the surface.
struct RobotStart {
    y: Vec9,
    yd: Vec9,
    theta: Vec6,
    thetad: Vec6,
    mass_scale: Option<[f64; N_LINKS]>,
    points_per_foot: usize,
    warnings: Vec<String>,
}

/// What a robot stands on: the terrain and the see-saws at their start angle.
struct Ground<'a> {
    terrain: &'a Terrain,
    planks: Vec<(Seesaw, f64)>,
}

impl Ground<'_> {
    /// Height of the highest surface under `x` (terrain or a plank's top face).
    fn height(&self, x: f64) -> f64 {
        let mut h = self.terrain.height(x);
        for (s, angle) in &self.planks {
            h = h.max(s.top_height(*angle, x).unwrap_or(f64::NEG_INFINITY));
        }
        h
    }
    /// Lowest clearance of the sole points (heel to toe, both feet) at `y`,
    /// with where it is: (gap \[m\], foot, x).
    fn sole_gap(&self, model: &Model, y: &Vec9, points: usize) -> (f64, Foot, f64) {
        let mut worst = (f64::INFINITY, Foot::Left, 0.0);
        for foot in Foot::ALL {
            let p = model.sole_pose(foot, y);
            let g = model.foot_of(foot);
            for i in 0..points {
                let u = g.heel + (g.toe - g.heel) * i as f64 / (points - 1) as f64;
                let r = super::body::rotate(p.z, u, 0.0);
                let (x, z) = (p.x + r.x, p.y + r.y);
                let gap = z - self.height(x);
                if gap < worst.0 {
                    worst = (gap, foot, x);
                }
            }
        }
        worst
    }
}

fn foot_name(f: Foot) -> &'static str {
    match f {
        Foot::Left => "left",
        Foot::Right => "right",
    }
}

/// `[robot]`: the initial configuration (by its feet or explicit), checked
/// against the URDF joint limits and the surface.
fn robot_start(r: RawRobot, model: &Model, ground: &Ground) -> Result<RobotStart, FieldError> {
    let points_per_foot = r.points_per_foot.unwrap_or(DEFAULT_POINTS_PER_FOOT);
    if !(2..=200).contains(&points_per_foot) {
        return Err(bad("robot.points_per_foot", "must be in [2, 200]"));
    }
    let mut warnings = Vec::new();
    let y = match (r.y, r.posture, r.q) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => return Err(bad(
            "robot.y",
            "give either y (explicit) or posture / q with feet_x (placed by the feet), not both",
        )),
        (_, Some(_), Some(_)) => return Err(bad("robot.q", "give either posture or q, not both")),
        (Some(y), None, None) => {
            if r.feet_x.is_some() {
                return Err(bad(
                    "robot.feet_x",
                    "places the robot by its feet: drop robot.y",
                ));
            }
            explicit_start(y, model, ground, points_per_foot, &mut warnings)?
        }
        (None, posture, q) => {
            let q = match q {
                Some(q) => {
                    finite("robot.q", &q)?;
                    Vec6::from(q)
                }
                None => posture.unwrap_or_default().joints(),
            };
            let feet_x = r.feet_x.unwrap_or(0.0);
            finite("robot.feet_x", &[feet_x])?;
            let mut y = Vec9::zeros();
            y.fixed_rows_mut::<6>(3).copy_from(&q);
            check_joint_limits("robot.q", &y, model, 0)?;
            place_on_feet(model, ground, y, feet_x, points_per_foot)
        }
    };
    let yd = r.yd.map(Vec9::from).unwrap_or_else(Vec9::zeros);
    finite("robot.yd", yd.as_slice())?;
    let theta = r
        .theta
        .map(Vec6::from)
        .unwrap_or_else(|| y.fixed_rows::<6>(3).into());
    let thetad = r
        .thetad
        .map(Vec6::from)
        .unwrap_or_else(|| yd.fixed_rows::<6>(3).into());
    finite("robot.theta", theta.as_slice())?;
    finite("robot.thetad", thetad.as_slice())?;
    Ok(RobotStart {
        y,
        yd,
        theta,
        thetad,
        mass_scale: mass_scale(r.mass_scale.as_deref())?,
        points_per_foot,
        warnings,
    })
}

/// An explicit start configuration `robot.y`: finite, inside the joint
/// limits and not inside the ground; a sole gap beyond
/// `SOLE_GAP_WARNING_M` is a warning.
fn explicit_start(
    y: [f64; 9],
    model: &Model,
    ground: &Ground,
    points_per_foot: usize,
    warnings: &mut Vec<String>,
) -> Result<Vec9, FieldError> {
    finite("robot.y", &y)?;
    let y = Vec9::from(y);
    check_joint_limits("robot.y", &y, model, 3)?;
    let (gap, foot, x) = ground.sole_gap(model, &y, points_per_foot);
    if gap < -MAX_START_PENETRATION_M {
        return Err(bad(
            "robot.y",
            format!(
                "the {} sole is {:.3} m below the surface at x = {x:.3} m (the robot would \
                 start inside the ground); use robot.posture and robot.feet_x to stand it \
                 on its feet",
                foot_name(foot),
                -gap
            ),
        ));
    }
    if gap.abs() > SOLE_GAP_WARNING_M {
        warnings.push(format!(
            "robot.y leaves the soles {:.1} mm {} the surface (lowest point: {} foot at \
             x = {x:.3} m); robot.posture and robot.feet_x place the robot by its feet",
            1e3 * gap.abs(),
            if gap > 0.0 { "above" } else { "inside" },
            foot_name(foot)
        ));
    }
    Ok(y)
}

/// `robot.mass_scale`: one factor for every link or one per link, each
/// positive and finite.
fn mass_scale(v: Option<&[f64]>) -> Result<Option<[f64; N_LINKS]>, FieldError> {
    let s = match v {
        None => return Ok(None),
        Some([s]) => [*s; N_LINKS],
        Some(v) if v.len() == N_LINKS => std::array::from_fn(|i| v[i]),
        Some(v) => {
            return Err(bad(
                "robot.mass_scale",
                format!("needs 1 or {N_LINKS} entries, got {}", v.len()),
            ))
        }
    };
    if !s.iter().all(|x| *x > 0.0 && x.is_finite()) {
        return Err(bad(
            "robot.mass_scale",
            "every entry must be > 0 and finite",
        ));
    }
    Ok(Some(s))
}

/// A joint angle of `y` outside its URDF limits is an error naming the joint;
/// `first` is the index of q_lh in the field as written (3 for `y`, 0 for `q`).
fn check_joint_limits(
    field: &str,
    y: &Vec9,
    model: &Model,
    first: usize,
) -> Result<(), FieldError> {
    let (lo, hi) = model.joint_limits();
    for i in 0..6 {
        let q = y[3 + i];
        if q < lo[i] - 1e-9 || q > hi[i] + 1e-9 {
            return Err(bad(
                format!("{field}[{}]", first + i),
                format!(
                    "{} = {q} rad is outside its URDF limits [{}, {}]",
                    JOINT_NAMES[i], lo[i], hi[i]
                ),
            ));
        }
    }
    Ok(())
}

/// The trunk upright at joint angles `y[3..]`, the sole frames' mid-point at
/// `feet_x`, lowered until the lowest sole point touches the surface.
fn place_on_feet(model: &Model, ground: &Ground, mut y: Vec9, feet_x: f64, points: usize) -> Vec9 {
    y[0] = 0.0;
    y[1] = 0.0;
    y[2] = 0.0;
    let mid = 0.5 * (model.sole_pose(Foot::Left, &y).x + model.sole_pose(Foot::Right, &y).x);
    y[0] = feet_x - mid;
    // The gap is affine in the base height (the x positions do not move), so
    // one correction puts the lowest point on the surface exactly.
    let (gap, _, _) = ground.sole_gap(model, &y, points);
    y[1] -= gap;
    y
}

fn build(raw: RawScene, file: &str, model: &Model) -> Result<Scene, FieldError> {
    let sim = SimSpec::try_from(raw.sim)?;
    let actuator = ActuatorParams::try_from((raw.actuator, model.sea()))?;
    let Some(controller) = raw.controller else {
        return Err(bad(
            "controller",
            "missing table [controller] with kind = \"passive\", \"stand\", \"balance\" or \"walk\"",
        ));
    };
    controller.validate()?;
    let contact = ContactParams::try_from(raw.contact)?;
    let terrain = Terrain::try_from(raw.terrain)?;
    for (i, s) in raw.seesaw.iter().enumerate() {
        s.validate()
            .map_err(|(f, why)| bad(format!("seesaw[{i}].{f}"), why))?;
    }
    for (i, p) in raw.push.iter().enumerate() {
        p.validate()
            .map_err(|e| bad(format!("push[{i}].{}", e.field), e.reason))?;
    }
    raw.noise
        .validate()
        .map_err(|f| bad(format!("noise.{f}"), "must be >= 0 and finite"))?;
    let fall = FallSpec::try_from(raw.fall)?;
    let log = LogSpec::try_from((raw.log, &sim))?;
    let ground = Ground {
        terrain: &terrain,
        planks: raw
            .seesaw
            .iter()
            .map(|s| (Seesaw::new(*s, model.gravity_accel()), s.angle))
            .collect(),
    };
    let joint_stops = raw.robot.joint_stops.unwrap_or(true);
    let robot = robot_start(raw.robot, model, &ground)?;
    let hip = model.link_poses(&robot.y)[0];
    if hip.y - ground.height(hip.x) < fall.min_trunk_height {
        return Err(bad(
            "robot",
            format!(
                "the start already counts as fallen: hip {:.3} m above the ground (fall.min_trunk_height {})",
                hip.y - ground.height(hip.x),
                fall.min_trunk_height
            ),
        ));
    }
    drop(ground);
    Ok(Scene {
        file: file.to_string(),
        sim,
        y: robot.y,
        yd: robot.yd,
        theta: robot.theta,
        thetad: robot.thetad,
        mass_scale: robot.mass_scale,
        points_per_foot: robot.points_per_foot,
        joint_stops,
        actuator,
        controller,
        contact,
        terrain,
        seesaws: raw.seesaw,
        pushes: raw.push,
        noise: raw.noise,
        fall,
        log,
        warnings: robot.warnings,
    })
}
