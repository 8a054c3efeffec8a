//! Proofs for the morphological-computation estimators (`cellarray::mc`):
//! binning equals the exact conditional mutual information of known discrete joint
//! distributions; binning and kNN converge to the Gaussian closed form, the kNN bias
//! shrinking with the sample count; the KD-tree search equals brute force; relabelling bins,
//! swapping columns and affine rescaling leave the estimates unchanged; bad input is an
//! error, not a panic.

use cellarray::mc::{self, binning, knn, Estimator, McError, Run};

/// splitmix64 uniform numbers and Box–Muller normals, reproducible per seed.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// `I(X; Y | Z)` in bits straight from a table of counts `c[x][y][z]` (the definition,
/// `Σ p(x,y,z) log2 p(x,y,z) p(z) / (p(x,z) p(y,z))`), independent of the estimator.
fn exact_cmi(c: &[Vec<Vec<f64>>]) -> f64 {
    let (nx, ny, nz) = (c.len(), c[0].len(), c[0][0].len());
    let total: f64 = c.iter().flatten().flatten().sum();
    let p = |x: usize, y: usize, z: usize| c[x][y][z] / total;
    let pz = |z: usize| {
        (0..nx)
            .flat_map(|x| (0..ny).map(move |y| (x, y)))
            .map(|(x, y)| p(x, y, z))
            .sum::<f64>()
    };
    let pxz = |x: usize, z: usize| (0..ny).map(|y| p(x, y, z)).sum::<f64>();
    let pyz = |y: usize, z: usize| (0..nx).map(|x| p(x, y, z)).sum::<f64>();
    let mut i = 0.0;
    for x in 0..nx {
        for y in 0..ny {
            for z in 0..nz {
                let pxyz = p(x, y, z);
                if pxyz > 0.0 {
                    i += pxyz * (pxyz * pz(z) / (pxz(x, z) * pyz(y, z))).log2();
                }
            }
        }
    }
    i
}

/// Runs of two rows each, `(w, a)` then `(w', ·)`, repeated `count[w][a][w']` times: with
/// lag 1 their samples have exactly that joint distribution.
fn table_runs(count: &[Vec<Vec<usize>>], wv: &[f64], av: &[f64]) -> Vec<Run> {
    let mut runs = Vec::new();
    for (w, row) in count.iter().enumerate() {
        for (a, cell) in row.iter().enumerate() {
            for (wn, &m) in cell.iter().enumerate() {
                for _ in 0..m {
                    runs.push(Run {
                        world: vec![vec![wv[w], wv[wn]]],
                        action: vec![vec![av[a], av[0]]],
                    });
                }
            }
        }
    }
    runs
}

/// `c[w'][w][a]` and `c[w'][a][w]` as f64 tables from `count[w][a][w']`.
type Table = Vec<Vec<Vec<f64>>>;

fn tables(count: &[Vec<Vec<usize>>]) -> (Table, Table) {
    let (nw, na) = (count.len(), count[0].len());
    let mut mw = vec![vec![vec![0.0; na]; nw]; nw];
    let mut ma = vec![vec![vec![0.0; nw]; na]; nw];
    for w in 0..nw {
        for a in 0..na {
            for wn in 0..nw {
                mw[wn][w][a] = count[w][a][wn] as f64;
                ma[wn][a][w] = count[w][a][wn] as f64;
            }
        }
    }
    (mw, ma)
}

fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (tolerance {tol})");
}

#[test]
fn binning_equals_exact_cmi_of_a_known_discrete_distribution() {
    // W ∈ {0, 1, 2}, A ∈ {0, 1}; an arbitrary count table with every kind of entry (0, 1, many).
    let count = vec![
        vec![vec![5, 1, 0], vec![0, 3, 2]],
        vec![vec![2, 2, 2], vec![1, 0, 7]],
        vec![vec![0, 4, 1], vec![6, 1, 1]],
    ];
    let runs = table_runs(&count, &[0.0, 1.0, 2.0], &[0.0, 1.0]);
    let r = mc::estimate(&runs, 1, Estimator::Binning { bins: 3 }).unwrap();
    let (mw, ma) = tables(&count);
    let (ew, ea) = (exact_cmi(&mw), exact_cmi(&ma));
    assert!(ew > 0.05 && ea > 0.05, "a non-trivial case: {ew} {ea}");
    close(r.mc_w_bits, ew, 1e-12);
    close(r.mc_a_bits, ea, 1e-12);
    close(r.mc_a_normalised, 1.0 - ea / 3f64.log2(), 1e-12);
    close(r.mc_w_normalised, ew / 3f64.log2(), 1e-12);
    assert_eq!(r.samples, count.iter().flatten().flatten().sum::<usize>());
    let occ = r.occupancy.unwrap();
    assert_eq!((occ.world, occ.action), (3, 2));
    assert_eq!(
        occ.joint,
        count.iter().flatten().flatten().filter(|&&m| m > 0).count()
    );
}

#[test]
fn binning_closed_forms_xor_and_noisy_copy() {
    // W' = W xor A, W and A uniform bits: MC_W = MC_A = 1 bit.
    let xor: Vec<Vec<Vec<usize>>> = (0..2)
        .map(|w| {
            (0..2)
                .map(|a| (0..2).map(|wn| usize::from(wn == w ^ a)).collect())
                .collect()
        })
        .collect();
    let r = mc::estimate(
        &table_runs(&xor, &[0.0, 1.0], &[0.0, 1.0]),
        1,
        Estimator::Binning { bins: 2 },
    )
    .unwrap();
    close(r.mc_w_bits, 1.0, 1e-12);
    close(r.mc_a_bits, 1.0, 1e-12);
    close(r.mc_a_normalised, 0.0, 1e-12);
    // W' = W flipped with probability 1/4 whatever A: MC_W = 1 − h(1/4), MC_A = 0 (eq 3: 1).
    let copy: Vec<Vec<Vec<usize>>> = (0..2)
        .map(|w| {
            (0..2)
                .map(|_| (0..2).map(|wn| if wn == w { 3 } else { 1 }).collect())
                .collect()
        })
        .collect();
    let r = mc::estimate(
        &table_runs(&copy, &[0.0, 1.0], &[0.0, 1.0]),
        1,
        Estimator::Binning { bins: 2 },
    )
    .unwrap();
    let h = -(0.25f64 * 0.25f64.log2() + 0.75 * 0.75f64.log2());
    close(r.mc_w_bits, 1.0 - h, 1e-12);
    close(r.mc_a_bits, 0.0, 1e-12);
    close(r.mc_a_normalised, 1.0, 1e-12);
}

/// `W(t+1) = a W(t) + b A(t) + σ ε`, A and ε iid standard normal; the closed forms
/// `I(W'; W | A) = ½ log2((a² Var W + σ²)/σ²)` with `Var W = (b² + σ²)/(1 − a²)` and
/// `I(W'; A | W) = ½ log2((b² + σ²)/σ²)`.
const A: f64 = 0.8;
const B: f64 = 0.9;
const SIGMA: f64 = 0.5;

fn gaussian_truth() -> (f64, f64) {
    let var_w = (B * B + SIGMA * SIGMA) / (1.0 - A * A);
    let s2 = SIGMA * SIGMA;
    (
        0.5 * ((A * A * var_w + s2) / s2).log2(),
        0.5 * ((B * B + s2) / s2).log2(),
    )
}

fn gaussian_run(n: usize, seed: u64) -> Run {
    let mut rng = Rng(seed);
    let var_w = (B * B + SIGMA * SIGMA) / (1.0 - A * A);
    let mut w = vec![var_w.sqrt() * rng.normal()];
    let mut a = Vec::with_capacity(n + 1);
    for _ in 0..n {
        let at = rng.normal();
        let last = *w.last().unwrap();
        w.push(A * last + B * at + SIGMA * rng.normal());
        a.push(at);
    }
    a.push(0.0);
    Run {
        world: vec![w],
        action: vec![a],
    }
}

#[test]
fn knn_converges_to_the_gaussian_closed_form_with_shrinking_bias() {
    let (tw, ta) = gaussian_truth();
    let err = |n: usize, seeds: u64| -> f64 {
        let mut e = 0.0;
        for s in 0..seeds {
            let r = mc::estimate(
                &[gaussian_run(n, 100 + s)],
                1,
                Estimator::Knn { k: 4, bins: 8 },
            )
            .unwrap();
            e += (r.mc_w_bits - tw).abs() + (r.mc_a_bits - ta).abs();
        }
        e / (2 * seeds) as f64
    };
    let small = err(500, 8);
    let large = err(20_000, 2);
    assert!(
        large < small,
        "bias must shrink with samples: {small} at n=500, {large} at n=20000"
    );
    assert!(
        large < 0.03,
        "{large} bits from the closed form at n = 20000"
    );
}

#[test]
fn binning_converges_to_the_gaussian_closed_form() {
    // Uniform bins lose information (the estimate rises towards the closed form as the bins
    // shrink); 400,000 samples keep the plug-in bias small at 48 bins (≈ 9,000 joint cells).
    let (tw, ta) = gaussian_truth();
    let run = gaussian_run(400_000, 7);
    let errs: Vec<(f64, f64)> = [12, 24, 48]
        .iter()
        .map(|&bins| {
            let r =
                mc::estimate(std::slice::from_ref(&run), 1, Estimator::Binning { bins }).unwrap();
            (tw - r.mc_w_bits, ta - r.mc_a_bits)
        })
        .collect();
    for w in errs.windows(2) {
        assert!(
            w[1].0.abs() < w[0].0.abs() && w[1].1.abs() < w[0].1.abs(),
            "{errs:?}"
        );
    }
    let (ew, ea) = errs[2];
    assert!(ew.abs() < 0.06 && ea.abs() < 0.06, "{errs:?}");
}

fn random_samples(n: usize, seed: u64) -> Vec<Run> {
    // a 2-D world (x, v) driven by a binary and a continuous action: ties in A.
    let mut rng = Rng(seed);
    let (mut x, mut v) = (vec![0.0], vec![0.0]);
    let (mut a1, mut a2) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let b = f64::from(u8::from(rng.uniform() < 0.4));
        let c = rng.normal();
        let (x0, v0) = (*x.last().unwrap(), *v.last().unwrap());
        v.push(0.9 * v0 - 0.2 * x0 + 0.5 * b + 0.1 * c + 0.05 * rng.normal());
        x.push(x0 + 0.1 * v0 + 0.02 * rng.normal());
        a1.push(b);
        a2.push(c);
    }
    a1.push(0.0);
    a2.push(0.0);
    vec![Run {
        world: vec![x, v],
        action: vec![a1, a2],
    }]
}

#[test]
fn kd_tree_equals_brute_force() {
    let runs = random_samples(600, 3);
    let s = mc::samples(&runs, 2).unwrap();
    for k in [1, 4, 9] {
        let (tw, ta) = knn::mc(&s, k);
        let (bw, ba) = knn::mc_brute(&s, k);
        close(tw, bw, 1e-12);
        close(ta, ba, 1e-12);
    }
    // the tree's neighbour distances and ball counts against a direct scan
    let mut rng = Rng(11);
    let pts: Vec<f64> = (0..3000)
        .map(|_| (rng.uniform() * 8.0).floor() / 4.0 + 0.01 * rng.normal())
        .collect();
    let t = knn::KdTree::new(&pts, 3);
    let mut best = Vec::new();
    for i in (0..1000).step_by(37) {
        let q = &pts[3 * i..3 * i + 3];
        let mut d: Vec<f64> = pts
            .chunks(3)
            .map(|p| {
                p.iter()
                    .zip(q)
                    .fold(0.0, |m: f64, (a, b)| m.max((a - b).abs()))
            })
            .collect();
        d.sort_by(f64::total_cmp);
        assert_eq!(t.mth_distance(q, 5, &mut best), d[4]);
        let r = d[40];
        assert_eq!(
            t.count_within(q, r, true),
            d.iter().filter(|&&x| x < r).count()
        );
        assert_eq!(
            t.count_within(q, r, false),
            d.iter().filter(|&&x| x <= r).count()
        );
    }
}

#[test]
fn swapping_columns_changes_nothing() {
    let runs = random_samples(3000, 5);
    let swapped: Vec<Run> = runs
        .iter()
        .map(|r| Run {
            world: vec![r.world[1].clone(), r.world[0].clone()],
            action: vec![r.action[1].clone(), r.action[0].clone()],
        })
        .collect();
    for est in [
        Estimator::Binning { bins: 5 },
        Estimator::Knn { k: 4, bins: 5 },
    ] {
        let a = mc::estimate(&runs, 3, est).unwrap();
        let b = mc::estimate(&swapped, 3, est).unwrap();
        close(a.mc_w_bits, b.mc_w_bits, 1e-12);
        close(a.mc_a_bits, b.mc_a_bits, 1e-12);
        assert!(a.mc_w_bits > 0.1 && a.mc_a_bits > 0.1, "{a:?}");
    }
}

#[test]
fn affine_rescaling_leaves_knn_unchanged() {
    let runs = random_samples(3000, 9);
    let scaled: Vec<Run> = runs
        .iter()
        .map(|r| Run {
            world: vec![
                r.world[0].iter().map(|x| 1000.0 * x - 3.0).collect(),
                r.world[1].iter().map(|v| -0.01 * v + 42.0).collect(),
            ],
            action: vec![
                r.action[0].iter().map(|a| 5.0 * a + 1.0).collect(),
                r.action[1].iter().map(|a| -2.0 * a).collect(),
            ],
        })
        .collect();
    let a = mc::estimate(&runs, 1, Estimator::Knn { k: 5, bins: 8 }).unwrap();
    let b = mc::estimate(&scaled, 1, Estimator::Knn { k: 5, bins: 8 }).unwrap();
    close(a.mc_w_bits, b.mc_w_bits, 1e-9);
    close(a.mc_a_bits, b.mc_a_bits, 1e-9);
}

#[test]
fn relabelling_bins_changes_nothing() {
    // discrete values relabelled by a permutation: binning (and the label estimator) agree
    let mut rng = Rng(21);
    let n = 5000;
    let mut w = vec![0u32];
    let mut a = Vec::new();
    for _ in 0..n {
        let at = (rng.uniform() * 3.0) as u32;
        let noise = u32::from(rng.uniform() < 0.2);
        w.push((w.last().unwrap() + at + noise) % 4);
        a.push(at);
    }
    a.push(0);
    let perm_w = [2.0, 0.0, 3.0, 1.0];
    let perm_a = [1.0, 2.0, 0.0];
    let run = |pw: &[f64], pa: &[f64]| Run {
        world: vec![w.iter().map(|&x| pw[x as usize]).collect()],
        action: vec![a.iter().map(|&x| pa[x as usize]).collect()],
    };
    let plain = mc::estimate(
        &[run(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 2.0])],
        1,
        Estimator::Binning { bins: 12 },
    )
    .unwrap();
    let relabelled =
        mc::estimate(&[run(&perm_w, &perm_a)], 1, Estimator::Binning { bins: 12 }).unwrap();
    close(plain.mc_w_bits, relabelled.mc_w_bits, 1e-12);
    close(plain.mc_a_bits, relabelled.mc_a_bits, 1e-12);
    // and on raw labels
    let wn: Vec<u32> = w[1..].to_vec();
    let w0: Vec<u32> = w[..n].to_vec();
    let a0: Vec<u32> = a[..n].to_vec();
    let remap = |v: &[u32], p: &[u32]| -> Vec<u32> { v.iter().map(|&x| p[x as usize]).collect() };
    let x = binning::cmi(&wn, &w0, &a0);
    let y = binning::cmi(
        &remap(&wn, &[7, 1, 9, 3]),
        &remap(&w0, &[7, 1, 9, 3]),
        &remap(&a0, &[4, 0, 8]),
    );
    close(x, y, 1e-12);
    close(x, plain.mc_w_bits, 1e-12);
}

#[test]
fn bad_input_is_an_error() {
    let run = Run {
        world: vec![vec![0.0, 1.0, 2.0]],
        action: vec![vec![1.0, 0.0, 1.0]],
    };
    let knn = Estimator::Knn { k: 4, bins: 8 };
    assert_eq!(
        mc::estimate(std::slice::from_ref(&run), 1, knn),
        Err(McError::TooFewSamples {
            samples: 2,
            need: 5
        })
    );
    assert!(matches!(
        mc::estimate(
            std::slice::from_ref(&run),
            3,
            Estimator::Binning { bins: 4 }
        ),
        Err(McError::TooFewSamples { samples: 0, .. })
    ));
    assert!(matches!(
        mc::estimate(std::slice::from_ref(&run), 0, knn),
        Err(McError::BadParameter(_))
    ));
    assert!(matches!(
        mc::estimate(
            std::slice::from_ref(&run),
            1,
            Estimator::Binning { bins: 1 }
        ),
        Err(McError::BadParameter(_))
    ));
    let ragged = Run {
        world: vec![vec![0.0, 1.0]],
        action: vec![vec![1.0]],
    };
    assert_eq!(
        mc::estimate(&[ragged], 1, knn),
        Err(McError::Ragged { run: 0 })
    );
    let nan = Run {
        world: vec![vec![0.0, f64::NAN]],
        action: vec![vec![1.0, 2.0]],
    };
    assert_eq!(
        mc::estimate(&[nan], 1, knn),
        Err(McError::NotFinite { run: 0, row: 1 })
    );
    let none = Run {
        world: vec![],
        action: vec![vec![1.0]],
    };
    assert_eq!(mc::estimate(&[none], 1, knn), Err(McError::NoWorld));
}
