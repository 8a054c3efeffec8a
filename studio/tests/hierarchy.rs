//! Morphological computation across a control hierarchy: a synthetic world whose next state
//! one level fully determines (its MC_W^sel near zero, the bound I(W'; W) where the action
//! says nothing), a constant level reported and equal to the bound, the rule's verdicts; and
//! the arm's main movement, reduced to two runs, where (as the README states) binning with
//! 4 bins passes the rule and puts MC_W^sel highest at the EP-command level.

use cellarray::mc::Estimator;
use cellarray_studio::control::hierarchy::{study, Series};

// the arm's experiment runners and the supplement's data, as the `arm26_tasks` example has them
#[path = "../examples/arm26/tables.rs"]
#[allow(dead_code)]
mod tables;
#[path = "../examples/arm26/tasks.rs"]
#[allow(dead_code)]
mod tasks;

/// W is a slow random walk; level `low` is W's next step itself (it determines W'), level
/// `mid` is noise, level `top` is constant.
fn synthetic(seed: u64, n: usize) -> Series {
    let mut z = seed;
    let mut uniform = move || {
        z = z
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (z >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut w = vec![0.0f64; n];
    let mut step = vec![0.0f64; n];
    for i in 1..n {
        step[i - 1] = uniform() - 0.5;
        w[i] = 0.9 * w[i - 1] + step[i - 1];
    }
    // the action at i that moves W from i to i + 1
    let low: Vec<f64> = (0..n).map(|i| w[(i + 1).min(n - 1)]).collect();
    let mid: Vec<f64> = (0..n).map(|_| uniform()).collect();
    Series {
        names: ["w", "low", "mid", "top"].map(String::from).to_vec(),
        columns: vec![w, low, mid, vec![1.0; n]],
    }
}

#[test]
fn a_level_that_determines_the_next_state_leaves_nothing_to_the_body() {
    let runs: Vec<Series> = (0..3).map(|s| synthetic(s + 1, 2000)).collect();
    let levels = vec![
        ("low".to_string(), vec!["low".to_string()]),
        ("mid".to_string(), vec!["mid".to_string()]),
        ("top".to_string(), vec!["top".to_string()]),
    ];
    let w = vec!["w".to_string()];
    for est in [
        Estimator::Binning { bins: 8 },
        Estimator::Knn { k: 4, bins: 8 },
    ] {
        let st = study(&runs, &w, &levels, 1, est).unwrap();
        let [low, _, _] = &st.levels[0].1;
        let [mid, _, _] = &st.levels[1].1;
        let [top, _, _] = &st.levels[2].1;
        assert!(st.bound.mean > 0.5, "{est:?}: {:?}", st.bound);
        assert!(low.mean < 0.25 * st.bound.mean, "{est:?}: {low:?}");
        // noise and a constant say nothing: their MC is (near) the bound
        assert!((top.mean - st.bound.mean).abs() < 1e-9, "{est:?}: {top:?}");
        assert!(
            mid.mean > 0.6 * st.bound.mean,
            "{est:?}: {mid:?} vs {:?}",
            st.bound
        );
        assert_eq!(st.constant, vec!["top".to_string()]);
        // accumulated with all below includes `low` at every level
        for (_, [_, below, _]) in &st.levels {
            assert!(below.mean < 0.5 * st.bound.mean, "{est:?}: {below:?}");
        }
        assert_eq!(low.samples, 1999);
    }
    // the kNN rule: 4 · 2^3 = 32 ≤ 1999 samples in (W', W, A): meaningful
    let st = study(&runs, &w, &levels, 1, Estimator::Knn { k: 4, bins: 8 }).unwrap();
    assert!(st.levels[0].1[0].meaningful);
    // but not with 30 samples per run
    let short: Vec<Series> = (0..3).map(|s| synthetic(s + 1, 31)).collect();
    let st = study(&short, &w, &levels, 1, Estimator::Knn { k: 4, bins: 8 }).unwrap();
    assert!(!st.levels[0].1[0].meaningful);
    assert!(st.levels[0].1[0]
        .reason
        .as_ref()
        .unwrap()
        .contains("k·2^d = 32"));
}

#[test]
fn the_main_movement_puts_mc_highest_at_the_ep_commands_by_binning() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let c = cellc::compile_file(&root.join("examples/arm26.cell"));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap();
    let runs = tasks::movement_series(&ss, 1).unwrap();
    assert_eq!(runs.len(), 2);
    let st = study(
        &runs,
        &tasks::world(false),
        &tasks::levels(),
        10,
        Estimator::Binning { bins: 4 },
    )
    .unwrap();
    let sel: Vec<f64> = st.levels.iter().map(|l| l.1[0].mean).collect();
    assert!(st.levels.iter().all(|l| l.1[0].meaningful), "{st:?}");
    assert!(
        sel[3] > sel[0] && sel[3] > sel[1] && sel[3] > sel[2],
        "{sel:?}"
    );
    assert!(sel[3] < st.bound.mean);
    assert!(st.constant.is_empty());
}
