//! Errors found only when a model is stamped point at the equation (and at the param that
//! made it fail), and a file that is not UTF-8 text, or not a file at all, is refused with
//! the place of its first bad byte or the reason.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::PathBuf;

fn temp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cellc-located-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The rendered stamping error of model `model` of `src` (its code first).
fn stamp_error(src: &str, model: &str) -> (String, String) {
    let c = cellc::compile_str("m.cell", src);
    assert!(!c.has_errors(), "{}", c.render(false));
    let module = c.module.as_ref().unwrap();
    let e = cellc::stamp::stamp(module, model).expect_err("stamping must fail");
    let d = *e
        .diagnostic
        .unwrap_or_else(|| panic!("not located: {}", e.message));
    (d.code.to_string(), c.sources.render(&[d], false))
}

#[test]
fn an_infinite_coefficient_points_at_the_equation_and_the_param() {
    let src = "cell RC {\n    param b = 4.9e-324;\n    state c = 0.0;\n    force = c;\n    \
               der(c) = (vR - c)/b;\n}\n\
               array A { cell = RC; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }\n";
    let (code, text) = stamp_error(src, "A");
    assert_eq!(code, "E0271", "{text}");
    assert!(text.contains("m.cell:5:5"), "at the der equation:\n{text}");
    assert!(
        text.contains("the coefficient of `vR` in `der(c)` is inf"),
        "{text}"
    );
    assert!(text.contains("param `b` is 5e-324 in this cell"), "{text}");
}

#[test]
fn the_reflex_example_with_a_tiny_fmax_points_into_the_muscle_cell() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let text = std::fs::read_to_string(root.join("reflex_rod.cell"))
        .unwrap()
        .replace("Fmax = 1420,", "Fmax = 1e-320,");
    let c = cellc::driver::compile_str_in("reflex.cell", &text, &root, None);
    assert!(!c.has_errors(), "{}", c.render(false));
    let module = c.module.as_ref().unwrap();
    let e = cellc::stamp::stamp(module, "ReflexRod").expect_err("not finite");
    let d = *e
        .diagnostic
        .unwrap_or_else(|| panic!("not located: {}", e.message));
    // the tiny Fmax makes a folded constant NaN (E0271); were the constants finite, the
    // equation's value at the initial state would be checked (E0270): both are located
    assert_eq!(d.code, "E0271");
    let text = c.sources.render(&[d], false);
    assert!(text.contains("haeufle2014.cell:"), "{text}");
    assert!(
        text.contains("force = F_MTU;"),
        "shows the equation:\n{text}"
    );
    assert!(
        text.contains("param `Fmax` is 1e-320 in this cell"),
        "{text}"
    );
}

#[test]
fn a_non_utf8_byte_is_given_as_line_and_column() {
    let p = temp("bad.cell", b"cell A {\n  param k = 1; // caf\xe9\n}\n");
    let c = cellc::compile_file(&p);
    let text = c.render(false);
    assert!(c.has_errors());
    assert!(
        text.contains("not UTF-8 text (byte 0xE9 at line 2, column 22)"),
        "{text}"
    );
    assert!(text.contains("bad.cell:2:22"), "{text}");
    assert!(!text.contains("offset"), "{text}");
}

#[test]
fn a_non_utf8_import_is_located_in_the_imported_file() {
    temp("lib.cell", b"// \xff\n");
    let p = temp("main.cell", b"import \"lib.cell\";\n");
    let c = cellc::compile_file(&p);
    let text = c.render(false);
    assert!(text.contains("E0005"), "{text}");
    assert!(text.contains("lib.cell:1:4"), "{text}");
}

#[test]
fn devices_and_directories_are_refused_at_once() {
    let dir = std::env::temp_dir();
    let c = cellc::compile_file(&dir);
    assert!(
        c.render(false).contains("it is a directory"),
        "{}",
        c.render(false)
    );
    #[cfg(unix)]
    {
        // a guard against reading for ever: the answer must come quickly
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(cellc::compile_file(std::path::Path::new("/dev/zero")).render(false));
        });
        let text = rx
            .recv_timeout(std::time::Duration::from_secs(60))
            .expect("reading /dev/zero hung");
        assert!(text.contains("it is a device"), "{text}");
    }
}

#[test]
fn a_file_over_the_limit_is_refused_naming_the_limit() {
    let big = vec![b' '; cellc::driver::MAX_MODEL_BYTES as usize + 10];
    let p = temp("big.cell", &big);
    let c = cellc::compile_file(&p);
    let text = c.render(false);
    assert!(text.contains("longer than 16 MiB"), "{text}");
    let _ = std::fs::remove_file(p);
}

// Found by the fuzzer (`fuzz/`): a division by a zero param inside `min(…)` folds to a NaN
// constant in the nonlinear part, finite at the initial state through the other branch;
// the generated C then held `NaN + inf * v5`, which gcc rejects.
#[test]
fn a_non_finite_constant_in_the_nonlinear_part_points_at_its_equation() {
    let src = "cell C0 {\n    param p2 = 0;\n    state w0 = 1;\n    force = xR - xL;\n    \
               der(w0) = min(1, xR*13.694/(p2)) - w0;\n}\n\
               array A { cell = C0; mass = 0.8; fingerprint = [# | 1 ; 1 | #]; }\n";
    let (code, text) = stamp_error(src, "A");
    assert_eq!(code, "E0271", "{text}");
    assert!(text.contains("m.cell:5:5"), "at der(w0):\n{text}");
    assert!(
        text.contains("is NaN once its params are folded in"),
        "{text}"
    );
    assert!(text.contains("param `p2` is 0 in this cell"), "{text}");
}

// Found by the fuzzer: two springs of k = 1e308 on one node give finite coefficients whose
// sum in A is -inf.
#[test]
fn coefficients_that_overflow_when_added_point_at_a_cell_on_the_node() {
    let src = "cell Spring { param k = 1e308; input theta; force = k*(xR - xL) + theta; }\n\
               array E { cell = Spring; mass = 1.0; connect 1: 1 -> 2; connect 2: 2 -> 3; \
               connect 3: 1 -> 3; }\n";
    let (code, text) = stamp_error(src, "E");
    assert_eq!(code, "E0271", "{text}");
    assert!(text.contains("entry (2, 1) of A is -inf"), "{text}");
    assert!(
        text.contains("m.cell:1:45"),
        "at the force equation:\n{text}"
    );
    assert!(text.contains("param `k` is 1e308"), "{text}");
}

#[test]
fn e0226_also_points_at_the_equation() {
    let src = "cell R {\n    param k = -1;\n    force = sqrt(k) + xR - xL;\n}\n\
               array A { cell = R; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n";
    let c = cellc::compile_str("m.cell", src);
    let text = c.render(false);
    assert!(text.contains("E0226"), "{text}");
    assert!(text.contains("force = sqrt(k) + xR - xL;"), "{text}");
    assert!(text.contains("this equation"), "{text}");
}

/// A model's C and FMU files are named after it: a name too long for a file name, and two
/// names with the same C name (`__x` and `x` overwrote each other's files), are E0121 at
/// the model's name.
#[test]
fn model_names_that_cannot_name_their_files_are_located() {
    let cell = "cell C { force = xR - xL; }\n";
    let array = |name: &str| {
        format!("array {name} {{ cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; }}\n")
    };
    let long = "M".repeat(10_000);
    let c = cellc::compile_str("m.cell", &format!("{cell}{}", array(&long)));
    let text = c.render(false);
    assert!(c.has_errors(), "{text}");
    assert!(
        text.contains("error[E0121]") && text.contains("m.cell:2:7"),
        "{text}"
    );
    assert!(text.contains("10000 characters long"), "{text}");
    assert!(!text.contains("File name too long"), "{text}");
    let c = cellc::compile_str("m.cell", &format!("{cell}{}{}", array("x"), array("__x")));
    let text = c.render(false);
    assert!(
        text.contains("error[E0121]") && text.contains("m.cell:3:7"),
        "{text}"
    );
    assert!(
        text.contains("`__x` and `x` have the same C name `x`"),
        "{text}"
    );
    // names that differ in C stay apart
    let c = cellc::compile_str("m.cell", &format!("{cell}{}{}", array("x"), array("x_2")));
    assert!(!c.has_errors(), "{}", c.render(false));
}
