//! The supplement's point-to-point experiments on the arm, in full: every movement of its
//! Table 6 with seven repetitions each (see `cellarray_studio::arm26_tasks`), the final
//! posture errors as a Markdown table on stdout, `DIR/movements.csv` with every run's final
//! posture, and `DIR/<movement>.svg` with ψ(t) and φ(t) of the repetitions overlaid.
//!
//! `cargo run --release -p cellarray-studio --example arm26_tasks -- DIR [SEED]`

use std::fmt::Write as _;

use plotters::prelude::*;

use cellarray_studio::arm26_tasks::{all_runs, rod, Rod, Run, TABLE6};

fn plot(path: &std::path::Path, name: &str, runs: &[&Run]) -> Result<(), String> {
    let root = SVGBackend::new(path, (900, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((2, 1));
    let t_end = runs
        .iter()
        .filter_map(|r| r.trajectory.last().map(|p| p.0))
        .fold(0.0, f64::max);
    for (k, (panel, label)) in panels
        .iter()
        .zip(["ψ (shoulder), °", "φ (elbow), °"])
        .enumerate()
    {
        let value = |p: &(f64, f64, f64)| if k == 0 { p.1 } else { p.2 };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in runs {
            for p in &r.trajectory {
                lo = lo.min(value(p));
                hi = hi.max(value(p));
            }
        }
        let pad = ((hi - lo) * 0.05).max(1.0);
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("movement {name}: {label} (repetition 0 as printed, bold)"),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t, s")
            .y_desc(label)
            .draw()
            .map_err(|e| e.to_string())?;
        for r in runs {
            let style = if r.repetition == 0 {
                BLACK.stroke_width(3)
            } else {
                Palette99::pick(r.repetition).stroke_width(1)
            };
            chart
                .draw_series(LineSeries::new(
                    r.trajectory.iter().map(|p| (p.0, value(p))),
                    style,
                ))
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

fn plot_rod(path: &std::path::Path, r: &Rod) -> Result<(), String> {
    let root = SVGBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((3, 1));
    let t_end = r.runs[0].trajectory.last().map_or(1.0, |p| p.0);
    let labels = ["rod deflection, mm", "ψ (shoulder), °", "φ (elbow), °"];
    for (k, (panel, label)) in panels.iter().zip(labels).enumerate() {
        let value = |p: &(f64, f64, f64, f64)| [p.1, p.2, p.3][k];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for run in &r.runs {
            for p in &run.trajectory {
                lo = lo.min(value(p));
                hi = hi.max(value(p));
            }
        }
        let pad = ((hi - lo) * 0.05).max(0.1);
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!(
                    "vibrating rod: {label} (CPG on for t < 4 s; bold: at {:.2} Hz)",
                    r.f_arm
                ),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t, s")
            .y_desc(label)
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, run) in r.runs.iter().enumerate() {
            let style = if i == 0 {
                BLACK.stroke_width(2)
            } else {
                Palette99::pick(i).stroke_width(1)
            };
            chart
                .draw_series(LineSeries::new(
                    run.trajectory.iter().map(|p| (p.0, value(p))),
                    style,
                ))
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().ok_or("usage: arm26_tasks DIR [SEED]")?);
    let seed: u64 = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|_| format!("SEED `{s}` is not a whole number"))?,
        None => 2026,
    };
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let c = cellc::compile_file(&root.join("examples/arm26.cell"));
    let module = c.module.ok_or("examples/arm26.cell does not compile")?;
    let ss = cellc::stamp::stamp(&module, "Arm26").map_err(|e| e.to_string())?;
    let t0 = std::time::Instant::now();
    let runs = all_runs(&ss, 7, seed)?;
    let mut csv = String::from("movement,repetition,psi_target,phi_target,psi_error,phi_error\n");
    for r in &runs {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            r.movement, r.repetition, r.eps[2].0, r.eps[2].1, r.final_error.0, r.final_error.1
        );
    }
    std::fs::write(dir.join("movements.csv"), csv).map_err(|e| e.to_string())?;
    println!("| movement | kp | final error ψ, φ (as printed) | repetitions within 1° of EP 3 | largest error of a repetition |");
    println!("|---|---:|---:|---:|---:|");
    for (name, kp, _) in TABLE6 {
        let mine: Vec<&Run> = runs.iter().filter(|r| r.movement == name).collect();
        plot(
            &dir.join(format!("{}.svg", name.replace("->", "_to_"))),
            name,
            &mine,
        )?;
        let printed = mine[0].final_error;
        let reps = &mine[1..];
        let within = reps
            .iter()
            .filter(|r| r.final_error.0.abs().max(r.final_error.1.abs()) < 1.0)
            .count();
        let worst = reps
            .iter()
            .map(|r| r.final_error.0.abs().max(r.final_error.1.abs()))
            .fold(0.0, f64::max);
        println!(
            "| {name} | {kp} | {:+.2}°, {:+.2}° | {within} of {} | {worst:.2}° |",
            printed.0,
            printed.1,
            reps.len()
        );
    }
    let ss_rod = cellc::stamp::stamp(&module, "Arm26Rod").map_err(|e| e.to_string())?;
    let r = rod(&ss_rod, 7, seed, 6.0)?;
    plot_rod(&dir.join("rod.svg"), &r)?;
    println!();
    println!(
        "Rod: alone {:.3} Hz; on the arm (linearisation at the EP, kp 0.27) {:.3} Hz, damping ratio {:.3}",
        r.f_alone, r.f_arm, r.damping
    );
    println!();
    println!(
        "| repetition | CPG frequency | rod amplitude 2–4 s | rod amplitude 5–6 s (CPG off) |"
    );
    println!("|---:|---:|---:|---:|");
    for (i, run) in r.runs.iter().enumerate() {
        println!(
            "| {i} | {:.3} Hz | {:.2} mm | {:.2} mm |",
            run.f,
            run.amplitude(2.0, 4.0),
            run.amplitude(5.0, 6.0)
        );
    }
    eprintln!(
        "{} runs in {:.1} s; CSV and plots in {}",
        runs.len(),
        t0.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}
