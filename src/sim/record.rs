//! In-memory recording of a run (preallocated: no allocation while the
//! simulation runs) and its CSV output.
use std::fmt::Write as _;

/// The columns of `log.csv`, in order (the issue's exact list).
pub fn log_columns() -> Vec<String> {
    let mut c = vec!["t".to_string()];
    let mut add = |name: &str, n: usize| {
        for i in 0..n {
            c.push(format!("{name}_{i}"));
        }
    };
    add("y", 9);
    add("yd", 9);
    add("theta", 6);
    add("thetad", 6);
    add("tau", 6);
    add("tau_m", 6);
    add("W_l", 3);
    add("W_r", 3);
    c
}

/// The columns of `extra.csv`: derived signals the paper plots.
pub const EXTRA_COLUMNS: [&str; 14] = [
    "t",
    "com_x",
    "com_z",
    "power_link",
    "power_motor",
    "energy_kinetic",
    "energy_gravity",
    "energy_elastic",
    "cop_l",
    "cop_r",
    "push_x",
    "max_penetration",
    "seesaw_angle",
    "tau_m_cmd_norm",
];

/// A table of `f64` rows with fixed width and preallocated capacity.
#[derive(Debug, Clone)]
pub struct Table {
    columns: Vec<String>,
    data: Vec<f64>,
}

impl Table {
    /// A table for up to `rows` rows (more rows still work, but allocate).
    pub fn new(columns: Vec<String>, rows: usize) -> Table {
        let n = columns.len();
        Table {
            columns,
            data: Vec::with_capacity(rows * n),
        }
    }
    /// Number of columns.
    pub fn width(&self) -> usize {
        self.columns.len()
    }
    /// Column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.len() / self.width().max(1)
    }
    /// Appends one row; its length must equal the width.
    pub fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width());
        self.data.extend_from_slice(row);
    }
    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.width();
        &self.data[i * w..(i + 1) * w]
    }
    /// Values of column `name` (empty if absent).
    pub fn column(&self, name: &str) -> Vec<f64> {
        match self.columns.iter().position(|c| c == name) {
            Some(j) => (0..self.rows()).map(|i| self.row(i)[j]).collect(),
            None => Vec::new(),
        }
    }
    /// The table as CSV text (header line, then one line per row; values in
    /// Rust's shortest round-trip form).
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.data.len() * 12 + 256);
        s.push_str(&self.columns.join(","));
        s.push('\n');
        for i in 0..self.rows() {
            for (j, x) in self.row(i).iter().enumerate() {
                if j > 0 {
                    s.push(',');
                }
                let _ = write!(s, "{x}");
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_has_the_issue_columns() {
        let c = log_columns();
        assert_eq!(c.len(), 1 + 9 + 9 + 6 + 6 + 6 + 6 + 3 + 3);
        assert_eq!(c[0], "t");
        assert_eq!(c[1], "y_0");
        assert_eq!(c[19], "theta_0");
        assert_eq!(c.last().unwrap(), "W_r_2");
    }

    #[test]
    fn csv_round_trips() {
        let mut t = Table::new(vec!["a".into(), "b".into()], 2);
        t.push(&[1.0, 0.1]);
        t.push(&[-2.5e-7, 3.0]);
        let csv = t.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "a,b");
        let back: Vec<f64> = lines[2].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(back, vec![-2.5e-7, 3.0]);
        assert_eq!(t.column("b"), vec![0.1, 3.0]);
    }
}
