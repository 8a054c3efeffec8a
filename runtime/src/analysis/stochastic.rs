//! Probabilistic broadcast and deterministic recruitment (thesis §5.2.1; docs/method.md §10).
//!
//! Under broadcast each control input v is independently on (`u_v = 1`) with probability p,
//! so the tension is `F = F_Z + Σ_v s_v B_v` with `B_v ~ Bernoulli(p)` and `s_v` its static
//! sensitivity: `E[F] = F_Z + p Σ s_v`, `Var[F] = p (1 − p) Σ s_v²` — the squares, which
//! the thesis's eq 187 leaves out but its Fig. 36 needs. The exact distribution is a sum
//! of independent scaled Bernoullis: equal sensitivities are merged into binomials, which
//! are then convolved.

/// One row of the broadcast table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BroadcastRow {
    pub p: f64,
    pub mean: f64,
    pub variance: f64,
    /// With the tension divided by `max_force`.
    pub mean_normalized: f64,
    pub variance_normalized: f64,
}

/// Mean and variance of the tension under broadcast at probability `p`.
pub fn moments(sensitivity: &[f64], base: f64, p: f64) -> (f64, f64) {
    let s1: f64 = sensitivity.iter().sum();
    let s2: f64 = sensitivity.iter().map(|s| s * s).sum();
    (base + p * s1, p * (1.0 - p) * s2)
}

/// Rows for p = 0, 0.1, …, 1. `base` is the tension with every control off (0 at relaxed
/// length); `max_force` normalises.
pub fn broadcast_rows(sensitivity: &[f64], base: f64, max_force: f64) -> Vec<BroadcastRow> {
    (0..=10)
        .map(|i| {
            let p = i as f64 / 10.0;
            let (mean, variance) = moments(sensitivity, base, p);
            BroadcastRow {
                p,
                mean,
                variance,
                mean_normalized: mean / max_force,
                variance_normalized: variance / (max_force * max_force),
            }
        })
        .collect()
}

/// Relative tolerance under which two sensitivities (or two tension values) count as equal.
const EQUAL: f64 = 1e-9;

/// The exact PMF of the tension at probability `p`: `(tension, probability)` sorted by
/// tension, equal values merged. Fails with [`super::AnalysisError::PmfTooLarge`] when the
/// support would exceed `limit` points.
pub fn pmf(
    sensitivity: &[f64],
    base: f64,
    p: f64,
    limit: usize,
) -> Result<Vec<(f64, f64)>, super::AnalysisError> {
    let scale = sensitivity
        .iter()
        .fold(0.0f64, |m, s| m.max(s.abs()))
        .max(1e-300);
    let tol = EQUAL * scale * (1.0 + sensitivity.len() as f64);
    // merge equal sensitivities: (value, count)
    let mut sorted: Vec<f64> = sensitivity.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut groups: Vec<(f64, usize)> = Vec::new();
    for s in sorted {
        match groups.last_mut() {
            Some(g) if (s - g.0).abs() <= EQUAL * scale => g.1 += 1,
            _ => groups.push((s, 1)),
        }
    }
    let mut dist: Vec<(f64, f64)> = vec![(base, 1.0)];
    let mut next: Vec<(f64, f64)> = Vec::new();
    for &(s, n) in &groups {
        if s == 0.0 {
            continue;
        }
        let binom = binomial(n, p);
        if dist.len().saturating_mul(n + 1) > limit.saturating_mul(4) {
            return Err(super::AnalysisError::PmfTooLarge { limit });
        }
        next.clear();
        for &(v, q) in &dist {
            for (k, &b) in binom.iter().enumerate() {
                if b > 0.0 || p == 0.0 || p == 1.0 {
                    next.push((v + s * k as f64, q * b));
                }
            }
        }
        next.sort_by(|a, b| a.0.total_cmp(&b.0));
        dist.clear();
        for &(v, q) in &next {
            match dist.last_mut() {
                Some(d) if (v - d.0).abs() <= tol => d.1 += q,
                _ => dist.push((v, q)),
            }
        }
        if dist.len() > limit {
            return Err(super::AnalysisError::PmfTooLarge { limit });
        }
    }
    dist.retain(|d| d.1 > 0.0);
    Ok(dist)
}

/// `P(K = k)` for `K ~ Binomial(n, p)`, k = 0..=n, by the stable recurrence in log space.
fn binomial(n: usize, p: f64) -> Vec<f64> {
    if p <= 0.0 {
        let mut v = vec![0.0; n + 1];
        v[0] = 1.0;
        return v;
    }
    if p >= 1.0 {
        let mut v = vec![0.0; n + 1];
        v[n] = 1.0;
        return v;
    }
    let (lp, lq) = (p.ln(), (1.0 - p).ln());
    let mut lc = 0.0; // ln C(n, k)
    (0..=n)
        .map(|k| {
            if k > 0 {
                lc += ((n - k + 1) as f64).ln() - (k as f64).ln();
            }
            (lc + k as f64 * lp + (n - k) as f64 * lq).exp()
        })
        .collect()
}

/// One command level of deterministic recruitment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecruitmentStep {
    /// How many control inputs are on (the first `level`, in input order).
    pub level: usize,
    pub tension: f64,
    pub tension_normalized: f64,
}

/// Recruitment (size principle, thesis Fig. 28): the control inputs switched on one after
/// another in input order (declare the groups smallest first); level 0 is all off.
pub fn recruitment(sensitivity: &[f64], base: f64, max_force: f64) -> Vec<RecruitmentStep> {
    let mut t = base;
    let mut out = vec![RecruitmentStep {
        level: 0,
        tension: t,
        tension_normalized: t / max_force,
    }];
    for (k, s) in sensitivity.iter().enumerate() {
        t += s;
        out.push(RecruitmentStep {
            level: k + 1,
            tension: t,
            tension_normalized: t / max_force,
        });
    }
    out
}
