//! The step tasks of a walk and the primitive chosen for each: the
//! commanded step length of every step, plus the step planner's foothold
//! difference, picks the nearest primitive the reference holds (library
//! entries and, optionally, the library's GP predictions on a grid, all
//! loaded before the walk), clamped to their range; what the primitive's
//! own length leaves of the asked step stays a swing-sole offset.
//!
//! ## Memory allocation
//! [`library_reference`] and [`StepSequence::new`] allocate; choosing does not.
use super::reference::StepReference;
use crate::gait::GaitError;
use crate::library::{check_limits, BlendSettings, Library, LibraryError, Task, Trajectory};
use serde::Serialize;
use std::cell::RefCell;
use std::rc::Rc;

/// How the primitive of a step is found in a library.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// The nearest solved entry.
    Nearest,
    /// The nearest of the solved entries and the GP predictions every
    /// `grid` metres between them (the generalisation).
    Predict {
        /// Spacing of the predicted step lengths \[m\].
        grid: f64,
    },
}

/// The reference of a library walk: every solved flat-ground entry (and
/// the predictions [`Selection::Predict`] asks for), the primitive nearest
/// `first` as primitive 0 (the walk starts on it).
pub fn library_reference(
    lib: &Library,
    selection: Selection,
    first: f64,
) -> Result<StepReference, LibraryError> {
    let mut entries: Vec<f64> = lib
        .solved()
        .filter(|e| e.task().step_height == 0.0)
        .map(|e| e.task().step_length)
        .collect();
    entries.sort_by(f64::total_cmp);
    let bad = |reason: String| LibraryError::Unavailable {
        dir: lib.dir().display().to_string(),
        reason,
    };
    let lengths = candidate_lengths(&entries, selection);
    let nearest = lengths
        .iter()
        .copied()
        .min_by(|a, b| (a - first).abs().total_cmp(&(b - first).abs()))
        .ok_or_else(|| bad("no solved flat-ground step to walk with".into()))?;
    let traj = |l: f64| lib.stored_or_predicted(Task::new(l, 0.0));
    let gait = |e: GaitError| bad(e.to_string());
    let t0 = traj(nearest)?;
    let mut r =
        StepReference::from_coefficients(t0.settings(), t0.coefficients().clone()).map_err(gait)?;
    for &l in lengths.iter().filter(|&&l| l != nearest) {
        let t = traj(l)?;
        r.add(t.settings(), t.coefficients().clone())
            .map_err(gait)?;
        debug_assert!((t.step_to() - l).abs() < 1e-12);
    }
    Ok(r)
}

/// The step lengths a walk may use: the entries, and with
/// [`Selection::Predict`] the grid points between them (those not within
/// a hundredth of the grid of an entry).
fn candidate_lengths(entries: &[f64], selection: Selection) -> Vec<f64> {
    let mut out = entries.to_vec();
    if let (Selection::Predict { grid }, [lo, .., hi]) = (selection, entries) {
        let n = ((hi - lo) / grid).floor() as usize;
        for k in 1..=n {
            let l = lo + k as f64 * grid;
            if entries.iter().all(|e| (e - l).abs() > 0.01 * grid) && l < *hi {
                out.push(l);
            }
        }
    }
    out
}

/// The commanded step lengths and the choice of primitive per step.
#[derive(Debug, Clone)]
pub struct StepSequence {
    /// Commanded step length of steps 1, 2, .. (the last one holds) \[m\].
    commanded: Vec<f64>,
    /// Step length of each primitive of the reference \[m\].
    lengths: Vec<f64>,
    /// Shortest and longest of them \[m\].
    range: [f64; 2],
    /// What the choices did (shared: readable after the walk, when the
    /// pattern generator has moved into the simulation).
    record: Rc<RefCell<SequenceRecord>>,
}

/// What a walk's choices did: the counts and which blends were walked.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceRecord {
    /// The counts.
    pub stats: SequenceStats,
    /// Step length of each primitive \[m\].
    pub lengths: Vec<f64>,
    /// `walked[from * n + to]`: a step blended from `from` into `to`
    /// (preallocated, so recording allocates nothing).
    walked: Vec<bool>,
}

impl SequenceRecord {
    /// Every `(from, to)` pair of primitives a step blended between
    /// (`from != to`), in index order.
    pub fn blends(&self) -> Vec<(usize, usize)> {
        let n = self.lengths.len();
        (0..n * n)
            .filter(|&k| self.walked[k])
            .map(|k| (k / n, k % n))
            .collect()
    }
}

/// What the choices did (for `walk_metrics.json`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SequenceStats {
    /// Steps whose primitive was chosen.
    pub choices: usize,
    /// Of which the asked step lay outside the primitives' range and was
    /// clamped to it.
    pub clamped: usize,
    /// Steps that blended from one primitive into another.
    pub blended_steps: usize,
    /// Largest |asked - chosen primitive's length| \[m\] (the swing offset
    /// the choice left).
    pub max_residual_m: f64,
}

impl StepSequence {
    /// Steps commanded at `commanded` (at least one; every length finite
    /// and >= 0) over the primitives of `reference`.
    pub fn new(reference: &StepReference, commanded: Vec<f64>) -> Result<StepSequence, String> {
        if commanded.is_empty() || commanded.iter().any(|l| !(l.is_finite() && *l >= 0.0)) {
            return Err(format!(
                "commanded step lengths {commanded:?}: need at least one, each finite and >= 0"
            ));
        }
        let lengths: Vec<f64> = (0..reference.n_primitives())
            .map(|i| reference.step_length_of(i))
            .collect();
        let range = [
            lengths.iter().copied().fold(f64::INFINITY, f64::min),
            lengths.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ];
        let n = lengths.len();
        let record = SequenceRecord {
            stats: SequenceStats::default(),
            lengths: lengths.clone(),
            walked: vec![false; n * n],
        };
        Ok(StepSequence {
            commanded,
            lengths,
            range,
            record: Rc::new(RefCell::new(record)),
        })
    }

    /// Commanded step length of step `k` (1 = the first after the start;
    /// 0, the start, is commanded as step 1) \[m\].
    pub fn commanded(&self, k: usize) -> f64 {
        self.commanded[k.saturating_sub(1).min(self.commanded.len() - 1)]
    }

    /// The primitive for step `k` asked `plan` \[m\] longer than commanded
    /// (the planner's foothold difference), blending from primitive
    /// `from`: its index and `commanded - L_i` (0 when the primitive is the
    /// commanded length), the swing offset under `plan`.
    pub fn choose(&mut self, k: usize, plan: f64, from: usize) -> (usize, f64) {
        let c = self.commanded(k);
        let asked = c + plan;
        let [lo, hi] = self.range;
        let target = asked.clamp(lo, hi);
        let i = nearest(&self.lengths, target);
        let offset = c - self.lengths[i];
        let mut r = self.record.borrow_mut();
        let n = self.lengths.len();
        r.walked[from * n + i] |= i != from;
        let s = &mut r.stats;
        s.choices += 1;
        s.clamped += usize::from(target != asked);
        s.blended_steps += usize::from(i != from);
        s.max_residual_m = s.max_residual_m.max((offset + plan).abs());
        (i, offset)
    }

    /// What the choices did (shared).
    pub fn record(&self) -> Rc<RefCell<SequenceRecord>> {
        Rc::clone(&self.record)
    }
}

/// The report of a walk over several primitives (`walk_metrics.json`'s
/// `library`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LibraryWalkReport {
    /// The counts of the step tasks' choices.
    #[serde(flatten)]
    pub stats: SequenceStats,
    /// Step lengths of the primitives the walk could choose from \[m\].
    pub primitives_m: Vec<f64>,
    /// Every blend walked (from, to) with its limit margins on the SEA
    /// robot ([`blend_margins`]; empty until they are computed).
    pub blends: Vec<BlendMargin>,
}

impl LibraryWalkReport {
    /// The counts of `record`, no margins yet.
    pub fn new(record: &SequenceRecord) -> LibraryWalkReport {
        LibraryWalkReport {
            stats: record.stats,
            primitives_m: record.lengths.clone(),
            blends: Vec::new(),
        }
    }
}

/// The limit margins of one blend (14) as walked (the library's check of
/// the blended step in the stance frame, without the walk's offsets, on
/// a 1 ms grid).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlendMargin {
    /// Step length blended from \[m\].
    pub from_m: f64,
    /// Step length blended into \[m\].
    pub to_m: f64,
    /// Every margin >= 0.
    pub within_limits: bool,
    /// Smallest margin relative to its group's limit.
    pub min_relative_margin: f64,
    /// The group of that margin.
    pub worst_group: Option<crate::gait::Group>,
    /// Peak |τ_m| \[N m\] and |θ̇| \[rad/s\].
    pub peak_motor: [f64; 2],
    /// Worst margin of every constraint group (motor torque and speed,
    /// wrenches: normal force, friction, CoP; joints, clearance), but a
    /// clearance only touched at lift-off and touchdown (its relative
    /// margin is infinite, which JSON cannot hold).
    pub groups: Vec<crate::library::GroupMargin>,
}

/// The limit margins of every blend `record` says was walked, from the
/// library the primitives came from, over the blend `window` (fractions
/// of the SSP).
pub fn blend_margins(
    lib: &Library,
    record: &SequenceRecord,
    window: [f64; 2],
) -> Result<Vec<BlendMargin>, LibraryError> {
    let mut out = Vec::new();
    for (i, j) in record.blends() {
        let (a, b) = (record.lengths[i], record.lengths[j]);
        let settings = BlendSettings::fixed(super::reference::BLEND_DEGREE, window[0], window[1]);
        let blend = lib.blend(Task::new(a, 0.0), Task::new(b, 0.0), settings)?;
        let check = check_limits(lib.model(), blend.to().settings(), &blend.samples(1e-3));
        out.push(BlendMargin {
            from_m: a,
            to_m: b,
            within_limits: check.within_limits,
            min_relative_margin: check.min_relative_margin,
            worst_group: check.worst().map(|g| g.group),
            peak_motor: [check.peak_motor_torque, check.peak_motor_speed],
            groups: check
                .groups
                .into_iter()
                .filter(|g| g.relative.is_finite())
                .collect(),
        });
    }
    Ok(out)
}

/// Index of the entry of `lengths` nearest `l` (the first on a tie).
fn nearest(lengths: &[f64], l: f64) -> usize {
    let mut best = 0;
    for (i, v) in lengths.iter().enumerate() {
        if (v - l).abs() < (lengths[best] - l).abs() {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prediction_grid_lies_between_the_entries() {
        let e = [0.06, 0.10, 0.14, 0.248];
        let c = candidate_lengths(&e, Selection::Predict { grid: 0.02 });
        assert_eq!(&c[..4], &e);
        let extra: Vec<f64> = c[4..].iter().map(|v| (v * 1e3).round() / 1e3).collect();
        assert_eq!(extra, [0.08, 0.12, 0.16, 0.18, 0.2, 0.22, 0.24], "{:?}", c);
        assert_eq!(candidate_lengths(&e, Selection::Nearest), e);
    }

    #[test]
    fn nearest_takes_the_first_on_a_tie() {
        assert_eq!(nearest(&[0.14, 0.10, 0.18], 0.16), 0);
        assert_eq!(nearest(&[0.14, 0.10, 0.18], 0.17), 2);
        assert_eq!(nearest(&[0.14, 0.10, 0.18], 0.0), 1);
    }
}
