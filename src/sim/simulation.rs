//! The closed loop: plant (robot + see-saws + terrain in the [`Engine`]),
//! sensors with noise, the controller at its own rate with a zero-order
//! hold, pushes, fall detection and recording.
use super::balance_stand::BalanceStand;
use super::body::Multibody;
use super::controller::{Controller, Passive, Sensed, Stand};
use super::engine::{Engine, EngineError, EngineSettings, StepStatus};
use super::record::{log_columns, Table, EXTRA_COLUMNS};
use super::robot::{split, RobotBody, NDOF};
use super::scene::{ControllerSpec, Scene};
use super::seesaw::Seesaw;
use crate::model::{cop, Model, Vec6, Vec9, N_LINKS};
use crate::util::Rng;
use nalgebra::{Vector2, Vector3};
use thiserror::Error;

/// At most this many see-saws per scene.
pub const MAX_SEESAWS: usize = 4;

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
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// The whole duration was simulated without a fall.
    Completed,
    /// The robot fell (trunk too low or tipped, or a knee on the ground).
    Fell {
        /// What was detected.
        reason: String,
    },
    /// The numerics failed (singular step matrix, non-finite state or a
    /// body tunnelling through the ground); the state before it is kept.
    Diverged {
        /// What failed.
        reason: String,
    },
}

impl RunStatus {
    /// `"completed"`, `"fell"` or `"diverged"`.
    pub fn label(&self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Fell { .. } => "fell",
            RunStatus::Diverged { .. } => "diverged",
        }
    }
    /// The detail, empty for a completed run.
    pub fn reason(&self) -> &str {
        match self {
            RunStatus::Completed => "",
            RunStatus::Fell { reason } | RunStatus::Diverged { reason } => reason,
        }
    }
}

/// Summary numbers of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Outcome {
    /// `completed`, `fell` or `diverged`.
    pub status: String,
    /// `true` if the robot fell.
    pub fell: bool,
    /// Why it fell or diverged.
    pub reason: String,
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
    /// Lowest hip height above the ground seen \[m\].
    pub min_hip_height_m: f64,
    /// Hip displacement from the start to the end `(x, z)` \[m\].
    pub hip_displacement_m: [f64; 2],
    /// Largest horizontal sole displacement of either foot from its start \[m\].
    pub max_foot_slip_m: f64,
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
    record: bool,
    /// `log.csv` rows.
    pub log: Table,
    /// `extra.csv` rows.
    pub extra: Table,
    /// Animation frames.
    pub frames: Vec<Frame>,
    row: Vec<f64>,
    xrow: Vec<f64>,
}

impl Simulation {
    /// The scene's own controller; `model` is the controller's model (the
    /// plant uses it too, mass-scaled if the scene says so).
    pub fn new(scene: &Scene, model: Model) -> Result<Simulation, SimError> {
        let controller: Box<dyn Controller> = match scene.controller {
            ControllerSpec::Passive => Box::new(Passive),
            ControllerSpec::Stand(g) => Box::new(Stand::new(&model, &scene.y, g)),
            ControllerSpec::Balance {
                torque_derivative_cutoff_hz,
            } => Box::new(
                BalanceStand::new(&model, &scene.y, torque_derivative_cutoff_hz).map_err(|e| {
                    SimError::Controller {
                        file: scene.file.clone(),
                        reason: e.to_string(),
                    }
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
        let robot = RobotBody::new(
            model.clone(),
            scene.actuator.clone(),
            scene.mass_scale,
            scene.points_per_foot,
        );
        let seesaws: Vec<Seesaw> = scene.seesaws.iter().map(|s| Seesaw::new(*s, g)).collect();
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
        let engine = {
            let bodies = body_list(&robot, &seesaws);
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
            })?
        };
        let dt = scene.sim.dt_s;
        let steps_per_tick = (scene.sim.control_dt_s / dt).round().max(1.0) as usize;
        let log_every = (1.0 / (scene.log.rate_hz * dt)).round().max(1.0) as usize;
        let frame_every = (1.0 / (scene.log.animation_fps * dt)).round().max(1.0) as usize;
        let total = (scene.sim.duration_s / dt).ceil() as usize;
        let cols = log_columns();
        let width = cols.len();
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
            record: true,
            log: Table::new(cols, total / log_every + 2),
            extra: Table::new(
                EXTRA_COLUMNS.iter().map(|s| s.to_string()).collect(),
                total / log_every + 2,
            ),
            frames: Vec::with_capacity(total / frame_every + 2),
            row: vec![0.0; width],
            xrow: vec![0.0; EXTRA_COLUMNS.len()],
        })
    }

    /// Turn recording off (benchmarks).
    pub fn set_recording(&mut self, on: bool) {
        self.record = on;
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

    /// Ground height under `x`: terrain or a see-saw's top face.
    pub fn ground_height(&self, x: f64) -> f64 {
        let mut h = self.engine.terrain().height(x);
        for (i, s) in self.seesaws.iter().enumerate() {
            let c = s.outline(self.engine.body_q(1 + i)[0]);
            let (a, b) = (c[0], c[1]);
            if (a[0]..=b[0]).contains(&x) && b[0] > a[0] {
                h = h.max(a[1] + (x - a[0]) / (b[0] - a[0]) * (b[1] - a[1]));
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

    fn fall_check(&self, y: &Vec9) -> Option<String> {
        let f = &self.scene.fall;
        let links = self.model.link_poses(y);
        let hip = links[0];
        let h = hip.y - self.ground_height(hip.x);
        if h < f.min_trunk_height {
            return Some(format!(
                "trunk too low: hip {h:.3} m above the ground (limit {:.3} m)",
                f.min_trunk_height
            ));
        }
        if y[2].abs() > f.max_trunk_pitch {
            return Some(format!(
                "trunk tipped: pitch {:.3} rad (limit {:.3} rad)",
                y[2], f.max_trunk_pitch
            ));
        }
        for (name, i) in [("left", 2), ("right", 5)] {
            let k = links[i];
            if k.y - self.ground_height(k.x) < f.knee_clearance {
                return Some(format!("{name} knee contact at x = {:.3} m", k.x));
            }
        }
        None
    }

    /// Runs the scene to its end (or a fall / divergence).
    pub fn run(&mut self) -> Outcome {
        let dt = self.scene.sim.dt_s;
        let total = (self.scene.sim.duration_s / dt).round() as usize;
        let (y0, _) = split(self.engine.body_q(0));
        let hip0 = self.model.link_poses(&y0)[0];
        let soles0 = sole_x(&self.model, &y0);
        let e0 = self.energy();
        let mut status = RunStatus::Completed;
        let (mut steps, mut ticks) = (0usize, 0usize);
        let mut tau_m = Vec6::zeros();
        let (mut max_pen, mut min_hip, mut slip) = (0.0f64, f64::INFINITY, 0.0f64);
        let (mut w_motor, mut w_link) = (0.0, 0.0);
        'outer: while steps < total {
            if steps % self.steps_per_tick == 0 {
                let s = self.sense();
                tau_m = self.controller.tick(&s);
                ticks += 1;
                if tau_m.iter().any(|x| !x.is_finite()) {
                    status = RunStatus::Diverged {
                        reason: format!(
                            "controller `{}` returned a non-finite torque",
                            self.controller.name()
                        ),
                    };
                    break;
                }
                self.robot.set_motor_command(tau_m);
            }
            let t = self.engine.time();
            let (push, off) = self.push_at(t);
            self.robot.set_push(push, off);
            // Pre-step state for the log row (the wrench comes from this step).
            let want_row = self.record && steps % self.log_every == 0;
            let want_frame = self.record && steps % self.frame_every == 0;
            let (y_pre, _) = split(self.engine.body_q(0));
            let st = {
                let bodies = body_list(&self.robot, &self.seesaws);
                let q = self.engine.body_q(0);
                let v = self.engine.body_v(0);
                let tau = self.robot.link_torque(q, v);
                let tm = self.robot.applied_motor_torque(v);
                let (yd, thd) = split(v);
                let qd = yd.fixed_rows::<6>(3);
                w_motor += thd.dot(&tm) * dt;
                w_link += (0..6).map(|i| (qd[i] * tau[i]).max(0.0)).sum::<f64>() * dt;
                if want_row {
                    let r = &mut self.row;
                    r[0] = t;
                    r[1..10].copy_from_slice(&q[..9]);
                    r[10..19].copy_from_slice(&v[..9]);
                    r[19..25].copy_from_slice(&q[9..15]);
                    r[25..31].copy_from_slice(&v[9..15]);
                    r[31..37].copy_from_slice(tau.as_slice());
                    r[37..43].copy_from_slice(tm.as_slice());
                    let e = self.robot.energy(q, v);
                    let x = &mut self.xrow;
                    x[0] = t;
                    x[3] = qd.dot(&tau);
                    x[4] = thd.dot(&tm);
                    x[5] = e.kinetic;
                    x[6] = e.gravity;
                    x[7] = e.elastic;
                    x[10] = push.x;
                    x[13] = tau_m.norm();
                    x[12] = if self.seesaws.is_empty() {
                        0.0
                    } else {
                        self.engine.body_q(1)[0]
                    };
                }
                self.engine.step(&bodies.0[..bodies.1])
            };
            steps += 1;
            if let Some(reason) = step_failure(st) {
                status = RunStatus::Diverged { reason };
                break;
            }
            let stats = self.engine.contact_stats();
            max_pen = max_pen.max(stats.max_depth);
            if stats.max_depth > self.scene.sim.max_penetration {
                status = RunStatus::Diverged {
                    reason: format!(
                        "penetration {:.4} m beyond sim.max_penetration (tunnelling)",
                        stats.max_depth
                    ),
                };
                break;
            }
            if want_row {
                let wl = self.engine.segment_wrench(0, 0);
                let wr = self.engine.segment_wrench(0, 1);
                self.row[43..46].copy_from_slice(wl.as_slice());
                self.row[46..49].copy_from_slice(wr.as_slice());
                let com = self.model.com(&y_pre);
                self.xrow[1] = com.x;
                self.xrow[2] = com.y;
                self.xrow[8] = cop(&wl).unwrap_or(f64::NAN);
                self.xrow[9] = cop(&wr).unwrap_or(f64::NAN);
                self.xrow[11] = stats.max_depth;
                self.log.push(&self.row);
                self.extra.push(&self.xrow);
            }
            if want_frame {
                self.push_frame(t);
            }
            if steps % self.steps_per_tick == 0 || steps == total {
                let (y, _) = split(self.engine.body_q(0));
                let links = self.model.link_poses(&y);
                min_hip = min_hip.min(links[0].y - self.ground_height(links[0].x));
                // Sole poses from the engine's frame cache (start of the step).
                let sx = [
                    self.engine.frame_pose(0, 0).x,
                    self.engine.frame_pose(0, 1).x,
                ];
                slip = slip
                    .max((sx[0] - soles0[0]).abs())
                    .max((sx[1] - soles0[1]).abs());
                if let Some(reason) = self.fall_check(&y) {
                    status = RunStatus::Fell { reason };
                    if self.scene.fall.stop {
                        break 'outer;
                    }
                }
            }
        }
        if self.record {
            self.push_frame(self.engine.time());
        }
        let (y, _) = split(self.engine.body_q(0));
        let hip = self.model.link_poses(&y)[0];
        Outcome {
            status: status.label().to_string(),
            fell: matches!(status, RunStatus::Fell { .. }),
            reason: status.reason().to_string(),
            duration_s: self.engine.time(),
            requested_duration_s: self.scene.sim.duration_s,
            steps,
            ticks,
            controller: self.controller.name().to_string(),
            max_penetration_m: max_pen,
            min_hip_height_m: min_hip,
            hip_displacement_m: [hip.x - hip0.x, hip.y - hip0.y],
            max_foot_slip_m: slip,
            motor_work_j: w_motor,
            link_positive_work_j: w_link,
            energy_j: [e0, self.energy()],
            seesaw_angles_rad: (0..self.seesaws.len())
                .map(|i| self.engine.body_q(1 + i)[0])
                .collect(),
            final_y: y.as_slice().to_vec(),
        }
    }

    fn energy(&self) -> f64 {
        let bodies = body_list(&self.robot, &self.seesaws);
        self.engine.energy(&bodies.0[..bodies.1]).total()
    }

    fn push_frame(&mut self, t: f64) {
        let (y, _) = split(self.engine.body_q(0));
        let links = self.model.link_poses(&y);
        let mut soles = [0.0; 8];
        for (k, foot) in crate::model::Foot::ALL.iter().enumerate() {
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

fn sole_x(model: &Model, y: &Vec9) -> [f64; 2] {
    [
        model.sole_pose(crate::model::Foot::Left, y).x,
        model.sole_pose(crate::model::Foot::Right, y).x,
    ]
}

fn step_failure(s: StepStatus) -> Option<String> {
    match s {
        StepStatus::Ok => None,
        StepStatus::Singular { index } => Some(format!(
            "step matrix not positive definite at pivot {index}"
        )),
        StepStatus::NonFinite => Some("state became non-finite".into()),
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
