//! Smooth SSP <-> DSP transitions: each foot's contact weight `s` moves
//! between 0 (interaction mode) and 1 (balancing mode) over a configurable
//! time after its contact flag changes, along the C2 "smootherstep"
//! `6r^5 - 15r^4 + 10r^3`, so the distributed wrenches and hence `tau_d`
//! have no jumps (the motor torque contains `taudd`).

/// Ramp state of both feet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRamp {
    progress: [f64; 2],
    started: bool,
    rate: f64,
}

impl ContactRamp {
    /// Ramp over `ramp_time` [s] at tick `dt` [s] (0: switch at once).
    pub fn new(ramp_time: f64, dt: f64) -> Self {
        ContactRamp {
            progress: [0.0; 2],
            started: false,
            rate: if ramp_time > 0.0 {
                dt / ramp_time
            } else {
                f64::INFINITY
            },
        }
    }

    /// Forget the state; the next update starts settled at its flags.
    pub fn reset(&mut self) {
        self.started = false;
    }

    /// Advance one tick towards `contact` and return the weights.
    pub fn update(&mut self, contact: [bool; 2]) -> [f64; 2] {
        for (i, &c) in contact.iter().enumerate() {
            let target = if c { 1.0 } else { 0.0 };
            if !self.started {
                self.progress[i] = target;
            } else {
                let p = self.progress[i];
                let next = if target > p {
                    p + self.rate
                } else {
                    p - self.rate
                };
                // Snap within round-off of the end (n steps of 1/n may sum
                // to 1 - eps).
                self.progress[i] =
                    if (next - target).abs() < 1e-9 || (next - p) * (target - next) < 0.0 {
                        target
                    } else {
                        next
                    };
            }
        }
        self.started = true;
        self.weights()
    }

    /// Current weights `s in [0, 1]`.
    pub fn weights(&self) -> [f64; 2] {
        self.progress
            .map(|r| r * r * r * (r * (6.0 * r - 15.0) + 10.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_over_the_configured_time_with_zero_slope_at_the_ends() {
        let mut r = ContactRamp::new(0.05, 0.001);
        assert_eq!(r.update([true, false]), [1.0, 0.0]);
        let mut n = 0;
        let mut prev = 0.0;
        let mut max_step: f64 = 0.0;
        let mut first_step = None;
        loop {
            let w = r.update([true, true]);
            n += 1;
            max_step = max_step.max(w[1] - prev);
            first_step.get_or_insert(w[1] - prev);
            prev = w[1];
            if w[1] >= 1.0 {
                break;
            }
        }
        assert_eq!(n, 50);
        // Peak slope of smootherstep is 15/8 per unit progress.
        assert!((max_step - 15.0 / 8.0 / 50.0).abs() < 2e-3);
        assert!(first_step.unwrap() < 1e-4);
        let mut r0 = ContactRamp::new(0.0, 0.001);
        r0.update([false, false]);
        assert_eq!(r0.update([true, false]), [1.0, 0.0]);
    }
}
