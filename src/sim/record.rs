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
use std::io::Write;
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
        self.to_csv_with(Digits::Exact)
    }
    /// The table as CSV text with numbers written to `digits`.
    pub fn to_csv_with(&self, digits: Digits) -> String {
        let mut s = Vec::with_capacity(self.data.len() * 12 + 256);
        let mut w = CsvWriter::new(&mut s, self.width(), digits, 1 << 16);
        let _ = w.header(&self.columns);
        for i in 0..self.rows() {
            let _ = w.row(self.row(i));
        }
        let _ = w.finish();
        drop(w);
        String::from_utf8(s).expect("CSV is ASCII")
    }
}

/// How many significant digits a log writes per number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Digits {
    /// The shortest form that reads back as the same `f64` (up to 17
    /// digits): exact, and about twice the bytes of 9 digits.
    Exact,
    /// Rounded to this many significant digits (1..=15), trailing zeros
    /// dropped: `%g`-like, readable by any CSV reader.
    Significant(u8),
}

impl Digits {
    /// From a digit count: 1..=15 rounds, 16 and 17 are [`Digits::Exact`].
    pub fn from_count(n: u32) -> Option<Digits> {
        match n {
            1..=15 => Some(Digits::Significant(n as u8)),
            16 | 17 => Some(Digits::Exact),
            _ => None,
        }
    }
}

/// The digit count of the default log (`[log] digits`).
const DEFAULT_DIGITS: u8 = super::scene::DEFAULT_LOG_DIGITS as u8;

/// Room for one number (the longest is 24 bytes: sign, 15 digits, point,
/// four leading zeros or an exponent; the rest is slack for fixed-size copies).
const NUM_BYTES: usize = 48;

/// Powers of ten `10^0 ..= 10^308`, each correctly rounded.
fn pow10() -> &'static [f64; 309] {
    static P: std::sync::OnceLock<[f64; 309]> = std::sync::OnceLock::new();
    P.get_or_init(|| {
        let mut p = [1.0; 309];
        for (k, v) in p.iter_mut().enumerate() {
            *v = format!("1e{k}").parse().unwrap_or(f64::INFINITY);
        }
        p
    })
}

/// `"00" ..= "99"`: two digits per table read.
const DIGIT_PAIRS: &[u8; 200] = b"\
0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// Integer powers of ten `10^0 ..= 10^15`.
const POW10_INT: [u64; 16] = {
    let mut p = [1u64; 16];
    let mut i = 1;
    while i < 16 {
        p[i] = p[i - 1] * 10;
        i += 1;
    }
    p
};

/// Writes the finite `x` rounded to `d` (1..=15) significant digits into
/// `out` and returns the length, or `None` when `|x|` is outside
/// `[1e-290, 1e300)` (the caller then writes the shortest form). Decimal
/// notation for exponents -5..d, scientific otherwise; trailing zeros
/// dropped; zero is `0`. The digits come from one scaling by a correctly
/// rounded power of ten, so the last digit may differ by one from exact
/// decimal rounding right at a tie. Inlined, so that the call for the
/// default digit count is compiled with `d` a constant.
#[inline(always)]
fn format_significant(x: f64, d: u8, p10: &[f64; 309], out: &mut [u8; NUM_BYTES]) -> Option<usize> {
    if x == 0.0 {
        out[0] = b'0';
        return Some(1);
    }
    let a = x.abs();
    if !(1e-290..1e300).contains(&a) {
        return None;
    }
    let d = i32::from(d.clamp(1, 15));
    // Decimal exponent: floor(log2(a) log10(2)), corrected by one step.
    let e2 = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let mut e = (e2 * 78_913) >> 18;
    let ge = |k: i32| {
        if k >= 0 {
            a >= p10[k as usize]
        } else {
            a * p10[(-k) as usize] >= 1.0
        }
    };
    if ge(e + 1) {
        e += 1;
    } else if !ge(e) {
        e -= 1;
    }
    let k = d - 1 - e;
    let scaled = if k >= 0 {
        a * p10[k as usize]
    } else {
        a / p10[(-k) as usize]
    };
    // Round half up (scaled > 0); a carry into a new digit is 10^(d-1).
    let mut m = (scaled + 0.5) as u64;
    let mut n = d as usize;
    if m >= POW10_INT[n] {
        m = POW10_INT[n - 1];
        e += 1;
    }
    while n > 1 && m % 10 == 0 {
        m /= 10;
        n -= 1;
    }
    // The n digits of m end at dig[16]; zeros follow. Every copy below has
    // a fixed length (no call per number); `out` has room to spare.
    let mut dig = [b'0'; 32];
    let mut i = 16;
    while m >= 100 {
        let r = (m % 100) as usize * 2;
        m /= 100;
        dig[i - 2..i].copy_from_slice(&DIGIT_PAIRS[r..r + 2]);
        i -= 2;
    }
    if m >= 10 {
        let r = m as usize * 2;
        dig[i - 2..i].copy_from_slice(&DIGIT_PAIRS[r..r + 2]);
    } else {
        dig[i - 1] = b'0' + m as u8;
    }
    let s0 = 16 - n;
    let put16 = |out: &mut [u8; NUM_BYTES], at: usize, from: usize| {
        let src: [u8; 16] = dig[from..from + 16].try_into().unwrap_or([b'0'; 16]);
        out[at..at + 16].copy_from_slice(&src);
    };
    let mut len = usize::from(x < 0.0);
    out[0] = b'-';
    if (-5..d).contains(&e) {
        if e < 0 {
            // 0.000ddd
            out[len..len + 6].copy_from_slice(b"0.0000");
            len += (-e) as usize + 1;
            put16(out, len, s0);
            len += n;
        } else {
            let int = e as usize + 1;
            // Digits then zeros up to the point, then the remaining digits.
            put16(out, len, s0);
            if n <= int {
                len += int;
            } else {
                out[len + int] = b'.';
                put16(out, len + int + 1, s0 + int);
                len += n + 1;
            }
        }
    } else {
        out[len] = dig[s0];
        len += 1;
        if n > 1 {
            out[len] = b'.';
            put16(out, len + 1, s0 + 1);
            len += n;
        }
        out[len] = b'e';
        len += 1;
        if e < 0 {
            out[len] = b'-';
            len += 1;
        }
        let ue = e.unsigned_abs() as usize;
        if ue >= 100 {
            out[len] = b'0' + (ue / 100) as u8;
            len += 1;
        }
        if ue >= 10 {
            let r = (ue % 100) * 2;
            out[len..len + 2].copy_from_slice(&DIGIT_PAIRS[r..r + 2]);
            len += 2;
        } else {
            out[len] = b'0' + ue as u8;
            len += 1;
        }
    }
    Some(len)
}

/// CSV formatting of `f64` rows into any writer. Numbers are formatted
/// straight into one large buffer (fixed-size copies, no call per number)
/// that goes to the writer when full; `NaN`, `inf`, `-inf` are spelled out.
struct CsvWriter<W: Write> {
    out: W,
    num: zmij::Buffer,
    digits: Digits,
    p10: &'static [f64; 309],
    buf: Vec<u8>,
    len: usize,
    width: usize,
}

impl<W: Write> CsvWriter<W> {
    fn new(out: W, width: usize, digits: Digits, buffer_bytes: usize) -> Self {
        // Room for at least one row of the longest numbers.
        let cap = buffer_bytes.max((width + 1) * (NUM_BYTES + 1));
        CsvWriter {
            out,
            num: zmij::Buffer::new(),
            digits,
            p10: pow10(),
            buf: vec![0; cap],
            len: 0,
            width,
        }
    }
    fn flush_buf(&mut self) -> std::io::Result<()> {
        self.out.write_all(&self.buf[..self.len])?;
        self.len = 0;
        Ok(())
    }
    fn header(&mut self, columns: &[String]) -> std::io::Result<()> {
        let line = columns.join(",");
        self.flush_buf()?;
        self.out.write_all(line.as_bytes())?;
        self.out.write_all(b"\n")
    }
    fn put_str(&mut self, s: &str) {
        let b = s.as_bytes();
        self.buf[self.len..self.len + b.len()].copy_from_slice(b);
        self.len += b.len();
    }
    fn row(&mut self, row: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(row.len(), self.width);
        if self.buf.len() - self.len < (row.len() + 1) * (NUM_BYTES + 1) {
            self.flush_buf()?;
        }
        for (j, &x) in row.iter().enumerate() {
            if j > 0 {
                self.buf[self.len] = b',';
                self.len += 1;
            }
            if !x.is_finite() {
                self.put_str(if x.is_nan() {
                    "NaN"
                } else if x > 0.0 {
                    "inf"
                } else {
                    "-inf"
                });
                continue;
            }
            if let Digits::Significant(d) = self.digits {
                // Straight into the buffer (the room check above leaves a
                // whole NUM_BYTES window per number): no copy per number.
                let at = self.len;
                let window: &mut [u8; NUM_BYTES] = (&mut self.buf[at..at + NUM_BYTES])
                    .try_into()
                    .expect("a NUM_BYTES window");
                // The default digit count gets its own constant-folded copy.
                let n = if d == DEFAULT_DIGITS {
                    format_significant(x, DEFAULT_DIGITS, self.p10, window)
                } else {
                    format_significant(x, d, self.p10, window)
                };
                if let Some(n) = n {
                    self.len += n;
                    continue;
                }
            }
            let text = self.num.format_finite(x);
            let (start, n) = (self.len, text.len());
            self.buf[start..start + n].copy_from_slice(text.as_bytes());
            self.len += n;
        }
        self.buf[self.len] = b'\n';
        self.len += 1;
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.flush_buf()?;
        self.out.flush()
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
    /// Creates `path`, writes the header and starts the writer thread;
    /// numbers are written to `digits`.
    pub fn create(path: &Path, columns: &[String], digits: Digits) -> std::io::Result<CsvStream> {
        let f = File::create(path)?;
        let width = columns.len();
        let mut w = CsvWriter::new(f, width, digits, STREAM_BUFFER_BYTES);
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
                result.and_then(|()| w.finish())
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
        let mut s = CsvStream::create(&p, &cols, Digits::Exact).unwrap();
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

    /// Formats `x` to `d` digits through the log's writer.
    fn sig(x: f64, d: u8) -> String {
        let mut t = Table::new(vec!["x".into()], 1);
        t.push(&[x]);
        let csv = t.to_csv_with(Digits::Significant(d));
        csv.lines().nth(1).unwrap().to_string()
    }

    #[test]
    fn significant_digits_agree_with_exact_decimal_rounding() {
        // Known spellings (decimal for exponents -5..d, scientific beyond).
        for (x, d, want) in [
            (0.0, 9, "0"),
            (1.0, 9, "1"),
            (-2.5, 9, "-2.5"),
            (0.001, 9, "0.001"),
            (1.998, 9, "1.998"),
            (-0.0008449771006539311, 9, "-0.000844977101"),
            (0.9200607707405266, 9, "0.920060771"),
            (327.9512228442184, 9, "327.951223"),
            (123456789.0, 9, "123456789"),
            (1234567890.0, 9, "1.23456789e9"),
            (9.9999999999, 9, "10"),
            (-9.9999999999e-7, 9, "-1e-6"),
            (1.5e-7, 3, "1.5e-7"),
            (6.02214076e23, 4, "6.022e23"),
            (1e-300, 9, "1e-300"),
            (4.9e-324, 9, "5e-324"),
            (f64::MAX, 9, "1.7976931348623157e+308"),
            (f64::NAN, 9, "NaN"),
            (f64::NEG_INFINITY, 9, "-inf"),
        ] {
            assert_eq!(sig(x, d), want, "{x:e} to {d} digits");
        }
        // Random magnitudes: the text reads back within half a unit of
        // the d-th digit, and equals Rust's own exact rounding except
        // (rarely) one unit away right at a tie.
        let mut rng = crate::util::Rng::new(7);
        let mut off_by_one = 0;
        for i in 0..20_000 {
            let d = 1 + (i % 15) as u8;
            let x = (rng.uniform() - 0.5) * 10f64.powi((rng.uniform() * 40.0 - 20.0) as i32);
            let text = sig(x, d);
            let back: f64 = text.parse().unwrap();
            let exact: f64 = format!("{:.*e}", usize::from(d) - 1, x).parse().unwrap();
            if back != exact {
                off_by_one += usize::from(d <= 12);
                let ulp = 10f64.powi(x.abs().log10().floor() as i32 - i32::from(d) + 1);
                let bound = 0.5 * ulp + 4.0 * f64::EPSILON * x.abs();
                assert!((back - x).abs() <= bound, "{x:e} d={d}: {text}");
            }
            assert!(text.len() <= 24, "{text}");
        }
        assert!(
            off_by_one < 5,
            "{off_by_one} differ from exact rounding (d <= 12)"
        );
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
