//! The FMU of `examples/arm26.cell`'s `Arm26` started from a posture and watched at its joint
//! limits, through fmpy (`compiler/tests/fmu_start.py`): its states take start values
//! (`simulate_fmu(start_values=…)`, set with `fmi2SetReal` before initialization, as FMI 2.0
//! allows for a state with `initial="exact"`), so both Co-Simulation and Model Exchange start
//! there; with the muscles off the arm falls and its elbow passes 0, and the FMU logs each
//! coordinate that leaves its limits once, as an fmi2Warning, at the time the runtime's
//! `LimitWatch` finds (RK4 at the same step for Co-Simulation, to rounding; CVode for Model
//! Exchange, within five communication intervals).
//!
//! The Python interpreter (with fmpy, and cmake in the same venv) comes from
//! `CELLARRAY_PYTHON`; without it the test is skipped with a notice, except under CI.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

mod codegen_support;

use std::path::Path;
use std::process::Command;

use cellarray::simulate::{simulate, Drive, Method};
use cellarray::start::{start_state, LimitWatch, StateValue};
use cellarray::SparseModel;
use cellc::codegen::{self, Options};
use codegen_support as sup;

/// The FMU's RK4 sub-step and the runtime's step (the muscles need it: RK4 at 1 ms is
/// unstable on this model).
const STEP: f64 = 1e-4;
/// The communication (and output) interval.
const INTERVAL: f64 = 1e-3;
const STOP: f64 = 1.0;

/// `(coordinate, t, value)` of each limit warning in an fmpy log (`[[status, message]…]`).
fn warnings(log: &serde_json::Value) -> Vec<(String, f64, f64)> {
    log.as_array()
        .unwrap()
        .iter()
        .filter(|e| e[0] == 1)
        .filter_map(|e| {
            let m = e[1].as_str().unwrap();
            let rest = m.strip_prefix("coordinate `")?;
            let (name, rest) = rest.split_once('`')?;
            let t = rest.split_once("at t = ")?.1.split_once(' ')?.0;
            let v = rest.rsplit_once(" = ")?.1.trim_end_matches(')');
            Some((name.to_string(), t.parse().ok()?, v.parse().ok()?))
        })
        .collect()
}

#[test]
fn fmu_states_take_start_values_and_limits_are_logged() {
    let Some(python) = sup::python("the FMU start-value check") else {
        return;
    };
    let ss = sup::stamp_file("examples/arm26.cell", "Arm26");
    let work = sup::scratch("fmu_start");
    let o = Options {
        source: "arm26.cell".into(),
        strategy: None,
        cs_step: STEP,
    };
    let path = work.join("arm26.fmu");
    std::fs::write(&path, codegen::fmu::emit(&ss, &o, o.strategy_for(&ss))).unwrap();
    let start = [("psi.q", 0.9), ("phi.q", 1.2), ("psi.rate", 0.5)];
    let out = work.join("out.json");
    let variables = ["psi.q", "phi.q", "psi.rate", "phi.rate"];
    let config = work.join("config.json");
    std::fs::write(
        &config,
        serde_json::json!({
            "work": work,
            "name": "arm26",
            "fmu": path,
            "start_values": start.iter().map(|(n, v)| (n.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
            "stop_time": STOP,
            "interval": INTERVAL,
            "variables": variables,
            "out": out,
        })
        .to_string(),
    )
    .unwrap();
    let bin = Path::new(&python)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let env_path = std::env::join_paths(std::iter::once(bin).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .unwrap();
    let run = Command::new(&python)
        .arg(sup::root().join("compiler/tests/fmu_start.py"))
        .arg(&config)
        .env("PATH", &env_path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    assert!(
        run.status.success(),
        "fmu_start.py failed ({}):\n{}\n{}",
        run.status,
        String::from_utf8_lossy(&run.stderr),
        String::from_utf8_lossy(&run.stdout)
    );
    let got: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();

    // the runtime from the same start, and its limit watch
    let values: Vec<StateValue> = start.iter().map(|(n, v)| StateValue::new(*n, *v)).collect();
    let x0 = start_state(
        &ss.model,
        &ss.states,
        &ss.x0,
        &ss.mechanism,
        &[("start", &values)],
    )
    .unwrap();
    let mut rt = SparseModel::new(&ss);
    rt.set_initial_state(&x0);
    let mut watch = LimitWatch::new(rt.mechanism());
    let mut drive = Drive {
        signals: vec![None; ss.inputs.len()],
    };
    simulate(
        &mut rt,
        &mut drive,
        Method::Rk4 { dt: STEP },
        STOP,
        (INTERVAL / STEP).round() as usize,
        &mut |t, x, _| watch.observe(t, x),
        &mut |_| {},
    )
    .unwrap();
    let crossings = watch.crossings();
    assert!(
        crossings.iter().any(|c| c.coordinate == "phi"),
        "the falling arm's elbow passes 0: {crossings:?}"
    );

    for (kind, slack) in [("cs", 1e-9), ("me", 5.0 * INTERVAL)] {
        // the first sample is the start, every state given
        let first = &got[kind][0];
        assert_eq!(first[0], 0.0);
        for (k, (name, v)) in start.iter().enumerate() {
            assert_eq!(
                first[k + 1].as_f64().unwrap(),
                *v,
                "{kind}: {name} at t = 0"
            );
        }
        assert_eq!(
            first[4].as_f64().unwrap(),
            x0[ss.states.iter().position(|s| s == "phi.rate").unwrap()]
        );
        // each coordinate logged once, where the runtime saw it leave its limits
        let w = warnings(&got[format!("{kind}_log")]);
        assert_eq!(
            w.len(),
            crossings.len(),
            "{kind}: {:?}",
            got[format!("{kind}_log")]
        );
        for c in &crossings {
            let mine: Vec<_> = w.iter().filter(|(n, _, _)| *n == c.coordinate).collect();
            assert_eq!(
                mine.len(),
                1,
                "{kind}: {} logged {} times",
                c.coordinate,
                mine.len()
            );
            let (_, t, v) = mine[0];
            assert!(
                (t - c.t).abs() <= slack,
                "{kind}: {} left at {t}, the runtime says {}",
                c.coordinate,
                c.t
            );
            assert!(
                !(c.low..=c.high).contains(v),
                "{kind}: {} = {v} is within its limits",
                c.coordinate
            );
            if kind == "cs" {
                assert!(
                    (v - c.value).abs() <= 1e-6 * c.value.abs().max(1e-3),
                    "{kind}: {v} vs {}",
                    c.value
                );
            }
        }
    }
}
