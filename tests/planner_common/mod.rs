//! Shared by the planner tests: a plan checked from its samples alone
//! (from the library's `Sample`s or from the samples of `plan --json`).
use seawalk::planner::{PlannerSettings, Sample};

/// Worst residuals of a plan's samples, computed without the planner's
/// code: Newton-Euler of the point mass with each sole at its own height
/// (0 on flat ground), and (6) per loaded foot.
#[derive(Debug, Default)]
pub struct Check {
    /// Largest force residual |sum f - m (acc + g)| [N].
    pub newton: f64,
    /// Largest moment residual about the CoM [N m].
    pub moment: f64,
    /// Smallest normal force of a loaded foot [N].
    pub fz_min: f64,
    /// Largest excess |f_x| - mu f_z [N].
    pub friction: f64,
    /// Largest CoP excess beyond the planning margin [m].
    pub cop: f64,
    /// Largest CoP excess beyond the physical foot [m].
    pub cop_foot: f64,
}

/// What the check needs besides the samples.
pub struct Params<'a> {
    pub mass: f64,
    pub gravity: f64,
    pub mu: f64,
    /// CoP margin range at time t [m].
    pub cop_bounds: &'a dyn Fn(f64) -> (f64, f64),
    /// (heel, toe) of the physical foot [m].
    pub foot: (f64, f64),
}

/// One loaded foot: sole x, sole height, wrench `[f_x, f_z, tau_y]`.
pub type Foot = (f64, f64, [f64; 3]);

/// One instant: t, CoM x, z, xdd, zdd, and the loaded feet.
pub struct Instant {
    pub t: f64,
    pub com: [f64; 4],
    pub feet: Vec<Foot>,
}

/// The residuals of the instants under `p`.
pub fn check_instants(samples: impl IntoIterator<Item = Instant>, p: &Params) -> Check {
    let mut c = Check {
        fz_min: f64::INFINITY,
        ..Default::default()
    };
    for smp in samples {
        let [com_x, com_z, com_xdd, com_zdd] = smp.com;
        let (mut fx, mut fz, mut mom) = (0.0, 0.0, 0.0);
        for (x, z, [wx, wz, ty]) in smp.feet {
            fx += wx;
            fz += wz;
            // Moment about +y at the CoM of the wrench at the sole (x_i, z_i).
            mom += ty + (z - com_z) * wx - (x - com_x) * wz;
            c.fz_min = c.fz_min.min(wz);
            c.friction = c.friction.max(wx.abs() - p.mu * wz);
            let cop = -ty / wz;
            let (lo, hi) = (p.cop_bounds)(smp.t);
            c.cop = c.cop.max(lo - cop).max(cop - hi);
            c.cop_foot = c.cop_foot.max(p.foot.0 - cop).max(cop - p.foot.1);
        }
        c.newton = c
            .newton
            .max((fx - p.mass * com_xdd).abs())
            .max((fz - p.mass * (p.gravity + com_zdd)).abs());
        c.moment = c.moment.max(mom.abs());
    }
    c
}

/// The residuals of the planner's `samples` under the settings `s`.
#[allow(dead_code)] // not every test binary that includes this module uses it
pub fn check(samples: &[Sample], s: &PlannerSettings) -> Check {
    let bounds = |t| s.cop_bounds(t);
    let p = Params {
        mass: s.mass,
        gravity: s.gravity,
        mu: s.contact.mu,
        cop_bounds: &bounds,
        foot: (s.foot.heel, s.foot.toe),
    };
    let instants = samples.iter().map(|smp| Instant {
        t: smp.t,
        com: [smp.com_x, smp.com_z, smp.com_xdd, smp.com_zdd],
        feet: smp.feet.iter().map(|f| (f.x, f.z, f.w)).collect(),
    });
    check_instants(instants, &p)
}
