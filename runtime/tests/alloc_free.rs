//! After construction the runtime allocates nothing: RK4 and trapezoid steps, dopri5 runs,
//! and `SparseModel::derivatives`/`outputs` on a linear 1,000-cell array and on an array of
//! nonlinear cells, on the reflex-controlled muscle pair (remainders and delay lines) and on a
//! two-link arm with elements along a muscle path (a mechanism: its tape, the forces on its
//! kinematic nodes, the Cholesky solve), driven by every kind of signal; and the symbolic
//! tangents of forward sensitivities (`prepare_tangents`, `tangent_derivatives`/`outputs`).
//!
//! A counting global allocator (testkit/src/alloc.rs) counts the allocations made
//! on the measuring thread while it measures. One test function measures everything, so
//! nothing else runs on its thread meanwhile.

use cellarray::integrate::{Dopri5, NewtonTrapezoid, Rk4, Trapezoid, TrapezoidError};
use cellarray::signal::{table, Signal};
use cellarray::simulate::Drive;
use cellarray::sparse_model::Direction;
use cellarray::{Model, SparseModel, StateSpace};

#[global_allocator]
static ALLOC: testkit::alloc::Counting = testkit::alloc::Counting;
use counting_alloc::allocations;
use testkit::alloc as counting_alloc;

fn stamp(text: &str, name: &str) -> StateSpace {
    let c = cellc::compile_str("<test>", text);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), name).unwrap()
}

/// 100 layers of ten parallel damped Hill cells in series: 1,000 cells, 99 inner masses.
fn big_linear() -> String {
    let layers = 100;
    let front = vec!["3FF"; layers].join(" | ");
    let back = vec!["10"; layers].join(" | ");
    format!(
        "cell DampedHill {{
            param kpe = 20.0; param kse = 386.52; param kae = 1000.0; param bde = 500.0;
            input theta;
            state w = 0.0;
            let ext = xR - xL;
            force = kpe*ext + kae*w + theta;
            der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL);
        }}
        array Big {{
            cell = DampedHill;
            mass = 0.01583;
            fingerprint = [# | {front} ; {back} | #];
            group odd = [1..500];
            group even = [501..1000] gain 2.0;
        }}"
    )
}

/// The thesis's topology with cells that are nonlinear in position, state and time.
const NONLINEAR: &str = "
cell Nl {
    param k = 20.0; param knl = 5e3; param kse = 386.52; param bde = 500.0;
    input theta;
    state w = 0.1;
    let ext = xR - xL;
    force = k*ext + knl*ext^3 + 1000*w + theta;
    der(w) = kse/bde*ext - 2.77*w - theta/bde + (vR - vL) + 0.1*sin(w) + 0.01*tanh(t)
             + if(ext > 0, 0.01*ext^2, 0);
}
array Nonlinear {
    cell = Nl;
    mass = 0.01583;
    fingerprint = [# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #];
    group g1 = [1..3] gain 2.0;
    group g2 = [4..6];
}
";

/// One signal of each kind on the control inputs, cycling; the end inputs stay 0.
fn drive(ss: &StateSpace) -> Drive {
    let kinds = [
        Signal::parse("step(0.001, 1)").unwrap(),
        Signal::parse("ramp(0, 0.01, 2)").unwrap(),
        Signal::parse("pulse(0.004, 0.002, 1, 0.001)").unwrap(),
        Signal::parse("sine(0.5, 50, 0.3, 0.1)").unwrap(),
        Signal::parse("sma(1, 0, 0.02)").unwrap(),
        table("t,u\n0,0\n0.005,1\n0.01,-1\n", 1).unwrap(),
        Signal::parse("broadcast(0.5, 1000, 7)").unwrap(),
    ];
    let first = ss.inputs.len() - ss.n_controls;
    let signals = (0..ss.inputs.len())
        .map(|k| (k >= first).then(|| kinds[k % kinds.len()].clone().with_stream(k as u64)))
        .collect();
    Drive { signals }
}

/// Counts for one model: (derivatives+outputs, rk4, trapezoid, dopri5).
fn measure(ss: &StateSpace, steps: usize, dt: f64) -> [Option<usize>; 4] {
    let mut model = SparseModel::new(ss);
    let mut drive = drive(ss);
    let (n, m, p) = (model.n_states(), model.n_inputs(), model.n_outputs());
    let mut x = vec![0.0; n];
    model.initial_state(&mut x);
    let mut dx = vec![0.0; n];
    let mut u = vec![0.0; m];
    let mut y = vec![0.0; p];
    let mut rk4 = Rk4::new(n, m);
    let trap = Trapezoid::new(&model, dt);
    let mut dopri = Dopri5::new(n, m, 1e-6, 1e-9);
    let mut sink = 0.0;

    let evals = allocations(|| {
        for k in 0..steps {
            let t = k as f64 * dt;
            cellarray::integrate::Inputs::eval(&mut drive, t, &mut u);
            model.derivatives(t, &x, &u, &mut dx);
            model.outputs(t, &x, &u, &mut y);
            sink += dx[k % n] + y[k % p];
        }
    });
    let x_start = x.clone();
    let rk = allocations(|| {
        for k in 0..steps {
            rk4.step(&mut model, &mut drive, k as f64 * dt, &mut x, dt);
        }
    });
    assert!(x.iter().all(|v| v.is_finite()), "rk4 stayed finite");
    assert_ne!(x, x_start, "rk4 moved the state");
    let tr = match trap {
        Ok(mut trap) => {
            model.initial_state(&mut x);
            Some(allocations(|| {
                for k in 0..steps {
                    trap.step(&mut drive, k as f64 * dt, &mut x);
                }
            }))
        }
        Err(e) => {
            // a nonlinear model: the Newton trapezoid, after one warm-up step (the first
            // numeric factorisation sizes the LU's storage)
            assert!(!model.is_linear());
            assert_eq!(e, TrapezoidError::Nonlinear);
            let mut newton = NewtonTrapezoid::new(&model).expect("Newton trapezoid");
            model.initial_state(&mut x);
            newton
                .step(&mut model, &mut drive, 0.0, dt, &mut x)
                .expect("Newton step");
            let count = allocations(|| {
                for k in 1..steps {
                    newton
                        .step(&mut model, &mut drive, k as f64 * dt, dt, &mut x)
                        .expect("Newton step");
                }
            });
            assert!(x.iter().all(|v| v.is_finite()), "Newton stayed finite");
            assert!(newton.stats.jacobians >= steps, "a Jacobian each step");
            Some(count)
        }
    };
    model.initial_state(&mut x);
    let mut samples = 0usize;
    let dp = allocations(|| {
        let mut sample =
            |_: &mut dyn Model, _: &mut dyn cellarray::integrate::Inputs, t: f64, xs: &[f64]| {
                samples += 1;
                sink += t + xs[0];
                true
            };
        let reached = dopri.solve(
            &mut model,
            &mut drive,
            0.0,
            steps as f64 * dt,
            dt,
            &mut x,
            &mut sample,
        );
        sink += reached;
    });
    assert!(
        samples > steps / 2 && dopri.stats.accepted > 0,
        "dopri5 ran"
    );
    assert!(sink.is_finite());
    [Some(evals), Some(rk), tr, Some(dp)]
}

#[test]
fn stepping_allocates_nothing() {
    counting_alloc::assert_counting();
    let big = stamp(&big_linear(), "Big");
    assert_eq!(big.states.len(), 2 * 99 + 1000);
    assert!(big.nonlinear.is_empty());
    let nl = stamp(NONLINEAR, "Nonlinear");
    assert!(
        !nl.nonlinear.is_empty(),
        "the Nl cell keeps nonlinear remainders"
    );

    let names = [
        "derivatives/outputs",
        "Rk4::step",
        "Trapezoid::step (Newton when nonlinear)",
        "Dopri5::solve",
    ];
    let mut report = Vec::new();
    // the reflex-controlled muscle pair: remainders and two delay lines (histories fill up)
    let reflex = {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/reflex_rod.cell");
        let c = cellc::compile_file(&path);
        assert!(!c.has_errors(), "{}", c.render(false));
        cellc::stamp::stamp(&c.module.unwrap(), "ReflexRod").unwrap()
    };
    assert_eq!(reflex.delays.len(), 2);
    let arm = testkit::arm::arm();
    assert!(!arm.mechanism.is_empty());
    for (what, ss, steps) in [
        ("1000-cell linear", &big, 50),
        ("nonlinear", &nl, 500),
        ("delays", &reflex, 500),
        ("mechanism", &arm, 500),
    ] {
        let counts = measure(ss, steps, 1e-5);
        for (name, count) in names.iter().zip(counts) {
            if let Some(c) = count {
                report.push(format!("{what}: {name} × {steps}: {c} allocations"));
            }
        }
        for (name, count) in names.iter().zip(counts) {
            assert!(
                count.unwrap_or(0) == 0,
                "{what}: {name} allocated {} times in {steps} steps:\n{}",
                count.unwrap_or(0),
                report.join("\n")
            );
        }
    }
    // the symbolic tangents of forward sensitivities: tunable stiffness, mass and load
    let tuned = {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/tunable.cell");
        let c = cellc::compile_file(&path);
        assert!(!c.has_errors(), "{}", c.render(false));
        cellc::stamp::stamp(&c.module.unwrap(), "TunedBench").unwrap()
    };
    let mut model = SparseModel::new(&tuned);
    let (n, m, np) = (model.n_states(), model.n_outputs(), model.params().len());
    let mut x = vec![0.0; n];
    model.initial_state(&mut x);
    let (s, u) = (vec![0.1; n], vec![0.5; model.n_inputs()]);
    let (mut dx, mut dy) = (vec![0.0; n], vec![0.0; m]);
    let c = allocations(|| {
        for step in 0..100 {
            model.prepare_tangents(step as f64 * 1e-3, &x, &u);
            model.prepared_derivatives(&mut dx);
            model.prepared_outputs(&x, &u, &mut dy);
            for j in 0..np {
                model.tangent_derivatives(
                    Direction {
                        states: &s,
                        param: Some(j),
                        delayed: &[],
                    },
                    &mut dx,
                );
                model.tangent_outputs(
                    Direction {
                        states: &s,
                        param: Some(j),
                        delayed: &[],
                    },
                    &mut dy,
                );
            }
        }
    });
    report.push(format!(
        "tangents: prepare + {np} directions × 100: {c} allocations"
    ));
    assert_eq!(c, 0, "the tangents allocated:\n{}", report.join("\n"));
    assert!(dx.iter().chain(&dy).all(|v| v.is_finite()) && dx.iter().any(|v| *v != 0.0));
    // the counter counts: a vector allocates once
    let c = allocations(|| {
        let v = std::hint::black_box(vec![1.0f64; 10]);
        drop(v);
    });
    assert_eq!(c, 1);
    println!("{}", report.join("\n"));
}
