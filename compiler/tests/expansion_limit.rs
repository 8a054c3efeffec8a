//! The limit on a model's expanded size (E0130): macro-cells nested ten wide stand for 10^k
//! cells in a file of a few lines; such a model is refused at the use that makes it too
//! large, before it is expanded, and the limit can be raised (`CompileOptions::max_cells`).
//! The peak of the bytes held while compiling is measured with `testkit::alloc::Peak`.

use std::path::Path;

use cellc::{Compilation, CompileOptions};

#[global_allocator]
static ALLOC: testkit::alloc::Peak = testkit::alloc::Peak;

/// Macro-cells nested `wide` × `deep`: array `Ak` holds `wide` cells `M(k-1)`, each the
/// system `S(k-1)` around array `A(k-1)`; `A1` holds `wide` equation cells. `Ak` stands for
/// `wide^k` cells (parallel, so no masses), each with its own input.
fn nested(wide: usize, deep: usize) -> String {
    let mask = format!("{:X}", (1u128 << wide) - 1);
    let mut s =
        String::from("cell C { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n");
    let mut prev = "C".to_string();
    for i in 1..=deep {
        s += &format!("array A{i} {{ cell = {prev}; mass = 1.0; fingerprint = [# | {mask} ; {wide} | #]; }}\n");
        if i < deep {
            s += &format!("system S{i} {{ node left port; node right port; element a = A{i} between left right; }}\n");
            s += &format!("cell M{i} = system S{i};\n");
            prev = format!("M{i}");
        }
    }
    s
}

fn compile(src: &str, max_cells: u64) -> Compilation {
    cellc::driver::compile_str_in_with(
        "nested.cell",
        src,
        Path::new("."),
        None,
        &CompileOptions { max_cells },
    )
}

/// The one error of `c`: its code, message and `line:col`.
fn only_error(c: &Compilation) -> (String, String, String) {
    let errors: Vec<_> = c.errors().collect();
    assert_eq!(errors.len(), 1, "{}", c.render(false));
    let d = errors[0];
    let at = c.sources.location(d.primary_span().expect("located"));
    (d.code.to_string(), d.message.clone(), at)
}

#[test]
fn a_model_of_a_hundred_billion_cells_is_refused_before_it_is_expanded() {
    // the campaign's model: 10 wide, 11 deep (10^11 cells), 1.7 KB of text
    let src = nested(10, 11);
    assert!(src.len() < 2000);
    let mut c = None;
    let peak = testkit::alloc::peak_bytes(|| c = Some(compile(&src, 10_000)));
    let c = c.unwrap();
    let (code, message, at) = only_error(&c);
    assert_eq!(code, "E0130");
    // A5 (10^5 cells) is the first past 10^4: refused at its `cell = M4;`
    assert_eq!(at, "nested.cell:14:12", "{}", c.render(false));
    assert!(
        message.contains(
            "array `A5` expands to 100000 cells and masses, more than the limit of 10000"
        ),
        "{message}"
    );
    let shown = c.render(false);
    assert!(
        shown.contains("^^^^^^^^^^ 10 × `M4`, 10000 cells and masses each"),
        "{shown}"
    );
    // nothing past the limit was built: A4 and its system hold 10^4 inputs each
    assert!(peak < 20 << 20, "{} MB held while refusing", peak >> 20);

    // with the default limit (a million), the same model stops at A7
    let mut c = None;
    let peak = testkit::alloc::peak_bytes(|| c = Some(compile(&src, cellc::sema::size::MAX_CELLS)));
    let c = c.unwrap();
    let (code, message, at) = only_error(&c);
    assert_eq!((code.as_str(), at.as_str()), ("E0130", "nested.cell:20:12"));
    assert!(
        message.contains("array `A7` expands to 1e7 cells and masses"),
        "{message}"
    );
    assert!(peak < 1 << 30, "{} MB held while refusing", peak >> 20);
}

#[test]
fn the_limit_counts_cells_and_masses_and_can_be_raised() {
    // A3 is 1000 cells exactly
    let src = nested(10, 3);
    assert!(!compile(&src, 1000).has_errors());
    let (code, message, _) = only_error(&compile(&src, 999));
    assert_eq!(code, "E0130");
    assert!(
        message.contains("array `A3` expands to 1000 cells"),
        "{message}"
    );

    // ten cells in series: ten cells and nine masses
    let series = "cell C { force = xR - xL; }\n\
                  array A { cell = C; mass = 1; fingerprint = [# | 1 | 1 | 1 | 1 | 1 | 1 | 1 | 1 | 1 | 1 ; 1 | 1 | 1 | 1 | 1 | 1 | 1 | 1 | 1 | 1 | #]; }\n";
    assert!(!compile(series, 19).has_errors());
    let (code, message, at) = only_error(&compile(series, 18));
    assert_eq!((code.as_str(), at.as_str()), ("E0130", "nested.cell:2:11"));
    assert!(
        message.contains("expands to 19 cells and masses"),
        "{message}"
    );
}

#[test]
fn a_system_is_refused_at_the_element_that_passes_the_limit() {
    let src = format!(
        "{}system Big {{\n    node l fixed;\n    node m mass 1;\n    node r fixed;\n    element one = A3 between l m;\n    element two = A3 between m r;\n}}\n",
        nested(10, 3)
    );
    // l, m, r and the first A3: 1003; the second passes 1500
    let c = compile(&src, 1500);
    let (code, message, at) = only_error(&c);
    assert_eq!(code, "E0130");
    assert_eq!(at, "nested.cell:14:19", "{}", c.render(false));
    assert!(
        message
            .contains("system `Big` expands to 2003 cells and masses, more than the limit of 1500"),
        "{message}"
    );
    assert!(!compile(&src, 2003).has_errors());
}

#[test]
fn models_refused_by_the_limit_stay_refused_in_the_files_that_use_them() {
    // a macro-cell of a refused system is not reported again
    let src = format!("{}system T {{ node l port; node r port; element a = A3 between l r; }}\ncell N = system T;\narray Top {{ cell = N; mass = 1; fingerprint = [# | 3 ; 2 | #]; }}\n", nested(10, 3));
    let (code, _, at) = only_error(&compile(&src, 500));
    assert_eq!((code.as_str(), at.as_str()), ("E0130", "nested.cell:8:12"));
}
