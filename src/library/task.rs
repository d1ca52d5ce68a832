//! Tasks of the library (step length, step height), the task space as
//! ranges `A:B:STEP`, and cluster shards `i/n`.
use super::LibraryError;
use serde::{Deserialize, Serialize};

/// Resolution of task coordinates [m]: tasks closer than this are the same task.
pub const TASK_RESOLUTION: f64 = 1e-6;

/// One task: the step a primitive realises.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// Step length L [m] (negative: a backward step).
    pub step_length: f64,
    /// Step height H [m]: the swing foot lands H above the stance foot.
    pub step_height: f64,
}

impl Task {
    /// A task of step length `l` and height `h` [m].
    pub fn new(l: f64, h: f64) -> Task {
        Task {
            step_length: l,
            step_height: h,
        }
    }

    /// Integer key (micrometres), so that equal tasks compare equal.
    pub fn key(&self) -> (i64, i64) {
        let q = |v: f64| (v / TASK_RESOLUTION).round() as i64;
        (q(self.step_length), q(self.step_height))
    }

    /// Same task up to [`TASK_RESOLUTION`].
    pub fn same(&self, o: &Task) -> bool {
        self.key() == o.key()
    }

    /// Directory name of the task inside the library, e.g. `L+0.1400_H+0.0000`.
    pub fn dir_name(&self) -> String {
        format!("L{:+.4}_H{:+.4}", self.step_length, self.step_height)
    }

    /// Distance in the task space [m] (length and height weigh alike).
    pub fn distance(&self, o: &Task) -> f64 {
        (self.step_length - o.step_length).hypot(self.step_height - o.step_height)
    }

    /// Human-readable name for messages: `L = 0.140 m, H = 0.000 m (L+0.1400_H+0.0000)`.
    pub fn label(&self) -> String {
        format!(
            "L = {:.3} m, H = {:.3} m ({})",
            self.step_length,
            self.step_height,
            self.dir_name()
        )
    }
}

/// `v` rounded to [`TASK_RESOLUTION`] (the nearest double to its 6-decimal text).
pub fn round_task(v: f64) -> f64 {
    format!("{v:.6}").parse().unwrap_or(v)
}

/// Parses `A:B:STEP` (inclusive of B up to rounding) or a single value `A`.
/// An empty range, a non-positive step or a non-finite number is an error
/// naming `option`.
pub fn parse_range(option: &'static str, text: &str) -> Result<Vec<f64>, LibraryError> {
    let bad = |reason: &str| LibraryError::BadOption {
        option,
        text: text.to_string(),
        reason: reason.to_string(),
    };
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let num = |s: &str| -> Result<f64, LibraryError> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("`{s}` is not a finite number")))
    };
    match parts.as_slice() {
        [a] => Ok(vec![num(a)?]),
        [a, b, s] => {
            let (a, b, s) = (num(a)?, num(b)?, num(s)?);
            if s <= 0.0 {
                return Err(bad("STEP must be positive"));
            }
            if b < a - 1e-9 {
                return Err(bad("empty range: B is below A"));
            }
            let n = ((b - a) / s + 1e-9).floor() as usize;
            if n > 100_000 {
                return Err(bad("more than 100000 values"));
            }
            // Rounded to the task resolution (through its decimal text, so
            // that 0.1 + 0.02 * k is 0.1 and not 0.09999999999999999).
            Ok((0..=n).map(|k| round_task(a + s * k as f64)).collect())
        }
        _ => Err(bad("expected A:B:STEP or a single value")),
    }
}

/// Every combination of the given step lengths and heights, lengths fastest.
pub fn task_grid(lengths: &[f64], heights: &[f64]) -> Vec<Task> {
    heights
        .iter()
        .flat_map(|&h| lengths.iter().map(move |&l| Task::new(l, h)))
        .collect()
}

/// One slice `index/count` (1-based) of a task list, for cluster job arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 1..=count.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `i/n` with 1 <= i <= n.
    pub fn parse(text: &str) -> Result<Shard, LibraryError> {
        let bad = |reason: &str| LibraryError::BadOption {
            option: "--shard",
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected i/n, e.g. 3/8"))?;
        let i: usize = i.trim().parse().map_err(|_| bad("i is not a number"))?;
        let n: usize = n.trim().parse().map_err(|_| bad("n is not a number"))?;
        if n == 0 || i == 0 || i > n {
            return Err(bad("need 1 <= i <= n"));
        }
        Ok(Shard { index: i, count: n })
    }

    /// The tasks of this shard: the `index`-th of `count` contiguous,
    /// nearly equal slices of the task list (contiguous, so that the tasks
    /// of one shard are each other's near neighbours for warm starts).
    pub fn select(&self, tasks: &[Task]) -> Vec<Task> {
        let n = tasks.len();
        let (a, b) = (
            (self.index - 1) * n / self.count,
            self.index * n / self.count,
        );
        tasks[a..b].to_vec()
    }
}
