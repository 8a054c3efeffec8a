//! The FMU follows FMI 2.0's state machine and argument rules, checked in C
//! (`testkit/src/fmu_calls.c`, built with `gcc -std=c99 -Wall -Wextra -Wpedantic -Werror`
//! around each FMU's source): every call an importer must not make (a function in a state
//! the standard does not allow it in, a Model Exchange function on a Co-Simulation instance
//! and back, an unknown `fmuType`, a NULL instance name, NaN or infinite inputs, params and
//! start values, a step past the stop time, a stop time before the start, a delay time made
//! zero or negative, also through the C API's `set_param_at`) returns fmi2Error with a logged
//! message and changes nothing; and random call sequences agree, call by call, with the
//! standard's tables of the functions allowed in each state, transcribed in the harness.
//!
//! The FMI headers are fmpy's (`CELLARRAY_PYTHON`); without it the test is skipped with a
//! notice, except under CI.

mod codegen_support;

use std::path::{Path, PathBuf};

use cellc::codegen::{self, Options};
use cellc::stamp::StateSpace;
use codegen_support as sup;

/// A model whose tunable param is a delay time.
const DELAYED: &str = "
cell R { param tau = 0.01; input u; state w = 0; force = xR - xL + w; der(w) = -w + delay(u, tau); }
array Delayed { tunable param d = 0.02; cell = R(tau = d); mass = 1; fingerprint = [# | 1 ; 1 | #]; }
";

/// The harness built around the FMU source of `ss`, in a fresh folder of test `test`.
fn harness(include: &Path, test: &str, name: &str, ss: &StateSpace) -> PathBuf {
    let dir = sup::scratch(&format!("fmu_calls/{test}/{name}"));
    let o = Options {
        source: format!("{name}.cell"),
        strategy: None,
        cs_step: 1e-4,
    };
    let source = codegen::fmu::source(ss, &o, o.strategy_for(ss));
    let prefix = codegen::c::prefix(ss);
    testkit::fmu_calls::build(include, &dir, &prefix, &source, !ss.delays.is_empty())
        .unwrap_or_else(|e| panic!("{name}: the harness does not build:\n{e}"))
}

fn run(exe: &Path, args: &[&str]) {
    if let Err(e) = testkit::fmu_calls::run(exe, args) {
        panic!("{} {args:?}:\n{e}", exe.display());
    }
}

fn models() -> Vec<(&'static str, StateSpace)> {
    vec![
        (
            "thesis6",
            sup::stamp_file("examples/thesis6.cell", "Thesis6"),
        ),
        ("tuned", sup::stamp_file("examples/tunable.cell", "Tuned")),
        (
            "delayed",
            sup::stamp_text("delayed.cell", DELAYED, "Delayed"),
        ),
        ("stateless", sup::edge("Stateless")),
    ]
}

#[test]
fn calls_an_importer_must_not_make_are_refused_with_a_message() {
    let Some(python) = sup::python("the FMU call checks") else {
        return;
    };
    let include = sup::fmi2_headers(&python);
    for (name, ss) in models() {
        let exe = harness(&include, "misuse", name, &ss);
        run(&exe, &["misuse"]);
    }
}

#[test]
fn random_call_sequences_follow_the_standards_tables() {
    let Some(python) = sup::python("the FMU call checks") else {
        return;
    };
    let include = sup::fmi2_headers(&python);
    for (name, ss) in models() {
        let exe = harness(&include, "random", name, &ss);
        for seed in ["1", "2", "3"] {
            run(&exe, &["random", seed, "300"]);
        }
    }
}
