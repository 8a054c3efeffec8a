//! Diagnostics of the `.cell` compiler: every error and warning code, with its message and the
//! exact place it points at, plus golden files of whole rendered outputs.
//!
//! Each code has at least one small model compiled with `cellc::compile_str("m.cell", src)`;
//! [`expect`] checks the code, a distinctive part of the message (which name / cell / mass /
//! layer is at fault) and `file:line:col` of the primary label. Sources are built from lists of
//! lines so that line and column numbers can be read off the test.
//!
//! `golden_files` compiles every `compiler/tests/diagnostics/*.cell` and compares the rendered
//! output with the `.stderr` next to it (`testkit::golden`); `UPDATE_GOLDEN=1 cargo test -p cellc
//! --test diagnostics` rewrites them.
//!
//! Tests marked `#[ignore = "bug: …"]` state the correct behaviour of a known compiler bug.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::{Path, PathBuf};

use cellc::diagnostics::Severity;
use cellc::{compile_str, Compilation};

// ------------------------------------------------------------------------------------------
// helpers

/// Every diagnostic as `CODE message @ file:line:col`, for failure messages.
fn summary(c: &Compilation) -> String {
    c.diagnostics
        .iter()
        .map(|d| {
            let at = d
                .primary_span()
                .map_or("<no span>".to_string(), |s| c.sources.location(s));
            format!("  {} {} @ {at}\n", d.code, d.message)
        })
        .collect()
}

fn fail(c: &Compilation, src: &str, what: String) -> ! {
    panic!(
        "{what}\n--- source ---\n{src}\n--- diagnostics ---\n{}--- rendered ---\n{}",
        summary(c),
        c.render(false)
    )
}

/// Compile `src` as `m.cell` and require a diagnostic with `code`, a message containing
/// `msg_part` and its primary label starting at `loc` (`m.cell:LINE:COL`).
fn expect(src: &str, code: &str, msg_part: &str, loc: &str) -> Compilation {
    let c = compile_str("m.cell", src);
    let with_code: Vec<_> = c.diagnostics.iter().filter(|d| d.code == code).collect();
    if with_code.is_empty() {
        fail(&c, src, format!("expected a {code} diagnostic"));
    }
    let with_msg: Vec<_> = with_code
        .iter()
        .filter(|d| d.message.contains(msg_part))
        .collect();
    if with_msg.is_empty() {
        fail(
            &c,
            src,
            format!("expected a {code} whose message contains {msg_part:?}"),
        );
    }
    let found = with_msg.iter().find(|d| {
        d.primary_span()
            .is_some_and(|s| c.sources.location(s) == loc)
    });
    let Some(d) = found else {
        fail(&c, src, format!("expected {code} ({msg_part:?}) at {loc}"));
    };
    let severity = if code.starts_with('W') {
        Severity::Warning
    } else {
        Severity::Error
    };
    if d.severity != severity {
        fail(&c, src, format!("{code} should be a {severity:?}"));
    }
    if severity == Severity::Error && c.module.is_some() {
        fail(
            &c,
            src,
            "a model with errors must not produce a model".into(),
        );
    }
    c
}

/// Like [`expect`], and that diagnostic is the only one (no cascade, no duplicates).
fn expect_only(src: &str, code: &str, msg_part: &str, loc: &str) -> Compilation {
    let c = expect(src, code, msg_part, loc);
    if c.diagnostics.len() != 1 {
        fail(
            &c,
            src,
            format!("expected only the {code}, got {}", c.diagnostics.len()),
        );
    }
    c
}

/// The codes of all diagnostics, in order.
fn codes(c: &Compilation) -> Vec<&'static str> {
    c.diagnostics.iter().map(|d| d.code).collect()
}

/// Require that the rendered output contains `text` (a help or note).
fn rendered_has(c: &Compilation, text: &str) {
    let r = c.render(false);
    assert!(r.contains(text), "expected {text:?} in:\n{r}");
}

/// `cell C {` + body lines + `}`: body line `i` (0-based) is line `i + 2`.
fn cell(body: &[&str]) -> String {
    format!("cell C {{\n{}\n}}", body.join("\n"))
}

/// Three cell types used by the array tests (lines 1–3).
const PRELUDE: &str = "cell Spring { param k = 1; input u; force = k*(xR - xL) + u; }
cell Rod { force = 10*(xR - xL); }
cell Two { input a, b; force = a - b; }";

/// The prelude, then `array A {` on line 4: body line `i` (0-based) is line `i + 5`.
fn array(body: &[&str]) -> String {
    format!("{PRELUDE}\narray A {{\n{}\n}}", body.join("\n"))
}

/// Default cell and mass (line 5).
const BASE: &str = "cell = Spring; mass = 1;";
/// Cells 1, 2 from mass 1 to mass 2, cell 3 from mass 2 to mass 3 (line 6).
const FP3: &str = "fingerprint = [# | 3 | 1 ; 2 | 1 | #];";

/// An array with fingerprint `fp` on line 6; `fp` starts at column 15.
fn fingerprint(fp: &str) -> String {
    array(&[BASE, &format!("fingerprint = {fp};")])
}

// ------------------------------------------------------------------------------------------
// E0001, E0002: syntax

#[test]
fn e0001_missing_semicolon() {
    let c = expect_only(
        &cell(&["force = 1", "der(w) = 0;"]),
        "E0001",
        "syntax error: expected an operator",
        "m.cell:3:1",
    );
    assert!(
        c.diagnostics[0].message.contains("found `der`"),
        "{}",
        summary(&c)
    );
    rendered_has(&c, "is a `;` missing here?");
}

#[test]
fn e0001_missing_expression_in_array() {
    let c = expect_only(
        &array(&["cell = Spring; mass = ;", FP3]),
        "E0001",
        "expected an expression, found `;`",
        "m.cell:5:23",
    );
    let _ = c;
}

#[test]
fn e0001_comparison_outside_if() {
    let c = expect_only(
        &cell(&["force = xR < 1;"]),
        "E0001",
        "found `<`",
        "m.cell:2:12",
    );
    rendered_has(&c, "comparisons are only allowed as the condition of `if(");
}

#[test]
fn e0001_unclosed_cell_at_end_of_file() {
    let c = expect_only(
        "cell C { force = 0;\n",
        "E0001",
        "found end of file",
        "m.cell:2:1",
    );
    rendered_has(&c, "a `}` is missing");
}

#[test]
fn e0001_import_inside_an_item_names_the_word_and_says_where_imports_go() {
    let c = expect_only(
        "cell A { import \"lib.cell\"; force = 0; }",
        "E0001",
        "found `import`",
        "m.cell:1:10",
    );
    rendered_has(&c, "^^^^^^");
    rendered_has(&c, "goes at the top level of a file");
}

#[test]
fn e0001_names_a_whole_number_found() {
    let c = expect_only(
        "cell A { force = xR - xL 2.5e-3; }",
        "E0001",
        "found `2.5e-3`",
        "m.cell:1:26",
    );
    rendered_has(&c, "^^^^^^");
}

#[test]
fn e0001_stray_text_between_items() {
    expect_only(
        "cell A { force = 0; }\nx\ncell B { force = 0; }",
        "E0001",
        "found `x`",
        "m.cell:2:1",
    );
}

#[test]
fn e0001_typo_in_first_keyword() {
    expect_only(
        "cel C { force = 0; }",
        "E0001",
        "expected `import`, `cell`, `array` or `system`",
        "m.cell:1:1",
    );
}

#[test]
fn e0001_typo_in_array_statement() {
    let c = expect_only(
        &array(&["celll = Spring;"]),
        "E0001",
        "expected an array statement",
        "m.cell:5:1",
    );
    let m = &c.diagnostics[0].message;
    assert!(!m.contains("`array`"), "{m}");
}

#[test]
fn e0001_every_broken_item_is_reported_and_the_rest_checked() {
    let src = "cell A { force = 1 }\ncell B { force = q; }\narray X { cell = A; mass = ; }\ncell D { force = 1; }";
    let c = compile_str("m.cell", src);
    assert_eq!(codes(&c), ["E0001", "E0001", "E0106"], "{}", summary(&c));
    expect(src, "E0001", "found `}`", "m.cell:1:20");
    expect(src, "E0001", "found `;`", "m.cell:3:28");
    expect(src, "E0106", "unknown name `q` in cell `B`", "m.cell:2:18");
}

#[test]
fn e0002_float_too_large() {
    expect_only(
        &cell(&["force = 1e999*xR;"]),
        "E0002",
        "number too large",
        "m.cell:2:9",
    );
}

#[test]
fn e0002_integer_too_large() {
    expect_only(
        &array(&[BASE, "connect 99999999999: 1 -> 2;"]),
        "E0002",
        "number too large",
        "m.cell:6:9",
    );
}

#[test]
fn e0002_in_a_file_with_syntax_errors_is_reported_per_item() {
    let src = "cell A { force = 1e999; }\ncell B { force = 1 }\ncell C { force = q; }";
    let c = compile_str("m.cell", src);
    assert_eq!(codes(&c), ["E0002", "E0001", "E0106"], "{}", summary(&c));
}

#[test]
fn e0002_does_not_hide_the_errors_of_other_items() {
    let src = "cell A { force = 1e999; }\ncell B { force = q; }\narray X { cell = B; }";
    let c = compile_str("m.cell", src);
    expect(src, "E0002", "number too large", "m.cell:1:18");
    expect(src, "E0106", "unknown name `q` in cell `B`", "m.cell:2:18");
    expect(src, "E0201", "array `X` has no topology", "m.cell:3:7");
    assert_eq!(c.diagnostics.len(), 3, "{}", summary(&c));
}

#[test]
fn e0004_nesting_too_deep() {
    let src = cell(&[&format!(
        "force = {}xR{};",
        "(".repeat(101),
        ")".repeat(101)
    )]);
    // the 101st `(` is column 9 + 100
    expect_only(
        &src,
        "E0004",
        "nesting deeper than 100 levels",
        "m.cell:2:109",
    );
    let ok = cell(&[&format!(
        "force = {}xR{};",
        "(".repeat(100),
        ")".repeat(100)
    )]);
    let c = compile_str("m.cell", &ok);
    assert!(c.diagnostics.is_empty(), "{}", summary(&c));
}

#[test]
fn e0004_statement_too_long() {
    let src = cell(&[&format!("force = {}xR;", "xR + ".repeat(1001))]);
    // the 1001st `+` is at column 8 + 5*1000 + 4
    expect_only(
        &src,
        "E0004",
        "more than 1000 operators in one statement",
        "m.cell:2:5012",
    );
}

// ------------------------------------------------------------------------------------------
// E0100–E0118: names and cells

#[test]
fn e0100_cell_and_array_share_a_name() {
    let c = expect_only(
        "cell A { force = 0; }\narray A { cell = A; mass = 1; fingerprint = [# | 1 ; 1 | #]; }",
        "E0100",
        "`A` is defined twice",
        "m.cell:2:7",
    );
    assert_eq!(c.diagnostics[0].labels.len(), 2);
    rendered_has(&c, "first defined here");
}

#[test]
fn e0100_two_cells() {
    expect_only(
        "cell A { force = 0; }\n\ncell A { force = 1; }",
        "E0100",
        "`A` is defined twice",
        "m.cell:3:6",
    );
}

#[test]
fn e0101_reserved_param_name() {
    expect_only(
        &cell(&["param t = 1;", "force = t;"]),
        "E0101",
        "`t` is a reserved name",
        "m.cell:2:7",
    );
}

#[test]
fn e0101_reserved_let_name() {
    expect_only(
        &cell(&["let xL = 1;", "force = 0;"]),
        "E0101",
        "`xL` is a reserved name",
        "m.cell:2:5",
    );
}

#[test]
fn e0101_reserved_group_name() {
    expect_only(
        &array(&[BASE, FP3, "group zL = [1];"]),
        "E0101",
        "`zL` is a reserved name",
        "m.cell:7:7",
    );
}

#[test]
fn e0102_declared_twice_in_a_cell() {
    let c = expect_only(
        &cell(&["param a = 1;", "state a;", "force = a;"]),
        "E0102",
        "`a` is declared twice in cell `C`",
        "m.cell:3:7",
    );
    rendered_has(&c, "first declared here as a param");
}

#[test]
fn e0102_input_listed_twice() {
    expect_only(
        &cell(&["input u, u;", "force = u;"]),
        "E0102",
        "`u` is declared twice in cell `C`",
        "m.cell:2:10",
    );
}

#[test]
fn e0102_label_article_for_input() {
    let c = expect_only(
        &cell(&["input u;", "let u = 1;", "force = u;"]),
        "E0102",
        "`u` is declared twice in cell `C`",
        "m.cell:3:5",
    );
    rendered_has(&c, "first declared here as an input");
}

#[test]
fn e0102_param_set_twice_in_a_cell_reference() {
    expect_only(
        &array(&["cell = Spring(k = 1, k = 2); mass = 1;", FP3]),
        "E0102",
        "param `k` is set twice",
        "m.cell:5:22",
    );
}

#[test]
fn e0103_param_uses_a_later_param() {
    expect_only(
        &cell(&["param a = 2*b;", "param b = 1;", "force = a;"]),
        "E0103",
        "param `a` uses `b`, which is defined after it",
        "m.cell:2:13",
    );
}

#[test]
fn e0103_let_uses_a_later_let() {
    expect_only(
        &cell(&["let x = y + xR;", "let y = xL;", "force = x;"]),
        "E0103",
        "`let x` uses `y`, which is defined after it",
        "m.cell:2:9",
    );
}

#[test]
fn e0104_param_depends_on_itself() {
    expect_only(
        &cell(&["param a = a + 1;", "force = a;"]),
        "E0104",
        "param `a` depends on itself",
        "m.cell:2:11",
    );
}

#[test]
fn e0104_let_depends_on_itself() {
    expect_only(
        &cell(&["let x = 2*x;", "force = x;"]),
        "E0104",
        "`let x` depends on itself",
        "m.cell:2:11",
    );
}

#[test]
fn e0105_param_reads_the_motion() {
    expect_only(
        &cell(&["param a = xL;", "force = a;"]),
        "E0105",
        "param `a` must be a constant",
        "m.cell:2:11",
    );
}

#[test]
fn e0105_state_initial_value_reads_an_input() {
    expect_only(
        &cell(&["input u;", "state w = u;", "der(w) = 0;", "force = w;"]),
        "E0105",
        "the initial value of state `w` must be a constant",
        "m.cell:3:11",
    );
}

#[test]
fn e0106_unknown_name_with_suggestion() {
    let c = expect_only(
        &cell(&["param stiff = 1;", "force = stif*xR;"]),
        "E0106",
        "unknown name `stif` in cell `C`",
        "m.cell:3:9",
    );
    rendered_has(&c, "did you mean `stiff`?");
}

#[test]
fn e0107_der_of_an_unknown_state() {
    expect_only(
        &cell(&["state w;", "der(v) = 0;", "der(w) = 0;", "force = w;"]),
        "E0107",
        "`der(v)` of an unknown state",
        "m.cell:3:5",
    );
}

#[test]
fn e0108_der_of_a_param() {
    expect_only(
        &cell(&["param a = 1;", "der(a) = 0;", "force = a;"]),
        "E0108",
        "`der(a)`: `a` is not a state",
        "m.cell:3:5",
    );
}

#[test]
fn e0108_der_of_a_reserved_name() {
    expect_only(
        &cell(&["der(xL) = 0;", "force = 0;"]),
        "E0108",
        "`der(xL)`: `xL` is not a state",
        "m.cell:2:5",
    );
}

#[test]
fn e0109_der_given_twice() {
    expect_only(
        &cell(&["state w;", "der(w) = 0;", "der(w) = 1;", "force = w;"]),
        "E0109",
        "`der(w)` is given twice",
        "m.cell:4:1",
    );
}

#[test]
fn e0109_force_given_twice() {
    expect_only(
        &cell(&["force = 1;", "  force = 2;"]),
        "E0109",
        "`force` is given twice",
        "m.cell:3:3",
    );
}

#[test]
fn e0110_state_without_der() {
    expect_only(
        &cell(&["state w = 1;", "force = w;"]),
        "E0110",
        "state `w` has no `der` equation",
        "m.cell:2:7",
    );
}

#[test]
fn e0111_no_force() {
    expect_only(
        &cell(&["param a = 1;"]),
        "E0111",
        "cell `C` gives no force",
        "m.cell:1:6",
    );
}

#[test]
fn e0112_tension_and_end_force() {
    expect_only(
        &cell(&["force = 1;", "force_right = 2;"]),
        "E0112",
        "cell `C` mixes `force` with `force_left`/`force_right`",
        "m.cell:3:1",
    );
}

#[test]
fn e0113_left_force_only() {
    expect_only(
        &cell(&["param k = 1;", "force_left = k;"]),
        "E0113",
        "cell `C` gives `force_left` but no `force_right`",
        "m.cell:3:1",
    );
}

#[test]
fn e0113_right_force_only() {
    expect_only(
        &cell(&["force_right = 1;"]),
        "E0113",
        "cell `C` gives `force_right` but no `force_left`",
        "m.cell:2:1",
    );
}

#[test]
fn e0114_unknown_function() {
    let c = expect_only(
        &cell(&["force = sinn(xR);"]),
        "E0114",
        "unknown function `sinn`",
        "m.cell:2:9",
    );
    rendered_has(&c, "did you mean `sin`?");
}

#[test]
fn e0115_if_with_two_arguments() {
    expect_only(
        &cell(&["force = 1 + if(xR < 1, 2);"]),
        "E0115",
        "`if` takes 3 arguments, not 2",
        "m.cell:2:13",
    );
}

#[test]
fn e0115_function_with_wrong_arity() {
    expect_only(
        &cell(&["force = exp(xR, 2);"]),
        "E0115",
        "`exp` takes 1 argument, not 2",
        "m.cell:2:9",
    );
    expect_only(
        &cell(&["force = 2*max(xR);"]),
        "E0115",
        "`max` takes 2 arguments, not 1",
        "m.cell:2:11",
    );
}

#[test]
fn e0116_if_condition_not_a_comparison() {
    expect_only(
        &cell(&["force = if(xR, 1, 2);"]),
        "E0116",
        "the condition of `if` must be a comparison",
        "m.cell:2:12",
    );
}

#[test]
fn e0117_comparison_as_a_plain_argument() {
    expect_only(
        &cell(&["force = max(xR > 1, 0);"]),
        "E0117",
        "a comparison can only be the condition of `if(…)`",
        "m.cell:2:13",
    );
}

#[test]
fn e0119_delay_time_not_constant() {
    expect_only(
        &cell(&["state w = 0;", "force = xR;", "der(w) = delay(w, xR);"]),
        "E0119",
        "the delay time of `delay` must be a constant",
        "m.cell:4:19",
    );
    expect_only(
        &cell(&["force = delay(xR);"]),
        "E0115",
        "`delay` takes 2 arguments, not 1",
        "m.cell:2:9",
    );
}

#[test]
fn e0225_delay_time_not_positive_where_the_cell_is_set() {
    let src =
        "cell R { param tau = 0.01; state w = 0; force = xR - xL; der(w) = -delay(w, tau); }\n\
               array A { cell = R(tau = 0); mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n";
    expect_only(
        src,
        "E0225",
        "a delay time of cell 1 (`R`) is 0",
        "m.cell:2:11",
    );
}

#[test]
fn e0225_delay_time_written_as_a_number_is_located_at_the_delay() {
    let src = "cell R { state w = 0; force = xR - xL; der(w) = -delay(w, -0.5); }\n\
               array A { cell = R; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n";
    expect_only(src, "E0225", "a delay time of -0.5 s", "m.cell:1:59");
}

#[test]
fn e0225_delay_time_from_a_tunable_param_not_positive_at_its_default() {
    let src = "cell R { param tau = 0.01; state w = 0; force = xR - xL; der(w) = -delay(w, tau); }\n\
               array A { tunable param d = -0.02; cell = R(tau = d); mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n";
    expect_only(
        src,
        "E0225",
        "a delay time of cell 1 (`R`) is -0.02",
        "m.cell:2:36",
    );
}

#[test]
fn e0226_equation_not_finite_at_the_initial_state() {
    let src = "cell R { param w0 = 1; state w = w0; force = ln(w) + xR - xL; der(w) = -w; }\n\
               system S { node a fixed; node b mass 1; element r = R(w0 = 0) between a b; }\n";
    expect_only(
        src,
        "E0226",
        "equation `force` of element `r` (`R`) is -inf at its initial state",
        "m.cell:2:53",
    );
}

#[test]
fn e0118_param_not_finite() {
    expect_only(
        &cell(&["param k = 1;", "param a = 1/0;", "force = a*k;"]),
        "E0118",
        "param `a` evaluates to inf",
        "m.cell:3:7",
    );
    expect_only(
        &cell(&["param a = sqrt(-1);", "force = a;"]),
        "E0118",
        "param `a` evaluates to NaN",
        "m.cell:2:7",
    );
}

#[test]
fn e0118_param_override_not_finite() {
    expect_only(
        &array(&["cell = Spring(k = 1/0); mass = 1;", FP3]),
        "E0118",
        "the value of `k` evaluates to inf",
        "m.cell:5:19",
    );
}

#[test]
fn e0118_mass_not_finite() {
    expect(
        &array(&["cell = Spring; mass = 0/0;", FP3]),
        "E0118",
        "a mass evaluates to NaN",
        "m.cell:5:23",
    );
    expect_only(
        &array(&[BASE, FP3, "mass 2 = ln(0);"]),
        "E0118",
        "a mass evaluates to -inf",
        "m.cell:7:10",
    );
}

#[test]
fn e0118_gain_not_finite() {
    expect_only(
        &array(&[BASE, FP3, "group g = [1..3] gain 1/0;"]),
        "E0118",
        "the gain of group `g` evaluates to inf",
        "m.cell:7:23",
    );
}

const DERIVED: &str = "cell D { param k = 1; param j = 1/k; input u; force = j*u; }";

#[test]
fn e0118_derived_param_of_a_cell_override() {
    let src = format!("{DERIVED}\narray A {{\ncell = D; mass = 1;\nfingerprint = [# | 3 ; 2 | #];\ncell 2 = D(k = 0);\n}}");
    let c = expect_only(
        &src,
        "E0118",
        "param `j` of cell 2 evaluates to inf",
        "m.cell:5:1",
    );
    rendered_has(&c, "defined here");
}

#[test]
fn e0118_derived_param_of_the_default_cell() {
    let src = format!(
        "{DERIVED}\narray A {{\n    cell = D(k = 0); mass = 1;\nfingerprint = [# | 3 ; 2 | #];\n}}"
    );
    expect_only(
        &src,
        "E0118",
        "param `j` of cell 1 evaluates to inf",
        "m.cell:3:5",
    );
}

// ------------------------------------------------------------------------------------------
// E0201–E0224: arrays

#[test]
fn e0201_no_topology() {
    expect_only(
        &array(&[BASE]),
        "E0201",
        "array `A` has no topology",
        "m.cell:4:7",
    );
}

#[test]
fn e0202_fingerprint_and_connect() {
    expect_only(
        &array(&[BASE, "fingerprint = [# | 1 ; 1 | #];", "connect 1: 1 -> 2;"]),
        "E0202",
        "array `A` has both a fingerprint and `connect` lines",
        "m.cell:6:1",
    );
}

#[test]
fn e0203_two_fingerprints() {
    expect_only(
        &array(&[BASE, FP3, "  fingerprint = [# | 1 ; 1 | #];"]),
        "E0203",
        "array `A` has two fingerprints",
        "m.cell:7:3",
    );
}

#[test]
fn e0204_unknown_cell_type() {
    let c = expect_only(
        &array(&["cell = Sprng; mass = 1;", FP3]),
        "E0204",
        "unknown cell type `Sprng`",
        "m.cell:5:8",
    );
    rendered_has(&c, "did you mean `Spring`?");
}

#[test]
fn e0204_not_reported_for_a_broken_cell_type() {
    // `B` exists but has its own error: no second error for the array that uses it.
    let c = compile_str(
        "m.cell",
        "cell B { force = q; }\narray A { cell = B; mass = 1; fingerprint = [# | 1 ; 1 | #]; }",
    );
    assert_eq!(codes(&c), ["E0106"], "{}", summary(&c));
}

#[test]
fn e0205_unknown_param_in_override() {
    let c = expect_only(
        &array(&["cell = Spring(kk = 2); mass = 1;", FP3]),
        "E0205",
        "cell `Spring` has no param `kk`",
        "m.cell:5:15",
    );
    rendered_has(&c, "its params are `k`");
}

#[test]
fn e0206_mass_not_constant() {
    expect(
        &array(&["cell = Spring; mass = m;", FP3]),
        "E0206",
        "a mass must be a constant",
        "m.cell:5:23",
    );
    expect_only(
        &array(&[BASE, FP3, "mass 2 = 2*m;"]),
        "E0206",
        "a mass must be a constant",
        "m.cell:7:12",
    );
}

#[test]
fn e0206_param_override_not_constant() {
    expect_only(
        &array(&["cell = Spring(k = xR); mass = 1;", FP3]),
        "E0206",
        "the value of `k` must be a constant",
        "m.cell:5:19",
    );
}

#[test]
fn e0206_gain_not_constant() {
    expect_only(
        &array(&[BASE, FP3, "group g = [1..3] gain u;"]),
        "E0206",
        "the gain of group `g` must be a constant",
        "m.cell:7:23",
    );
}

#[test]
fn e0207_cell_zero() {
    expect_only(
        &array(&[BASE, FP3, "cell 0 = Rod;"]),
        "E0207",
        "cells are numbered from 1",
        "m.cell:7:6",
    );
}

#[test]
fn e0207_mass_zero() {
    expect_only(
        &array(&[BASE, FP3, "mass 0 = 2;"]),
        "E0207",
        "are numbered from 1",
        "m.cell:7:6",
    );
}

#[test]
fn e0207_mass_zero_message_spelling() {
    expect_only(
        &array(&[BASE, FP3, "mass 0 = 2;"]),
        "E0207",
        "masses are numbered from 1",
        "m.cell:7:6",
    );
    expect_only(
        &array(&[BASE, "connect 1: 1 -> 2;", "connect 2: 0 -> 2;"]),
        "E0207",
        "masses are numbered from 1",
        "m.cell:7:12",
    );
}

#[test]
fn e0207_in_a_group_range() {
    expect_only(
        &array(&[BASE, FP3, "group g = [0..3];"]),
        "E0207",
        "cells are numbered from 1",
        "m.cell:7:12",
    );
}

#[test]
fn e0207_in_connect() {
    expect_only(
        &array(&[BASE, "connect 1: 1 -> 2;", "connect 2: 0 -> 2;"]),
        "E0207",
        "are numbered from 1",
        "m.cell:7:12",
    );
    expect_only(
        &array(&[BASE, "connect 0: 1 -> 2;"]),
        "E0207",
        "cells are numbered from 1",
        "m.cell:6:9",
    );
}

#[test]
fn e0208_cell_connected_twice() {
    let c = expect_only(
        &array(&[BASE, "connect 1: 1 -> 2;", "connect 1: 2 -> 3;"]),
        "E0208",
        "cell 1 is connected twice",
        "m.cell:7:9",
    );
    rendered_has(&c, "first connection");
}

#[test]
fn e0209_cell_number_without_connect() {
    expect_only(
        &array(&[BASE, "connect 1: 1 -> 2;", "connect 3: 2 -> 3;"]),
        "E0209",
        "cell 2 of array `A` has no left or right mass",
        "m.cell:4:7",
    );
}

#[test]
fn e0210_cell_on_one_mass() {
    expect_only(
        &array(&[BASE, "connect 1: 1 -> 2;", "connect 2: 2 -> 2;"]),
        "E0210",
        "cell 2 connects mass 2 to itself",
        "m.cell:7:1",
    );
}

#[test]
fn e0211_mass_without_cells() {
    expect_only(
        &array(&[BASE, "connect 1: 1 -> 3;"]),
        "E0211",
        "mass 2 of array `A` is connected to no cell",
        "m.cell:4:7",
    );
}

#[test]
fn e0212_mass_off_the_path() {
    let c = expect_only(
        &array(&[BASE, "connect 1: 1 -> 3;", "connect 2: 1 -> 2;"]),
        "E0212",
        "mass 2 of array `A` is on no path from the left end (mass 1) to the right end (mass 3)",
        "m.cell:7:1",
    );
    rendered_has(&c, "mass 2 hangs here");
}

#[test]
fn e0213_cell_out_of_range() {
    let c = expect_only(
        &array(&[BASE, FP3, "cell 4 = Rod;"]),
        "E0213",
        "there is no cell 4 in array `A`",
        "m.cell:7:6",
    );
    rendered_has(&c, "out of range: the array has 3 cells");
}

#[test]
fn e0213_mass_out_of_range() {
    expect_only(
        &array(&[BASE, FP3, "mass 7 = 2;"]),
        "E0213",
        "there is no mass 7 in array `A`",
        "m.cell:7:6",
    );
}

#[test]
fn e0213_group_range_end_out_of_range() {
    expect_only(
        &array(&[BASE, FP3, "group g = [2..9];"]),
        "E0213",
        "there is no cell 9 in array `A`",
        "m.cell:7:15",
    );
}

#[test]
fn e0214_default_cell_twice() {
    expect_only(
        &array(&[BASE, FP3, "cell = Rod;"]),
        "E0214",
        "array `A` sets its default cell twice",
        "m.cell:7:1",
    );
}

#[test]
fn e0214_cell_type_twice() {
    expect_only(
        &array(&[BASE, FP3, "cell 2 = Rod;", "cell 1..2 = Spring;"]),
        "E0214",
        "cell 2 is given a type twice",
        "m.cell:8:1",
    );
}

#[test]
fn e0214_default_mass_twice() {
    expect_only(
        &array(&[BASE, FP3, "mass = 2;"]),
        "E0214",
        "array `A` sets its default mass twice",
        "m.cell:7:1",
    );
}

#[test]
fn e0214_mass_twice() {
    expect_only(
        &array(&[BASE, FP3, "mass 2 = 2;", "mass 2 = 3;"]),
        "E0214",
        "mass 2 is given twice",
        "m.cell:8:1",
    );
}

#[test]
fn e0215_cells_without_type() {
    expect_only(
        &array(&["mass = 1;", FP3, "cell 2 = Rod;"]),
        "E0215",
        "cells 1, 3 of array `A` have no cell type",
        "m.cell:4:7",
    );
}

#[test]
fn e0216_mass_not_positive() {
    expect(
        &array(&["cell = Spring; mass = -1;", FP3]),
        "E0216",
        "a mass must be positive, not -1",
        "m.cell:5:23",
    );
    expect_only(
        &array(&[BASE, FP3, "mass 2 = 0;"]),
        "E0216",
        "a mass must be positive, not 0",
        "m.cell:7:10",
    );
}

#[test]
fn invalid_default_mass_does_not_cascade_into_e0217() {
    for (mass, code) in [("-1", "E0216"), ("m", "E0206"), ("0/0", "E0118")] {
        let src = array(&[&format!("cell = Spring; mass = {mass};"), FP3]);
        let c = expect(&src, code, "a mass", "m.cell:5:23");
        assert_eq!(codes(&c), [code], "{}", summary(&c));
    }
}

#[test]
fn e0217_inner_mass_without_value() {
    expect_only(
        &array(&["cell = Spring;", FP3]),
        "E0217",
        "mass 2 of array `A` has no value",
        "m.cell:4:7",
    );
}

#[test]
fn e0218_group_defined_twice() {
    expect_only(
        &array(&[BASE, FP3, "group g = [1];", "group g = [2, 3];"]),
        "E0218",
        "group `g` is defined twice",
        "m.cell:8:7",
    );
}

#[test]
fn e0219_cell_listed_twice_in_a_group() {
    expect_only(
        &array(&[BASE, FP3, "group g = [1..2, 2, 3];"]),
        "E0219",
        "group `g` lists cell 2 twice",
        "m.cell:7:11",
    );
}

#[test]
fn e0219_input_driven_by_two_groups() {
    let c = expect_only(
        &array(&[BASE, FP3, "group g = [1..2];", "group h = [2, 3];"]),
        "E0219",
        "input `u` of cell 2 is driven by two groups: `g` and `h`",
        "m.cell:8:11",
    );
    rendered_has(&c, "already in group `g`");
}

#[test]
fn e0220_group_drives_a_cell_without_input() {
    let c = expect_only(
        &array(&[BASE, FP3, "cell 3 = Rod;", "group g = [2..3];"]),
        "E0220",
        "group `g` drives cell 3, which has no input",
        "m.cell:8:11",
    );
    rendered_has(&c, "`Rod` declares no `input`");
}

#[test]
fn e0221_drives_an_unknown_input() {
    let c = expect_only(
        &array(&[
            "cell = Two; mass = 1;",
            FP3,
            "group g = [1] drives c;",
            "group h = [2..3] drives a;",
        ]),
        "E0221",
        "cell 1 (`Two`) has no input `c`",
        "m.cell:7:22",
    );
    rendered_has(&c, "its inputs are `a`, `b`");
}

#[test]
fn e0222_several_inputs_without_drives() {
    let c = expect_only(
        &array(&[
            "cell = Two; mass = 1;",
            FP3,
            "group g = [1..3] drives a;",
            "  group h = [2];",
        ]),
        "E0222",
        "cell 2 (`Two`) has several inputs: group `h` must say which it drives",
        "m.cell:8:3",
    );
    rendered_has(&c, "add `drives a`");
}

#[test]
fn e0223_empty_group() {
    expect_only(
        &array(&[BASE, FP3, "group g = [];"]),
        "E0223",
        "group `g` drives no cells",
        "m.cell:7:11",
    );
}

#[test]
fn e0223_empty_group_is_reported() {
    // The code and message are right; only the location is wrong (see `e0223_empty_group`).
    let c = compile_str("m.cell", &array(&[BASE, FP3, "group g = [];"]));
    assert_eq!(codes(&c), ["E0223"], "{}", summary(&c));
    assert!(c.diagnostics[0]
        .message
        .contains("group `g` drives no cells"));
}

#[test]
fn e0224_empty_range() {
    let c = expect_only(
        &array(&[BASE, FP3, "group g = [3..1];"]),
        "E0224",
        "empty range 3..1",
        "m.cell:7:12",
    );
    rendered_has(&c, "write `1..3`");
}

// ------------------------------------------------------------------------------------------
// E0300: fingerprints (the fingerprint text starts at m.cell:6:15)

#[test]
fn e0300_mask_names_a_cell_that_does_not_exist() {
    expect_only(
        &fingerprint("[# | 3 ; 1 | #]"),
        "E0300",
        "malformed fingerprint: mass 2 (layer 2) takes cell 2 of the previous layer, but only 1 cell",
        "m.cell:6:20",
    );
}

#[test]
fn e0300_cell_covered_twice() {
    expect_only(
        &fingerprint("[# | 1, 1 | 3 ; 1 | 1, 1 | #]"),
        "E0300",
        "cell 1 (cell 1 of layer 1) is taken twice: by mass 2 and mass 3",
        "m.cell:6:23",
    );
}

#[test]
fn e0300_cell_not_covered() {
    expect_only(
        &fingerprint("[# | 1 ; 2 | #]"),
        "E0300",
        "cell 2 leaving layer 1 (from mass 1) reaches no mass of layer 2",
        "m.cell:6:20",
    );
}

#[test]
fn e0300_cells_not_covered_in_a_later_layer() {
    // layer 2 sends cells 3, 4, 5 (numbered after cells 1, 2 of layer 1); mask 1 takes only cell 3
    expect_only(
        &fingerprint("[# | 3 | 1 ; 2 | 3 | #]"),
        "E0300",
        "cells 4, 5 leaving layer 2 (from mass 2) reach no mass of layer 3",
        "m.cell:6:24",
    );
}

#[test]
fn e0300_long_list_of_uncovered_cells_is_cut_short() {
    let c = compile_str("m.cell", &fingerprint("[# | 1 ; 200 | #]"));
    let d = c
        .diagnostics
        .iter()
        .find(|d| d.code == "E0300")
        .expect("E0300");
    assert!(
        d.message.len() < 200,
        "{} characters: {}",
        d.message.len(),
        d.message
    );
}

#[test]
fn e0300_hash_in_the_front_row() {
    expect_only(
        &fingerprint("[# | # ; 1 | #]"),
        "E0300",
        "`#` in the front row of layer 2",
        "m.cell:6:20",
    );
}

#[test]
fn e0300_hash_in_the_back_row() {
    expect_only(
        &fingerprint("[# | 1 | 1 ; # | 1 | #]"),
        "E0300",
        "`#` in the back row of layer 1",
        "m.cell:6:28",
    );
}

#[test]
fn e0300_mask_in_the_first_layer() {
    expect_only(
        &fingerprint("[1 | 1 ; 1 | #]"),
        "E0300",
        "the first layer is the left end and has no incoming cells",
        "m.cell:6:16",
    );
}

#[test]
fn e0300_count_in_the_last_layer() {
    expect_only(
        &fingerprint("[# | 1 ; 1 | 1]"),
        "E0300",
        "the last layer is the right end and sends no cells onward",
        "m.cell:6:28",
    );
}

#[test]
fn e0300_rows_with_different_layer_counts() {
    expect_only(
        &fingerprint("[# | 1 | 1 ; 1 | #]"),
        "E0300",
        "the front row has 3 layers but the back row has 2",
        "m.cell:6:15",
    );
}

#[test]
fn e0300_layer_with_different_mass_counts() {
    expect_only(
        &fingerprint("[# | 1, 2 | 3 ; 2 | 1 | #]"),
        "E0300",
        "layer 2 lists 2 masses in the front row but 1 in the back row",
        "m.cell:6:35",
    );
}

#[test]
fn e0300_empty_layer() {
    // The empty layer has no token: the diagnostic points where it would be, at the next `|`.
    expect_only(
        &fingerprint("[# | | 1 ; 1 | 1 | #]"),
        "E0300",
        "layer 2 is empty",
        "m.cell:6:20",
    );
    expect_only(
        &fingerprint("[# | 1 | 1 ; 1 |  | #]"),
        "E0300",
        "layer 2 is empty",
        "m.cell:6:33",
    );
}

#[test]
fn e0300_mask_of_zero() {
    expect_only(
        &fingerprint("[# | 0 ; 1 | #]"),
        "E0300",
        "mask `0` in layer 2 selects no cells",
        "m.cell:6:20",
    );
}

#[test]
fn e0300_count_of_zero() {
    expect_only(
        &fingerprint("[# | 1 | 1 ; 1 | 0 | #]"),
        "E0300",
        "a mass of layer 2 sends no cells to the right",
        "m.cell:6:32",
    );
}

#[test]
fn e0300_count_not_decimal() {
    expect_only(
        &fingerprint("[# | 1 ; A | #]"),
        "E0300",
        "`A` is not a cell count",
        "m.cell:6:24",
    );
    expect_only(
        &fingerprint("[# | 1 ; &1 | #]"),
        "E0300",
        "`&1` is not a cell count",
        "m.cell:6:24",
    );
}

#[test]
fn e0300_only_one_layer() {
    expect_only(
        &fingerprint("[# ; #]"),
        "E0300",
        "a fingerprint needs at least two layers",
        "m.cell:6:15",
    );
}

#[test]
fn e0300_first_layer_with_two_masses() {
    expect_only(
        &fingerprint("[#, # | 3 ; 1, 1 | #]"),
        "E0300",
        "layer 1 is the left end and holds exactly one mass, not 2",
        "m.cell:6:16",
    );
}

#[test]
fn e0300_last_layer_with_two_masses() {
    expect_only(
        &fingerprint("[# | 1, 2 ; 2 | #, #]"),
        "E0300",
        "layer 2 is the right end and holds exactly one mass, not 2",
        "m.cell:6:31",
    );
}

#[test]
fn e0300_every_malformed_entry_is_reported() {
    let src = fingerprint("[# | # | 0 ; 0 | 1 | #]");
    let c = compile_str("m.cell", &src);
    assert_eq!(codes(&c), ["E0300", "E0300", "E0300"], "{}", summary(&c));
    expect(
        &src,
        "E0300",
        "a mass of layer 1 sends no cells",
        "m.cell:6:28",
    );
    expect(
        &src,
        "E0300",
        "`#` in the front row of layer 2",
        "m.cell:6:20",
    );
    expect(
        &src,
        "E0300",
        "mask `0` in layer 3 selects no cells",
        "m.cell:6:24",
    );
}

#[test]
fn e0300_from_the_command_line_form() {
    let (sources, r) = cellc::fingerprint_str("<fingerprint>", "[# | 3 ; 1 | #]");
    let errs = r.expect_err("malformed");
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].code, "E0300");
    assert!(
        errs[0].message.contains("takes cell 2"),
        "{}",
        errs[0].message
    );
    assert_eq!(
        sources.location(errs[0].primary_span().unwrap()),
        "<fingerprint>:1:6"
    );
}

// ------------------------------------------------------------------------------------------
// W0201, W0202: warnings

#[test]
fn w0201_left_end_mass() {
    let c = expect_only(
        &array(&[BASE, FP3, "mass 1 = 2;"]),
        "W0201",
        "mass 1 is the left end of array `A`: its value has no effect",
        "m.cell:7:1",
    );
    assert!(c.module.is_some(), "a warning does not stop the model");
    assert_eq!(c.module.unwrap().arrays[0].mass, [None, Some(1.0), None]);
}

#[test]
fn w0201_right_end_mass() {
    let c = expect_only(
        &array(&[BASE, FP3, "mass 2..3 = 2;"]),
        "W0201",
        "mass 3 is the right end of array `A`: its value has no effect",
        "m.cell:7:1",
    );
    assert_eq!(c.module.unwrap().arrays[0].mass, [None, Some(2.0), None]);
}

#[test]
fn w0202_cells_in_no_group() {
    let c = expect_only(
        &array(&[BASE, FP3, "group g = [1, 2];"]),
        "W0202",
        "cell 3 of array `A` is in no group: its input stays 0",
        "m.cell:4:7",
    );
    assert!(c.module.is_some());
    expect_only(
        &array(&[BASE, FP3, "group g = [2];"]),
        "W0202",
        "cells 1, 3 of array `A` are in no group: their input stays 0",
        "m.cell:4:7",
    );
}

#[test]
fn w0202_not_for_cells_without_input() {
    let c = compile_str(
        "m.cell",
        &array(&[BASE, FP3, "cell 3 = Rod;", "group g = [1, 2];"]),
    );
    assert!(c.diagnostics.is_empty(), "{}", summary(&c));
}

// ------------------------------------------------------------------------------------------
// E0003 (files) and whole files

#[test]
fn e0003_unreadable_file() {
    let c = cellc::compile_file(Path::new("/nonexistent/dir/m.cell"));
    assert_eq!(codes(&c), ["E0003"]);
    assert!(c.diagnostics[0]
        .message
        .contains("cannot read /nonexistent/dir/m.cell"));
    assert!(c.module.is_none());
    assert!(
        c.render(false).contains("error[E0003]"),
        "{}",
        c.render(false)
    );
}

#[test]
fn all_errors_of_a_file_are_reported() {
    let src = "cell A { param k = 1; force = k*kk; }\ncell B { input u; }\narray X { cell = A; mass = 1; }";
    let c = compile_str("m.cell", src);
    assert_eq!(codes(&c), ["E0106", "E0111", "E0201"], "{}", summary(&c));
    expect(src, "E0106", "unknown name `kk` in cell `A`", "m.cell:1:33");
    expect(src, "E0111", "cell `B` gives no force", "m.cell:2:6");
    expect(src, "E0201", "array `X` has no topology", "m.cell:3:7");
    assert!(c.module.is_none());
}

#[test]
fn valid_model_has_no_diagnostics() {
    let c = compile_str(
        "m.cell",
        &array(&[
            BASE,
            FP3,
            "cell 3 = Spring(k = 2);",
            "mass 2 = 0.5;",
            "group g = [1..3] gain 2;",
        ]),
    );
    assert!(c.diagnostics.is_empty(), "{}", summary(&c));
    assert!(!c.has_errors());
    let m = c.module.expect("a model");
    assert!(m.cell("Spring").is_some() && m.cell("Rod").is_some() && m.cell("Two").is_some());
    let a = m.array("A").expect("array A");
    assert_eq!(a.topology.cells(), 3);
    assert_eq!(a.mass, [None, Some(0.5), None]);
    assert_eq!(a.controls.len(), 1);
    assert_eq!(a.controls[0].gain, 2.0);
}

#[test]
fn the_tour_example_compiles() {
    let c = compile_str(
        "examples/tour.cell",
        include_str!("../../examples/tour.cell"),
    );
    assert!(c.diagnostics.is_empty(), "{}", c.render(false));
    assert!(c.module.is_some());
}

#[test]
fn the_language_example_compiles() {
    let c = compile_str("language.cell", include_str!("models/language.cell"));
    assert!(c.diagnostics.is_empty(), "{}", c.render(false));
    let m = c.module.expect("a model");
    assert!(m.cell("DampedHill").is_some() && m.cell("Spring").is_some());

    let t = m.array("Thesis6").expect("Thesis6");
    assert_eq!(t.topology.cells(), 6);
    assert_eq!(t.topology.masses, 5);
    let names: Vec<&str> = t.controls.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["g1", "g2"]);
    let targets = |k: usize| -> Vec<(usize, usize)> {
        t.controls[k]
            .targets
            .iter()
            .map(|t| (t.cell, t.input))
            .collect()
    };
    assert_eq!(targets(0), [(0, 0), (1, 0)]);
    assert_eq!(targets(1), [(2, 0), (3, 0), (4, 0), (5, 0)]);
    assert_eq!(t.state_count(&m.cells), 12);
    assert!(t.fingerprint.is_some());
    assert_eq!(
        t.fingerprint.as_ref().unwrap().to_string(),
        "[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]"
    );
    let kse = |cell: usize| t.variant_of(cell).params[1];
    assert_eq!(kse(2), 400.0, "cell 3 overrides kse");
    assert_eq!(kse(0), 386.52, "cell 1 keeps the default kse");
    assert_eq!(kse(5), 386.52);
    assert_eq!(t.variants.len(), 2, "cells other than 3 share one variant");
    // Masses are numbered from 1 with mass 1 the left end (README, W0201, `connect`), so
    // `mass 2 = 0.02` sets the first inner mass, index 1.
    assert_eq!(
        t.mass,
        [None, Some(0.02), Some(0.01583), Some(0.01583), None]
    );

    let e = m.array("Explicit").expect("Explicit");
    assert_eq!(e.topology.cells(), 3);
    assert_eq!(e.topology.masses, 3);
    assert!(e.fingerprint.is_none(), "cell 3 skips mass 2: not layered");
    let names: Vec<&str> = e.controls.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["theta[1]", "theta[2]", "theta[3]"]);
    assert_eq!(e.mass, [None, Some(1.0), None]);
}

// ------------------------------------------------------------------------------------------
// bugs that abort the process: run one at a time (`--ignored --exact <name>`)

#[test]
fn huge_cell_number_in_connect_is_an_error() {
    let src = array(&[BASE, "connect 4000000000: 1 -> 2;"]);
    let c = compile_str("m.cell", &src);
    assert!(c.has_errors(), "{}", summary(&c));
    expect(
        &src,
        "E0209",
        "numbers its cells up to 4000000000",
        "m.cell:6:1",
    );
}

#[test]
fn huge_mass_number_in_connect_is_an_error() {
    let src = array(&[BASE, "connect 1: 1 -> 4000000000;"]);
    let c = compile_str("m.cell", &src);
    assert!(c.has_errors(), "{}", summary(&c));
}

// ------------------------------------------------------------------------------------------
// golden files: compiler/tests/diagnostics/*.cell → *.stderr (testkit::golden)

fn tests_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests")
}

#[test]
fn golden_files() {
    let dir = tests_dir().join("diagnostics");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "cell"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 8,
        "expected the golden .cell files in {}",
        dir.display()
    );
    let mut failures = Vec::new();
    for path in &files {
        let file = path.file_name().unwrap().to_string_lossy();
        let name = format!("diagnostics/{file}");
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let rendered = compile_str(&name, &text).render(false);
        assert!(!rendered.is_empty(), "{name} should show some diagnostics");
        if let Err(e) = testkit::golden::check(&path.with_extension("stderr"), &rendered) {
            failures.push(format!("{name}: {e}"));
        }
    }
    testkit::golden::assert_all(&failures);
}

// ------------------------------------------------------------------------------------------
// params of arrays and systems (tunable params)

const STATEFUL: &str = "cell S { param k = 1.0; state w = k; force = k*(xR - xL); der(w) = -w; }";
const DRIVEN: &str = "cell D { param k = 1.0; input u; force = k*(xR - xL) + u; }";

#[test]
fn e0240_param_declared_twice() {
    let src = [
        STATEFUL,
        "array A {",
        "    tunable param kt = 2.0;",
        "    param kt = 3.0;",
        "    cell = S;",
        "    mass = 1.0;",
        "    fingerprint = [# | 1 ; 1 | #];",
        "}",
    ]
    .join("\n");
    expect(
        &src,
        "E0240",
        "`kt` is declared twice in array `A`",
        "m.cell:4:11",
    );
}

#[test]
fn e0241_tunable_param_in_an_initial_value() {
    let src = [
        STATEFUL,
        "array A {",
        "    tunable param kt = 2.0;",
        "    cell = S(k = 2*kt);",
        "    mass = 1.0;",
        "    fingerprint = [# | 1 ; 1 | #];",
        "}",
    ]
    .join("\n");
    expect(&src, "E0241", "initial value of state `w`", "m.cell:4:14");
}

#[test]
fn e0241_tunable_param_as_a_gain_or_a_param_value() {
    let src = [
        DRIVEN,
        "system Sys {",
        "    tunable param g = 2.0;",
        "    param h = 3*g;",
        "    node a fixed;",
        "    node b mass 1.0;",
        "    element e = D(k = h) between a b;",
        "}",
        "array A {",
        "    tunable param g = 2.0;",
        "    cell = D(k = g);",
        "    fingerprint = [# | 1 ; 1 | #];",
        "    group one = [1] gain g;",
        "}",
    ]
    .join("\n");
    expect(&src, "E0241", "param `h` must be a constant", "m.cell:4:17");
    expect(&src, "E0241", "the gain of group `one`", "m.cell:13:26");
}

#[test]
fn e0242_tunable_in_a_cell() {
    let src = "cell T { tunable param k = 1.0; force = k*(xR - xL); }";
    expect(
        src,
        "E0242",
        "param `k` of cell `T` cannot be tunable",
        "m.cell:1:10",
    );
}

#[test]
fn e0243_tunable_param_named_like_an_input() {
    let src = [
        DRIVEN,
        "array A {",
        "    tunable param zL = 2.0;",
        "    cell = D;",
        "    fingerprint = [# | 1 ; 1 | #];",
        "    group g = [1];",
        "}",
    ]
    .join("\n");
    expect(&src, "E0243", "tunable param `zL`", "m.cell:3:19");
}

#[test]
fn e0206_unknown_name_suggests_a_param() {
    let src = [
        DRIVEN,
        "array A {",
        "    tunable param stiff = 2.0;",
        "    cell = D(k = stif);",
        "    fingerprint = [# | 1 ; 1 | #];",
        "    group g = [1];",
        "}",
    ]
    .join("\n");
    let c = expect(
        &src,
        "E0206",
        "the value of `k` must be a constant",
        "m.cell:4:18",
    );
    assert!(
        c.render(false).contains("did you mean the param `stiff`?"),
        "{}",
        c.render(false)
    );
}

#[test]
fn tunable_params_check_clean() {
    let c = compile_str("tunable.cell", include_str!("../../examples/tunable.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    assert!(c.diagnostics.is_empty(), "{}", c.render(false));
}

/// A warning about one array is shown to a command on that array, or on a system that holds
/// it, and left out for the file's other models; errors and `render` show everything.
#[test]
fn warnings_about_other_models_are_left_out_for_one_model() {
    let src = "cell Spring { param k = 1.0; input u; force = k*(xR - xL) + u; }\n\
               array Idle { cell = Spring; mass = 1.0; fingerprint = [# | 3 | 1 ; 2 | 1 | #]; group one = [1]; }\n\
               array Busy { cell = Spring; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; group all = [1]; }\n\
               system Holds { node base fixed; node tip mass 0.1; element act = Idle between base tip; output x = tip.x; }\n\
               system Other { node base fixed; node tip mass 0.1; element act = Busy between base tip; output x = tip.x; }\n";
    let c = compile_str("two.cell", src);
    assert!(!c.has_errors(), "{}", c.render(false));
    assert_eq!(codes(&c), ["W0202"]);
    let all = c.render(false);
    assert!(all.contains("array `Idle`"), "{all}");
    for shown in ["Idle", "Holds"] {
        let r = c.render_for(shown, false);
        assert!(
            r.contains("warning[W0202]") && r.contains("array `Idle`"),
            "{shown}: {r}"
        );
    }
    for quiet in ["Busy", "Other", "NoSuchModel"] {
        assert_eq!(c.render_for(quiet, false), "", "{quiet}");
    }
    // with an error in the file, every diagnostic is shown whatever the model
    let bad = format!(
        "{src}array Broken {{ cell = Nope; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }}\n"
    );
    let c = compile_str("bad.cell", &bad);
    assert!(c.has_errors());
    assert_eq!(c.render_for("Busy", false), c.render(false));
}

/// 10⁵ errors once gave 30 MB of stderr: the first MAX_SHOWN are shown and a note counts
/// the rest.
#[test]
fn the_number_of_diagnostics_shown_is_capped() {
    let src: String = (0..1000)
        .map(|i| format!("cell C{i} {{ force = ; }}\n"))
        .collect();
    let c = cellc::compile_str("m.cell", &src);
    let n = c.errors().count();
    assert!(n >= 1000, "{n}");
    let text = c.render(false);
    let shown = cellc::diagnostics::MAX_SHOWN;
    assert_eq!(text.matches("error[").count(), shown, "{}", &text[..500]);
    assert!(
        text.contains(&format!("note: … and {} more errors", n - shown)),
        "{}",
        &text[text.len() - 400..]
    );
}

/// A 100,000-character line is not echoed whole: a window around the caret is, and the
/// location is still the column in the whole line.
#[test]
fn a_long_line_is_cut_around_the_caret() {
    let pad = " ".repeat(50_000);
    let src = format!("cell C {{ param k = 1;{pad}force = k*(xR - xL) + nope;{pad} }}\n");
    let c = cellc::compile_str("m.cell", &src);
    let text = c.render(false);
    assert!(text.contains("error[E0"), "{text}");
    let col = src.find("nope").unwrap() + 1;
    assert!(text.contains(&format!("m.cell:1:{col}")), "{text}");
    assert!(text.len() < 2_000, "{} bytes", text.len());
    assert!(text.contains("…") && text.contains("+ nope;"), "{text}");
    // the caret is under `nope`
    let line = text.lines().find(|l| l.contains("+ nope;")).unwrap();
    let caret = text
        .lines()
        .skip_while(|l| !l.contains("+ nope;"))
        .nth(1)
        .unwrap();
    let chars = |s: &str, i: usize| s[..i].chars().count();
    let at = chars(line, line.find("nope").unwrap());
    assert_eq!(
        chars(caret, caret.find('^').unwrap()),
        at,
        "{line}\n{caret}"
    );
    // a short line is shown whole, as before
    let c = cellc::compile_str("m.cell", "cell C { force = k; }\n");
    assert!(c.render(false).contains("1 │ cell C { force = k; }"));
}
