//! The decision curves and their affine parameterisation by free coefficients.
//!
//! Curves: the trunk pose `P(t) = (x, z, phi)` over the whole step and the
//! right (swing) sole pose `S(t) = (x_s, z_s, phi_s)` over the SSP, each a
//! clamped B-spline. The left sole stands at the origin; during the DSP the
//! right sole stands at `(L, h, 0)`.
//!
//! - Swing sole: its first and last 5 coefficients equal the lift-off pose
//!   `(-L, -h, 0)` and the touchdown pose `(L, h, 0)` (h: step height), so
//!   pose (12)-(13) and derivatives 1..4 (impact-free touchdown, C^4
//!   lift-off) hold exactly.
//! - Trunk: cyclicity `P(T) = P(0) + (L, h, 0)`, `P^(k)(T) = P^(k)(0)`,
//!   k = 1..4, is linear in the coefficients; its last 5 coefficients are
//!   solved from the first ones (the linear projector), so the free
//!   parameters are the first `n - 5`.
//!
//! Free vector `z = [x free, z free, phi free (trunk), x_s, z_s, phi_s free (swing)]`.
use super::{GaitError, GaitSettings};
use crate::spline::BSpline;
use nalgebra::SMatrix;

/// Conditions fixed at each end: value and derivatives 1..4.
pub const N_END: usize = 5;
/// Kernel input length: trunk 15, swing 15, alpha 3.
pub const N_U: usize = 33;

/// The curves' splines and the map from free parameters to coefficients.
#[derive(Debug, Clone)]
pub struct Curves {
    trunk: BSpline,
    swing: BSpline,
    /// Last 5 trunk coefficients = `tail * first 5 + shift * tail_off`
    /// (shift L for x, h for z, 0 for phi).
    tail: SMatrix<f64, N_END, N_END>,
    tail_off: [f64; N_END],
    step: f64,
    rise: f64,
    t_ssp: f64,
    t_dsp: f64,
}

/// Full spline coefficients of one primitive: trunk `[x, z, phi]` and swing sole `[x, z, phi]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    /// Trunk curves, `trunk_coeffs` each.
    pub trunk: [Vec<f64>; 3],
    /// Swing-sole curves, `swing_coeffs` each.
    pub swing: [Vec<f64>; 3],
}

impl Curves {
    /// Splines and projector for these settings (validated by the caller).
    pub fn new(s: &GaitSettings) -> Result<Self, GaitError> {
        let trunk = BSpline::clamped_uniform(s.degree, s.trunk_coeffs, 0.0, s.duration())?;
        let swing = BSpline::clamped_uniform(s.degree, s.swing_coeffs, 0.0, s.t_ssp)?;
        let (n, p) = (s.trunk_coeffs, s.degree);
        let (t0, t1) = trunk.domain();
        // Rows k: k-th derivative at the end over the last 5 coefficients,
        // and at the start over the first 5.
        let mut end = SMatrix::<f64, N_END, N_END>::zeros();
        let mut start = SMatrix::<f64, N_END, N_END>::zeros();
        let mut b = vec![0.0; p + 1];
        for k in 0..N_END {
            let f = trunk.basis(t1, k, &mut b);
            for (a, v) in b.iter().enumerate() {
                if f + a >= n - N_END {
                    end[(k, f + a - (n - N_END))] = *v;
                }
            }
            let f = trunk.basis(t0, k, &mut b);
            for (a, v) in b.iter().enumerate() {
                if f + a < N_END {
                    start[(k, f + a)] = *v;
                }
            }
        }
        let inv = end.try_inverse().ok_or_else(|| GaitError::InvalidSetting {
            field: "trunk_coeffs",
            value: n as f64,
            reason: "cyclic end conditions are singular".into(),
        })?;
        let tail = inv * start;
        let mut tail_off = [0.0; N_END];
        for (k, o) in tail_off.iter_mut().enumerate() {
            *o = inv[(k, 0)];
        }
        Ok(Curves {
            trunk,
            swing,
            tail,
            tail_off,
            step: s.step_length,
            rise: s.step_height,
            t_ssp: s.t_ssp,
            t_dsp: s.t_dsp,
        })
    }

    /// The trunk spline basis (over the whole step).
    pub fn trunk(&self) -> &BSpline {
        &self.trunk
    }
    /// The swing-sole spline basis (over the SSP).
    pub fn swing(&self) -> &BSpline {
        &self.swing
    }
    /// Step length L [m].
    pub fn step_length(&self) -> f64 {
        self.step
    }
    /// Free coefficients per trunk curve.
    pub fn trunk_free(&self) -> usize {
        self.trunk.n_coeffs() - N_END
    }
    /// Free coefficients per swing curve.
    pub fn swing_free(&self) -> usize {
        self.swing.n_coeffs() - 2 * N_END
    }
    /// Length of the free vector z.
    pub fn n_free(&self) -> usize {
        3 * (self.trunk_free() + self.swing_free())
    }
    /// Column of the first free parameter of trunk curve `c`.
    pub fn trunk_col(&self, c: usize) -> usize {
        c * self.trunk_free()
    }
    /// Column of the first free parameter of swing curve `c`.
    pub fn swing_col(&self, c: usize) -> usize {
        3 * self.trunk_free() + c * self.swing_free()
    }

    /// The same curves for step length `step` (only the constants of the
    /// affine map change: the swing-sole ends and the trunk's cyclic shift).
    pub fn with_step_length(&self, step: f64) -> Curves {
        Curves {
            step,
            ..self.clone()
        }
    }

    /// Step height h [m].
    pub fn step_height(&self) -> f64 {
        self.rise
    }

    /// Shift of trunk coordinate `c` over one step: `(L, h, 0)`.
    pub fn trunk_shift(&self, c: usize) -> f64 {
        [self.step, self.rise, 0.0][c]
    }

    /// Lift-off (= touchdown mirrored) swing-sole pose coordinate `c` at the start and end.
    pub fn swing_ends(&self, c: usize) -> (f64, f64) {
        let s = self.trunk_shift(c);
        (-s, s)
    }

    /// Full coefficients from a free vector.
    pub fn expand(&self, z: &[f64]) -> Coefficients {
        let (nt, nft) = (self.trunk.n_coeffs(), self.trunk_free());
        let trunk = std::array::from_fn(|c| {
            let zc = &z[self.trunk_col(c)..self.trunk_col(c) + nft];
            let mut v = vec![0.0; nt];
            v[..nft].copy_from_slice(zc);
            for k in 0..N_END {
                let s: f64 = (0..N_END).map(|a| self.tail[(k, a)] * zc[a]).sum();
                v[nt - N_END + k] = s + self.trunk_shift(c) * self.tail_off[k];
            }
            v
        });
        let (ns, nfs) = (self.swing.n_coeffs(), self.swing_free());
        let swing = std::array::from_fn(|c| {
            let (a, b) = self.swing_ends(c);
            let mut v = vec![a; ns];
            v[N_END..N_END + nfs].copy_from_slice(&z[self.swing_col(c)..self.swing_col(c) + nfs]);
            v[ns - N_END..].fill(b);
            v
        });
        Coefficients { trunk, swing }
    }

    /// Free vector of full coefficients (exact when they satisfy the fixed
    /// and cyclic conditions; otherwise their projection).
    pub fn free_of(&self, c: &Coefficients) -> Vec<f64> {
        let mut z = vec![0.0; self.n_free()];
        let (nft, nfs) = (self.trunk_free(), self.swing_free());
        for k in 0..3 {
            z[self.trunk_col(k)..self.trunk_col(k) + nft].copy_from_slice(&c.trunk[k][..nft]);
            z[self.swing_col(k)..self.swing_col(k) + nfs]
                .copy_from_slice(&c.swing[k][N_END..N_END + nfs]);
        }
        z
    }

    /// DSP weight (9) of the left foot and its first two time derivatives:
    /// 1 in the SSP, then a quintic smoothstep down to 0 over the DSP (its
    /// first and second derivatives vanish at both ends, so the wrenches are
    /// C^2 across touchdown and lift-off).
    pub fn alpha(&self, t: f64) -> [f64; 3] {
        if t <= self.t_ssp {
            return [1.0, 0.0, 0.0];
        }
        let s = ((t - self.t_ssp) / self.t_dsp).min(1.0);
        let h = self.t_dsp;
        [
            1.0 - s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
            -30.0 * s * s * (1.0 - s) * (1.0 - s) / h,
            -60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (h * h),
        ]
    }

    /// Kernel input u at time t from full coefficients (module doc of codegen/gait.py).
    pub fn input(&self, c: &Coefficients, t: f64) -> [f64; N_U] {
        let mut u = [0.0; N_U];
        for k in 0..N_END {
            for a in 0..3 {
                u[3 * k + a] = self.trunk.eval(&c.trunk[a], t, k);
                u[15 + 3 * k + a] = if t < self.t_ssp {
                    self.swing.eval(&c.swing[a], t, k)
                } else if k == 0 {
                    self.swing_ends(a).1
                } else {
                    0.0
                };
            }
        }
        u[30..].copy_from_slice(&self.alpha(t));
        u
    }

    /// Sparse affine map `u = G z + h` at time t: for each of the 33 inputs
    /// the structural (column, value) pairs are appended to `cols`/`vals`
    /// (with `ptr[i]..ptr[i+1]` its range) and the constant goes to `h[i]`.
    pub fn input_map(
        &self,
        t: f64,
        ptr: &mut Vec<usize>,
        cols: &mut Vec<usize>,
        vals: &mut Vec<f64>,
        h: &mut [f64; N_U],
    ) {
        let p = self.trunk.degree();
        let (nt, nft) = (self.trunk.n_coeffs(), self.trunk_free());
        let (ns, nfs) = (self.swing.n_coeffs(), self.swing_free());
        let mut b = vec![0.0; p + 1];
        let mut dense = vec![0.0; nft];
        ptr.clear();
        ptr.push(cols.len());
        let mut rows: [(Vec<usize>, Vec<f64>, f64); N_U] =
            std::array::from_fn(|_| (Vec::new(), Vec::new(), 0.0));
        for k in 0..N_END {
            // Trunk: coefficient i < nft is z directly; the tail depends on z[0..5].
            let f = self.trunk.basis(t, k, &mut b);
            dense.fill(0.0);
            let mut tail_used = false;
            let mut off = 0.0;
            for (a, &v) in b.iter().enumerate() {
                let i = f + a;
                if i < nft {
                    dense[i] += v;
                } else {
                    tail_used = true;
                    let r = i - (nt - N_END);
                    for (q, d) in dense.iter_mut().take(N_END).enumerate() {
                        *d += v * self.tail[(r, q)];
                    }
                    off += v * self.tail_off[r];
                }
            }
            let mut pattern: Vec<usize> = (f..(f + p + 1).min(nft)).collect();
            if tail_used {
                pattern.extend(0..N_END);
                pattern.sort_unstable();
                pattern.dedup();
            }
            for c in 0..3 {
                let row = &mut rows[3 * k + c];
                for &q in &pattern {
                    row.0.push(self.trunk_col(c) + q);
                    row.1.push(dense[q]);
                }
                row.2 = self.trunk_shift(c) * off;
            }
            // Swing sole.
            for c in 0..3 {
                let row = &mut rows[15 + 3 * k + c];
                let (lo, hi) = self.swing_ends(c);
                if t >= self.t_ssp {
                    row.2 = if k == 0 { hi } else { 0.0 };
                    continue;
                }
                let f = self.swing.basis(t, k, &mut b);
                for (a, &v) in b.iter().enumerate() {
                    let i = f + a;
                    if i < N_END {
                        row.2 += v * lo;
                    } else if i >= ns - N_END {
                        row.2 += v * hi;
                    } else {
                        row.0.push(self.swing_col(c) + i - N_END);
                        row.1.push(v);
                    }
                }
                debug_assert!(nfs > 0);
            }
        }
        let al = self.alpha(t);
        for (a, v) in al.iter().enumerate() {
            rows[30 + a].2 = *v;
        }
        for (i, (c, v, off)) in rows.into_iter().enumerate() {
            cols.extend(c);
            vals.extend(v);
            ptr.push(cols.len());
            h[i] = off;
        }
    }
}
