//! Time per RK4 step of a 1,000-cell damped Hill array (~1,000 states): the runtime's
//! sparse model against, in the same run, a dense nalgebra implementation of the same step
//! and SciPy's `solve_ivp` (RK45, fixed work per step) on the same matrices; plus the bound
//! a step cannot beat: the bytes it must move, against this machine's measured bandwidth.
//!
//! `cargo bench -p cellarray --bench rk4_step` (SciPy when CELLARRAY_PYTHON names a Python
//! with numpy and scipy, as `./scripts/test` sets up in `.venv`).
#![allow(clippy::disallowed_methods)] // a benchmark reads and writes its own files

use testkit::bench_model as common;

use std::hint::black_box;
use std::time::Instant;

use cellarray::integrate::Rk4;
use cellarray::{Model, SparseModel, StateSpace};
use nalgebra::{DMatrix, DVector};

fn stamped(n: usize) -> StateSpace {
    common::stamped(n)
}

/// Median seconds per call of `f`, over `reps` batches of `inner` calls.
fn time(reps: usize, inner: usize, mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..inner {
                f();
            }
            t.elapsed().as_secs_f64() / inner as f64
        })
        .collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[reps / 2]
}

/// The same RK4 step with dense matrices.
struct Dense {
    a: DMatrix<f64>,
    bu: DVector<f64>,
    k: [DVector<f64>; 4],
    tmp: DVector<f64>,
}

impl Dense {
    fn deriv(a: &DMatrix<f64>, bu: &DVector<f64>, x: &DVector<f64>, out: &mut DVector<f64>) {
        out.copy_from(bu);
        out.gemv(1.0, a, x, 1.0);
    }
    fn step(&mut self, x: &mut DVector<f64>, h: f64) {
        let [k1, k2, k3, k4] = &mut self.k;
        Self::deriv(&self.a, &self.bu, x, k1);
        self.tmp.copy_from(x);
        self.tmp.axpy(0.5 * h, k1, 1.0);
        Self::deriv(&self.a, &self.bu, &self.tmp, k2);
        self.tmp.copy_from(x);
        self.tmp.axpy(0.5 * h, k2, 1.0);
        Self::deriv(&self.a, &self.bu, &self.tmp, k3);
        self.tmp.copy_from(x);
        self.tmp.axpy(h, k3, 1.0);
        Self::deriv(&self.a, &self.bu, &self.tmp, k4);
        x.axpy(h / 6.0, k1, 1.0);
        x.axpy(h / 3.0, k2, 1.0);
        x.axpy(h / 3.0, k3, 1.0);
        x.axpy(h / 6.0, k4, 1.0);
    }
}

/// Read bandwidth: a dot product of two arrays of `len` doubles (what a sparse
/// matrix–vector product mostly does: stream values and indices), bytes per second.
fn bandwidth(len: usize) -> f64 {
    let (b, c) = (vec![1.0f64; len], vec![2.0f64; len]);
    let reps = (200_000_000 / len).clamp(3, 20_000);
    let t = time(7, reps, || {
        let mut s = [0.0f64; 4];
        for (x, y) in b.chunks_exact(4).zip(c.chunks_exact(4)) {
            for k in 0..4 {
                s[k] += x[k] * y[k];
            }
        }
        black_box(s);
    });
    (2 * 8 * len) as f64 / t
}

fn main() {
    let n_cells = 1_000;
    let ss = stamped(n_cells);
    let nx = ss.states.len();
    let mut model = SparseModel::new(&ss);
    let nu = model.n_inputs();
    let h = 1e-5;
    let mut rk4 = Rk4::new(nx, nu);
    let mut x = vec![0.0; nx];
    let mut inputs = |_t: f64, u: &mut [f64]| {
        u.fill(0.0);
        u[4] = 1.0;
    };
    let sparse = time(15, 2_000, || {
        rk4.step(&mut model, &mut inputs, 0.0, &mut x, h);
        black_box(&x);
    });

    let mut dense = {
        let mut a = DMatrix::zeros(nx, nx);
        for &(i, j, v) in &ss.a.entries {
            a[(i, j)] = v;
        }
        let mut bu = DVector::zeros(nx);
        for &(i, j, v) in &ss.b.entries {
            if j == 4 {
                bu[i] += v;
            }
        }
        Dense {
            a,
            bu,
            k: std::array::from_fn(|_| DVector::zeros(nx)),
            tmp: DVector::zeros(nx),
        }
    };
    let mut xd = DVector::zeros(nx);
    let dense_t = time(7, 20, || {
        dense.step(&mut xd, h);
        black_box(&xd);
    });

    // the bound: per step, 4 evaluations read A (value + column index + row pointer) and B,
    // read x and write dx; the stage updates read and write ~11 vectors of nx doubles
    let nnz = ss.a.nnz() + ss.b.nnz();
    let bytes = 4.0 * (nnz as f64 * 16.0 + (nx as f64 + 1.0) * 8.0 + 2.0 * nx as f64 * 8.0)
        + 11.0 * nx as f64 * 8.0;
    let flops = 4.0 * 2.0 * nnz as f64 + 15.0 * nx as f64;
    let work_doubles = (nnz * 2 + 6 * nx) / 2; // the step's working set, split over two arrays
    let bw_cache = bandwidth(work_doubles.max(1024));
    let bw_dram = bandwidth(8 << 20);
    let bound = bytes / bw_cache;

    println!("model: {n_cells} damped Hill cells, {nx} states, nnz(A)+nnz(B) = {nnz}");
    println!(
        "sparse RK4 step (cellarray runtime): {:>10.2} µs",
        sparse * 1e6
    );
    println!(
        "dense RK4 step (nalgebra gemv):      {:>10.2} µs   ratio dense/sparse = {:.0}×",
        dense_t * 1e6,
        dense_t / sparse
    );
    println!(
        "bytes per step {:.0} KB, flops {:.0}; read bandwidth in cache {:.1} GB/s, from DRAM {:.1} GB/s",
        bytes / 1e3,
        flops,
        bw_cache / 1e9,
        bw_dram / 1e9
    );
    println!(
        "bound (bytes / in-cache bandwidth):  {:>10.2} µs   step/bound = {:.2}",
        bound * 1e6,
        sparse / bound
    );
    println!(
        "(from DRAM the bound would be {:.2} µs; the step's {:.0} KB stay in cache)",
        bytes / bw_dram * 1e6,
        bytes / 4.0 / 1e3
    );

    match std::env::var("CELLARRAY_PYTHON") {
        Ok(py) => {
            let dir = std::env::temp_dir().join(format!("cellarray-bench-{}", std::process::id()));
            std::fs::create_dir_all(&dir).expect("temp dir");
            let json = dir.join("big.json");
            std::fs::write(&json, ss.to_json().to_string()).expect("write json");
            let script =
                std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scipy_step.py");
            // OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE, set on some machines here for old OpenBLAS
            // builds, slow a current numpy down: measure it without them
            let out = std::process::Command::new(py)
                .env_remove("OPENBLAS_CORETYPE")
                .env_remove("OPENBLAS_L2_SIZE")
                .arg(script)
                .arg(&json)
                .output()
                .expect("run python");
            let text = String::from_utf8_lossy(&out.stdout);
            let nums: Vec<f64> = text
                .split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect();
            match nums.as_slice() {
                [sp, de] => {
                    println!("SciPy solve_ivp RK45 step, sparse A: {:>10.2} µs   ratio scipy/sparse = {:.0}×", sp * 1e6, sp / sparse);
                    println!("SciPy solve_ivp RK45 step, dense A:  {:>10.2} µs   ratio scipy/sparse = {:.0}×", de * 1e6, de / sparse);
                }
                _ => println!(
                    "SciPy run failed: {}{}",
                    text,
                    String::from_utf8_lossy(&out.stderr)
                ),
            }
        }
        Err(_) => {
            println!("SciPy: skipped (set CELLARRAY_PYTHON to a Python with numpy and scipy)")
        }
    }
}
