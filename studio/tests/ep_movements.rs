//! The equilibrium-point controller on the arm, reduced from the full experiment
//! (`cargo run --release -p cellarray-studio --example arm26_tasks -- DIR`): the supplement's
//! four point-to-point movements as printed (Table 6), each from rest at its first EP, all
//! end within 1° of EP 3 0.5 s after the last switch — the document's headline result, which
//! the continuous muscle paths (the wrapping rule's joint side taken in the zero
//! configuration) make hold; and the seven repetitions of the main movement take Table 2's
//! angles (checked for one of them here).

use cellarray::StateSpace;

// the supplement's data and the experiment runners, as the example has them
#[path = "../examples/arm26/tables.rs"]
#[allow(dead_code)]
mod tables;
#[path = "../examples/arm26/tasks.rs"]
#[allow(dead_code)]
mod tasks;

use tables::{TABLE2, TABLE6};
use tasks::{run, table2_spread};

fn arm26() -> StateSpace {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let c = cellc::compile_file(&root.join("examples/arm26.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap()
}

#[test]
fn the_four_movements_end_where_the_readme_says() {
    let ss = arm26();
    for m in &TABLE6 {
        let r = run(&ss, m, 0, m.2.map(|e| (e.0, e.1))).unwrap();
        let (t_end, psi, _) = *r.trajectory.last().unwrap();
        assert!((t_end - (m.2[2].3 + 0.5)).abs() < 1e-9);
        let err = r.final_error.0.abs().max(r.final_error.1.abs());
        // the trajectory starts at rest at EP 1
        let first = r.trajectory[0];
        assert!((first.1 - m.2[0].0).abs() < 1e-9 && (first.2 - m.2[0].1).abs() < 1e-9);
        assert!(err < 1.0, "{}: final error {:?}°", m.0, r.final_error);
        let settled = r.time_within(1.0).expect("within 1° at the end");
        assert!(settled > 0.0 && settled < 0.5, "{}: {settled} s", m.0);
        // and it moved: EP 3 is several degrees from EP 1 in every movement
        let travel = (m.2[2].0 - m.2[0].0).abs().max((m.2[2].1 - m.2[0].1).abs());
        assert!(travel > 5.0, "{}", m.0);
        assert!(
            (psi - m.2[2].0).abs() < 1.0,
            "{}: ends at ψ = {psi}°, EP 3 at {}°",
            m.0,
            m.2[2].0
        );
    }
}

#[test]
fn a_repetition_of_the_main_movement_uses_table2_and_the_spread_is_table2s() {
    let ss = arm26();
    let r = run(&ss, &TABLE6[0], 4, TABLE2[3]).unwrap();
    assert_eq!(r.eps, TABLE2[3]);
    assert!((r.trajectory[0].1 - 76.44).abs() < 1e-9);
    // the spread of the initial shoulder angle, by hand: sample SD 1.637°
    let sd = table2_spread()[0].0;
    assert!((sd - 1.637037).abs() < 1e-5, "{sd}");
}

/// The vibrating rod on the arm, reduced (1.5 s, no repetitions): the linearisation at the
/// EP puts the rod's mode on the arm just below its own 5.04 Hz and lightly damped, and the
/// CPG at that frequency builds the rod's swing to several centimetres within 1.5 s while the
/// arm stays within a few degrees of its EP.
#[test]
fn the_cpg_at_the_rods_resonance_on_the_arm_sets_it_swinging() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let c = cellc::compile_file(&root.join("examples/arm26.cell"));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Arm26Rod").unwrap();
    let r = tasks::rod(&ss, 0, 1, 1.5).unwrap();
    assert!((r.f_alone - 5.037).abs() < 1e-3, "{}", r.f_alone);
    assert!(r.f_arm > 4.8 && r.f_arm < r.f_alone, "{}", r.f_arm);
    assert!(r.damping > 0.0 && r.damping < 0.1, "{}", r.damping);
    let run = &r.runs[0];
    assert!(
        run.amplitude(1.0, 1.5) > 40.0,
        "{}",
        run.amplitude(1.0, 1.5)
    );
    assert!(run.amplitude(1.0, 1.5) > 1.2 * run.amplitude(0.0, 0.5));
    for p in &run.trajectory {
        assert!(
            (p.2 - 76.4).abs() < 5.0 && (p.3 - 61.1).abs() < 8.0,
            "{p:?}"
        );
    }
}
