//! Time of kNN morphological computation: MC_W and MC_A of 10^5 samples in a
//! 4-dimensional joint space (W', W, A with a 1-D world and a 2-D action), KD-tree search on
//! 1 and 2 threads. Baselines measured in the same run: brute-force neighbour search
//! (O(n²)) at n = 5,000, with the tree at the same n, scaled to 10^5 by n²; and binning at
//! 10^5.
//!
//! `cargo bench -p cellarray --bench mc`

use std::hint::black_box;
use std::time::Instant;

use cellarray::mc::{self, knn, Estimator, Run};

/// A damped oscillator driven by a binary and a continuous action, x observed.
fn run(n: usize) -> Run {
    let mut z: u64 = 12345;
    let mut uni = move || {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut s = z;
        s = (s ^ (s >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        s = (s ^ (s >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((s ^ (s >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut x, mut v) = (0.0f64, 0.0f64);
    let (mut xs, mut a1, mut a2) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n + 1 {
        let b = f64::from(u8::from(uni() < 0.4));
        let c = uni() - 0.5;
        xs.push(x);
        a1.push(b);
        a2.push(c);
        v = 0.9 * v - 0.2 * x + 0.5 * b + 0.3 * c + 0.05 * (uni() - 0.5);
        x += 0.1 * v;
    }
    Run {
        world: vec![xs],
        action: vec![a1, a2],
    }
}

fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("reps > 0"))
}

fn main() {
    let big = 100_000;
    let small = 5_000;
    let k = 4;
    let s_big = mc::samples(&[run(big)], 1).expect("samples");
    let s_small = mc::samples(&[run(small)], 1).expect("samples");

    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let (t1, r1) = time(3, || one.install(|| knn::mc(black_box(&s_big), k)));
    let (t2, r2) = time(3, || knn::mc(black_box(&s_big), k));
    let (ts, _) = time(3, || one.install(|| knn::mc(black_box(&s_small), k)));
    let (tb, rb) = time(1, || knn::mc_brute(black_box(&s_small), k));
    let (tbin, rbin) = time(3, || {
        mc::estimate(&[run(big)], 1, Estimator::Binning { bins: 10 }).expect("binning")
    });
    let scale = (big as f64 / small as f64).powi(2);
    println!("kNN MC (k = {k}), 4-D joint space (W', W, A1, A2)");
    println!("| what | n | time | MC_W, MC_A (bits) |");
    println!("|---|---:|---:|---|");
    println!(
        "| KD-tree, 1 thread | {big} | {:.3} s | {:.4}, {:.4} |",
        t1, r1.0, r1.1
    );
    println!(
        "| KD-tree, 2 threads | {big} | {:.3} s | {:.4}, {:.4} |",
        t2, r2.0, r2.1
    );
    println!("| KD-tree, 1 thread | {small} | {:.4} s | |", ts);
    println!(
        "| brute force, 1 thread | {small} | {:.3} s | {:.4}, {:.4} |",
        tb, rb.0, rb.1
    );
    println!(
        "| brute force scaled by n² | {big} | {:.0} s | |",
        tb * scale
    );
    println!(
        "| binning (10 bins, data generation included) | {big} | {:.3} s | {:.4}, {:.4} |",
        tbin, rbin.mc_w_bits, rbin.mc_a_bits
    );
    println!(
        "tree vs brute at n = {small}: {:.0}x; at n = {big} (brute scaled): {:.0}x on 1 thread; 2 threads {:.2}x faster than 1",
        tb / ts,
        tb * scale / t1,
        t1 / t2
    );
}
