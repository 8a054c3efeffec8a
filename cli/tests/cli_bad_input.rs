//! Bad input to the newer commands and language features (`linearize --at`, `mc`,
//! `simulate --param`, `state … steady`, `delay`): each is exit 1 with a clear message that
//! names the place, never a panic, a silent wrong answer or a misleading hint.

use std::path::PathBuf;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text, write};

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    cellc_cli::scratch("bad", name)
}

/// Exit 1, no internal error, and every needle in stderr.
fn fails(args: &[&str], needles: &[&str]) -> String {
    let o = cellc(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: stderr: {err}");
    assert!(!err.contains("internal error"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    err
}

/// A cell whose state `w` is `steady` with the derivative `der`.
fn steady_model(der: &str) -> String {
    format!(
        "cell R {{\n    input u;\n    state w = 1.0 steady;\n    force = 50*(xR - xL) + w;\n    \
         der(w) = {der};\n}}\narray D {{ cell = R; mass = 0.01; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; group all = [1, 2]; }}\n"
    )
}

#[test]
fn a_steady_state_without_a_solution_is_located_at_its_declaration() {
    let d = scratch("steady");
    // no root (w² + 1 > 0), a derivative independent of w, and no root reached (exp)
    for (name, der, what) in [
        ("noroot", "w*w + 1", "is not determined"),
        ("const", "5 + u", "is not determined"),
        ("exp", "exp(w)", "no steady initial value"),
    ] {
        let f = write(&d, &format!("{name}.cell"), &steady_model(der));
        let at = format!("{name}.cell:3:11");
        for cmd in [
            vec!["check", f.as_str()],
            vec![
                "simulate", &f, "--model", "D", "--t-end", "0.1", "--dt", "0.01",
            ],
            vec!["linearize", &f, "--model", "D"],
            vec!["matrices", &f, "--model", "D"],
            vec!["analyze", &f, "--model", "D"],
        ] {
            fails(
                &cmd,
                &[
                    "error[E0227]",
                    what,
                    "`w[",
                    &at,
                    "state w = 1.0 steady;",
                    "declared `steady` here",
                    "help:",
                ],
            );
        }
    }
}

/// Two coupled steady states (`der(a) = b`, `der(b) = 1`): the error names `b`, whose
/// equation cannot be met, not `a`, whose derivative is already zero.
#[test]
fn a_singular_coupled_steady_group_names_the_unsatisfied_state() {
    let d = scratch("steady2");
    let f = write(
        &d,
        "coupled.cell",
        "cell S {\n    state a = 1 steady;\n    state b = 0 steady;\n    force = xR - xL;\n    der(a) = b;\n    der(b) = 1 + 0*a*b;\n}\n\
         array A { cell = S; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n",
    );
    let err = fails(
        &["check", &f],
        &[
            "error[E0227]",
            "`b[1]` is not determined",
            "derivative is 1e0",
            "coupled.cell:3:11",
        ],
    );
    assert!(!err.contains("`a[1]`"), "{err}");
    // one cause in a cell type used by two arrays: reported once by `check`
    let f = write(
        &d,
        "twice.cell",
        "cell Never { state w = 1.0 steady; force = xR - xL + w; der(w) = w*w + 1; }\n\
         array D { cell = Never; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n\
         array E { cell = Never; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n",
    );
    let err = fails(&["check", &f], &["has 2 models that cannot be stamped"]);
    assert_eq!(err.matches("error[E0227]").count(), 1, "{err}");
}

#[test]
fn a_param_that_makes_a_tunable_mass_non_positive_is_refused() {
    let sim = |params: &[&str]| {
        let mut a = vec![
            "simulate",
            "examples/tunable.cell",
            "--model",
            "Tuned",
            "--t-end",
            "0.01",
            "--dt",
            "1e-3",
        ];
        for p in params {
            a.extend(["--param", p]);
        }
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    // m = 0 used to diverge with a hint about the step, m = -1 to run with a negative mass
    for (p, kg) in [("m=0", "0 kg"), ("m=-1", "-1 kg")] {
        let a = sim(&[p]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let err = fails(&a, &[p, "`v2`", kg, "a mass must be positive"]);
        assert!(!err.contains("diverged"), "{err}");
    }
    let a = sim(&["m=0.5"]);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let o = cellc(&a);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

#[test]
fn a_param_that_makes_a_tunable_delay_time_non_positive_is_refused() {
    let sim = |p: &str| {
        [
            "simulate",
            "compiler/tests/models/delay.cell",
            "--model",
            "DelayedTunable",
            "--t-end",
            "0.01",
            "--dt",
            "1e-3",
            "--param",
            p,
        ]
        .map(String::from)
    };
    for (p, s) in [("d=0", "be 0 s"), ("d=-0.01", "be -0.01 s")] {
        let a = sim(p);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        fails(
            &a,
            &[p, s, "a delay time must be a positive number of seconds"],
        );
    }
    let a = sim("d=0.03");
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let o = cellc(&a);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

#[test]
fn linearize_rejects_a_bad_operating_point_naming_where_it_came_from() {
    let d = scratch("linearize");
    let model = "examples/stiffening.cell";
    let lin = |extra: &[&str], needles: &[&str]| {
        let mut a = vec!["linearize", model, "--model", "Stiffening4"];
        a.extend(extra);
        fails(&a, needles)
    };
    // a non-finite input value is the argument's fault, not the model's
    for v in ["nan", "inf", "-inf"] {
        let spec = format!("all={v}");
        let err = lin(&["--input", &spec], &[&spec, "is not a finite number"]);
        assert!(!err.contains("cannot be evaluated"), "{err}");
    }
    lin(
        &["--input", "foo=1"],
        &["--input `foo=1`", "no input `foo`", "zL"],
    );
    // unknown names in the point file name the file
    let names = write(&d, "names.json", r#"{"x": {"nope": 1}}"#);
    lin(
        &["--at", &names],
        &["names.json", "no state `nope`", "a[1]"],
    );
    let inputs = write(&d, "inputs.json", r#"{"u": {"nope": 1}}"#);
    lin(&["--at", &inputs], &["inputs.json", "no input `nope`"]);
    for (name, body, needle) in [
        ("bad.json", "{bad", "not valid JSON"),
        ("short.json", "[1, 2]", "needs all 14 states, found 2"),
        (
            "string.json",
            r#"{"x": {"a[1]": "a"}}"#,
            "expected a number",
        ),
        ("nan.json", r#"{"x": {"a[1]": NaN}}"#, "not valid JSON"),
        ("null.json", "null", "expected an object"),
        ("t.json", r#"{"t": "zero"}"#, "t: expected a number"),
        ("empty.json", "", "not valid JSON"),
    ] {
        let f = write(&d, name, body);
        lin(&["--at", &f], &[name, needle]);
    }
    lin(&["--at", "no/such.json"], &["cannot read no/such.json"]);
    // a model without states: the message says so instead of an empty list
    let f = write(
        &d,
        "nostate.cell",
        "cell S { force = xR - xL; }\narray One { cell = S; fingerprint = [# | 1 ; 1 | #]; }\n",
    );
    let at = write(&d, "x.json", r#"{"w": 1}"#);
    fails(
        &["linearize", &f, "--model", "One", "--at", &at],
        &["x.json", "the model has no states, so it has no state `w`"],
    );
}

/// A cell with one delay line of time `tau`.
fn delay_model(tau: &str) -> String {
    format!(
        "cell R {{\n    input u;\n    state w = 0.0;\n    force = 50*(xR - xL) + w;\n    \
         der(w) = -10*w + u - 100*delay(xR - xL, {tau});\n}}\n\
         array D {{ cell = R; mass = 0.01; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; group all = [1, 2]; }}\n"
    )
}

#[test]
fn dopri5_refuses_a_delay_too_short_for_the_run() {
    let d = scratch("delay");
    let tiny = write(&d, "tiny.cell", &delay_model("1e-300"));
    // it stalled at t = 0 with a hint about tolerances and discontinuities
    let err = fails(
        &[
            "simulate", &tiny, "--model", "D", "--t-end", "0.01", "--method", "dopri5",
        ],
        &["shortest delay time is 1e-300 s", "--method rk4"],
    );
    assert!(!err.contains("rounding level"), "{err}");
    // a fixed step runs it
    let o = cellc(&[
        "simulate", &tiny, "--model", "D", "--t-end", "0.01", "--dt", "1e-3",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // delays that fit in the run, or are longer than it, are fine
    for tau in ["0.02", "1e9"] {
        let f = write(&d, "ok.cell", &delay_model(tau));
        let o = cellc(&[
            "simulate",
            &f,
            "--model",
            "D",
            "--t-end",
            "0.1",
            "--method",
            "dopri5",
            "--all-inputs",
            "step(0.01, 1)",
        ]);
        assert_eq!(o.status.code(), Some(0), "{tau}: {}", text(&o.stderr));
    }
    // non-positive or non-constant delay times are located compile errors
    for (tau, code) in [
        ("0", "E0225"),
        ("-1", "E0225"),
        ("w", "E0119"),
        ("t", "E0119"),
    ] {
        let f = write(&d, "bad.cell", &delay_model(tau));
        fails(&["check", &f], &[code, "bad.cell:"]);
    }
}

/// `linearize` of a delay of a delay: at steady state (no history) it is the value now, the
/// same as one delay of the summed time; it used to drop the term (and dx) entirely.
#[test]
fn linearize_sees_through_a_delay_of_a_delay_and_warns_about_delays() {
    let d = scratch("nested");
    let run = |tau: &str| {
        let f = write(&d, "m.cell", &delay_model(tau));
        let at = write(&d, "at.json", r#"{"p2": 0.01}"#);
        let o = cellc(&["linearize", &f, "--model", "D", "--at", &at]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("warning: D has") && text(&o.stderr).contains("steady state"),
            "{}",
            text(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        (v["A"].clone(), v["operating_point"]["dx"].clone())
    };
    let one = run("0.03");
    let nested = {
        let f = write(
            &d,
            "n.cell",
            &delay_model("0.01")
                .replace("delay(xR - xL, 0.01)", "delay(delay(xR - xL, 0.01), 0.02)"),
        );
        let at = write(&d, "at.json", r#"{"p2": 0.01}"#);
        let o = cellc(&["linearize", &f, "--model", "D", "--at", &at]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        (v["A"].clone(), v["operating_point"]["dx"].clone())
    };
    assert_eq!(one, nested);
    // der(w[1]) = -100·(xR - xL) at steady state, xR = p2 = 0.01
    assert_eq!(nested.1[2], serde_json::json!(-1.0), "{:?}", nested.1);
}

/// dopri5 that cannot go on says why: a solution growing without bound (`w' = w²` blows up
/// at t = 1) is told apart from a step input against tolerances too tight for it.
#[test]
fn a_dopri5_stall_says_whether_the_solution_blows_up() {
    let dir = scratch("stall");
    let blow = write(
        &dir,
        "blow.cell",
        "cell Grow { state w = 1.0; force = xR - xL + w; der(w) = w*w; }
         array A { cell = Grow; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }",
    );
    let err = fails(
        &[
            "simulate", &blow, "--model", "A", "--t-end", "2", "--method", "dopri5",
        ],
        &["dopri5 stopped at t = 1.0", "`w[1]`", "grows without bound"],
    );
    assert!(!err.contains("discontinuity"), "{err}");
    let err = fails(
        &[
            "simulate",
            "examples/thesis6.cell",
            "--model",
            "Thesis6",
            "--t-end",
            "2",
            "--method",
            "dopri5",
            "--rtol",
            "1e-14",
            "--atol",
            "1e-20",
            "--all-inputs",
            "step(1, 1)",
        ],
        &[
            "dopri5 stopped at t = 1.0",
            "discontinuity",
            "loosen --atol/--rtol",
        ],
    );
    assert!(!err.contains("without bound"), "{err}");
    // a blow-up beside a larger, bounded state; a state chattering about a switch at 0
    for (name, body, blows_up) in [
        (
            "beside",
            "state a = 1e15; state w = 1; force = xR - xL + w; der(a) = 0; der(w) = w*w;",
            true,
        ),
        (
            "chatter",
            "state w = 1; force = xR - xL; der(w) = if(w > 0, -1, 1);",
            false,
        ),
    ] {
        let f = write(
            &dir,
            &format!("{name}.cell"),
            &format!(
                "cell G {{ {body} }}\narray A {{ cell = G; mass = 1; fingerprint = [# | 1 ; 1 | #]; }}"
            ),
        );
        let args = [
            "simulate", &f, "--model", "A", "--t-end", "2", "--rtol", "1e-10", "--atol", "1e-20",
        ];
        let err = fails(&args, &["dopri5 stopped at t = 1.0"]);
        assert_eq!(
            err.contains("`w[1]`") && err.contains("grows without bound"),
            blows_up,
            "{name}: {err}"
        );
        assert_eq!(err.contains("discontinuity"), !blows_up, "{name}: {err}");
    }
}

/// Arguments that cannot mean what they say: tolerances for a fixed-step method, a run of
/// more steps than any machine takes, a tunable param given twice.
#[test]
fn simulate_refuses_contradictory_or_endless_runs() {
    let m = ["examples/thesis6.cell", "--model", "Thesis6"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["simulate"];
        v.extend_from_slice(&m);
        v.extend_from_slice(extra);
        v
    };
    fails(
        &with(&[
            "--t-end", "1", "--dt", "0.1", "--rtol", "1e-8", "--method", "rk4",
        ]),
        &["--method rk4 takes a fixed step and would ignore them"],
    );
    fails(
        &with(&["--t-end", "1e300", "--dt", "1e-3"]),
        &["1.0e303 steps: this run would not end"],
    );
    fails(
        &with(&["--t-end", "1", "--dt", "1e-300", "--method", "dopri5"]),
        &["output interval", "would not end"],
    );
    // --dt with tolerances and no --method: dopri5, --dt the output interval
    let o = cellc(&with(&["--t-end", "1", "--dt", "0.25", "--rtol", "1e-8"]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout).lines().count(),
        1 + 5,
        "{}",
        text(&o.stdout)
    );
    fails(
        &[
            "simulate",
            "examples/tunable.cell",
            "--model",
            "Tuned",
            "--t-end",
            "0.01",
            "--dt",
            "1e-3",
            "--param",
            "k=1",
            "--param",
            "k=2",
        ],
        &["`k` is set twice"],
    );
}
