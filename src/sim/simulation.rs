//! The closed loop: plant (robot + see-saws + terrain in the [`Engine`]),
//! sensors with noise, the controller at its own rate with a zero-order
//! hold, pushes, fall detection and recording.
use super::balance_stand::BalanceStand;
use super::body::Multibody;
use super::controller::{Controller, Passive, Sensed, Stand};
use super::engine::{Engine, EngineError, EngineSettings, StepStatus};
use super::joint_stop::largest_excess;
use super::record::{
    log_columns, CsvStream, Digits, Extra, LogBlock, Preview, Table, EXTRA_COLUMNS,
};
use super::robot::{split, RobotBody, NDOF};
use super::scene::{ControllerSpec, Scene};
use super::seesaw::Seesaw;
use crate::model::{cop, Foot, Model, Vec9, N_LINKS};
use crate::util::Rng;
use nalgebra::{Vector2, Vector3};
use serde::Serialize;
use std::path::Path;
use thiserror::Error;

/// At most this many see-saws per scene.
pub const MAX_SEESAWS: usize = 4;

/// Most animation frames kept: beyond, the frame rate halves (in place),
/// so the animation of a long run stays bounded in memory and file size.
pub const MAX_FRAMES: usize = 8192;

/// A simulation that cannot be set up.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The engine rejected the setup.
    #[error("{file}: {source}")]
    Engine {
        /// Scene file.
        file: String,
        /// Why.
        source: EngineError,
    },
    /// The balancing controller could not be built.
    #[error("{file}: controller: {reason}")]
    Controller {
        /// Scene file.
        file: String,
        /// Why.
        reason: String,
    },
    /// Too many see-saws.
    #[error("{file}: seesaw: at most {MAX_SEESAWS} see-saws, got {got}")]
    TooManySeesaws {
        /// Scene file.
        file: String,
        /// Number given.
        got: usize,
    },
    /// A streamed log file could not be created.
    #[error("{file}: cannot write: {reason}")]
    Log {
        /// The log file.
        file: String,
        /// OS error.
        reason: String,
    },
}

/// What the fall detection saw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FallReason {
    /// The hip axis came below `fall.min_trunk_height` above the ground.
    TrunkTooLow {
        /// Hip height above the ground \[m\].
        hip_height_m: f64,
        /// The limit \[m\].
        limit_m: f64,
    },
    /// The trunk pitch exceeded `fall.max_trunk_pitch`.
    TrunkTipped {
        /// Trunk pitch \[rad\].
        pitch_rad: f64,
        /// The limit \[rad\].
        limit_rad: f64,
    },
    /// A knee came closer than `fall.knee_clearance` to the ground.
    KneeContact {
        /// Which leg.
        leg: Foot,
        /// Where \[m\].
        x_m: f64,
    },
}

impl std::fmt::Display for FallReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FallReason::TrunkTooLow {
                hip_height_m,
                limit_m,
            } => write!(
                f,
                "trunk too low: hip {hip_height_m:.3} m above the ground (limit {limit_m:.3} m)"
            ),
            FallReason::TrunkTipped {
                pitch_rad,
                limit_rad,
            } => write!(
                f,
                "trunk tipped: pitch {pitch_rad:.3} rad (limit {limit_rad:.3} rad)"
            ),
            FallReason::KneeContact { leg, x_m } => {
                let name = match leg {
                    Foot::Left => "left",
                    Foot::Right => "right",
                };
                write!(f, "{name} knee contact at x = {x_m:.3} m")
            }
        }
    }
}

/// What made the numerics fail.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DivergeReason {
    /// The controller returned NaN or infinity.
    NonFiniteTorque {
        /// Its name.
        controller: String,
    },
    /// The step matrix lost positive definiteness.
    SingularStep {
        /// Pivot index.
        pivot: usize,
    },
    /// The state became NaN or infinite.
    NonFiniteState,
    /// A body went deeper into a surface than `sim.max_penetration`.
    Tunnelling {
        /// Depth \[m\].
        penetration_m: f64,
    },
}

impl std::fmt::Display for DivergeReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DivergeReason::NonFiniteTorque { controller } => {
                write!(f, "controller `{controller}` returned a non-finite torque")
            }
            DivergeReason::SingularStep { pivot } => {
                write!(f, "step matrix not positive definite at pivot {pivot}")
            }
            DivergeReason::NonFiniteState => write!(f, "state became non-finite"),
            DivergeReason::Tunnelling { penetration_m } => write!(
                f,
                "penetration {penetration_m:.4} m beyond sim.max_penetration (tunnelling)"
            ),
        }
    }
}

/// How a run ended (`"status"` in `summary.json`, with its `"reason"`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", content = "detail", rename_all = "snake_case")]
pub enum RunStatus {
    /// The whole duration was simulated without a fall.
    Completed,
    /// The robot fell: a result, not an error.
    Fell(FallReason),
    /// The numerics failed; the state before it is kept. The command line
    /// exits with code 1.
    Diverged(DivergeReason),
}

impl RunStatus {
    /// `"completed"`, `"fell"` or `"diverged"`.
    pub fn label(&self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Fell(_) => "fell",
            RunStatus::Diverged(_) => "diverged",
        }
    }
    /// The detail as one line, empty for a completed run.
    pub fn reason(&self) -> String {
        match self {
            RunStatus::Completed => String::new(),
            RunStatus::Fell(r) => r.to_string(),
            RunStatus::Diverged(r) => r.to_string(),
        }
    }
    /// `true` if the robot fell.
    pub fn fell(&self) -> bool {
        matches!(self, RunStatus::Fell(_))
    }
    /// `true` if the numerics failed.
    pub fn diverged(&self) -> bool {
        matches!(self, RunStatus::Diverged(_))
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunStatus::Completed => f.write_str("completed"),
            RunStatus::Fell(r) => write!(f, "fell ({r})"),
            RunStatus::Diverged(r) => write!(f, "diverged ({r})"),
        }
    }
}

/// Summary numbers of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub status: RunStatus,
    /// Simulated time reached \[s\].
    pub duration_s: f64,
    /// Time asked for \[s\].
    pub requested_duration_s: f64,
    /// Integrator steps taken.
    pub steps: usize,
    /// Controller ticks.
    pub ticks: usize,
    /// Controller name.
    pub controller: String,
    /// Deepest contact penetration seen \[m\].
    pub max_penetration_m: f64,
    /// Largest excess of a joint past its URDF limit seen \[rad\] (how far
    /// the stops were pressed in; without stops, how far the joints went).
    pub max_joint_limit_excess_rad: f64,
    /// Lowest hip height above the ground seen \[m\].
    pub min_hip_height_m: f64,
    /// Hip displacement from the start to the end `(x, z)` \[m\].
    pub hip_displacement_m: [f64; 2],
    /// Largest horizontal sole displacement of either foot from its start \[m\].
    pub max_foot_slip_m: f64,
    /// Largest horizontal CoM excursion from its start \[m\] (at the log rate).
    pub max_com_excursion_m: f64,
    /// Mechanical motor work `∫ θ̇ᵀ τ_m dt` \[J\].
    pub motor_work_j: f64,
    /// Positive link-side work `∫ Σ max(q̇_i τ_i, 0) dt` \[J\].
    pub link_positive_work_j: f64,
    /// Total mechanical energy at the start and end \[J\].
    pub energy_j: [f64; 2],
    /// Final see-saw angles \[rad\].
    pub seesaw_angles_rad: Vec<f64>,
    /// Final configuration `y`.
    pub final_y: Vec<f64>,
    /// Rows recorded in `log.csv`.
    pub log_rows: usize,
}

impl Outcome {
    /// `true` if the robot fell.
    pub fn fell(&self) -> bool {
        self.status.fell()
    }
}

/// One animation frame: time, link frames, see-saw angles.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    /// Time \[s\].
    pub t: f64,
    /// `(x, z, phi)` of every link frame.
    pub links: [Vector3<f64>; N_LINKS],
    /// Heel and toe of both soles `\[lx0, lz0, lx1, lz1, rx0, rz0, rx1, rz1\]`.
    pub soles: [f64; 8],
    /// See-saw angles.
    pub seesaw: [f64; MAX_SEESAWS],
}

/// Where the rows of `log.csv` and `extra.csv` go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Recording {
    /// Kept in memory ([`Simulation::log`], [`Simulation::extra`]): library
    /// use and tests; memory grows with the duration.
    Memory,
    /// Written to `DIR/log.csv` and `DIR/extra.csv` as the run goes (the
    /// command line): memory stays flat in the duration.
    Stream(std::path::PathBuf),
    /// Nothing recorded (benchmarks).
    Off,
}

/// Simulated seconds between two progress reports.
pub const PROGRESS_EVERY_S: f64 = 0.1;

/// A progress report during [`Simulation::run_with_progress`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time reached \[s\].
    pub t: f64,
    /// Time asked for \[s\].
    pub duration: f64,
}

struct Streams {
    log: CsvStream,
    extra: CsvStream,
}

/// Accumulators of one run.
struct Stats {
    max_pen: f64,
    max_excess: f64,
    min_hip: f64,
    slip: f64,
    com_x0: Option<f64>,
    com_excursion: f64,
    w_motor: f64,
    w_link: f64,
    soles0: [f64; 2],
}

/// A configured run.
pub struct Simulation {
    scene: Scene,
    model: Model,
    robot: RobotBody,
    seesaws: Vec<Seesaw>,
    engine: Engine,
    controller: Box<dyn Controller>,
    rng: Rng,
    steps_per_tick: usize,
    log_every: usize,
    frame_every: usize,
    recording: Recording,
    streams: Option<Streams>,
    /// `log.csv` rows (with [`Recording::Memory`] only; empty otherwise).
    pub log: Table,
    /// `extra.csv` rows (with [`Recording::Memory`] only; empty otherwise).
    pub extra: Table,
    preview: Preview,
    /// Animation frames (at most [`MAX_FRAMES`], evenly spaced).
    pub frames: Vec<Frame>,
    log_rows: usize,
    row: Vec<f64>,
    xrow: Vec<f64>,
}

impl Simulation {
    /// The scene's own controller; `model` is the controller's model (the
    /// plant uses it too, mass-scaled if the scene says so).
    pub fn new(scene: &Scene, model: Model) -> Result<Simulation, SimError> {
        let controller: Box<dyn Controller> = match &scene.controller {
            ControllerSpec::Passive {} => Box::new(Passive),
            ControllerSpec::Stand(g) => Box::new(Stand::new(&model, &scene.y, *g)),
            ControllerSpec::Walk(w) => {
                // The walk places the robot at its primitive's start posture.
                let (placed, ctl) =
                    crate::walk::walk_controller(&model, scene, w).map_err(|(f, why)| {
                        SimError::Controller {
                            file: scene.file.clone(),
                            reason: format!("{f}: {why}"),
                        }
                    })?;
                return Simulation::with_controller(&placed, model, Box::new(ctl));
            }
            ControllerSpec::Balance {
                torque_derivative_cutoff_hz,
                torque_second_derivative,
            } => Box::new(
                BalanceStand::new(
                    &model,
                    &scene.y,
                    *torque_derivative_cutoff_hz,
                    *torque_second_derivative,
                )
                .map_err(|e| SimError::Controller {
                    file: scene.file.clone(),
                    reason: e.to_string(),
                })?,
            ),
        };
        Simulation::with_controller(scene, model, controller)
    }

    /// Any controller (e.g. the balancing controller) on the scene's plant.
    pub fn with_controller(
        scene: &Scene,
        model: Model,
        controller: Box<dyn Controller>,
    ) -> Result<Simulation, SimError> {
        if scene.seesaws.len() > MAX_SEESAWS {
            return Err(SimError::TooManySeesaws {
                file: scene.file.clone(),
                got: scene.seesaws.len(),
            });
        }
        let g = model.gravity_accel();
        let mut robot = RobotBody::new(
            model.clone(),
            scene.actuator.clone(),
            scene.mass_scale,
            scene.points_per_foot,
        );
        if !scene.joint_stops {
            robot.set_joint_stops(None);
        }
        let seesaws: Vec<Seesaw> = scene.seesaws.iter().map(|s| Seesaw::new(*s, g)).collect();
        let engine = build_engine(scene, &robot, &seesaws)?;
        let dt = scene.sim.dt_s;
        let steps_per_tick = (scene.sim.control_dt_s / dt).round().max(1.0) as usize;
        let log_every = (1.0 / (scene.log.rate_hz * dt)).round().max(1.0) as usize;
        let frame_every = (1.0 / (scene.log.animation_fps * dt)).round().max(1.0) as usize;
        let total = (scene.sim.duration_s / dt).ceil() as usize;
        let cols = log_columns();
        let extra_cols: Vec<String> = EXTRA_COLUMNS.iter().map(|s| s.to_string()).collect();
        Ok(Simulation {
            rng: Rng::new(scene.noise.seed),
            scene: scene.clone(),
            model,
            robot,
            seesaws,
            engine,
            controller,
            steps_per_tick,
            log_every,
            frame_every,
            recording: Recording::Memory,
            streams: None,
            log: Table::new(cols.clone(), total / log_every + 2),
            extra: Table::new(extra_cols, total / log_every + 2),
            preview: Preview::new(cols),
            frames: Vec::with_capacity((total / frame_every + 2).min(MAX_FRAMES)),
            log_rows: 0,
            row: vec![0.0; super::record::LOG_WIDTH],
            xrow: vec![0.0; EXTRA_COLUMNS.len()],
        })
    }

    /// Where rows go (default [`Recording::Memory`]); call before `run`.
    /// [`Recording::Stream`] creates `DIR/log.csv` and `DIR/extra.csv` now.
    pub fn set_recording(&mut self, recording: Recording) -> Result<(), SimError> {
        self.streams = None;
        if let Recording::Stream(dir) = &recording {
            let digits = self.log_digits();
            let open = |name: &str, cols: &[String]| {
                let p = dir.join(name);
                CsvStream::create(&p, cols, digits).map_err(|e| SimError::Log {
                    file: p.display().to_string(),
                    reason: e.to_string(),
                })
            };
            let extra_cols: Vec<String> = EXTRA_COLUMNS.iter().map(|s| s.to_string()).collect();
            self.streams = Some(Streams {
                log: open("log.csv", &log_columns())?,
                extra: open("extra.csv", &extra_cols)?,
            });
        }
        if recording != Recording::Memory {
            // Give back the memory reserved for in-memory tables.
            self.log = Table::new(log_columns(), 0);
            self.extra = Table::new(self.extra.columns().to_vec(), 0);
        }
        self.recording = recording;
        Ok(())
    }
    /// Flushes streamed logs (after `run`); the files written.
    pub fn finish_streams(&mut self) -> Result<Vec<std::path::PathBuf>, SimError> {
        let mut files = Vec::new();
        if let Some(s) = &mut self.streams {
            for c in [&mut s.log, &mut s.extra] {
                c.finish().map_err(|e| SimError::Log {
                    file: c.path().display().to_string(),
                    reason: e.to_string(),
                })?;
                files.push(c.path().to_path_buf());
            }
        }
        Ok(files)
    }
    /// How the scene asks numbers in the logs to be written.
    pub fn log_digits(&self) -> Digits {
        Digits::from_count(self.scene.log.digits).unwrap_or(Digits::Exact)
    }
    /// How rows are recorded.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }
    /// A bounded, evenly decimated copy of the log rows (for plots).
    pub fn preview(&self) -> &Table {
        self.preview.table()
    }
    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The engine (state, contact wrenches).
    pub fn engine(&self) -> &Engine {
        &self.engine
    }
    /// The see-saw bodies.
    pub fn seesaws(&self) -> &[Seesaw] {
        &self.seesaws
    }
    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Largest excess of a joint past its URDF limit now \[rad\].
    fn limit_excess(&self) -> f64 {
        let (lo, hi) = self.model.joint_limits();
        largest_excess(&lo, &hi, &self.engine.body_q(0)[3..9])
    }

    /// Ground height under `x`: terrain or a see-saw's top face.
    pub fn ground_height(&self, x: f64) -> f64 {
        let mut h = self.engine.terrain().height(x);
        for (i, s) in self.seesaws.iter().enumerate() {
            if let Some(top) = s.top_height(self.engine.body_q(1 + i)[0], x) {
                h = h.max(top);
            }
        }
        h
    }

    fn sense(&mut self) -> Sensed {
        let q = self.engine.body_q(0);
        let v = self.engine.body_v(0);
        let (y, theta) = split(q);
        let (yd, thetad) = split(v);
        let mut s = Sensed {
            t: self.engine.time(),
            y,
            yd,
            theta,
            thetad,
            tau: self.robot.link_torque(q, v),
            contact_fz: [
                self.engine.segment_wrench(0, 0)[1],
                self.engine.segment_wrench(0, 1)[1],
            ],
            contact_extent: [
                self.engine.segment_contact_extent(0, 0),
                self.engine.segment_contact_extent(0, 1),
            ],
        };
        self.scene.noise.apply(&mut self.rng, &mut s);
        s
    }

    fn push_at(&self, t: f64) -> (Vector2<f64>, f64) {
        let mut f = Vector2::zeros();
        let mut off = 0.0;
        for p in &self.scene.pushes {
            if t >= p.start_s && t < p.start_s + p.duration_s {
                f += Vector2::new(p.force_n, p.force_z_n);
                off = p.offset_m;
            }
        }
        (f, off)
    }

    fn fall_check(&self, y: &Vec9) -> Option<FallReason> {
        let f = &self.scene.fall;
        let links = self.model.link_poses(y);
        let hip = links[0];
        let h = hip.y - self.ground_height(hip.x);
        if h < f.min_trunk_height {
            return Some(FallReason::TrunkTooLow {
                hip_height_m: h,
                limit_m: f.min_trunk_height,
            });
        }
        if y[2].abs() > f.max_trunk_pitch {
            return Some(FallReason::TrunkTipped {
                pitch_rad: y[2],
                limit_rad: f.max_trunk_pitch,
            });
        }
        for (leg, i) in [(Foot::Left, 2), (Foot::Right, 5)] {
            let k = links[i];
            if k.y - self.ground_height(k.x) < f.knee_clearance {
                return Some(FallReason::KneeContact { leg, x_m: k.x });
            }
        }
        None
    }

    /// Runs the scene to its end (or a fall / divergence).
    pub fn run(&mut self) -> Outcome {
        self.run_with_progress(&mut |_| {})
    }

    /// [`Simulation::run`], reporting progress every [`PROGRESS_EVERY_S`]
    /// simulated seconds.
    pub fn run_with_progress(&mut self, progress: &mut dyn FnMut(Progress)) -> Outcome {
        let dt = self.scene.sim.dt_s;
        let total = (self.scene.sim.duration_s / dt).round() as usize;
        let report_every = ((PROGRESS_EVERY_S / dt).round() as usize).max(1);
        let (y0, _) = split(self.engine.body_q(0));
        let hip0 = self.model.link_poses(&y0)[0];
        let e0 = self.energy();
        let mut stats = Stats {
            max_pen: 0.0,
            max_excess: 0.0,
            min_hip: hip0.y - self.ground_height(hip0.x),
            slip: 0.0,
            com_x0: None,
            com_excursion: 0.0,
            w_motor: 0.0,
            w_link: 0.0,
            soles0: sole_x(&self.model, &y0),
        };
        let mut status = RunStatus::Completed;
        let (mut steps, mut ticks) = (0usize, 0usize);
        while steps < total {
            if steps % self.steps_per_tick == 0 {
                ticks += 1;
                if let Err(reason) = self.control_tick() {
                    status = RunStatus::Diverged(reason);
                    break;
                }
            }
            if let Err(reason) = self.step(steps, &mut stats) {
                status = RunStatus::Diverged(reason);
                steps += 1;
                break;
            }
            steps += 1;
            if steps % self.steps_per_tick == 0 || steps == total {
                if let Some(reason) = self.monitor(&mut stats) {
                    status = RunStatus::Fell(reason);
                    if self.scene.fall.stop {
                        break;
                    }
                }
            }
            if steps % report_every == 0 {
                progress(Progress {
                    t: self.engine.time(),
                    duration: self.scene.sim.duration_s,
                });
            }
        }
        if self.recording != Recording::Off {
            self.push_frame(self.engine.time());
        }
        let (y, _) = split(self.engine.body_q(0));
        let hip = self.model.link_poses(&y)[0];
        Outcome {
            status,
            duration_s: self.engine.time(),
            requested_duration_s: self.scene.sim.duration_s,
            steps,
            ticks,
            controller: self.controller.name().to_string(),
            max_penetration_m: stats.max_pen,
            max_joint_limit_excess_rad: stats.max_excess,
            min_hip_height_m: stats.min_hip,
            hip_displacement_m: [hip.x - hip0.x, hip.y - hip0.y],
            max_foot_slip_m: stats.slip,
            max_com_excursion_m: stats.com_excursion,
            motor_work_j: stats.w_motor,
            link_positive_work_j: stats.w_link,
            energy_j: [e0, self.energy()],
            seesaw_angles_rad: (0..self.seesaws.len())
                .map(|i| self.engine.body_q(1 + i)[0])
                .collect(),
            final_y: y.as_slice().to_vec(),
            log_rows: self.log_rows,
        }
    }

    /// One controller tick: sense, command, hold.
    fn control_tick(&mut self) -> Result<(), DivergeReason> {
        let s = self.sense();
        let tau_m = self.controller.tick(&s);
        if tau_m.iter().any(|x| !x.is_finite()) {
            return Err(DivergeReason::NonFiniteTorque {
                controller: self.controller.name().to_string(),
            });
        }
        self.robot.set_motor_command(tau_m);
        Ok(())
    }

    /// One integrator step, with work accounting and the log row of the
    /// pre-step state (its wrench comes from this step).
    fn step(&mut self, steps: usize, st: &mut Stats) -> Result<(), DivergeReason> {
        let dt = self.scene.sim.dt_s;
        let t = self.engine.time();
        let (push, off) = self.push_at(t);
        self.robot.set_push(push, off);
        let on = self.recording != Recording::Off;
        let at_log_rate = steps % self.log_every == 0;
        let want_row = on && at_log_rate;
        let want_frame = on && steps % self.frame_every == 0;
        let (y_pre, _) = split(self.engine.body_q(0));
        let status = {
            let bodies = body_list(&self.robot, &self.seesaws);
            let q = self.engine.body_q(0);
            let v = self.engine.body_v(0);
            let tau = self.robot.link_torque(q, v);
            let tm = self.robot.applied_motor_torque(v);
            let (yd, thd) = split(v);
            let qd = yd.fixed_rows::<6>(3);
            st.w_motor += thd.dot(&tm) * dt;
            st.w_link += (0..6).map(|i| (qd[i] * tau[i]).max(0.0)).sum::<f64>() * dt;
            if want_row {
                let r = &mut self.row;
                r[LogBlock::T.offset()] = t;
                r[LogBlock::Y.range()].copy_from_slice(&q[..9]);
                r[LogBlock::Yd.range()].copy_from_slice(&v[..9]);
                r[LogBlock::Theta.range()].copy_from_slice(&q[9..15]);
                r[LogBlock::Thetad.range()].copy_from_slice(&v[9..15]);
                r[LogBlock::Tau.range()].copy_from_slice(tau.as_slice());
                r[LogBlock::TauM.range()].copy_from_slice(tm.as_slice());
                // The energy of this state is computed after the step,
                // from the mass matrix the step evaluates here anyway.
                self.robot.keep_next_mass_matrix();
                let x = &mut self.xrow;
                x[Extra::T as usize] = t;
                x[Extra::PowerLink as usize] = qd.dot(&tau);
                x[Extra::PowerMotor as usize] = thd.dot(&tm);
                x[Extra::PushX as usize] = push.x;
                x[Extra::TauMCmdNorm as usize] = self.robot.motor_command().norm();
                x[Extra::SeesawAngle as usize] = if self.seesaws.is_empty() {
                    0.0
                } else {
                    self.engine.body_q(1)[0]
                };
            }
            self.engine.step(&bodies.0[..bodies.1])
        };
        step_failure(status)?;
        let stats = self.engine.contact_stats();
        st.max_pen = st.max_pen.max(stats.max_depth);
        st.max_excess = st.max_excess.max(self.limit_excess());
        if stats.max_depth > self.scene.sim.max_penetration {
            return Err(DivergeReason::Tunnelling {
                penetration_m: stats.max_depth,
            });
        }
        if at_log_rate {
            let com = self.model.com(&y_pre);
            let x0 = *st.com_x0.get_or_insert(com.x);
            st.com_excursion = st.com_excursion.max((com.x - x0).abs());
            self.xrow[Extra::ComX as usize] = com.x;
            self.xrow[Extra::ComZ as usize] = com.y;
        }
        if want_row {
            let r = &self.row;
            let (q, v) = (&r[LogBlock::Y.range()], &r[LogBlock::Yd.range()]);
            let (th, thd) = (&r[LogBlock::Theta.range()], &r[LogBlock::Thetad.range()]);
            let e = self.robot.energy_with_com(
                &pre_state(q, th),
                &pre_state(v, thd),
                self.xrow[Extra::ComZ as usize],
            );
            let x = &mut self.xrow;
            x[Extra::EnergyKinetic as usize] = e.kinetic;
            x[Extra::EnergyGravity as usize] = e.gravity;
            x[Extra::EnergyElastic as usize] = e.elastic;
            let wl = self.engine.segment_wrench(0, 0);
            let wr = self.engine.segment_wrench(0, 1);
            self.row[LogBlock::WL.range()].copy_from_slice(wl.as_slice());
            self.row[LogBlock::WR.range()].copy_from_slice(wr.as_slice());
            let x = &mut self.xrow;
            x[Extra::CopL as usize] = cop(&wl).unwrap_or(f64::NAN);
            x[Extra::CopR as usize] = cop(&wr).unwrap_or(f64::NAN);
            x[Extra::MaxPenetration as usize] = stats.max_depth;
            self.record_row();
        }
        if want_frame {
            self.push_frame(t);
        }
        Ok(())
    }

    fn record_row(&mut self) {
        self.log_rows += 1;
        self.preview.push(&self.row);
        match (&self.recording, &mut self.streams) {
            (Recording::Memory, _) => {
                self.log.push(&self.row);
                self.extra.push(&self.xrow);
            }
            (Recording::Stream(_), Some(s)) => {
                s.log.push(&self.row);
                s.extra.push(&self.xrow);
            }
            _ => {}
        }
    }

    /// Hip height, sole slip and the fall check at a control tick.
    fn monitor(&self, st: &mut Stats) -> Option<FallReason> {
        let (y, _) = split(self.engine.body_q(0));
        let links = self.model.link_poses(&y);
        st.min_hip = st.min_hip.min(links[0].y - self.ground_height(links[0].x));
        // Sole poses from the engine's frame cache (start of the step).
        let sx = [
            self.engine.frame_pose(0, 0).x,
            self.engine.frame_pose(0, 1).x,
        ];
        st.slip = st
            .slip
            .max((sx[0] - st.soles0[0]).abs())
            .max((sx[1] - st.soles0[1]).abs());
        self.fall_check(&y)
    }

    fn energy(&self) -> f64 {
        let bodies = body_list(&self.robot, &self.seesaws);
        self.engine.energy(&bodies.0[..bodies.1]).total()
    }

    fn push_frame(&mut self, t: f64) {
        if self.frames.len() == MAX_FRAMES {
            // Keep every other frame and halve the frame rate from here on.
            let n = self.frames.len();
            for (k, i) in (0..n).step_by(2).enumerate() {
                self.frames[k] = self.frames[i];
            }
            self.frames.truncate(n.div_ceil(2));
            self.frame_every *= 2;
        }
        let (y, _) = split(self.engine.body_q(0));
        let links = self.model.link_poses(&y);
        let mut soles = [0.0; 8];
        for (k, foot) in Foot::ALL.iter().enumerate() {
            let p = self.model.sole_pose(*foot, &y);
            let g = self.model.foot_of(*foot);
            for (j, u) in [g.heel, g.toe].iter().enumerate() {
                let r = super::body::rotate(p.z, *u, 0.0);
                soles[4 * k + 2 * j] = p.x + r.x;
                soles[4 * k + 2 * j + 1] = p.y + r.y;
            }
        }
        let mut seesaw = [0.0; MAX_SEESAWS];
        for (i, s) in seesaw.iter_mut().enumerate().take(self.seesaws.len()) {
            *s = self.engine.body_q(1 + i)[0];
        }
        self.frames.push(Frame {
            t,
            links,
            soles,
            seesaw,
        });
    }
}

/// The engine for the scene's bodies and initial state.
fn build_engine(scene: &Scene, robot: &RobotBody, seesaws: &[Seesaw]) -> Result<Engine, SimError> {
    let mut q0 = Vec::with_capacity(NDOF + seesaws.len());
    q0.extend_from_slice(scene.y.as_slice());
    q0.extend_from_slice(scene.theta.as_slice());
    let mut v0 = Vec::with_capacity(q0.capacity());
    v0.extend_from_slice(scene.yd.as_slice());
    v0.extend_from_slice(scene.thetad.as_slice());
    for s in &scene.seesaws {
        q0.push(s.angle);
        v0.push(0.0);
    }
    let settings = EngineSettings {
        dt: scene.sim.dt_s,
        integrator: scene.sim.integrator,
        max_penetration: scene.sim.max_penetration,
    };
    let bodies = body_list(robot, seesaws);
    Engine::new(
        &bodies.0[..bodies.1],
        &q0,
        &v0,
        scene.terrain.clone(),
        scene.contact,
        settings,
    )
    .map_err(|source| SimError::Engine {
        file: scene.file.clone(),
        source,
    })
}

/// The 15 robot coordinates `[link (9), motor (6)]` from their log blocks.
fn pre_state(link: &[f64], motor: &[f64]) -> [f64; 15] {
    let mut q = [0.0; 15];
    q[..9].copy_from_slice(link);
    q[9..].copy_from_slice(motor);
    q
}

/// The directory a streamed run writes into, if any.
pub fn stream_dir(r: &Recording) -> Option<&Path> {
    match r {
        Recording::Stream(d) => Some(d),
        _ => None,
    }
}

fn sole_x(model: &Model, y: &Vec9) -> [f64; 2] {
    [
        model.sole_pose(Foot::Left, y).x,
        model.sole_pose(Foot::Right, y).x,
    ]
}

fn step_failure(s: StepStatus) -> Result<(), DivergeReason> {
    match s {
        StepStatus::Ok => Ok(()),
        StepStatus::Singular { index } => Err(DivergeReason::SingularStep { pivot: index }),
        StepStatus::NonFinite => Err(DivergeReason::NonFiniteState),
    }
}

/// The bodies in engine order on the stack: robot, then see-saws.
fn body_list<'a>(
    robot: &'a RobotBody,
    seesaws: &'a [Seesaw],
) -> ([&'a dyn Multibody; 1 + MAX_SEESAWS], usize) {
    let mut arr: [&dyn Multibody; 1 + MAX_SEESAWS] = [robot; 1 + MAX_SEESAWS];
    for (i, s) in seesaws.iter().enumerate().take(MAX_SEESAWS) {
        arr[1 + i] = s;
    }
    (arr, 1 + seesaws.len().min(MAX_SEESAWS))
}
