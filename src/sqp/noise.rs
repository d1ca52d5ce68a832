//! The functions' own noise at a solver's end point, and stationarity
//! judged against it.
//!
//! A KKT test at `tol` assumes the dual residual `grad f + J^T lambda +
//! lambda_x` can be computed more accurately than `tol`. Where rounding in
//! the objective, its gradient or the Jacobian is larger, no iterate can
//! show a smaller residual, however good. [`Solver::noise_floor`] measures
//! that noise (Moré and Wild's ECnoise: a difference table of the function
//! along a random direction at tiny steps) for the scaled objective, every
//! constraint and every component of the dual residual at fixed
//! multipliers, and recomputes the scaled KKT error with each residual
//! component reduced by `kappa` times its own noise (SNOPT's "optimal to
//! the accuracy of the functions"). A component whose noise the table does
//! not detect gets no allowance.
use super::kkt::multiplier_scales;
use super::line_search::objective_noise;
use super::problem::Problem;
use super::solver::Solver;
use serde::{Deserialize, Serialize};

/// ECnoise's verdict on one difference table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseLevel {
    /// The noise was read off the difference table.
    Detected {
        /// Its standard deviation.
        sigma: f64,
        /// The difference order it was read at.
        order: usize,
    },
    /// All values equal: the noise is below what this step resolves.
    BelowResolution,
    /// No consistent order: the step is too large (the smooth part shows)
    /// or the values are not noise of one level.
    NotDetected,
}

impl NoiseLevel {
    /// The noise allowance: sigma when detected, 0 otherwise (conservative).
    pub fn sigma(&self) -> f64 {
        match *self {
            NoiseLevel::Detected { sigma, .. } => sigma,
            _ => 0.0,
        }
    }
}

/// ECnoise (Moré and Wild, 2011) on values `f(x + (i - m/2) h p)`,
/// `i = 0..=m` (m >= 6): the k-th differences of pure noise of standard
/// deviation sigma have mean square `(2k)!/(k!)^2 sigma^2`; the level is
/// read at the lowest order whose next two orders agree within a factor 4
/// and whose differences change sign (the smooth part has died out). (The
/// paper's test of the values' relative range is left out: constraint rows
/// sit at 0, where it would refuse every step.)
pub fn ecnoise(values: &[f64]) -> NoiseLevel {
    let m = values.len().saturating_sub(1);
    assert!(m >= 6, "ecnoise needs at least 7 values");
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(hi - lo).is_finite() {
        return NoiseLevel::NotDetected;
    }
    if hi == lo {
        return NoiseLevel::BelowResolution;
    }
    let mut d = values.to_vec();
    let (mut levels, mut sign_change) = (vec![0.0; m], vec![false; m]);
    let mut gamma = 1.0;
    for j in 0..m {
        let len = m - j;
        for i in 0..len {
            d[i] = d[i + 1] - d[i];
        }
        let col = &d[..len];
        sign_change[j] = col.iter().any(|&v| v < 0.0) && col.iter().any(|&v| v > 0.0);
        let k = (j + 1) as f64;
        gamma *= 0.5 * k / (2.0 * k - 1.0);
        levels[j] = (gamma * col.iter().map(|v| v * v).sum::<f64>() / len as f64).sqrt();
    }
    for k in 0..m.saturating_sub(2) {
        let w = &levels[k..k + 3];
        let (emin, emax) = w
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        if emax <= 4.0 * emin && sign_change[k] {
            return NoiseLevel::Detected {
                sigma: levels[k],
                order: k + 1,
            };
        }
    }
    NoiseLevel::NotDetected
}

/// How the noise is sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSettings {
    /// Relative step sizes tried in turn (a component takes the first whose
    /// table detects its noise); component j moves by `h (1 + |x_j|)`.
    pub steps: Vec<f64>,
    /// Points per table minus one (ECnoise's m).
    pub points: usize,
    /// Multiple of a residual component's noise that counts as zero.
    pub kappa: f64,
}

impl Default for NoiseSettings {
    fn default() -> Self {
        NoiseSettings {
            steps: vec![1e-6, 1e-9],
            points: 8,
            kappa: 10.0,
        }
    }
}

/// The measured noise at a solver's end point, in the solver's scaled
/// terms (those of the KKT test).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseFloor {
    /// Noise (standard deviation) of the scaled objective.
    pub objective: f64,
    /// ... relative to the scaled objective's size.
    pub objective_relative: f64,
    /// The line search's first-order model of the same noise
    /// (`eps (|f| + sum |grad_j x_j|)`), for comparison.
    pub objective_model: f64,
    /// Largest noise of a scaled constraint.
    pub constraints: f64,
    /// Largest noise of a dual residual component, over s_d (the KKT
    /// test's dual scale): the stationarity the functions can resolve.
    pub dual: f64,
    /// Dual residual components whose noise no step detected.
    pub undetected: usize,
    /// The scaled KKT error of the point: `max(primal, dual / s_d, compl / s_c)`.
    pub kkt: f64,
    /// The same with each dual component reduced by `kappa` times its noise.
    pub kkt_beyond_noise: f64,
    /// The multiple of the noise taken as zero.
    pub kappa: f64,
}

/// Values of the scaled objective, constraints and dual residual along one
/// stencil.
struct Stencil {
    f: Vec<f64>,
    g: Vec<Vec<f64>>,
    r: Vec<Vec<f64>>,
}

impl<P: Problem> Solver<P> {
    /// Evaluates the stencil `x + (i - m/2) h p` (`p` a fixed pseudo-random
    /// sign vector scaled by `1 + |x_j|`) at the end point's multipliers.
    fn stencil(&mut self, h: f64, points: usize) -> Stencil {
        let (n, m) = (self.n, self.m);
        let x = self.ws.x.clone();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let p: Vec<f64> = (0..n)
            .map(|j| {
                seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                let sign = if seed >> 63 == 1 { 1.0 } else { -1.0 };
                sign * h * (1.0 + x[j].abs())
            })
            .collect();
        let (mut xt, mut jac) = (vec![0.0; n], vec![0.0; self.jp.nnz()]);
        let mut st = Stencil {
            f: Vec::new(),
            g: vec![vec![0.0; points + 1]; m],
            r: vec![vec![0.0; points + 1]; n],
        };
        let (mut g, mut r) = (vec![0.0; m], vec![0.0; n]);
        for i in 0..=points {
            let t = i as f64 - (points / 2) as f64;
            for j in 0..n {
                xt[j] = x[j] + t * p[j];
            }
            st.f.push(self.scale.objective(&mut self.problem, &xt));
            self.scale.constraints(&mut self.problem, &xt, &mut g);
            self.scale.gradient(&mut self.problem, &xt, &mut r);
            self.scale.jacobian(&mut self.problem, &xt, &mut jac);
            self.jp.tmul_add(&jac, &self.ws.lam_g, &mut r);
            for j in 0..n {
                r[j] += self.ws.lam_x[j];
                st.r[j][i] = r[j];
            }
            for (row, &v) in st.g.iter_mut().zip(&g) {
                row[i] = v;
            }
        }
        st
    }

    /// Measures the noise of the objective, the constraints and the dual
    /// residual at the last iterate and multipliers of [`Solver::solve`]
    /// (`(settings.points + 1)` evaluations of every callback per step size;
    /// allocates: an offline check, not a hot path).
    pub fn noise_floor(&mut self, settings: &NoiseSettings) -> NoiseFloor {
        let (n, m) = (self.n, self.m);
        let (mut sf, mut sg, mut sr) = (None, vec![None; m], vec![None; n]);
        for &h in &settings.steps {
            let st = self.stencil(h, settings.points);
            let first = |slot: &mut Option<NoiseLevel>, v: &[f64]| {
                if !matches!(slot, Some(NoiseLevel::Detected { .. })) {
                    let l = ecnoise(v);
                    if slot.is_none() || matches!(l, NoiseLevel::Detected { .. }) {
                        *slot = Some(l);
                    }
                }
            };
            first(&mut sf, &st.f);
            for (slot, v) in sg.iter_mut().zip(&st.g) {
                first(slot, v);
            }
            for (slot, v) in sr.iter_mut().zip(&st.r) {
                first(slot, v);
            }
        }
        let sigma = |l: &Option<NoiseLevel>| l.map_or(0.0, |l| l.sigma());
        let k = self.compute_kkt();
        let (sd, sc) = multiplier_scales(&self.ws.lam_g, &self.ws.lam_x, &self.bd);
        let r = &self.ws.r; // the dual residual compute_kkt left
        let beyond = (0..n)
            .map(|j| (r[j].abs() - settings.kappa * sigma(&sr[j])).max(0.0))
            .fold(0.0f64, f64::max);
        let f = self.ws.f;
        let objective = sigma(&sf);
        NoiseFloor {
            objective,
            objective_relative: objective / f.abs().max(f64::MIN_POSITIVE),
            objective_model: objective_noise(f, &self.ws.grad, &self.ws.x),
            constraints: sg.iter().map(sigma).fold(0.0, f64::max),
            dual: sr.iter().map(sigma).fold(0.0, f64::max) / sd,
            undetected: sr
                .iter()
                .filter(|l| !matches!(l, Some(NoiseLevel::Detected { .. })))
                .count(),
            kkt: k.scaled,
            kkt_beyond_noise: k.primal.max(beyond / sd).max(k.compl / sc),
            kappa: settings.kappa,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic uniform noise in [-1, 1] from the bits of `x` and a salt.
    fn hash_noise(x: f64, salt: u64) -> f64 {
        let mut z = x.to_bits() ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        2.0 * (z >> 11) as f64 / (1u64 << 53) as f64 - 1.0
    }

    /// Uniform noise of amplitude a has sigma a / sqrt(3); ECnoise finds it
    /// within a factor 2 on a smooth curve, says "below resolution" on a
    /// constant and "not detected" when the step is so large that the
    /// smooth part dominates.
    #[test]
    fn ecnoise_recovers_a_known_noise_level() {
        let a = 1e-7;
        for h in [1e-4, 1e-3] {
            let v: Vec<f64> = (0..9)
                .map(|i| {
                    let t = 0.3 + h * (i as f64 - 4.0);
                    t.sin() + 2.0 + a * hash_noise(t, 1)
                })
                .collect();
            let s = ecnoise(&v).sigma();
            let truth = a / 3f64.sqrt();
            assert!(s > truth / 2.0 && s < truth * 2.0, "h {h}: {s} vs {truth}");
        }
        assert_eq!(ecnoise(&[1.5; 9]), NoiseLevel::BelowResolution);
        let smooth: Vec<f64> = (0..9).map(|i| (1.0 + 0.1 * i as f64).exp()).collect();
        assert_eq!(ecnoise(&smooth), NoiseLevel::NotDetected);
    }
}
