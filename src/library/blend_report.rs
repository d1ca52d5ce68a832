//! Limits of blends between library entries: one pair ([`blend_report`],
//! `seawalk blend`) and, for every entry, the largest step-length change to
//! another entry that stays within the limits ([`largest_changes`]).
use super::blend::{check_limits, Blend, BlendSettings, LimitCheck};
use super::trajectory::Trajectory;
use super::{Library, LibraryError, Task};
use crate::gait::FINE_DT;
use serde::{Deserialize, Serialize};

/// `blend.json`: one transition and its limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlendReport {
    /// Primitive 1 (lift-off).
    pub from: Task,
    /// Primitive 2 (touchdown).
    pub to: Task,
    /// beta's degree and window.
    pub settings: BlendSettings,
    /// The blended trajectory on the SEA robot (1 ms grid).
    pub blend: LimitCheck,
    /// Primitive 1 alone, for comparison.
    pub from_alone: LimitCheck,
    /// Primitive 2 alone, for comparison.
    pub to_alone: LimitCheck,
}

/// Blends `from` -> `to` and checks the result (and both primitives alone)
/// on the 1 ms grid.
pub fn blend_report(
    lib: &Library,
    from: Task,
    to: Task,
    settings: BlendSettings,
) -> Result<(Blend, BlendReport), LibraryError> {
    let b = lib.blend(from, to, settings)?;
    let s = lib.settings_for(to);
    let check = |t: &dyn Trajectory| check_limits(lib.model(), &s, &t.samples(FINE_DT));
    let r = BlendReport {
        from,
        to,
        settings: *b.settings(),
        blend: check(&b),
        from_alone: check(b.from()),
        to_alone: check(b.to()),
    };
    Ok((b, r))
}

/// For one entry: the largest step-length change (up and down) to another
/// solved entry of the same height whose blend stays within the limits,
/// scanning outwards and stopping at the first blend that does not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChangeRow {
    /// The entry blended from.
    pub from: Task,
    /// Largest increase of the step length within limits [m] (0: none).
    pub largest_increase: f64,
    /// Largest decrease within limits [m] (0: none).
    pub largest_decrease: f64,
    /// The group that ended the scan upwards, if a blend failed.
    pub binding_up: Option<String>,
    /// The group that ended the scan downwards, if a blend failed.
    pub binding_down: Option<String>,
}

/// [`ChangeRow`] for every solved entry (the report of the largest step
/// change a pattern generator may make in one step).
pub fn largest_changes(
    lib: &Library,
    settings: BlendSettings,
) -> Result<Vec<ChangeRow>, LibraryError> {
    let solved: Vec<Task> = lib.solved().map(|e| e.task()).collect();
    let mut rows = Vec::new();
    for &from in &solved {
        let mut row = ChangeRow {
            from,
            largest_increase: 0.0,
            largest_decrease: 0.0,
            binding_up: None,
            binding_down: None,
        };
        for up in [true, false] {
            let mut others: Vec<Task> = solved
                .iter()
                .filter(|t| {
                    (t.step_height - from.step_height).abs() < 1e-9
                        && if up {
                            t.step_length > from.step_length
                        } else {
                            t.step_length < from.step_length
                        }
                })
                .copied()
                .collect();
            others.sort_by(|a, b| from.distance(a).total_cmp(&from.distance(b)));
            for to in others {
                let (_, r) = blend_report(lib, from, to, settings)?;
                if !r.blend.within_limits {
                    let g = r.blend.worst().map(|g| g.group.name().to_string());
                    if up {
                        row.binding_up = g;
                    } else {
                        row.binding_down = g;
                    }
                    break;
                }
                let d = (to.step_length - from.step_length).abs();
                if up {
                    row.largest_increase = d;
                } else {
                    row.largest_decrease = d;
                }
            }
        }
        rows.push(row);
    }
    Ok(rows)
}
