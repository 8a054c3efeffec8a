//! Zero overhead: a 1,000-cell damped Hill array embedded with `cellarray!` against a
//! hand-written, specialised Rust RK4 step for the same array (a loop over cells scattering
//! forces to masses), in the same run; and the compile time the macro adds to a crate for
//! 1,000 and 10,000 cells.
//!
//! `cargo bench -p cellarray --bench macro_step`
#![allow(clippy::disallowed_methods)] // a benchmark reads and writes its own files

use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

cellarray::cellarray!(file = "benches/models/big1000.cell", model = "Big");

const N: usize = 1000; // cells
const LAYERS: usize = N / 10; // masses: LAYERS + 1
const INNER: usize = LAYERS - 1; // inner masses

/// The same array written by hand: cell n joins mass n/10 to mass n/10 + 1.
struct Hand {
    x: Vec<f64>, // p (INNER), v (INNER), w (N)
    k: [Vec<f64>; 5],
    acc: Vec<f64>,
    theta: f64,
}

const KPE: f64 = 20.0;
const KSE: f64 = 386.52;
const KAE: f64 = 1000.0;
const BDE: f64 = 500.0;
const PHI: f64 = 0.01583;

impl Hand {
    fn new() -> Hand {
        let n = 2 * INNER + N;
        Hand {
            x: vec![0.0; n],
            k: std::array::from_fn(|_| vec![0.0; n]),
            acc: vec![0.0; LAYERS + 1],
            theta: 0.0,
        }
    }

    fn deriv(theta: f64, x: &[f64], dx: &mut [f64], acc: &mut [f64]) {
        let (p, rest) = x.split_at(INNER);
        let (v, w) = rest.split_at(INNER);
        acc.fill(0.0);
        let pos = |m: usize| if m == 0 || m == LAYERS { 0.0 } else { p[m - 1] };
        let vel = |m: usize| if m == 0 || m == LAYERS { 0.0 } else { v[m - 1] };
        for n in 0..N {
            let (l, r) = (n / 10, n / 10 + 1);
            let ext = pos(r) - pos(l);
            let t = KPE * ext + KAE * w[n] + theta;
            dx[2 * INNER + n] =
                KSE / BDE * ext - (KSE + KAE) / BDE * w[n] - theta / BDE + (vel(r) - vel(l));
            acc[l] += t;
            acc[r] -= t;
        }
        for m in 0..INNER {
            dx[m] = v[m];
            dx[INNER + m] = acc[m + 1] / PHI;
        }
    }

    fn step(&mut self, h: f64) {
        let [k1, k2, k3, k4, tmp] = &mut self.k;
        let th = self.theta;
        Self::deriv(th, &self.x, k1, &mut self.acc);
        for i in 0..self.x.len() {
            tmp[i] = self.x[i] + 0.5 * h * k1[i];
        }
        Self::deriv(th, tmp, k2, &mut self.acc);
        for i in 0..self.x.len() {
            tmp[i] = self.x[i] + 0.5 * h * k2[i];
        }
        Self::deriv(th, tmp, k3, &mut self.acc);
        for i in 0..self.x.len() {
            tmp[i] = self.x[i] + h * k3[i];
        }
        Self::deriv(th, tmp, k4, &mut self.acc);
        for i in 0..self.x.len() {
            self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

fn best(reps: usize, inner: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..inner {
                f();
            }
            t.elapsed().as_secs_f64() / inner as f64
        })
        .fold(f64::MAX, f64::min)
}

fn main() {
    let mut m = Big::new();
    m.set_all(1.0);
    let mut hand = Hand::new();
    hand.theta = 1.0;
    let t_macro = best(9, 2000, || {
        m.step_rk4(1e-5);
        black_box(&m.x);
    });
    let t_hand = best(9, 2000, || {
        hand.step(1e-5);
        black_box(&hand.x);
    });
    // same physics: after the same steps both states agree
    let mut a = Big::new();
    a.set_all(1.0);
    let mut b = Hand::new();
    b.theta = 1.0;
    for _ in 0..100 {
        a.step_rk4(1e-5);
        b.step(1e-5);
    }
    let diff =
        a.x.iter()
            .zip(&b.x)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
    let scale = b.x.iter().map(|q| q.abs()).fold(0.0, f64::max);
    println!(
        "1,000 cells, {} states; states after 100 steps agree to {:.1e} (relative)",
        Big::N_STATES,
        diff / scale
    );
    println!("cellarray! RK4 step:   {:.2} µs", t_macro * 1e6);
    println!(
        "hand-written RK4 step: {:.2} µs   macro/hand = {:.2}",
        t_hand * 1e6,
        t_macro / t_hand
    );

    // compile time the macro adds: a crate that embeds the model, built after its
    // dependencies, against the same crate without the macro call
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap();
    let work = root.join("target/bench-macro");
    for n in [1000usize, 10000] {
        let dir = work.join(format!("m{n}"));
        std::fs::create_dir_all(dir.join("src")).unwrap();
        std::fs::write(
            dir.join("Cargo.toml"),
            format!("[package]\nname = \"m{n}\"\nversion = \"0.1.0\"\nedition = \"2021\"\n[dependencies]\ncellarray = {{ path = {:?} }}\n[workspace]\n", root.join("runtime")),
        )
        .unwrap();
        let model = root.join(format!("runtime/benches/models/big{n}.cell"));
        let with = format!("cellarray::cellarray!(file = {:?}, model = \"Big\");\nfn main() {{ let mut m = Big::new(); m.step_rk4(1e-5); println!(\"{{}}\", m.x[0]); }}\n", model.display().to_string());
        let without = "fn main() { println!(\"{}\", 0.0); }\n".to_string();
        let build = |src: &str| {
            std::fs::write(dir.join("src/main.rs"), src).unwrap();
            let t = Instant::now();
            let out = Command::new(env!("CARGO"))
                .current_dir(&dir)
                .env("CARGO_TARGET_DIR", work.join("target"))
                .args(["build", "--release", "--quiet"])
                .output()
                .expect("cargo");
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            t.elapsed().as_secs_f64()
        };
        build(&without); // dependencies
        let base = build(&format!("{without}\n"));
        let full = build(&with);
        println!("compile time added by cellarray! for {n} cells (release): {:.2} s (crate alone {:.2} s without the macro)", full - base, base);
    }
}
