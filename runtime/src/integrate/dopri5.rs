//! Dormand–Prince 5(4) (the method of MATLAB's `ode45`, which the thesis used): adaptive
//! steps under a mixed relative/absolute tolerance, FSAL, and Hairer's fourth-order dense
//! output so results come at the requested times without shortening steps.

use super::Inputs;
use crate::Model;

const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A21: f64 = 0.2;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Called at each output time with the model, the inputs, `t` and the state; returns
/// `false` to stop.
pub type Sampler<'a> = dyn FnMut(&mut dyn Model, &mut dyn Inputs, f64, &[f64]) -> bool + 'a;

/// Counts of an adaptive run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dopri5Stats {
    pub accepted: usize,
    pub rejected: usize,
    pub evaluations: usize,
}

pub struct Dopri5 {
    pub rtol: f64,
    pub atol: f64,
    /// Largest step allowed (default: unbounded).
    pub h_max: f64,
    pub stats: Dopri5Stats,
    k: [Vec<f64>; 7],
    y1: Vec<f64>,
    tmp: Vec<f64>,
    /// Dense-output coefficients of the last step.
    r: [Vec<f64>; 5],
    u: Vec<f64>,
}

impl Dopri5 {
    pub fn new(n_states: usize, n_inputs: usize, rtol: f64, atol: f64) -> Dopri5 {
        let z = || vec![0.0; n_states];
        Dopri5 {
            rtol,
            atol,
            h_max: f64::INFINITY,
            stats: Dopri5Stats::default(),
            k: [z(), z(), z(), z(), z(), z(), z()],
            y1: z(),
            tmp: z(),
            r: [z(), z(), z(), z(), z()],
            u: vec![0.0; n_inputs],
        }
    }

    /// Integrate from `t0` to `t_end`, calling `sample(model, inputs, t, x)` at `t0`,
    /// `t0 + dt_out`, … and `t_end`. `sample` returns `false` to stop early. Returns the
    /// time reached.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        model: &mut dyn Model,
        inputs: &mut dyn Inputs,
        t0: f64,
        t_end: f64,
        dt_out: f64,
        x: &mut [f64],
        sample: &mut Sampler,
    ) -> f64 {
        let n = x.len();
        let mut t = t0;
        inputs.eval(t, &mut self.u);
        model.derivatives(t, x, &self.u, &mut self.k[0]);
        self.stats.evaluations += 1;
        if !sample(model, inputs, t, x) {
            return t;
        }
        // sample times t0 + k·dt_out strictly before t_end; t_end itself comes last
        let mut next_out = 1usize;
        let before_end = |k: usize| {
            let to = t0 + k as f64 * dt_out;
            (to < t_end - 1e-9 * dt_out).then_some(to)
        };
        let mut h = self.initial_step(model, inputs, t, x, t_end - t0);
        let mut fac_old: f64 = 1e-4;
        let mut last_rejected = false;
        while t < t_end {
            inputs.eval(t, &mut self.u);
            model.accept(t, x, &self.u);
            let h_step = h.min(self.h_max).min(t_end - t);
            if h_step <= 16.0 * f64::EPSILON * t.abs().max(1.0) {
                break;
            }
            self.stages(model, inputs, t, h_step, x);
            let err = self.error_norm(h_step, x);
            if !err.is_finite() {
                // a blow-up: shrink hard and retry; give up when the step underflows
                self.stats.rejected += 1;
                h = h_step * 0.1;
                if h < 1e-14 * t_end.abs().max(1.0) {
                    x.copy_from_slice(&self.y1);
                    let _ = sample(model, inputs, t + h_step, x);
                    return t + h_step;
                }
                last_rejected = true;
                continue;
            }
            // step-size control with Lund stabilisation (Hairer's dopri5)
            let fac11 = err.powf(0.2 - 0.04 * 0.75);
            let mut fac = fac11 / fac_old.powf(0.04);
            fac = (fac / 0.9).clamp(0.1, 5.0);
            let h_new = h_step / fac;
            if err <= 1.0 {
                fac_old = err.max(1e-4);
                self.stats.accepted += 1;
                self.dense_coefficients(h_step, x);
                let t_new = t + h_step;
                while let Some(to) = before_end(next_out).filter(|&to| to <= t_new) {
                    self.dense_value(((to - t) / h_step).clamp(0.0, 1.0), n);
                    next_out += 1;
                    if !sample(model, inputs, to, &self.tmp) {
                        x.copy_from_slice(&self.tmp);
                        return to;
                    }
                }
                x.copy_from_slice(&self.y1);
                let k = &mut self.k;
                let k6 = std::mem::take(&mut k[6]);
                let k0 = std::mem::replace(&mut k[0], k6);
                k[6] = k0;
                t = t_new;
                h = if last_rejected {
                    h_new.min(h_step)
                } else {
                    h_new
                };
                last_rejected = false;
            } else {
                self.stats.rejected += 1;
                h = h_step / (fac11 / 0.9).min(10.0);
                last_rejected = true;
            }
        }
        let _ = sample(model, inputs, t, x);
        t
    }

    /// Stages 2..7 of a step of size `h_step` from `(t, x)`: `k[1..7]` and the fifth-order
    /// solution `y1` (`k[0]` holds the derivative at `t`).
    fn stages(
        &mut self,
        model: &mut dyn Model,
        inputs: &mut dyn Inputs,
        t: f64,
        h_step: f64,
        x: &[f64],
    ) {
        let n = x.len();
        let k = &mut self.k;
        macro_rules! stage {
            ($s:expr, $c:expr, $($a:expr => $j:expr),*) => {{
                for i in 0..n {
                    self.tmp[i] = x[i] + h_step * (0.0 $(+ $a * k[$j][i])*);
                }
                inputs.eval(t + $c * h_step, &mut self.u);
                let (lo, hi) = k.split_at_mut($s);
                let _ = lo;
                model.derivatives(t + $c * h_step, &self.tmp, &self.u, &mut hi[0]);
            }};
        }
        stage!(1, C[1], A21 => 0);
        stage!(2, C[2], A31 => 0, A32 => 1);
        stage!(3, C[3], A41 => 0, A42 => 1, A43 => 2);
        stage!(4, C[4], A51 => 0, A52 => 1, A53 => 2, A54 => 3);
        stage!(5, C[5], A61 => 0, A62 => 1, A63 => 2, A64 => 3, A65 => 4);
        for i in 0..n {
            self.y1[i] = x[i]
                + h_step
                    * (A71 * k[0][i]
                        + A73 * k[2][i]
                        + A74 * k[3][i]
                        + A75 * k[4][i]
                        + A76 * k[5][i]);
        }
        inputs.eval(t + h_step, &mut self.u);
        {
            let (lo, hi) = k.split_at_mut(6);
            let _ = lo;
            model.derivatives(t + h_step, &self.y1, &self.u, &mut hi[0]);
        }
        self.stats.evaluations += 6;
    }

    /// The RMS of the embedded error estimate of the last step, scaled by the tolerances.
    fn error_norm(&self, h_step: f64, x: &[f64]) -> f64 {
        let (n, k) = (x.len(), &self.k);
        let mut err = 0.0;
        for i in 0..n {
            let e = h_step
                * (E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i]);
            let sk = self.atol + self.rtol * x[i].abs().max(self.y1[i].abs());
            err += (e / sk) * (e / sk);
        }
        (err / n.max(1) as f64).sqrt()
    }

    /// The dense-output coefficients `r` of the accepted step from `x` to `y1`.
    fn dense_coefficients(&mut self, h_step: f64, x: &[f64]) {
        let k = &self.k;
        for i in 0..x.len() {
            let ydiff = self.y1[i] - x[i];
            let bspl = h_step * k[0][i] - ydiff;
            self.r[0][i] = x[i];
            self.r[1][i] = ydiff;
            self.r[2][i] = bspl;
            self.r[3][i] = ydiff - h_step * k[6][i] - bspl;
            self.r[4][i] = h_step
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }

    /// The dense output at fraction `theta` of the last step, into `tmp`.
    fn dense_value(&mut self, theta: f64, n: usize) {
        let th1 = 1.0 - theta;
        let r = &self.r;
        for i in 0..n {
            self.tmp[i] =
                r[0][i] + theta * (r[1][i] + th1 * (r[2][i] + theta * (r[3][i] + th1 * r[4][i])));
        }
    }

    /// Hairer's starting step: the size at which an explicit Euler step would be accurate.
    fn initial_step(
        &mut self,
        model: &mut dyn Model,
        inputs: &mut dyn Inputs,
        t: f64,
        x: &[f64],
        span: f64,
    ) -> f64 {
        let n = x.len();
        let sk = |i: usize, x: &[f64]| self.atol + self.rtol * x[i].abs();
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..n {
            let s = sk(i, x);
            dnf += (self.k[0][i] / s).powi(2);
            dny += (x[i] / s).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * (dny / dnf).sqrt()
        };
        h = h.min(self.h_max).min(span);
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k[0][i];
        }
        inputs.eval(t + h, &mut self.u);
        model.derivatives(t + h, &self.tmp, &self.u, &mut self.k[1]);
        self.stats.evaluations += 1;
        let mut der2 = 0.0;
        for i in 0..n {
            der2 += ((self.k[1][i] - self.k[0][i]) / sk(i, x)).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (1e-6f64).max(h * 1e-3)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(self.h_max).min(span)
    }
}
