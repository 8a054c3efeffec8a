//! Parse + check + stamp of large damped Hill arrays (1,000 / 10,000 / 100,000 cells),
//! against, in the same run, the thesis's own method: dense incidence matrices G, H and the
//! closed-form products of its eqs 37–49 (what its MATLAB code computes), for 1,000 cells.
//!
//! `cargo bench -p cellc --bench stamp`

use testkit::bench_model as common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::DMatrix;

/// `n` cells as layers of ten in parallel, in series, one group.
pub fn model(n: usize) -> String {
    common::source(n, &format!("group all = [1..{n}];"))
}

fn compile_and_stamp(src: &str) -> usize {
    let c = cellc::compile_str("big.cell", src);
    let m = c.module.expect("model compiles");
    let s = cellc::stamp::stamp(&m, "Big").expect("stamps");
    s.a.nnz() + s.b.nnz()
}

/// The thesis's closed form (eqs 37–49) for identical damped Hill cells, with dense G and H.
fn thesis_dense(n: usize) -> f64 {
    let (kpe, kse, kae, bde, phi) = (20.0, 386.52, 1000.0, 500.0, 0.01583);
    let layers = n / 10;
    let m = layers + 1;
    let mut g = DMatrix::<f64>::zeros(m, n);
    let mut h = DMatrix::<f64>::zeros(n, m);
    for c in 0..n {
        g[(c / 10, c)] = 1.0;
        h[(c, c / 10 + 1)] = 1.0;
    }
    let mu = DMatrix::<f64>::from_element(n, 1, 1.0);
    let phi_inv = {
        let mut p = DMatrix::<f64>::identity(m, m);
        for i in 1..m - 1 {
            p[(i, i)] = 1.0 / phi;
        }
        p
    };
    // coe(p_R)_R = -kpe, coe(p_L)_L = -kpe, coe(p_L)_R = kpe, coe(p_R)_L = kpe (eq 56)
    let diag = h.transpose() * &mu * (-kpe) + &g * &mu * (-kpe);
    let alpha = &phi_inv
        * (DMatrix::from_diagonal(&diag.column(0)) + (&g * &h * kpe).transpose() + &g * &h * kpe);
    // γ = Φ [ (coe(w)_R H)^T + G coe(w)_L ], coe(w)_L = kae, coe(w)_R = -kae (eq 61)
    let gamma = &phi_inv * ((&h * -kae).transpose() + &g * kae);
    // ζ = (G cow(p_L))^T + cow(p_R) H, η likewise, ι, κ diagonal (eqs 63–66)
    let zeta = (&g * (-kse / bde)).transpose() + &h * (kse / bde);
    let eta = (&g * -1.0).transpose() + &h;
    let iota = DMatrix::<f64>::identity(n, n) * (-(kse + kae) / bde);
    let kappa = DMatrix::<f64>::identity(n, n) * (-1.0 / bde);
    let inner = m - 2;
    let nx = 2 * inner + n;
    let mut a = DMatrix::<f64>::zeros(nx, nx);
    for i in 0..inner {
        a[(i, inner + i)] = 1.0;
        for j in 0..inner {
            a[(inner + i, j)] = alpha[(i + 1, j + 1)];
        }
        for c in 0..n {
            a[(inner + i, 2 * inner + c)] = gamma[(i + 1, c)];
        }
    }
    for c in 0..n {
        for j in 0..inner {
            a[(2 * inner + c, j)] = zeta[(c, j + 1)];
            a[(2 * inner + c, inner + j)] = eta[(c, j + 1)];
        }
        for d in 0..n {
            a[(2 * inner + c, 2 * inner + d)] = iota[(c, d)];
        }
    }
    a.sum() + kappa.sum()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("parse+check+stamp");
    g.sample_size(10);
    for n in [1_000usize, 10_000, 100_000] {
        let src = model(n);
        g.bench_with_input(BenchmarkId::new("cellc", n), &src, |b, s| {
            b.iter(|| compile_and_stamp(s))
        });
    }
    g.bench_function(BenchmarkId::new("thesis-dense-closed-form", 1_000), |b| {
        b.iter(|| thesis_dense(1_000))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
