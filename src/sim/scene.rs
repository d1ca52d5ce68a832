//! Scene files (TOML): everything a simulation run needs, checked up front
//! so that a bad file fails with its name, the field and the reason.
//!
//! ```toml
//! [sim]        # duration_s, dt_s (0.5 ms), control_dt_s (1 ms), integrator
//! [robot]      # y [9], yd [9], theta [6], thetad [6], mass_scale [1 or 7], points_per_foot
//! [actuator]   # motor_viscous, motor_coulomb, coulomb_speed, damping [1 or 6], saturate
//! [controller] # kind = "passive" | "stand" | "balance"; kp, kd, motor_kp, motor_kd (stand);
//!              # torque_derivative_cutoff_hz (balance)
//! [contact]    # stiffness, exponent, damping, friction, stick_stiffness, stick_damping
//! [terrain]    # height (flat) or points = [[x, z], ...] (profile)
//! [[seesaw]]   # pivot, back, front, thickness, top, mass, angle, damping
//! [[push]]     # start_s, duration_s, force_n, force_z_n, offset_m
//! [noise]      # seed and standard deviations
//! [fall]       # min_trunk_height, max_trunk_pitch, knee_clearance, stop
//! [log]        # rate_hz, animation, animation_fps, plot
//! ```
use super::actuator::ActuatorParams;
use super::contact::ContactParams;
use super::controller::StandGains;
use super::engine::Integrator;
use super::seesaw::SeesawSpec;
use super::sensor::NoiseSpec;
use super::terrain::{Profile, Terrain};
use crate::model::{Mat6, Model, Vec6, Vec9, N_LINKS};
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;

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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default)]
    sim: RawSim,
    #[serde(default)]
    robot: RawRobot,
    #[serde(default)]
    actuator: RawActuator,
    controller: Option<RawController>,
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
    yd: Option<[f64; 9]>,
    theta: Option<[f64; 6]>,
    thetad: Option<[f64; 6]>,
    mass_scale: Option<Vec<f64>>,
    points_per_foot: Option<usize>,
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    kind: String,
    kp: Option<f64>,
    kd: Option<f64>,
    motor_kp: Option<f64>,
    motor_kd: Option<f64>,
    torque_derivative_cutoff_hz: Option<f64>,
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
}

/// A horizontal (optionally also vertical) push at the trunk.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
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

/// Which controller drives the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerSpec {
    /// Zero motor torque.
    Passive,
    /// Joint PD at the initial posture with gravity feed-forward.
    Stand(StandGains),
    /// The balancing controller of `src/control` holding the initial posture.
    Balance {
        /// Cut-off of the filtered tau_d derivatives in the SEA feedforward
        /// [Hz]; 0 turns that feedforward off (advisable with sensor noise:
        /// the second derivative amplifies it). Default: the controller's.
        torque_derivative_cutoff_hz: Option<f64>,
    },
}

/// When a run counts as fallen.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LogSpec {
    /// Rows per second of `log.csv`. Default 1000.
    pub rate_hz: f64,
    /// Write `animation.html`. Default true.
    pub animation: bool,
    /// Frames per second of the animation. Default 50.
    pub animation_fps: f64,
    /// Write `summary.svg`. Default true.
    pub plot: bool,
}

/// Simulation timing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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
        build(raw, file, model)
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

fn build(raw: RawScene, file: &str, model: &Model) -> Result<Scene, SceneError> {
    let bad = |field: &str, reason: &str| SceneError::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        reason: reason.to_string(),
    };
    let finite = |field: &str, x: &[f64]| {
        if x.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(bad(field, "must be finite"))
        }
    };
    // [sim]
    let s = &raw.sim;
    let sim = SimSpec {
        duration_s: s.duration_s.unwrap_or(5.0),
        dt_s: s.dt_s.unwrap_or(5e-4),
        control_dt_s: s.control_dt_s.unwrap_or(1e-3),
        integrator: s.integrator.unwrap_or(Integrator::SemiImplicitEuler),
        max_penetration: s.max_penetration.unwrap_or(0.05),
    };
    if !(sim.duration_s > 0.0 && sim.duration_s <= 3600.0) {
        return Err(bad("sim.duration_s", "must be in (0, 3600] s"));
    }
    if !(sim.dt_s > 0.0 && sim.dt_s <= 2e-3) {
        return Err(bad("sim.dt_s", "must be in (0, 0.002] s"));
    }
    let ratio = sim.control_dt_s / sim.dt_s;
    if !(sim.control_dt_s > 0.0 && ratio >= 0.999 && (ratio - ratio.round()).abs() < 1e-6) {
        return Err(bad(
            "sim.control_dt_s",
            "must be a positive whole multiple of sim.dt_s",
        ));
    }
    if !(sim.max_penetration > 0.0 && sim.max_penetration.is_finite()) {
        return Err(bad("sim.max_penetration", "must be > 0"));
    }
    // [robot]
    let r = &raw.robot;
    let y =
        r.y.map(Vec9::from)
            .unwrap_or_else(|| model.nominal_posture());
    let yd = r.yd.map(Vec9::from).unwrap_or_else(Vec9::zeros);
    finite("robot.y", y.as_slice())?;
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
    let mass_scale = match r.mass_scale.as_deref() {
        None => None,
        Some([s]) => Some([*s; N_LINKS]),
        Some(v) if v.len() == N_LINKS => Some(std::array::from_fn(|i| v[i])),
        Some(v) => {
            return Err(bad(
                "robot.mass_scale",
                &format!("needs 1 or {N_LINKS} entries, got {}", v.len()),
            ))
        }
    };
    if let Some(s) = &mass_scale {
        if !s.iter().all(|x| *x > 0.0 && x.is_finite()) {
            return Err(bad("robot.mass_scale", "every entry must be > 0"));
        }
    }
    let points_per_foot = r.points_per_foot.unwrap_or(10);
    if !(2..=200).contains(&points_per_foot) {
        return Err(bad("robot.points_per_foot", "must be in [2, 200]"));
    }
    // [actuator]
    let a = &raw.actuator;
    let mut actuator = ActuatorParams::from_sea(model.sea());
    actuator.viscous = a.motor_viscous.unwrap_or(actuator.viscous);
    actuator.coulomb = a.motor_coulomb.unwrap_or(actuator.coulomb);
    actuator.coulomb_speed = a.coulomb_speed.unwrap_or(actuator.coulomb_speed);
    actuator.saturate = a.saturate.unwrap_or(true);
    actuator.damper = match a.damping.as_deref() {
        None => Mat6::zeros(),
        Some([d]) => Mat6::identity() * *d,
        Some(v) if v.len() == 6 => Mat6::from_diagonal(&Vec6::from_column_slice(v)),
        Some(v) => {
            return Err(bad(
                "actuator.damping",
                &format!("needs 1 or 6 entries [N m s/rad], got {}", v.len()),
            ))
        }
    };
    actuator
        .validate()
        .map_err(|(f, why)| bad(&format!("actuator.{f}"), why))?;
    // [controller]
    let Some(c) = &raw.controller else {
        return Err(bad(
            "controller",
            "missing table [controller] with kind = \"passive\", \"stand\" or \"balance\"",
        ));
    };
    let controller = match c.kind.as_str() {
        "passive" => {
            if c.kp.is_some() || c.kd.is_some() || c.motor_kp.is_some() || c.motor_kd.is_some() {
                return Err(bad("controller", "the passive controller takes no gains"));
            }
            ControllerSpec::Passive
        }
        "stand" => {
            let d = StandGains::default();
            let g = StandGains {
                kp: c.kp.unwrap_or(d.kp),
                kd: c.kd.unwrap_or(d.kd),
                motor_kp: c.motor_kp.unwrap_or(d.motor_kp),
                motor_kd: c.motor_kd.unwrap_or(d.motor_kd),
            };
            for (name, x) in [
                ("kp", g.kp),
                ("kd", g.kd),
                ("motor_kp", g.motor_kp),
                ("motor_kd", g.motor_kd),
            ] {
                if !(x >= 0.0 && x.is_finite()) {
                    return Err(bad(&format!("controller.{name}"), "must be >= 0"));
                }
            }
            ControllerSpec::Stand(g)
        }
        "balance" => {
            if c.kp.is_some() || c.kd.is_some() || c.motor_kp.is_some() || c.motor_kd.is_some() {
                return Err(bad(
                    "controller",
                    "the balance controller takes no gains here",
                ));
            }
            if let Some(fc) = c.torque_derivative_cutoff_hz {
                if !(fc >= 0.0 && fc.is_finite()) {
                    return Err(bad(
                        "controller.torque_derivative_cutoff_hz",
                        "must be >= 0 (0 = no derivative feedforward)",
                    ));
                }
            }
            ControllerSpec::Balance {
                torque_derivative_cutoff_hz: c.torque_derivative_cutoff_hz,
            }
        }
        other => {
            return Err(bad(
                "controller.kind",
                &format!(
                    "unknown controller `{other}` (expected \"passive\", \"stand\" or \"balance\")"
                ),
            ))
        }
    };
    // [contact]
    let k = &raw.contact;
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
        .map_err(|e| bad(&format!("contact.{}", e.field), e.reason))?;
    // [terrain]
    let terrain = match (&raw.terrain.height, &raw.terrain.points) {
        (Some(_), Some(_)) => {
            return Err(bad(
                "terrain",
                "give either height (flat) or points (profile), not both",
            ))
        }
        (Some(h), None) => {
            finite("terrain.height", &[*h])?;
            Terrain::Flat { height: *h }
        }
        (None, Some(p)) => {
            Terrain::Profile(Profile::new(p).map_err(|e| bad("terrain.points", &e.to_string()))?)
        }
        (None, None) => Terrain::Flat { height: 0.0 },
    };
    // [[seesaw]]
    for (i, s) in raw.seesaw.iter().enumerate() {
        s.validate()
            .map_err(|(f, why)| bad(&format!("seesaw[{i}].{f}"), why))?;
    }
    // [[push]]
    for (i, p) in raw.push.iter().enumerate() {
        let f = |name: &str| format!("push[{i}].{name}");
        if !(p.start_s >= 0.0 && p.start_s.is_finite()) {
            return Err(bad(&f("start_s"), "must be >= 0"));
        }
        if !(p.duration_s > 0.0 && p.duration_s.is_finite()) {
            return Err(bad(&f("duration_s"), "must be > 0"));
        }
        finite(&f("force_n"), &[p.force_n, p.force_z_n, p.offset_m])?;
    }
    raw.noise
        .validate()
        .map_err(|f| bad(&format!("noise.{f}"), "must be >= 0 and finite"))?;
    // [fall]
    let fr = &raw.fall;
    let fall = FallSpec {
        min_trunk_height: fr.min_trunk_height.unwrap_or(0.45),
        max_trunk_pitch: fr.max_trunk_pitch.unwrap_or(1.0),
        knee_clearance: fr.knee_clearance.unwrap_or(0.02),
        stop: fr.stop.unwrap_or(true),
    };
    finite(
        "fall",
        &[
            fall.min_trunk_height,
            fall.max_trunk_pitch,
            fall.knee_clearance,
        ],
    )?;
    if fall.max_trunk_pitch <= 0.0 {
        return Err(bad("fall.max_trunk_pitch", "must be > 0"));
    }
    // [log]
    let l = &raw.log;
    let log = LogSpec {
        rate_hz: l.rate_hz.unwrap_or(1000.0),
        animation: l.animation.unwrap_or(true),
        animation_fps: l.animation_fps.unwrap_or(50.0),
        plot: l.plot.unwrap_or(true),
    };
    if !(log.rate_hz > 0.0 && log.rate_hz * sim.dt_s <= 1.0 + 1e-9) {
        return Err(bad("log.rate_hz", "must be in (0, 1/dt_s]"));
    }
    if !(log.animation_fps > 0.0 && log.animation_fps <= 200.0) {
        return Err(bad("log.animation_fps", "must be in (0, 200]"));
    }
    Ok(Scene {
        file: file.to_string(),
        sim,
        y,
        yd,
        theta,
        thetad,
        mass_scale,
        points_per_foot,
        actuator,
        controller,
        contact,
        terrain,
        seesaws: raw.seesaw,
        pushes: raw.push,
        noise: raw.noise,
        fall,
        log,
    })
}
