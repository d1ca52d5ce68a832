//! The clamped B-spline basis: knot vector, span search, de Boor and basis recurrences.
use super::{BasisMatrix, SplineError};

/// Largest supported degree. [`BSpline::eval`] keeps its de Boor table on the
/// stack, so the degree is bounded; degrees above ~7 are numerically poor
/// anyway.
pub const MAX_DEGREE: usize = 12;

/// A clamped B-spline basis of some degree on a knot vector whose end knots
/// are repeated `degree + 1` times. Coefficients are passed separately, so
/// one basis serves many curves (e.g. all nine coordinates of the robot).
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    degree: usize,
    /// Full knot vector, length `n_coeffs + degree + 1`.
    knots: Vec<f64>,
}

impl BSpline {
    /// Clamped, uniform interior knots on [t0, t1]; n_coeffs >= degree + 1.
    pub fn clamped_uniform(
        degree: usize,
        n_coeffs: usize,
        t0: f64,
        t1: f64,
    ) -> Result<Self, SplineError> {
        check_degree(degree)?;
        if n_coeffs < degree + 1 {
            return Err(SplineError::TooFewCoeffs {
                degree,
                n_coeffs,
                min: degree + 1,
            });
        }
        check_domain(t0, t1)?;
        let pieces = n_coeffs - degree;
        let breakpoints: Vec<f64> = (0..=pieces)
            .map(|i| {
                if i == pieces {
                    t1
                } else {
                    t0 + (t1 - t0) * i as f64 / pieces as f64
                }
            })
            .collect();
        Self::clamped(degree, &breakpoints)
    }

    /// Clamped with the given (nondecreasing) breakpoints, end knots repeated degree+1 times.
    ///
    /// Interior breakpoints must lie strictly inside the domain and may repeat
    /// up to `degree` times (a breakpoint repeated `m` times leaves the curve
    /// `degree - m` times continuously differentiable there).
    pub fn clamped(degree: usize, breakpoints: &[f64]) -> Result<Self, SplineError> {
        check_degree(degree)?;
        if breakpoints.len() < 2 {
            return Err(SplineError::BadDomain {
                t0: breakpoints.first().copied().unwrap_or(f64::NAN),
                t1: breakpoints.last().copied().unwrap_or(f64::NAN),
                reason: format!("need at least 2 breakpoints, got {}", breakpoints.len()),
            });
        }
        let (t0, t1) = (breakpoints[0], breakpoints[breakpoints.len() - 1]);
        check_domain(t0, t1)?;
        let max_mult = degree.max(1);
        let mut run = 0;
        for (i, w) in breakpoints.windows(2).enumerate() {
            let (index, value) = (i + 1, w[1]);
            let bad = |reason: String| SplineError::BadBreakpoint {
                index,
                value,
                reason,
            };
            if !value.is_finite() {
                return Err(bad("not finite".into()));
            }
            if value < w[0] {
                return Err(bad(format!("decreases (previous is {})", w[0])));
            }
            let interior = index < breakpoints.len() - 1;
            if interior && (value == t0 || value == t1) {
                return Err(bad("interior breakpoint equals an end of the domain".into()));
            }
            run = if value == w[0] { run + 1 } else { 1 };
            if interior && run > max_mult {
                return Err(bad(format!(
                    "repeated {run} times; at most {max_mult} allowed for degree {degree}"
                )));
            }
        }
        let interior = &breakpoints[1..breakpoints.len() - 1];
        let mut knots = Vec::with_capacity(interior.len() + 2 * (degree + 1));
        knots.resize(degree + 1, t0);
        knots.extend_from_slice(interior);
        knots.resize(knots.len() + degree + 1, t1);
        Ok(Self { degree, knots })
    }

    /// Polynomial degree `p`.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Number of coefficients (basis functions) `n`.
    pub fn n_coeffs(&self) -> usize {
        self.knots.len() - self.degree - 1
    }

    /// The time interval [t0, t1] the spline is defined on.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[0], self.knots[self.knots.len() - 1])
    }

    /// The full knot vector (end knots repeated `degree + 1` times).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// k-th derivative (k = 0..=degree) at t of the curve with these coefficients (t clamped into the domain).
    ///
    /// Uses de Boor's algorithm on differenced coefficients, independent of
    /// [`Self::basis`]. Derivatives above the degree are 0. At an interior
    /// knot the value is the one from the right.
    ///
    /// # Panics
    /// If `coeffs.len() != self.n_coeffs()` (a programming error).
    pub fn eval(&self, coeffs: &[f64], t: f64, k: usize) -> f64 {
        assert_eq!(
            coeffs.len(),
            self.n_coeffs(),
            "BSpline::eval: {} coefficients for a basis of {}",
            coeffs.len(),
            self.n_coeffs()
        );
        let p = self.degree;
        if k > p {
            return 0.0;
        }
        let Some((s, t)) = self.span(t) else {
            return f64::NAN;
        };
        let u = &self.knots;
        let mut d = [0.0; MAX_DEGREE + 1];
        d[..=p].copy_from_slice(&coeffs[s - p..=s]);
        // Difference the local coefficients k times: d[j] becomes the m-th
        // derivative's control point with global index s - p + j - m.
        for m in 1..=k {
            let f = (p - m + 1) as f64;
            for j in (m..=p).rev() {
                d[j] = f * (d[j] - d[j - 1]) / (u[s + j - m + 1] - u[s - p + j]);
            }
        }
        // de Boor on the degree q = p - k derivative spline (control points d[k..=p]).
        let q = p - k;
        let a = &mut d[k..=p];
        for r in 1..=q {
            for j in (r..=q).rev() {
                let lo = u[j + s - q];
                let alpha = (t - lo) / (u[j + 1 + s - r] - lo);
                a[j] = (1.0 - alpha) * a[j - 1] + alpha * a[j];
            }
        }
        a[q]
    }

    /// Writes the k-th derivatives of the degree+1 basis functions nonzero at t into out[..degree+1],
    /// returns the index of the first of them. Allocation-free.
    ///
    /// `t` is clamped into the domain; derivatives above the degree are 0;
    /// a NaN `t` gives NaN values.
    ///
    /// # Panics
    /// If `out.len() < self.degree() + 1` (a programming error).
    pub fn basis(&self, t: f64, k: usize, out: &mut [f64]) -> usize {
        let p = self.degree;
        assert!(
            out.len() > p,
            "BSpline::basis: output of length {} for degree {p}",
            out.len()
        );
        let out = &mut out[..=p];
        let Some((s, t)) = self.span(t) else {
            out.fill(f64::NAN);
            return 0;
        };
        if k > p {
            out.fill(0.0);
            return s - p;
        }
        let u = &self.knots;
        // Cox–de Boor: the nonzero basis functions of degree p - k,
        // out[r] = N_{s-j+r, j} after stage j.
        let q = p - k;
        out[0] = 1.0;
        for j in 1..=q {
            let mut saved = 0.0;
            for r in 0..j {
                let right = u[s + r + 1] - t;
                let left = t - u[s + 1 + r - j];
                let temp = out[r] / (right + left);
                out[r] = saved + right * temp;
                saved = left * temp;
            }
            out[j] = saved;
        }
        // Raise degree and derivative order together:
        // N^{(m+1)}_{i,d} = d (N^{(m)}_{i,d-1} / (u_{i+d} - u_i)
        //                      - N^{(m)}_{i+1,d-1} / (u_{i+d+1} - u_{i+1})).
        for d in q + 1..=p {
            let f = d as f64;
            out[d] = f * out[d - 1] / (u[s + d] - u[s]);
            for j in (1..d).rev() {
                out[j] = f
                    * (out[j - 1] / (u[s + j] - u[s + j - d])
                        - out[j] / (u[s + j + 1] - u[s + j + 1 - d]));
            }
            out[0] = -f * out[0] / (u[s + 1] - u[s + 1 - d]);
        }
        s - p
    }

    /// All derivatives 0..=kmax of the nonzero basis functions at once:
    /// `out[k * (degree + 1) + j]` is the k-th derivative of basis function
    /// `first + j`. Returns `first`. Allocation-free.
    ///
    /// # Panics
    /// If `out.len() < (kmax + 1) * (self.degree() + 1)`.
    pub fn basis_ders(&self, t: f64, kmax: usize, out: &mut [f64]) -> usize {
        let w = self.degree + 1;
        assert!(
            out.len() >= (kmax + 1) * w,
            "BSpline::basis_ders: output of length {} for {} derivatives of degree {}",
            out.len(),
            kmax + 1,
            self.degree
        );
        let mut first = 0;
        for (k, row) in out.chunks_exact_mut(w).take(kmax + 1).enumerate() {
            first = self.basis(t, k, row);
        }
        first
    }

    /// Sparse map coefficients -> k-th derivative at each of ts (rows = points).
    pub fn basis_matrix(&self, ts: &[f64], k: usize) -> BasisMatrix {
        let w = self.degree + 1;
        let mut first = Vec::with_capacity(ts.len());
        let mut values = vec![0.0; ts.len() * w];
        for (t, row) in ts.iter().zip(values.chunks_exact_mut(w)) {
            first.push(self.basis(*t, k, row));
        }
        BasisMatrix::from_parts(self.n_coeffs(), w, first, values)
    }

    /// Clamps `t` into the domain and finds the knot span `s` with
    /// `u_s <= t < u_{s+1}` (the last nonempty span at the right end).
    /// `None` for a NaN `t`.
    fn span(&self, t: f64) -> Option<(usize, f64)> {
        if t.is_nan() {
            return None;
        }
        let (t0, t1) = self.domain();
        let t = t.clamp(t0, t1);
        let (p, n) = (self.degree, self.n_coeffs());
        // Largest s in [p, n - 1] with u_s <= t.
        let s = p + self.knots[p + 1..n].partition_point(|&u| u <= t);
        Some((s, t))
    }
}

fn check_degree(degree: usize) -> Result<(), SplineError> {
    if degree > MAX_DEGREE {
        return Err(SplineError::DegreeTooHigh {
            degree,
            max: MAX_DEGREE,
        });
    }
    Ok(())
}

fn check_domain(t0: f64, t1: f64) -> Result<(), SplineError> {
    let reason = if !t0.is_finite() || !t1.is_finite() {
        "not finite"
    } else if t1 <= t0 {
        "end must be after start"
    } else {
        return Ok(());
    };
    Err(SplineError::BadDomain {
        t0,
        t1,
        reason: reason.into(),
    })
}
