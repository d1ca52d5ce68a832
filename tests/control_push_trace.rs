//! Trace of a push near the edge of the support (issue 15): every control
//! tick, the commanded and the simulated centre of pressure of each foot,
//! the sole roll, the trunk pitch, the CoM, the ankle link and motor
//! torques and the motor speeds beside their limits, written as CSV and
//! an SVG figure per case.
//!
//! `cargo test --release --test control_push_trace -- --ignored --nocapture`
//! traces the first failing impulse of the 0.2 m and noisy sweeps; set
//! `SEAWALK_TRACE="25,0.2,0;17.5,0,1"` (impulse [N s], offset [m], noise
//! 0/1) for other cases and `SEAWALK_TRACE_DIR` for the output directory
//! (default `target/push-trace`).
use seawalk::control::balance::{BalanceController, BalanceSettings, DesiredSample, SensedState};
use seawalk::model::{Foot, Model, Vec6, Vec9};
use seawalk::sim::controller::{static_balance, Controller, Sensed};
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::Simulation;
use seawalk::util::plot::{labelled_lines, padded_range};
use std::cell::RefCell;
use std::rc::Rc;

/// The feedforward of `scenes/push.toml` (with noise).
const NOISY_FEEDFORWARD: &str =
    "torque_derivative_cutoff_hz = 15.0\ntorque_second_derivative = false\n";

const NOISE: &str = "[robot]\nmass_scale = [1.05]\n[noise]\nseed = 7\nbase_pos = 0.0005\n\
    base_angle = 0.001\nbase_vel = 0.005\nbase_rate = 0.01\njoint_pos = 0.0002\n\
    joint_vel = 0.005\nmotor_pos = 0.0002\nmotor_vel = 0.005\ntorque = 0.5\n";

/// Columns recorded per tick by [`Tracer`].
const COLUMNS: [&str; 27] = [
    "t",
    "cop_cmd_l",
    "cop_cmd_r",
    "fz_cmd_l",
    "fz_cmd_r",
    "roll_l",
    "roll_r",
    "roll_rate_l",
    "phi",
    "com_x",
    "com_xd",
    "tau_d_la",
    "tau_d_ra",
    "tau_d_lk",
    "tau_d_lh",
    "tau_m_la",
    "tau_m_lk",
    "tau_m_lh",
    "thetad_la",
    "thetad_lk",
    "thetad_lh",
    "residual",
    "res_x",
    "res_z",
    "res_phi",
    "fx_cmd",
    "b_x",
];

/// The balancing controller of `kind = "balance"`, recording every tick.
struct Tracer {
    model: Model,
    ctl: BalanceController,
    desired: DesiredSample,
    rows: Rc<RefCell<Vec<[f64; COLUMNS.len()]>>>,
    last: Vec6,
}

impl Controller for Tracer {
    fn name(&self) -> &str {
        "balance-trace"
    }
    fn tick(&mut self, s: &Sensed) -> Vec6 {
        let Ok(out) = self.ctl.tick(&SensedState::from(s), &self.desired) else {
            return self.last;
        };
        self.last = out.tau_m;
        // Along the sole, from the sole frame (the simulator's convention).
        let cop = |w: &nalgebra::Vector3<f64>| {
            if w[1] > 1e-6 {
                -w[2] / w[1]
            } else {
                f64::NAN
            }
        };
        let sole = |f: Foot| self.model.sole_pose(f, &s.y);
        let (sl, sr) = (sole(Foot::Left), sole(Foot::Right));
        let rate = (self.model.sole_jacobian(Foot::Left, &s.y) * s.yd)[2];
        let com = self.model.com(&s.y);
        let jx = seawalk::control::intrinsic::task_jacobian(&self.model, &s.y);
        let v = jx * s.yd;
        let row = [
            s.t,
            cop(&out.w_bal[0]),
            cop(&out.w_bal[1]),
            out.w_bal[0][1],
            out.w_bal[1][1],
            sl[2],
            sr[2],
            rate,
            s.y[2],
            com[0],
            v[0],
            out.tau_d[2],
            out.tau_d[5],
            out.tau_d[1],
            out.tau_d[0],
            out.tau_m[2],
            out.tau_m[1],
            out.tau_m[0],
            s.thetad[2],
            s.thetad[1],
            s.thetad[0],
            out.residual_21.norm(),
            out.residual_21[0],
            out.residual_21[1],
            out.residual_21[2],
            out.w_bal[0][0] + out.w_bal[1][0],
            out.w_x[0],
        ];
        self.rows.borrow_mut().push(row);
        self.last
    }
}

struct Trace {
    label: String,
    fell: bool,
    rows: Vec<[f64; COLUMNS.len()]>,
    /// Simulated CoP of the left sole along the sole, per log row.
    cop_sim: Vec<(f64, f64)>,
}

fn run(model: &Model, impulse: f64, offset: f64, noisy: bool) -> Trace {
    let mut text = format!(
        "[sim]\nduration_s = 3.5\n[controller]\nkind = \"balance\"\n{}\
         [[push]]\nstart_s = 0.5\nduration_s = 0.1\nforce_n = {}\noffset_m = {offset}\n\
         [log]\nanimation = false\nplot = false\nrate_hz = 1000\n",
        if noisy { NOISY_FEEDFORWARD } else { "" },
        impulse / 0.1
    );
    if noisy {
        text += NOISE;
    }
    let scene = Scene::from_toml(&text, "push_trace.toml", model).unwrap();
    let mut settings = BalanceSettings::default();
    if noisy {
        settings.torque_derivative_cutoff_hz = 15.0;
        settings.torque_second_derivative = false;
    }
    let rows = Rc::new(RefCell::new(Vec::new()));
    let (_, wrench) = static_balance(model, &scene.y);
    let tracer = Tracer {
        model: model.clone(),
        ctl: BalanceController::new(model, settings).unwrap(),
        desired: DesiredSample {
            y: scene.y,
            yd: Vec9::zeros(),
            ydd: Vec9::zeros(),
            wrench,
            contact: [true, true],
        },
        rows: rows.clone(),
        last: Vec6::zeros(),
    };
    let mut sim = Simulation::with_controller(&scene, model.clone(), Box::new(tracer)).unwrap();
    let out = sim.run();
    let t = sim.extra.column("t").unwrap();
    let c = sim.extra.column("cop_l").unwrap();
    let rows = rows.borrow().clone();
    Trace {
        label: format!(
            "{impulse:+.1} N s, offset {offset:.1} m, noise {noisy}: {}",
            out.status
        ),
        fell: out.fell(),
        rows,
        cop_sim: t.into_iter().zip(c).collect(),
    }
}

fn write(dir: &std::path::Path, name: &str, tr: &Trace, model: &Model) {
    std::fs::create_dir_all(dir).unwrap();
    let mut csv = COLUMNS.join(",") + "\n";
    for r in &tr.rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.6e}")).collect();
        csv += &(line.join(",") + "\n");
    }
    std::fs::write(dir.join(format!("{name}.csv")), csv).unwrap();
    let sea = model.sea();
    let g = model.foot_of(Foot::Left);
    let lim = BalanceSettings::default().distribution.limits;
    let (pmin, pmax) = lim.cop_bounds(g.heel, g.toe);
    let col = |n: &str| {
        let k = COLUMNS.iter().position(|c| *c == n).unwrap();
        tr.rows
            .iter()
            .map(move |r| (r[0], r[k]))
            .collect::<Vec<_>>()
    };
    let flat = |v: f64| vec![(0.0, v), (3.5, v)];
    type Curves = Vec<(String, Vec<(f64, f64)>)>;
    let panels: Vec<(&str, Curves)> = vec![
        (
            "left CoP along the sole [m]: commanded, simulated, bounds",
            vec![
                ("commanded".into(), col("cop_cmd_l")),
                ("simulated".into(), tr.cop_sim.clone()),
                ("p_min".into(), flat(pmin)),
                ("p_max".into(), flat(pmax)),
            ],
        ),
        (
            "sole roll [rad], trunk pitch [rad]",
            vec![
                ("roll left".into(), col("roll_l")),
                ("roll right".into(), col("roll_r")),
                ("trunk phi".into(), col("phi")),
            ],
        ),
        (
            "CoM x [m], xd [m/s]; (21) residual / 1000",
            vec![
                ("com x".into(), col("com_x")),
                ("com xd".into(), col("com_xd")),
                (
                    "residual/1000".into(),
                    col("residual").iter().map(|&(t, v)| (t, v / 1e3)).collect(),
                ),
            ],
        ),
        (
            "left leg: tau_d and tau_m [Nm] vs limits",
            vec![
                ("tau_d ankle".into(), col("tau_d_la")),
                ("tau_m ankle".into(), col("tau_m_la")),
                ("tau_d knee".into(), col("tau_d_lk")),
                ("tau_d hip".into(), col("tau_d_lh")),
                ("tau_max".into(), flat(sea.tau_max)),
                ("-tau_max".into(), flat(-sea.tau_max)),
            ],
        ),
        (
            "left motor speeds [rad/s] vs limit",
            vec![
                ("ankle".into(), col("thetad_la")),
                ("knee".into(), col("thetad_lk")),
                ("hip".into(), col("thetad_lh")),
                ("max".into(), flat(sea.thetad_max)),
                ("-max".into(), flat(-sea.thetad_max)),
            ],
        ),
    ];
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 1200)).into_drawing_area();
        root.fill(&WHITE).unwrap();
        let root = root.titled(&tr.label, ("sans-serif", 18)).unwrap();
        for (area, (title, curves)) in root.split_evenly((panels.len(), 1)).iter().zip(&panels) {
            let (lo, hi) = padded_range(curves.iter().flat_map(|(_, v)| v.iter().map(|p| p.1)));
            let mut chart = ChartBuilder::on(area)
                .caption(*title, ("sans-serif", 14))
                .margin(6)
                .x_label_area_size(20)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..3.5, lo..hi)
                .unwrap();
            chart.configure_mesh().draw().unwrap();
            labelled_lines(
                &mut chart,
                curves
                    .iter()
                    .map(|(n, v)| (n.as_str(), v.iter().copied().filter(|p| p.1.is_finite()))),
                &seawalk::sim::plot::COLORS,
                1,
            )
            .unwrap();
        }
        root.present().unwrap();
    }
    std::fs::write(dir.join(format!("{name}.svg")), svg).unwrap();
}

#[test]
#[ignore = "diagnostic: writes traces; run in release"]
fn trace_pushes_at_the_edge() {
    let model = Model::bundled();
    let spec = std::env::var("SEAWALK_TRACE")
        .unwrap_or_else(|_| "27.5,0.2,0;-20,0.2,0;25,0,1;-20,0,1".into());
    let dir = std::path::PathBuf::from(
        std::env::var("SEAWALK_TRACE_DIR").unwrap_or_else(|_| "target/push-trace".into()),
    );
    for case in spec.split(';').filter(|c| !c.trim().is_empty()) {
        let f: Vec<f64> = case
            .split(',')
            .map(|v| v.trim().parse().expect("impulse,offset,noise"))
            .collect();
        let tr = run(&model, f[0], f[1], f[2] != 0.0);
        let name = format!("push_{:+.1}_{:.1}_{}", f[0], f[1], f[2] as i32);
        write(&dir, &name, &tr, &model);
        // One line per case: the time the commanded CoP first reaches its
        // bound, the largest roll, and how the run ended.
        let k_cop = 1;
        let roll_max = tr.rows.iter().map(|r| r[5].abs()).fold(0.0, f64::max);
        let t_edge = tr
            .rows
            .iter()
            .find(|r| r[k_cop].is_finite() && r[k_cop].abs() > 0.1)
            .map(|r| r[0]);
        println!(
            "{}: fell {}, largest left roll {roll_max:.3} rad, CoP beyond 0.1 m at {t_edge:?} -> {}",
            tr.label,
            tr.fell,
            dir.join(name).display()
        );
    }
}
