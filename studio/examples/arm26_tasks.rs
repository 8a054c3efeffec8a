//! The supplement's point-to-point experiments on the arm, in full: every movement of its
//! Table 6 with seven repetitions each (the runners in `arm26/tasks.rs`, the supplement's
//! tables in `arm26/tables.rs`), the final posture errors as a Markdown table on stdout,
//! `DIR/movements.csv` with every run's final posture, and `DIR/<movement>.svg` with ψ(t)
//! and φ(t) of the repetitions overlaid.
//!
//! `cargo run --release -p cellarray-studio --example arm26_tasks -- DIR [SEED]`
#![allow(clippy::disallowed_methods)] // an example writes its own outputs

use std::fmt::Write as _;

use plotters::prelude::*;

use cellarray::mc::Estimator;
use cellarray_studio::control::hierarchy::{study, Estimate, Series, Study};

#[path = "arm26/tables.rs"]
mod tables;
#[path = "arm26/tasks.rs"]
mod tasks;

use tables::TABLE6;
use tasks::{all_runs, levels, movement_series, rod, rod_series, world, Rod, Run};

/// One run to plot: whether it is drawn bold, and its samples `(t, value per panel)`.
type Line = (bool, Vec<(f64, Vec<f64>)>);

/// Stacked panels over time, one per `(caption, y label)`.
fn panels(path: &std::path::Path, titles: &[(String, &str)], runs: &[Line]) -> Result<(), String> {
    let root = SVGBackend::new(path, (900, 300 * titles.len() as u32 + 100)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((titles.len(), 1));
    let t_end = runs
        .iter()
        .filter_map(|r| r.1.last().map(|p| p.0))
        .fold(0.0, f64::max);
    for (k, (area, (caption, label))) in areas.iter().zip(titles).enumerate() {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, r) in runs {
            for p in r {
                lo = lo.min(p.1[k]);
                hi = hi.max(p.1[k]);
            }
        }
        let pad = ((hi - lo) * 0.05).max(0.1);
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t, s")
            .y_desc(*label)
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (bold, r)) in runs.iter().enumerate() {
            let style = if *bold {
                BLACK.stroke_width(3)
            } else {
                Palette99::pick(i).stroke_width(1)
            };
            chart
                .draw_series(LineSeries::new(r.iter().map(|p| (p.0, p.1[k])), style))
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

fn plot(path: &std::path::Path, name: &str, runs: &[&Run]) -> Result<(), String> {
    let titles: Vec<(String, &str)> = ["ψ (shoulder), °", "φ (elbow), °"]
        .iter()
        .map(|l| {
            (
                format!("movement {name}: {l} (repetition 0 as printed, bold)"),
                *l,
            )
        })
        .collect();
    let series: Vec<Line> = runs
        .iter()
        .map(|r| {
            let s = r.trajectory.iter().map(|p| (p.0, vec![p.1, p.2])).collect();
            (r.repetition == 0, s)
        })
        .collect();
    panels(path, &titles, &series)
}

fn plot_rod(path: &std::path::Path, r: &Rod) -> Result<(), String> {
    let titles: Vec<(String, &str)> = ["rod deflection, mm", "ψ (shoulder), °", "φ (elbow), °"]
        .iter()
        .map(|l| {
            let c = format!(
                "vibrating rod: {l} (CPG on for t < 4 s; bold: at {:.2} Hz)",
                r.f_arm
            );
            (c, *l)
        })
        .collect();
    let series: Vec<Line> = r
        .runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let s = run
                .trajectory
                .iter()
                .map(|p| (p.0, vec![p.1, p.2, p.3]))
                .collect();
            (i == 0, s)
        })
        .collect();
    panels(path, &titles, &series)
}

fn cell(e: &Estimate) -> String {
    format!(
        "{:.3} ± {:.3}{}",
        e.mean,
        e.sd,
        if e.meaningful { "" } else { " †" }
    )
}

fn print_study(task: &str, period_ms: f64, st: &Study) {
    let est = match st.estimator {
        Estimator::Binning { bins } => format!("binning, {bins} bins"),
        Estimator::Knn { k, .. } => format!("kNN, k = {k}"),
    };
    println!();
    println!(
        "{task}, {est}, lag {} ms: bound I(W'; W) = {} bits ({} samples per run)",
        st.lag as f64 * period_ms,
        cell(&st.bound),
        st.bound.samples
    );
    println!();
    println!("| level | MC_W^sel | with all below | with all above |");
    println!("|---|---:|---:|---:|");
    for (name, [sel, below, above]) in &st.levels {
        println!(
            "| {name} | {} | {} | {} |",
            cell(sel),
            cell(below),
            cell(above)
        );
    }
    let reasons: Vec<&String> = std::iter::once(&st.bound)
        .chain(st.levels.iter().flat_map(|l| l.1.iter()))
        .filter_map(|e| e.reason.as_ref())
        .collect();
    if let Some(r) = reasons.first() {
        println!();
        println!("† not meaningful by the rule, e.g. {r}");
    }
    if !st.constant.is_empty() {
        println!(
            "constant in some run (its MC is the bound): {}",
            st.constant.join(", ")
        );
    }
    // the document's claim, at face value: MC_W^sel highest at the highest level
    let sel: Vec<f64> = st.levels.iter().map(|l| l.1[0].mean).collect();
    let top = sel.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    println!(
        "MC_W^sel highest at the highest level: {}",
        if sel.last() == Some(&top) {
            "yes"
        } else {
            "no"
        }
    );
}

fn plot_mc(path: &std::path::Path, task: &str, st: &Study) -> Result<(), String> {
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let n = st.levels.len();
    let lo = st
        .levels
        .iter()
        .map(|l| (l.1[0].mean - l.1[0].sd).max(1e-3))
        .fold(st.bound.mean, f64::min)
        .max(1e-3)
        / 2.0;
    let hi = st
        .levels
        .iter()
        .map(|l| l.1[0].mean + l.1[0].sd)
        .fold(st.bound.mean, f64::max)
        * 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{task}: MC_W^sel per level, bits (log scale; line: the bound I(W'; W))"),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..n as f64, (lo..hi).log_scale())
        .map_err(|e| e.to_string())?;
    let names: Vec<String> = st.levels.iter().map(|l| l.0.clone()).collect();
    chart
        .configure_mesh()
        .x_labels(n * 2 + 1)
        .x_label_formatter(&|x| {
            let k = (x - 0.5).round();
            if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
                names[k as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc("bits")
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, (_, [sel, _, _])) in st.levels.iter().enumerate() {
        let x0 = k as f64 + 0.2;
        let x1 = k as f64 + 0.8;
        let top = sel.mean.max(lo);
        let color = if sel.meaningful {
            BLUE.mix(0.6)
        } else {
            RGBColor(160, 160, 160).mix(0.8)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x0, lo), (x1, top)],
                color.filled(),
            )))
            .map_err(|e| e.to_string())?;
        let xm = k as f64 + 0.5;
        let (a, b) = ((sel.mean - sel.sd).max(lo), sel.mean + sel.sd);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(xm, a), (xm, b)],
                BLACK.stroke_width(2),
            )))
            .map_err(|e| e.to_string())?;
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, st.bound.mean), (n as f64, st.bound.mean)],
            RED.stroke_width(2),
        )))
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// The hierarchy study of one task: tables for both estimators at both lags, and the plot
/// of the binned estimate at the longer lag as `DIR/mc_<key>.svg`.
fn hierarchy(
    dir: &std::path::Path,
    (task, key): (&str, &str),
    runs: &[Series],
    rod: bool,
    period_ms: f64,
    lags: [usize; 2],
) -> Result<(), String> {
    let w = world(rod);
    let lv = levels();
    for est in [
        Estimator::Binning { bins: 4 },
        Estimator::Knn { k: 4, bins: 4 },
    ] {
        for lag in lags {
            let st = study(runs, &w, &lv, lag, est).map_err(|e| e.to_string())?;
            print_study(task, period_ms, &st);
            if matches!(est, Estimator::Binning { .. }) && lag == lags[1] {
                let title = format!(
                    "{task}, binning (4 bins), lag {} ms",
                    lag as f64 * period_ms
                );
                plot_mc(&dir.join(format!("mc_{key}.svg")), &title, &st)?;
            }
        }
    }
    Ok(())
}

/// When a run comes within 1° of EP 3 for good, as table text.
fn within_text(r: &Run) -> String {
    r.time_within(1.0)
        .map_or("not within 1°".to_string(), |t| format!("{t:.2} s"))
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
    let mut csv = String::from(
        "movement,repetition,psi_target,phi_target,psi_error,phi_error,time_within_1deg\n",
    );
    for r in &runs {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            r.movement,
            r.repetition,
            r.eps[2].0,
            r.eps[2].1,
            r.final_error.0,
            r.final_error.1,
            r.time_within(1.0).map_or(String::new(), |t| t.to_string())
        );
    }
    std::fs::write(dir.join("movements.csv"), csv).map_err(|e| e.to_string())?;
    println!("| movement | kp | final error ψ, φ (as printed) | within 1° after the last switch | repetitions within 1° of EP 3 | largest error of a repetition |");
    println!("|---|---:|---:|---:|---:|---:|");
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
            "| {name} | {kp} | {:+.2}°, {:+.2}° | {} | {within} of {} | {worst:.2}° |",
            printed.0,
            printed.1,
            within_text(mine[0]),
            reps.len()
        );
    }
    println!();
    println!("Repetitions (the main movement: Table 2's rows; the others: seeded draws):");
    println!();
    println!("| movement | repetition | EP 3 ψ, φ | final error ψ, φ | within 1° after the last switch |");
    println!("|---|---:|---:|---:|---:|");
    for r in runs.iter().filter(|r| r.repetition > 0) {
        println!(
            "| {} | {} | {:.1}°, {:.1}° | {:+.2}°, {:+.2}° | {} |",
            r.movement,
            r.repetition,
            r.eps[2].0,
            r.eps[2].1,
            r.final_error.0,
            r.final_error.1,
            within_text(r)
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
    println!();
    println!("## Morphological computation across the hierarchy");
    let mv = movement_series(&ss, 7)?;
    hierarchy(
        &dir,
        ("movement 1->4", "movement_1_to_4"),
        &mv,
        false,
        1.0,
        [1, 10],
    )?;
    let freqs: Vec<f64> = r.runs.iter().map(|x| x.f).collect();
    let rs = rod_series(&ss_rod, &freqs, 6.0, 5)?;
    hierarchy(&dir, ("rod", "rod"), &rs, true, 5.0, [1, 4])?;
    eprintln!(
        "{} runs in {:.1} s; CSV and plots in {}",
        runs.len(),
        t0.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}
