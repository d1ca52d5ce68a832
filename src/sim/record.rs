//! Recording of a run: the column layout of `log.csv` and `extra.csv`
//! (addressed by name, never by bare index), in-memory tables (library use,
//! tests), streamed CSV (the command line: memory flat in the duration) and
//! a bounded, decimated preview for the plot.
//!
//! ## Memory allocation
//! [`Table`] reserves its rows in `new`; [`CsvStream`] preallocates three
//! chunks of [`STREAM_CHUNK_ROWS`] rows and recycles them with its writer
//! thread, which formats into one buffer of [`STREAM_BUFFER_BYTES`];
//! [`Preview`] holds at most [`PREVIEW_ROWS`] rows and halves itself in place
//! when full. Nothing allocates while a run records.
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A block of consecutive `log.csv` columns (`y` is `y_0..y_8`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogBlock {
    /// Time \[s\].
    T,
    /// Configuration `y` (9).
    Y,
    /// Velocity `ẏ` (9).
    Yd,
    /// Motor positions `θ` (6).
    Theta,
    /// Motor velocities `θ̇` (6).
    Thetad,
    /// Link torque `τ` (6).
    Tau,
    /// Applied motor torque `τ_m` (6).
    TauM,
    /// Left foot wrench `[f_x, f_z, τ_y]` at the sole, world-aligned (3).
    WL,
    /// Right foot wrench (3).
    WR,
}

impl LogBlock {
    /// Every block, in column order.
    pub const ALL: [LogBlock; 9] = [
        LogBlock::T,
        LogBlock::Y,
        LogBlock::Yd,
        LogBlock::Theta,
        LogBlock::Thetad,
        LogBlock::Tau,
        LogBlock::TauM,
        LogBlock::WL,
        LogBlock::WR,
    ];
    /// Column name stem (`y` for `y_0..`; `t` is a single column).
    pub const fn name(self) -> &'static str {
        match self {
            LogBlock::T => "t",
            LogBlock::Y => "y",
            LogBlock::Yd => "yd",
            LogBlock::Theta => "theta",
            LogBlock::Thetad => "thetad",
            LogBlock::Tau => "tau",
            LogBlock::TauM => "tau_m",
            LogBlock::WL => "W_l",
            LogBlock::WR => "W_r",
        }
    }
    /// Number of columns.
    pub const fn width(self) -> usize {
        match self {
            LogBlock::T => 1,
            LogBlock::Y | LogBlock::Yd => 9,
            LogBlock::Theta | LogBlock::Thetad | LogBlock::Tau | LogBlock::TauM => 6,
            LogBlock::WL | LogBlock::WR => 3,
        }
    }
    /// Index of the block's first column.
    pub const fn offset(self) -> usize {
        let mut i = 0;
        let mut off = 0;
        while i < Self::ALL.len() {
            if Self::ALL[i] as u8 == self as u8 {
                return off;
            }
            off += Self::ALL[i].width();
            i += 1;
        }
        off
    }
    /// The block's column range.
    pub const fn range(self) -> std::ops::Range<usize> {
        self.offset()..self.offset() + self.width()
    }
}

/// Number of `log.csv` columns.
pub const LOG_WIDTH: usize = LogBlock::WR.offset() + LogBlock::WR.width();

/// The columns of `log.csv`, in order.
pub fn log_columns() -> Vec<String> {
    let mut c = Vec::with_capacity(LOG_WIDTH);
    for b in LogBlock::ALL {
        if b == LogBlock::T {
            c.push(b.name().to_string());
        } else {
            c.extend((0..b.width()).map(|i| format!("{}_{i}", b.name())));
        }
    }
    c
}

/// The columns of `extra.csv`: derived signals the paper plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extra {
    /// Time \[s\].
    T,
    /// CoM x \[m\].
    ComX,
    /// CoM z \[m\].
    ComZ,
    /// Link power `q̇ᵀτ` \[W\].
    PowerLink,
    /// Motor power `θ̇ᵀτ_m` \[W\].
    PowerMotor,
    /// Kinetic energy \[J\].
    EnergyKinetic,
    /// Gravitational energy \[J\].
    EnergyGravity,
    /// Spring energy \[J\].
    EnergyElastic,
    /// Left centre of pressure along the sole \[m\] (NaN when unloaded).
    CopL,
    /// Right centre of pressure \[m\] (NaN when unloaded).
    CopR,
    /// Horizontal push force \[N\].
    PushX,
    /// Deepest contact penetration \[m\].
    MaxPenetration,
    /// First see-saw's angle \[rad\].
    SeesawAngle,
    /// Norm of the commanded motor torque \[N m\].
    TauMCmdNorm,
}

impl Extra {
    /// Every column, in order.
    pub const ALL: [Extra; 14] = [
        Extra::T,
        Extra::ComX,
        Extra::ComZ,
        Extra::PowerLink,
        Extra::PowerMotor,
        Extra::EnergyKinetic,
        Extra::EnergyGravity,
        Extra::EnergyElastic,
        Extra::CopL,
        Extra::CopR,
        Extra::PushX,
        Extra::MaxPenetration,
        Extra::SeesawAngle,
        Extra::TauMCmdNorm,
    ];
    /// Column name in `extra.csv`.
    pub const fn name(self) -> &'static str {
        EXTRA_COLUMNS[self as usize]
    }
}

/// The column names of `extra.csv`, in [`Extra`] order.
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

/// A column name that a table does not have.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("no column `{name}` (columns: {known})")]
pub struct UnknownColumn {
    /// The name asked for.
    pub name: String,
    /// The table's columns, comma-separated.
    pub known: String,
}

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
    /// Index of column `name`.
    pub fn index(&self, name: &str) -> Result<usize, UnknownColumn> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| UnknownColumn {
                name: name.to_string(),
                known: self.columns.join(","),
            })
    }
    /// Values of column `name`; an unknown name is an error.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, UnknownColumn> {
        let j = self.index(name)?;
        Ok((0..self.rows()).map(|i| self.row(i)[j]).collect())
    }
    /// Keeps every other row (rows 0, 2, 4, ...), in place.
    fn halve(&mut self) {
        let (w, n) = (self.width(), self.rows());
        for (k, i) in (0..n).step_by(2).enumerate() {
            self.data.copy_within(i * w..(i + 1) * w, k * w);
        }
        self.data.truncate(n.div_ceil(2) * w);
    }
    /// The table as CSV text (header line, then one line per row; values in
    /// shortest round-trip form, `NaN` for a missing value).
    pub fn to_csv(&self) -> String {
        let mut s = Vec::with_capacity(self.data.len() * 12 + 256);
        let mut w = CsvWriter::new(&mut s, self.width());
        let _ = w.header(&self.columns);
        for i in 0..self.rows() {
            let _ = w.row(self.row(i));
        }
        String::from_utf8(s).expect("CSV is ASCII")
    }
}

/// CSV formatting of `f64` rows into any writer (shortest round-trip
/// digits; `NaN`, `inf`, `-inf` spelled out).
struct CsvWriter<W: Write> {
    out: W,
    num: zmij::Buffer,
    width: usize,
}

impl<W: Write> CsvWriter<W> {
    fn new(out: W, width: usize) -> Self {
        CsvWriter {
            out,
            num: zmij::Buffer::new(),
            width,
        }
    }
    fn header(&mut self, columns: &[String]) -> std::io::Result<()> {
        for (j, c) in columns.iter().enumerate() {
            if j > 0 {
                self.out.write_all(b",")?;
            }
            self.out.write_all(c.as_bytes())?;
        }
        self.out.write_all(b"\n")
    }
    fn row(&mut self, row: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(row.len(), self.width);
        for (j, &x) in row.iter().enumerate() {
            if j > 0 {
                self.out.write_all(b",")?;
            }
            let text: &str = if x.is_finite() {
                self.num.format_finite(x)
            } else if x.is_nan() {
                "NaN"
            } else if x > 0.0 {
                "inf"
            } else {
                "-inf"
            };
            self.out.write_all(text.as_bytes())?;
        }
        self.out.write_all(b"\n")
    }
}

/// Bytes buffered per streamed CSV file before a write to disk.
pub const STREAM_BUFFER_BYTES: usize = 1 << 20;
/// Rows handed to the writer thread at a time.
pub const STREAM_CHUNK_ROWS: usize = 2048;
/// Chunks in flight per stream (the run waits when all are being written).
const STREAM_CHUNKS: usize = 3;

/// A CSV file written row by row as the run goes, so a long run needs no
/// memory for its log. Rows are copied into preallocated chunks; a writer
/// thread formats and writes them (buffered), so formatting overlaps the
/// simulation. The first write error is reported by [`CsvStream::finish`].
pub struct CsvStream {
    path: PathBuf,
    width: usize,
    chunk: Vec<f64>,
    full: Option<std::sync::mpsc::SyncSender<Vec<f64>>>,
    empty: std::sync::mpsc::Receiver<Vec<f64>>,
    writer: Option<std::thread::JoinHandle<std::io::Result<()>>>,
    rows: usize,
}

impl CsvStream {
    /// Creates `path`, writes the header and starts the writer thread.
    pub fn create(path: &Path, columns: &[String]) -> std::io::Result<CsvStream> {
        let f = File::create(path)?;
        let width = columns.len();
        let mut w = CsvWriter::new(BufWriter::with_capacity(STREAM_BUFFER_BYTES, f), width);
        w.header(columns)?;
        let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<Vec<f64>>(STREAM_CHUNKS);
        let (empty_tx, empty_rx) = std::sync::mpsc::sync_channel::<Vec<f64>>(STREAM_CHUNKS);
        for _ in 0..STREAM_CHUNKS - 1 {
            let _ = empty_tx.send(Vec::with_capacity(STREAM_CHUNK_ROWS * width));
        }
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || -> std::io::Result<()> {
                let mut result = Ok(());
                for mut chunk in full_rx {
                    if result.is_ok() {
                        for row in chunk.chunks_exact(width) {
                            if let Err(e) = w.row(row) {
                                result = Err(e);
                                break;
                            }
                        }
                    }
                    chunk.clear();
                    // The run may have finished and dropped its receiver.
                    let _ = empty_tx.send(chunk);
                }
                result.and_then(|()| w.out.flush())
            })?;
        Ok(CsvStream {
            path: path.to_path_buf(),
            width,
            chunk: Vec::with_capacity(STREAM_CHUNK_ROWS * width),
            full: Some(full_tx),
            empty: empty_rx,
            writer: Some(writer),
            rows: 0,
        })
    }
    /// Appends one row (its length must equal the width).
    pub fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width);
        self.chunk.extend_from_slice(row);
        self.rows += 1;
        if self.chunk.len() >= STREAM_CHUNK_ROWS * self.width {
            self.hand_over();
        }
    }
    fn hand_over(&mut self) {
        let Some(tx) = &self.full else { return };
        // A recycled chunk of the same capacity (waits while all are in use).
        let next = self
            .empty
            .recv()
            .unwrap_or_else(|_| Vec::with_capacity(STREAM_CHUNK_ROWS * self.width));
        let full = std::mem::replace(&mut self.chunk, next);
        if tx.send(full).is_err() {
            // The writer stopped (its error is reported by finish).
            self.full = None;
        }
    }
    /// Rows pushed.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// Writes what is left, waits for the writer; the first error, if any.
    pub fn finish(&mut self) -> std::io::Result<()> {
        if !self.chunk.is_empty() {
            if let Some(tx) = &self.full {
                let _ = tx.send(std::mem::take(&mut self.chunk));
            }
        }
        self.full = None;
        match self.writer.take() {
            Some(h) => h
                .join()
                .unwrap_or_else(|_| Err(std::io::Error::other("CSV writer thread panicked"))),
            None => Ok(()),
        }
    }
}

impl Drop for CsvStream {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Most rows a [`Preview`] keeps.
pub const PREVIEW_ROWS: usize = 4096;

/// A bounded, evenly decimated copy of a stream of rows: every row until
/// [`PREVIEW_ROWS`] are held, then every other row is dropped and only
/// every second new row kept, and so on. Whatever the duration, it holds
/// between `PREVIEW_ROWS / 2` and `PREVIEW_ROWS` evenly spaced rows.
#[derive(Debug, Clone)]
pub struct Preview {
    table: Table,
    every: usize,
    seen: usize,
}

impl Preview {
    /// An empty preview with these columns.
    pub fn new(columns: Vec<String>) -> Preview {
        Preview {
            table: Table::new(columns, PREVIEW_ROWS),
            every: 1,
            seen: 0,
        }
    }
    /// Offers one row.
    pub fn push(&mut self, row: &[f64]) {
        if self.seen % self.every == 0 {
            if self.table.rows() == PREVIEW_ROWS {
                self.table.halve();
                self.every *= 2;
                if self.seen % self.every != 0 {
                    self.seen += 1;
                    return;
                }
            }
            self.table.push(row);
        }
        self.seen += 1;
    }
    /// The rows kept.
    pub fn table(&self) -> &Table {
        &self.table
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_has_the_documented_columns() {
        let c = log_columns();
        assert_eq!(c.len(), 1 + 9 + 9 + 6 + 6 + 6 + 6 + 3 + 3);
        assert_eq!(c.len(), LOG_WIDTH);
        assert_eq!(c[0], "t");
        assert_eq!(c[LogBlock::Y.offset()], "y_0");
        assert_eq!(c[LogBlock::Theta.offset()], "theta_0");
        assert_eq!(c[LogBlock::WL.offset() + 1], "W_l_1");
        assert_eq!(c.last().unwrap(), "W_r_2");
        for e in Extra::ALL {
            assert_eq!(EXTRA_COLUMNS[e as usize], e.name());
        }
    }

    #[test]
    fn csv_round_trips_and_unknown_columns_are_errors() {
        let mut t = Table::new(vec!["a".into(), "b".into()], 2);
        t.push(&[1.0, 0.1]);
        t.push(&[-2.5e-7, f64::NAN]);
        let csv = t.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "a,b");
        let back: Vec<f64> = lines[2].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(back[0], -2.5e-7);
        assert!(back[1].is_nan());
        assert_eq!(t.column("a").unwrap(), vec![1.0, -2.5e-7]);
        let e = t.column("c").unwrap_err();
        assert!(e.to_string().contains("`c`") && e.to_string().contains("a,b"));
    }

    #[test]
    fn streamed_csv_equals_the_in_memory_csv() {
        let d = tempfile::tempdir().unwrap();
        let cols: Vec<String> = ["t", "x", "y"].iter().map(|s| s.to_string()).collect();
        let mut t = Table::new(cols.clone(), 0);
        let p = d.path().join("s.csv");
        let mut s = CsvStream::create(&p, &cols).unwrap();
        for i in 0..(2 * STREAM_CHUNK_ROWS + 17) {
            let x = i as f64;
            let row = [
                x * 1e-3,
                (x * 0.37).sin() * 1e-12,
                if i % 7 == 0 { f64::NAN } else { -x },
            ];
            t.push(&row);
            s.push(&row);
        }
        s.finish().unwrap();
        assert_eq!(s.rows(), t.rows());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), t.to_csv());
    }

    #[test]
    fn preview_stays_bounded_and_evenly_spaced() {
        let mut p = Preview::new(vec!["i".into()]);
        let n = 10 * PREVIEW_ROWS + 17;
        for i in 0..n {
            p.push(&[i as f64]);
        }
        let v = p.table().column("i").unwrap();
        assert!(v.len() <= PREVIEW_ROWS && v.len() >= PREVIEW_ROWS / 2);
        assert_eq!(v[0], 0.0);
        let step = v[1] - v[0];
        assert!(v.windows(2).all(|w| w[1] - w[0] == step), "even spacing");
        assert!(*v.last().unwrap() > (n as f64) - 2.0 * step);
    }
}
