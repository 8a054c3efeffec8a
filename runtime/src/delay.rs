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
        // binary search for the last sample at or before `at`
        let (mut lo, mut hi) = (0usize, n - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.at(l, mid).0 <= at {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        // Lagrange through samples lo-1 ..= hi+1 (clipped to the history)
        let first = lo.saturating_sub(1);
        let last = (hi + 1).min(n - 1);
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
