//! `trajectory.csv` and the Fig. 5 / Fig. 6 style plots of a primitive.
use super::point::{TAU, YD};
use super::verify::Sample;
use crate::model::JOINT_NAMES;
use crate::util::plot::{labelled_lines, padded_range};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

/// Motor model for electrical power: copper losses `tau_m^2 / k_m^2` per
/// joint (k_m the motor constant seen at the joint, through the gear) and a
/// driver efficiency. Ours, not the paper's (which gives no motor data).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerModel {
    /// Motor constant at the joint [Nm/sqrt(W)] (default 3.0).
    pub k_m: f64,
    /// Driver efficiency (default 0.9).
    pub eta: f64,
}

impl Default for PowerModel {
    fn default() -> Self {
        PowerModel { k_m: 3.0, eta: 0.9 }
    }
}

impl PowerModel {
    /// (link, motor-mechanical, electrical) power of a sample [W]:
    /// `qd^T tau`, `thetad^T tau_m`, `(thetad^T tau_m + sum tau_m^2 / k_m^2) / eta`.
    pub fn powers(&self, s: &Sample) -> (f64, f64, f64) {
        let p = self.joint_powers(
            &s.out[YD + 3..YD + 9],
            &s.out[TAU..TAU + 6],
            &s.thetad,
            &s.tau_m,
        );
        (p.link, p.mech, p.elec)
    }

    /// The powers [W] behind every cost of transport (docs/architecture.md,
    /// "Cost of transport") from link velocities `qd` [rad/s], link torques
    /// `tau` [Nm], motor velocities `thetad` [rad/s] and motor torques
    /// `tau_m` [Nm], one entry per joint: the one place the law lives.
    pub fn joint_powers(
        &self,
        qd: &[f64],
        tau: &[f64],
        thetad: &[f64],
        tau_m: &[f64],
    ) -> JointPowers {
        let mut p = JointPowers::default();
        let mut copper = 0.0;
        for i in 0..qd.len() {
            let l = qd[i] * tau[i];
            p.link += l;
            p.link_positive += l.max(0.0);
            p.link_absolute += l.abs();
            p.mech += thetad[i] * tau_m[i];
            copper += tau_m[i] * tau_m[i] / (self.k_m * self.k_m);
        }
        p.elec = (p.mech + copper) / self.eta;
        p
    }
}

/// Instantaneous powers of [`PowerModel::joint_powers`] [W].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointPowers {
    /// Net link power `qd^T tau`.
    pub link: f64,
    /// Positive link power summed per joint `sum_i max(qd_i tau_i, 0)`.
    pub link_positive: f64,
    /// Absolute link power summed per joint `sum_i |qd_i tau_i|`.
    pub link_absolute: f64,
    /// Motor mechanical power `thetad^T tau_m` (signed).
    pub mech: f64,
    /// Electrical bus power `(thetad^T tau_m + sum_i tau_m,i^2 / k_m^2) / eta`
    /// (signed: negative is braking the supply does not take back).
    pub elec: f64,
}

/// The CSV text of `trajectory.csv` (1 ms grid).
pub fn trajectory_csv(samples: &[Sample], power: &PowerModel) -> String {
    let mut h: Vec<String> = vec!["t".into()];
    for (p, n) in [
        ("y", 9),
        ("yd", 9),
        ("ydd", 9),
        ("tau", 6),
        ("theta", 6),
        ("tau_m", 6),
    ] {
        h.extend((0..n).map(|i| format!("{p}_{i}")));
    }
    for f in ["l", "r"] {
        h.extend((0..3).map(|i| format!("W_{f}_{i}")));
    }
    h.extend(["P_link".into(), "P_motor".into(), "P_elec".into()]);
    let mut out = h.join(",") + "\n";
    for s in samples {
        let mut row: Vec<f64> = vec![s.t];
        row.extend_from_slice(&s.out[..27]);
        row.extend_from_slice(&s.out[TAU..TAU + 6]);
        row.extend_from_slice(&s.theta);
        row.extend_from_slice(&s.tau_m);
        for w in s.wrenches() {
            row.extend_from_slice(&w);
        }
        let (a, b, c) = power.powers(s);
        row.extend([a, b, c]);
        let txt: Vec<String> = row.iter().map(|v| format!("{v:.9e}")).collect();
        out += &txt.join(",");
        out.push('\n');
    }
    out
}

type Curve = (String, Vec<(f64, f64)>);

/// Two chained steps: the second is the first mirrored (left and right
/// swapped), shifted by the step duration.
fn two_steps(
    samples: &[Sample],
    f: impl Fn(&Sample, usize) -> f64,
    leg_joint: usize,
) -> [Curve; 2] {
    let tf = samples.last().map(|s| s.t).unwrap_or(1.0);
    std::array::from_fn(|leg| {
        let mine = 3 * leg + leg_joint;
        let other = 3 * (1 - leg) + leg_joint;
        let mut pts: Vec<(f64, f64)> = samples.iter().map(|s| (s.t, f(s, mine))).collect();
        pts.extend(samples.iter().skip(1).map(|s| (tf + s.t, f(s, other))));
        (JOINT_NAMES[mine].to_string(), pts)
    })
}

fn panels(title: &str, groups: &[(String, Vec<Curve>)], out: &mut String) -> Result<(), String> {
    let root = SVGBackend::with_string(out, (1000, 300 * groups.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 20))
        .map_err(|e| e.to_string())?;
    let colors = [
        RGBColor(21, 101, 192),
        RGBColor(198, 40, 40),
        RGBColor(46, 125, 50),
    ];
    for (area, (ylabel, curves)) in root.split_evenly((groups.len(), 1)).iter().zip(groups) {
        let points = || {
            curves
                .iter()
                .flat_map(|(_, pts)| pts.iter().filter(|p| p.1.is_finite()))
        };
        let t1 = points().fold(0.0f64, |a, p| a.max(p.0));
        let (lo, hi) = padded_range(points().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t1.max(1e-3), lo..hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(ylabel.as_str())
            .draw()
            .map_err(|e| e.to_string())?;
        labelled_lines(
            &mut chart,
            curves
                .iter()
                .map(|(name, pts)| (name.as_str(), pts.iter().copied())),
            &colors,
            2,
        )?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Fig. 5: hip angle, link torque and motor torque over two chained steps.
pub fn fig5_svg(samples: &[Sample]) -> Result<String, String> {
    let hip = 0;
    let groups = vec![
        (
            "hip angle q [rad]".to_string(),
            two_steps(samples, |s, i| s.out[3 + i], hip).to_vec(),
        ),
        (
            "link torque tau [N m]".to_string(),
            two_steps(samples, |s, i| s.out[TAU + i], hip).to_vec(),
        ),
        (
            "motor torque tau_m [N m]".to_string(),
            two_steps(samples, |s, i| s.tau_m[i], hip).to_vec(),
        ),
    ];
    let mut out = String::new();
    panels(
        "Hip joints over two chained steps (cf. Fig. 5)",
        &groups,
        &mut out,
    )?;
    Ok(out)
}

/// Fig. 6: link, motor-mechanical and electrical power over two chained steps.
pub fn fig6_svg(samples: &[Sample], power: &PowerModel) -> Result<String, String> {
    let tf = samples.last().map(|s| s.t).unwrap_or(1.0);
    let series = |k: usize, name: &str| -> Curve {
        let p = |s: &Sample| {
            let (a, b, c) = power.powers(s);
            [a, b, c][k]
        };
        let mut pts: Vec<(f64, f64)> = samples.iter().map(|s| (s.t, p(s))).collect();
        pts.extend(samples.iter().skip(1).map(|s| (tf + s.t, p(s))));
        (name.to_string(), pts)
    };
    let groups = vec![(
        "power [W]".to_string(),
        vec![
            series(0, "link qd^T tau"),
            series(1, "motor mechanical thetad^T tau_m"),
            series(2, "electrical (copper losses, driver)"),
        ],
    )];
    let mut out = String::new();
    panels(
        "Power over two chained steps (cf. Fig. 6)",
        &groups,
        &mut out,
    )?;
    Ok(out)
}
