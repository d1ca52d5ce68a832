//! The fastest feasible walking speed at the nominal timing, by bisection
//! (`seawalk compare-actuation --fastest`).
//!
//! The speeds already judged (the sweep's rows) give the bracket: the
//! fastest feasible one below, the slowest infeasible one above it. With no
//! infeasible speed above, the bracket is widened (`lo + 0.05 m/s x 2^k`)
//! until a probe fails or [`MAX_SPEED`] is reached; with no feasible speed
//! at all, 0 m/s is probed first. Then the bracket is halved until it is at
//! most `resolution` wide. Bisection assumes one transition from feasible
//! to infeasible above the fastest feasible speed it starts from; every
//! probe is kept, so a reader can see where that does not hold.
use super::LibraryError;
use crate::gait::PrimitiveStatus;
use serde::{Deserialize, Serialize};

/// Highest speed probed when widening [m/s]: a step length of 1.6 m at the
/// nominal 0.8 s, beyond any leg of a robot this size (such a probe fails
/// at once, at the reach check).
pub const MAX_SPEED: f64 = 2.0;
/// First widening step [m/s].
const WIDEN: f64 = 0.05;
/// Probes at most (a bracket of MAX_SPEED halves below 1e-4 m/s by then).
const MAX_PROBES: usize = 30;

/// One judged speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedProbe {
    /// Walking speed [m/s].
    pub speed: f64,
    /// Step length [m].
    pub step_length: f64,
    /// Solved to the KKT tolerance, every limit held on the 1 ms grid, and
    /// trackable by the SEA robot (its motor torque and speed limits).
    pub feasible: bool,
    /// Status of the primitive (None: no attempt could start).
    pub status: Option<PrimitiveStatus>,
    /// Its scaled KKT error.
    pub kkt: Option<f64>,
    /// Why it is not feasible (None when it is).
    pub reason: Option<String>,
    /// From the sweep's rows (false: a probe of the search).
    pub from_sweep: bool,
}

/// The fastest feasible speed of one actuation's primitives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fastest {
    /// The fastest speed judged feasible [m/s] (None: none, not even 0).
    pub fastest_feasible_speed: Option<f64>,
    /// The slowest speed judged infeasible above it [m/s] (None: every
    /// speed up to [`MAX_SPEED`] was feasible).
    pub first_infeasible_speed: Option<f64>,
    /// Why that speed is infeasible (legs' reach, motor speed, ...).
    pub reason: Option<String>,
    /// Width the bracket was halved to [m/s].
    pub resolution: f64,
    /// Every judged speed, in the order judged.
    pub probes: Vec<SpeedProbe>,
}

/// The search over `known` (the sweep's judged speeds) with `probe`
/// judging a new speed. `probe` errors (bad settings, I/O) end the search.
pub fn fastest_feasible(
    known: Vec<SpeedProbe>,
    resolution: f64,
    probe: &mut dyn FnMut(f64) -> Result<SpeedProbe, LibraryError>,
) -> Result<Fastest, LibraryError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(LibraryError::BadOption {
            option: "--resolution",
            text: resolution.to_string(),
            reason: "must be positive and finite".into(),
        });
    }
    let mut s = Search { probes: known };
    let mut lo = s.fastest_feasible();
    if lo.is_none() && s.infeasible_above(None).map_or(true, |v| v > 0.0) {
        lo = s.run(0.0, probe)?.then_some(0.0);
    }
    let Some(mut lo) = lo else {
        return Ok(s.finish(None, resolution));
    };
    let mut hi = s.infeasible_above(Some(lo));
    let mut k = 0;
    while hi.is_none() && lo < MAX_SPEED && s.probes.len() < MAX_PROBES {
        let v = round_speed((lo + WIDEN * 2f64.powi(k)).min(MAX_SPEED));
        k += 1;
        match s.run(v, probe)? {
            true => lo = v,
            false => hi = Some(v),
        }
    }
    while let Some(h) = hi.filter(|h| h - lo > resolution * (1.0 + 1e-9)) {
        if s.probes.len() >= MAX_PROBES {
            break;
        }
        let v = round_speed(0.5 * (lo + h));
        match s.run(v, probe)? {
            true => lo = v,
            false => hi = Some(v),
        }
    }
    Ok(s.finish(Some(lo), resolution))
}

/// A speed rounded to 1e-6 m/s (probes print as the speeds they are).
fn round_speed(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

struct Search {
    probes: Vec<SpeedProbe>,
}

impl Search {
    /// Judges `v` and keeps the probe; whether it is feasible.
    fn run(
        &mut self,
        v: f64,
        probe: &mut dyn FnMut(f64) -> Result<SpeedProbe, LibraryError>,
    ) -> Result<bool, LibraryError> {
        let p = probe(v)?;
        let ok = p.feasible;
        self.probes.push(p);
        Ok(ok)
    }

    fn fastest_feasible(&self) -> Option<f64> {
        let feasible = self.probes.iter().filter(|p| p.feasible);
        feasible.map(|p| p.speed).reduce(f64::max)
    }

    /// The slowest infeasible speed above `lo` (None: above every speed).
    fn infeasible_above(&self, lo: Option<f64>) -> Option<f64> {
        self.slowest_infeasible(lo).map(|p| p.speed)
    }

    fn slowest_infeasible(&self, lo: Option<f64>) -> Option<&SpeedProbe> {
        let above = |p: &&SpeedProbe| !p.feasible && lo.map_or(true, |l| p.speed > l);
        (self.probes.iter().filter(above)).min_by(|a, b| a.speed.total_cmp(&b.speed))
    }

    fn finish(self, lo: Option<f64>, resolution: f64) -> Fastest {
        let bound = self.slowest_infeasible(lo);
        Fastest {
            fastest_feasible_speed: lo,
            first_infeasible_speed: bound.map(|p| p.speed),
            reason: bound.and_then(|p| p.reason.clone()),
            resolution,
            probes: self.probes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn judged(v: f64, limit: f64) -> SpeedProbe {
        let feasible = v <= limit;
        SpeedProbe {
            speed: v,
            step_length: 0.8 * v,
            feasible,
            status: Some(PrimitiveStatus::Solved),
            kkt: Some(1e-7),
            reason: (!feasible).then(|| format!("above {limit}")),
            from_sweep: false,
        }
    }

    fn search(known: &[f64], limit: f64) -> (Fastest, usize) {
        let sweep = |v| SpeedProbe {
            from_sweep: true,
            ..judged(v, limit)
        };
        let known = known.iter().map(|&v| sweep(v)).collect();
        let mut n = 0;
        let f = fastest_feasible(known, 0.01, &mut |v| {
            n += 1;
            Ok(judged(v, limit))
        })
        .unwrap();
        (f, n)
    }

    #[test]
    fn the_bracket_is_halved_to_the_resolution_around_the_threshold() {
        // Every sweep speed feasible: widened to 0.40, 0.50 (feasible),
        // 0.70 (not), then halved.
        let (f, n) = search(&[0.05, 0.15, 0.25, 0.35], 0.573);
        let (lo, hi) = (
            f.fastest_feasible_speed.unwrap(),
            f.first_infeasible_speed.unwrap(),
        );
        assert!(
            lo <= 0.573 && hi > 0.573 && hi - lo <= 0.01 + 1e-12,
            "{lo} {hi}"
        );
        assert_eq!(f.reason.as_deref(), Some("above 0.573"));
        assert!(n <= 10, "{n} probes");
        // A threshold inside the sweep: no widening.
        let (f, _) = search(&[0.05, 0.15, 0.25, 0.35], 0.2);
        assert!(f.fastest_feasible_speed.unwrap() >= 0.19);
        assert!(f.first_infeasible_speed.unwrap() <= 0.21);
        assert!(f
            .probes
            .iter()
            .filter(|p| !p.from_sweep)
            .all(|p| p.speed > 0.15 && p.speed < 0.25));
    }

    #[test]
    fn nothing_feasible_probes_standing_and_reports_none() {
        let (f, n) = search(&[0.05, 0.10], -1.0);
        assert_eq!(n, 1);
        assert_eq!(f.fastest_feasible_speed, None);
        assert_eq!(f.first_infeasible_speed, Some(0.0));
        // Feasible below the first sweep speed: found by bisection from 0.
        let (f, _) = search(&[0.05, 0.10], 0.031);
        let lo = f.fastest_feasible_speed.unwrap();
        assert!((0.021..=0.031).contains(&lo), "{lo}");
    }

    #[test]
    fn feasible_everywhere_stops_at_the_highest_speed() {
        let (f, _) = search(&[0.1], 10.0);
        assert_eq!(f.fastest_feasible_speed, Some(MAX_SPEED));
        assert_eq!(f.first_infeasible_speed, None);
        assert!(fastest_feasible(vec![], 0.0, &mut |v| Ok(judged(v, 1.0))).is_err());
    }
}
