//! A bounded run of macro-cells nested to random widths and depths (up to 12^12 cells in a
//! few lines): each is refused with E0130 past the expansion limit and compiles below it
//! (`cellarray_fuzz::nested`). Before the limit, the first large one took the memory of
//! the machine.

use std::path::PathBuf;

#[test]
fn nested_macro_cells_are_refused_past_the_limit_and_compile_below_it() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let mut rng = cellarray_fuzz::Rng::new(31);
    let (mut refused, mut compiled) = (0, 0);
    for _ in 0..60 {
        let n = cellarray_fuzz::nested::generate(&mut rng);
        if let Err(f) = cellarray_fuzz::nested::check(&n, &dir) {
            panic!("finding: {}\n--- input ---\n{}", f.what, f.input);
        }
        if n.size > cellc::sema::size::MAX_CELLS {
            refused += 1;
        } else {
            compiled += 1;
        }
    }
    // both answers were exercised
    assert!(
        refused >= 10 && compiled >= 10,
        "{refused} refused, {compiled} compiled"
    );
}
