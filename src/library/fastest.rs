//! The fastest feasible walking speed at the nominal timing, by bisection
//! (`seawalk compare-actuation --fastest`).
//!
//! Every judged speed has a [`Verdict`]: feasible, certified infeasible, or
//! undecided (the solver stopped short of the tolerance and phase 1 gave no
//! verdict). The bracket is `lo`, the fastest feasible speed, and `hi`, the
//! slowest infeasible one above it; undecided speeds are neither and never
//! move either end. With no infeasible speed above `lo`, the bracket is
//! widened (`lo + 0.05 m/s x 2^k`, `k` counting every widening probe, so an
//! undecided probe is stepped over) until a probe fails or [`MAX_SPEED`] is
//! reached; with no feasible speed at all, 0 m/s is probed first. Then the
//! rule: of the gaps between the judged speeds in `[lo, hi]` (the undecided
//! ones split the bracket), the highest one wider than `resolution` is
//! halved, until none is. So the search probes above an undecided speed
//! first, a feasible probe above it moves `lo` past it, and at the end
//! every gap is within `resolution`: `hi - lo` is the resolution unless
//! undecided speeds lie between them, which are then reported
//! ([`Fastest::undecided_between`]) rather than counted as a transition.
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

/// What a judged speed decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Solved to the KKT tolerance, every limit held on the 1 ms grid, and
    /// trackable by the SEA robot.
    Feasible,
    /// Certified: `locally_infeasible` with a binding group, no start within
    /// the legs' reach, or solved to the tolerance and breaking a SEA limit.
    Infeasible,
    /// Neither: the solver stopped short of the tolerance (`max_iterations`,
    /// `solved_acceptable`, a stall) after every retry, and phase 1 gave no
    /// verdict.
    Undecided,
}

/// One judged speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedProbe {
    /// Walking speed [m/s].
    pub speed: f64,
    /// Step length [m].
    pub step_length: f64,
    /// `verdict == Feasible`.
    pub feasible: bool,
    /// Feasible, certified infeasible or undecided.
    pub verdict: Verdict,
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
    /// speed up to [`MAX_SPEED`] was feasible or undecided).
    pub first_infeasible_speed: Option<f64>,
    /// Why that speed is infeasible (legs' reach, motor speed, ...).
    pub reason: Option<String>,
    /// Undecided speeds between the two [m/s], ascending (empty: the
    /// transition is measured to `resolution`).
    pub undecided_between: Vec<f64>,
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
    if s.lo().is_none() && s.hi().map_or(true, |v| v > 0.0) && !s.judged(0.0) {
        s.run(0.0, probe)?;
    }
    let Some(mut base) = s.lo() else {
        return Ok(s.finish(resolution));
    };
    let mut k = 0;
    while s.hi().is_none() && base < MAX_SPEED && s.probes.len() < MAX_PROBES {
        let v = round_speed((base + WIDEN * 2f64.powi(k)).min(MAX_SPEED));
        k += 1;
        if s.run(v, probe)? == Verdict::Feasible {
            base = v;
        } else if v >= MAX_SPEED {
            break;
        }
    }
    while s.probes.len() < MAX_PROBES {
        let Some((a, b)) = s.top_gap(resolution) else {
            break;
        };
        s.run(round_speed(0.5 * (a + b)), probe)?;
    }
    Ok(s.finish(resolution))
}

/// A speed rounded to 1e-6 m/s (probes print as the speeds they are).
fn round_speed(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

struct Search {
    probes: Vec<SpeedProbe>,
}

impl Search {
    /// Judges `v` and keeps the probe; its verdict.
    fn run(
        &mut self,
        v: f64,
        probe: &mut dyn FnMut(f64) -> Result<SpeedProbe, LibraryError>,
    ) -> Result<Verdict, LibraryError> {
        let p = probe(v)?;
        let verdict = p.verdict;
        self.probes.push(p);
        Ok(verdict)
    }

    fn judged(&self, v: f64) -> bool {
        self.probes.iter().any(|p| p.speed == v)
    }

    fn with(&self, verdict: Verdict) -> impl Iterator<Item = &SpeedProbe> {
        self.probes.iter().filter(move |p| p.verdict == verdict)
    }

    /// The fastest feasible speed.
    fn lo(&self) -> Option<f64> {
        self.with(Verdict::Feasible)
            .map(|p| p.speed)
            .reduce(f64::max)
    }

    /// The slowest infeasible speed above `lo` (above every speed without one).
    fn hi(&self) -> Option<f64> {
        self.hi_probe().map(|p| p.speed)
    }

    fn hi_probe(&self) -> Option<&SpeedProbe> {
        let lo = self.lo();
        (self.with(Verdict::Infeasible))
            .filter(|p| lo.map_or(true, |l| p.speed > l))
            .min_by(|a, b| a.speed.total_cmp(&b.speed))
    }

    /// The undecided speeds strictly between `lo` and `hi`, ascending.
    fn undecided_between(&self) -> Vec<f64> {
        let (Some(lo), Some(hi)) = (self.lo(), self.hi()) else {
            return Vec::new();
        };
        let mut u: Vec<f64> = (self.with(Verdict::Undecided))
            .map(|p| p.speed)
            .filter(|v| *v > lo && *v < hi)
            .collect();
        u.sort_by(f64::total_cmp);
        u
    }

    /// The highest gap between neighbouring judged speeds in `[lo, hi]`
    /// wider than `resolution` (None: the bracket is measured).
    fn top_gap(&self, resolution: f64) -> Option<(f64, f64)> {
        let (lo, hi) = (self.lo()?, self.hi()?);
        let mut points = vec![lo];
        points.extend(self.undecided_between());
        points.push(hi);
        (points.windows(2).rev())
            .find(|w| w[1] - w[0] > resolution * (1.0 + 1e-9))
            .map(|w| (w[0], w[1]))
    }

    fn finish(self, resolution: f64) -> Fastest {
        let bound = self.hi_probe();
        Fastest {
            fastest_feasible_speed: self.lo(),
            first_infeasible_speed: bound.map(|p| p.speed),
            reason: bound.and_then(|p| p.reason.clone()),
            undecided_between: self.undecided_between(),
            resolution,
            probes: self.probes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn judged(v: f64, limit: f64) -> SpeedProbe {
        let verdict = match v <= limit {
            true => Verdict::Feasible,
            false => Verdict::Infeasible,
        };
        scripted(v, verdict)
    }

    fn scripted(v: f64, verdict: Verdict) -> SpeedProbe {
        let feasible = verdict == Verdict::Feasible;
        SpeedProbe {
            speed: v,
            step_length: 0.8 * v,
            feasible,
            verdict,
            status: Some(match verdict {
                Verdict::Undecided => PrimitiveStatus::MaxIterations,
                _ => PrimitiveStatus::Solved,
            }),
            kkt: Some(1e-7),
            reason: (!feasible).then(|| format!("{verdict:?} at {v}")),
            from_sweep: false,
        }
    }

    fn search(known: &[f64], limit: f64) -> (Fastest, usize) {
        search_with(known, &|v| judged(v, limit))
    }

    /// The search with `judge` giving each speed's probe; the result and
    /// how many probes it asked for.
    fn search_with(known: &[f64], judge: &dyn Fn(f64) -> SpeedProbe) -> (Fastest, usize) {
        let sweep = |v| SpeedProbe {
            from_sweep: true,
            ..judge(v)
        };
        let known = known.iter().map(|&v| sweep(v)).collect();
        let mut n = 0;
        let f = fastest_feasible(known, 0.01, &mut |v| {
            n += 1;
            Ok(judge(v))
        })
        .unwrap();
        (f, n)
    }

    #[test]
    fn an_undecided_probe_is_stepped_over_not_taken_for_the_transition() {
        // Feasible to 0.90 m/s but undecided on 0.82..0.86 (the solver's
        // trouble, not a limit): the widening probe 0.85 is undecided, the
        // next (0.90) feasible, so the threshold is found above it.
        let judge = |v: f64| match v {
            v if v > 0.82 && v < 0.86 => scripted(v, Verdict::Undecided),
            v if v <= 0.90 => scripted(v, Verdict::Feasible),
            v => scripted(v, Verdict::Infeasible),
        };
        let (f, _) = search_with(&[0.80], &judge);
        let (lo, hi) = (
            f.fastest_feasible_speed.unwrap(),
            f.first_infeasible_speed.unwrap(),
        );
        assert!(
            lo <= 0.90 && hi > 0.90 && hi - lo <= 0.01 + 1e-12,
            "{lo} {hi}"
        );
        assert!(f.undecided_between.is_empty(), "{f:?}");
        let first = &f.probes[1];
        assert_eq!((first.speed, first.verdict), (0.85, Verdict::Undecided));
        // Undecided right below the threshold (0.56..0.573): the gaps on
        // both sides of the undecided speeds are halved, the undecided
        // ones reported between the bounds, none counted as infeasible.
        let judge = |v: f64| match v {
            v if v > 0.56 && v <= 0.573 => scripted(v, Verdict::Undecided),
            v if v <= 0.573 => scripted(v, Verdict::Feasible),
            v => scripted(v, Verdict::Infeasible),
        };
        let (f, _) = search_with(&[0.35], &judge);
        let (lo, hi) = (
            f.fastest_feasible_speed.unwrap(),
            f.first_infeasible_speed.unwrap(),
        );
        assert!(lo <= 0.56 && hi > 0.573, "{lo} {hi}");
        assert!(!f.undecided_between.is_empty(), "{f:?}");
        let mut points = vec![lo];
        points.extend(&f.undecided_between);
        points.push(hi);
        assert!(
            points.windows(2).all(|w| w[1] - w[0] <= 0.01 + 1e-12),
            "{points:?}"
        );
        assert!(f.undecided_between.iter().all(|v| *v > 0.56 && *v <= 0.573));
        assert_eq!(f.reason.as_deref(), Some(&*format!("Infeasible at {hi}")));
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
        assert_eq!(f.reason, Some(format!("Infeasible at {hi}")));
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
