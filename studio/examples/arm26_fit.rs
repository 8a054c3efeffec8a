//! The arm's schedule fitted to a trajectory, as the Haeufle et al. supplement found its
//! Table 6 (by a pattern search on the squared difference between simulated and measured
//! trajectories): with no measured trajectory at hand, movement 1→4 is simulated with
//! Table 6's values, its shoulder and elbow angles sampled every 10 ms with seeded noise
//! (0.2°), and the second EP's angles, both later EPs' co-contraction levels, both switching
//! times and kp are fitted from perturbed starts by `control::ep_fit::fit_schedule`
//! (Nelder–Mead). Prints the README's table (Markdown) and the search's counts.
//!
//! `cargo run --release -p cellarray-studio --example arm26_fit [MAX_ITERATIONS] [SEED]`

use rand::{rngs::StdRng, RngExt, SeedableRng};

use cellarray_studio::control::ep_control::{commands, movement, Ep};
use cellarray_studio::control::ep_fit::{fit_schedule, Knob, Knobbed, Target};
use cellarray_studio::control::fit_solve::Limits;

#[path = "arm26/tables.rs"]
#[allow(dead_code)]
mod tables;

use tables::{MUSCLES, TABLE6};

const DT: f64 = 1e-3;
/// Seconds simulated after the last switch.
const SETTLE: f64 = 0.5;
const SIGMA_DEG: f64 = 0.2;

fn normal(rng: &mut StdRng) -> f64 {
    let (a, b): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
}

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let max_iterations: usize = args
        .next()
        .map_or(Ok(20), |a| a.parse())
        .map_err(|e| format!("{e}"))?;
    let seed: u64 = args
        .next()
        .map_or(Ok(1), |a| a.parse())
        .map_err(|e| format!("{e}"))?;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/arm26.cell");
    let c = cellc::compile_file(&path);
    if c.has_errors() {
        return Err(c.render(false));
    }
    let ss = cellc::stamp::stamp(c.module.as_ref().unwrap(), "Arm26").map_err(|e| e.to_string())?;
    let muscles: Vec<String> = MUSCLES.map(String::from).to_vec();
    let (name, kp, table) = TABLE6[0];
    let eps: Vec<Ep> = table
        .iter()
        .map(|&(psi, phi, u_des, t)| Ep {
            posture: vec![
                ("psi".into(), psi.to_radians()),
                ("phi".into(), phi.to_radians()),
            ],
            u_des,
            t,
        })
        .collect();
    let t_end = table[2].3 + SETTLE;
    // the synthetic measurement: Table 6's movement, every 10 ms, with noise
    let cmds = commands(&ss, &muscles, &eps, &ss.param_defaults()).map_err(|e| e.to_string())?;
    let traj =
        movement(&ss, &cmds, &[("kp".into(), kp)], t_end, DT, 10).map_err(|e| e.to_string())?;
    let states = vec!["psi.q".to_string(), "phi.q".to_string()];
    let index: Vec<usize> = states
        .iter()
        .map(|s| {
            ss.states
                .iter()
                .position(|n| n == s)
                .ok_or(format!("no state {s}"))
        })
        .collect::<Result<_, _>>()?;
    let sigma = SIGMA_DEG.to_radians();
    let mut rng = StdRng::seed_from_u64(seed);
    let target = Target {
        states,
        t: traj.iter().skip(1).map(|s| s.0).collect(),
        values: traj
            .iter()
            .skip(1)
            .map(|(_, x)| {
                index
                    .iter()
                    .map(|&i| x[i] + sigma * normal(&mut rng))
                    .collect()
            })
            .collect(),
        sigma,
    };
    let deg = |d: f64| d.to_radians();
    let (psi2, phi2) = (table[1].0, table[1].1);
    // (knob, Table 6's value, start, lo, hi, shown in degrees)
    let plan = [
        (
            Knob::Angle { ep: 1, coord: 0 },
            "ψ of EP 2 (°)",
            deg(psi2),
            deg(psi2 + 3.0),
            deg(psi2 - 10.0),
            deg(psi2 + 10.0),
            true,
        ),
        (
            Knob::Angle { ep: 1, coord: 1 },
            "φ of EP 2 (°)",
            deg(phi2),
            deg(phi2 - 3.0),
            deg(phi2 - 10.0),
            deg(phi2 + 10.0),
            true,
        ),
        (
            Knob::CoContraction { ep: 1 },
            "co-contraction of EP 2",
            table[1].2,
            1.3 * table[1].2,
            0.01,
            0.6,
            false,
        ),
        (
            Knob::CoContraction { ep: 2 },
            "co-contraction of EP 3",
            table[2].2,
            0.8 * table[2].2,
            0.01,
            0.6,
            false,
        ),
        (
            Knob::Switch { ep: 1 },
            "switching time to EP 2 (s)",
            table[1].3,
            table[1].3 + 0.03,
            0.25,
            0.46,
            false,
        ),
        (
            Knob::Switch { ep: 2 },
            "switching time to EP 3 (s)",
            table[2].3,
            table[2].3 - 0.03,
            0.47,
            0.67,
            false,
        ),
        (Knob::Kp, "kp", kp, 1.5 * kp, 0.0, 1.0, false),
    ];
    let vars: Vec<Knobbed> = plan
        .iter()
        .map(|&(knob, _, _, start, lo, hi, _)| Knobbed {
            knob,
            start,
            lo,
            hi,
        })
        .collect();
    let clock = std::time::Instant::now();
    let mut watch = |i: usize, cost: f64| {
        if i.is_multiple_of(20) {
            eprintln!(
                "iteration {i}: cost {cost:.4e} ({:.0} s)",
                clock.elapsed().as_secs_f64()
            );
        }
        true
    };
    let limits = Limits {
        max_iterations,
        ..Limits::default()
    };
    let fit = fit_schedule(
        &ss,
        &muscles,
        &eps,
        kp,
        &vars,
        &target,
        (t_end, DT),
        limits,
        &mut watch,
    )?;
    println!(
        "Movement {name}: {} samples of ψ and φ (every 10 ms, noise {SIGMA_DEG}°), seed {seed}\n",
        target.t.len()
    );
    println!("| variable | Table 6 | start | fitted | fitted − Table 6 |");
    println!("|---|---:|---:|---:|---:|");
    for ((_, what, truth, start, _, _, degrees), v) in plan.iter().zip(&fit.values) {
        let show = |x: f64| if *degrees { x.to_degrees() } else { x };
        println!(
            "| {what} | {:.4} | {:.4} | {:.4} | {:+.4} |",
            show(*truth),
            show(*start),
            show(*v),
            show(*v) - show(*truth)
        );
    }
    println!(
        "\nRMS of the angle residuals {:.3}° (noise {SIGMA_DEG}°); {} Nelder–Mead iterations ({:?}), {} movements ({} not trimmable), {:.0} s",
        fit.rms.to_degrees(),
        fit.iterations,
        fit.end,
        fit.runs,
        fit.failed,
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}
