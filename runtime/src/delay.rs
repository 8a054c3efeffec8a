//! Delay lines for `delay(value, tau)`: a fixed-capacity history of each line's input,
//! recorded at step boundaries and read back `tau` later by cubic Lagrange interpolation
//! through the two samples either side (fewer at the ends of the history), so a history
//! as coarse as an importer's communication steps still reads smooth signals accurately.
//! Before the first record, and before `t0 + tau`, a line reads its first recorded value
//! (the initial history is the initial value); after the last record it holds the last.
//! A record at a time before the last one starts the history again, so a model run a second
//! time from t = 0 does not read the first run's past. Nothing is allocated after
//! construction.

/// Samples kept per line; a line records at most one sample per `tau / (CAPACITY − 8)`, so
/// the window `[t − tau, t]` always fits.
pub const CAPACITY: usize = 4096;

#[derive(Clone, Debug)]
pub struct DelayLines {
    pub tau: Vec<f64>,
    /// Per line, a ring of `(t, value)`, oldest at `start`.
    t: Vec<f64>,
    v: Vec<f64>,
    start: Vec<usize>,
    len: Vec<usize>,
    /// The value each line reads at the current evaluation time.
    pub current: Vec<f64>,
}

impl DelayLines {
    pub fn new(tau: &[f64]) -> DelayLines {
        let n = tau.len();
        DelayLines {
            tau: tau.to_vec(),
            t: vec![0.0; n * CAPACITY],
            v: vec![0.0; n * CAPACITY],
            start: vec![0; n],
            len: vec![0; n],
            current: vec![0.0; n],
        }
    }

    pub fn is_empty(&self) -> bool {
        self.tau.is_empty()
    }

    fn at(&self, l: usize, k: usize) -> (f64, f64) {
        let i = l * CAPACITY + (self.start[l] + k) % CAPACITY;
        (self.t[i], self.v[i])
    }

    /// Record line `l`'s input `value` at time `t`. A time before the last record starts a
    /// new history (a new run of the same model, from its start); the last record's own
    /// time replaces its value; a time after it by less than the line's resolution is
    /// ignored.
    pub fn record(&mut self, l: usize, t: f64, value: f64) {
        let n = self.len[l];
        if n > 0 {
            let (last, _) = self.at(l, n - 1);
            if t < last {
                self.start[l] = 0;
                self.len[l] = 0;
                return self.record(l, t, value);
            }
            if t == last {
                let i = l * CAPACITY + (self.start[l] + n - 1) % CAPACITY;
                self.v[i] = value;
                return;
            }
            if t - last < self.tau[l] / (CAPACITY - 8) as f64 {
                return;
            }
        }
        if n == CAPACITY {
            self.start[l] = (self.start[l] + 1) % CAPACITY;
            self.len[l] -= 1;
        }
        let i = l * CAPACITY + (self.start[l] + self.len[l]) % CAPACITY;
        self.t[i] = t;
        self.v[i] = value;
        self.len[l] += 1;
    }

    /// Set `current` to every line's value at `t − tau`.
    pub fn update(&mut self, t: f64) {
        for l in 0..self.tau.len() {
            self.current[l] = self.value(l, t - self.tau[l]);
        }
    }

    /// The derivative by time of line `l`'s interpolated history at `t − tau` (zero where
    /// the line holds a value: before its first record, after its last): how its delayed
    /// value moves when its delay time does (`d value / d tau = −slope`). At a sample's own
    /// time (within rounding), where the slope jumps from one piece of the interpolant to the
    /// next (or from the held value before the history to its first piece), it is the mean
    /// of the two, what a central difference sees: a delay time that is a whole number of
    /// steps lands there at every step.
    pub fn slope(&self, l: usize, t: f64) -> f64 {
        let at = t - self.tau[l];
        let n = self.len[l];
        if n < 2 {
            return 0.0;
        }
        let (t0, tn) = (self.at(l, 0).0, self.at(l, n - 1).0);
        // within rounding of a sample: 1e-9 of the mean interval
        let near = 1e-9 * (tn - t0) / (n - 1) as f64;
        if at < t0 - near || at > tn + near {
            return 0.0;
        }
        let lo = if at <= t0 {
            0
        } else if at >= tn {
            n - 2
        } else {
            self.bracket(l, at)
        };
        for s in [lo, lo + 1] {
            if (at - self.at(l, s).0).abs() <= near {
                // the pieces either side (a held value outside the history)
                let left = if s == 0 {
                    0.0
                } else {
                    self.slope_through(l, at, s - 1)
                };
                let right = if s == n - 1 {
                    0.0
                } else {
                    self.slope_through(l, at, s)
                };
                return 0.5 * (left + right);
            }
        }
        self.slope_through(l, at, lo)
    }

    /// The slope at `at` of the Lagrange polynomial of the interval from sample `lo`.
    fn slope_through(&self, l: usize, at: f64, lo: usize) -> f64 {
        let (first, last) = self.stencil(l, lo);
        // d/dat of Σ_i v_i Π_{j≠i} (at − t_j)/(t_i − t_j)
        let mut slope = 0.0;
        for i in first..=last {
            let (ti, vi) = self.at(l, i);
            let mut dw = 0.0;
            for m in first..=last {
                if m == i {
                    continue;
                }
                let mut w = 1.0 / (ti - self.at(l, m).0);
                for j in first..=last {
                    if j != i && j != m {
                        let tj = self.at(l, j).0;
                        w *= (at - tj) / (ti - tj);
                    }
                }
                dw += w;
            }
            slope += dw * vi;
        }
        slope
    }

    /// The last sample at or before `at` (inside the history).
    fn bracket(&self, l: usize, at: f64) -> usize {
        let (mut lo, mut hi) = (0usize, self.len[l] - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.at(l, mid).0 <= at {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// The samples the interpolation over the interval from sample `lo` goes through: two
    /// either side (fewer at the ends of the history).
    fn stencil(&self, l: usize, lo: usize) -> (usize, usize) {
        (lo.saturating_sub(1), (lo + 2).min(self.len[l] - 1))
    }

    fn value(&self, l: usize, at: f64) -> f64 {
        let n = self.len[l];
        if n == 0 {
            return 0.0;
        }
        let (t0, v0) = self.at(l, 0);
        if at <= t0 {
            return v0;
        }
        let (tn, vn) = self.at(l, n - 1);
        if at >= tn {
            return vn;
        }
        let (first, last) = self.stencil(l, self.bracket(l, at));
        let mut value = 0.0;
        for i in first..=last {
            let (ti, vi) = self.at(l, i);
            let mut w = 1.0;
            for j in first..=last {
                if j != i {
                    let tj = self.at(l, j).0;
                    w *= (at - tj) / (ti - tj);
                }
            }
            value += w * vi;
        }
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slope is the derivative of the interpolated value by time (a central difference
    /// of `value`), and a second run from t = 0 starts a new history.
    #[test]
    fn the_slope_differentiates_the_interpolation_and_a_new_run_restarts() {
        let mut d = DelayLines::new(&[0.02]);
        for k in 0..400 {
            let t = k as f64 * 1.3e-3;
            d.record(0, t, (7.0 * t).sin() + t * t);
        }
        for t in [0.05, 0.1234, 0.3] {
            let h = 1e-7;
            let fd = (d.value(0, t - 0.02 + h) - d.value(0, t - 0.02 - h)) / (2.0 * h);
            let s = d.slope(0, t);
            assert!((s - fd).abs() < 1e-6 * fd.abs().max(1.0), "{s} {fd}");
            let exact = 7.0 * (7.0 * (t - 0.02)).cos() + 2.0 * (t - 0.02);
            assert!((s - exact).abs() < 1e-3, "{s} {exact}");
        }
        assert_eq!(d.slope(0, 0.01), 0.0, "before the history: a held value");
        d.record(0, 0.0, 5.0);
        d.update(0.1);
        assert_eq!(d.current[0], 5.0, "the old run's history is gone");
        d.record(0, 0.0, 6.0);
        d.update(0.1);
        assert_eq!(d.current[0], 6.0, "a record at the last time replaces it");
    }
}
