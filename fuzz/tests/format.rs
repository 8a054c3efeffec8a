//! The formatter over the fuzzer's output: every grammar-generated model and every mutated
//! seed model that parses is formatted, formatting again changes nothing, and the formatted
//! text compiles to the same diagnostics and stamped equations ([`testkit::format::check`]).

use std::path::PathBuf;

use testkit::format::{check, Checked};

#[test]
fn generated_and_mutated_models_format_to_the_same_equations() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let seeds = cellarray_fuzz::seeds(&root);
    let mut rng = cellarray_fuzz::Rng::new(32);
    let mut inputs: Vec<String> = (0..150)
        .map(|_| cellarray_fuzz::generate(&mut rng))
        .collect();
    for _ in 0..150 {
        let (_, seed) = rng.pick(&seeds);
        inputs.push(cellarray_fuzz::mutate(&mut rng, seed));
    }
    let (mut failures, mut formatted, mut models) = (Vec::new(), 0, 0);
    for (i, text) in inputs.iter().enumerate() {
        match check(&format!("input {i}"), text, &root.join("examples")) {
            Ok(Checked::Formatted { models: m, .. }) => {
                formatted += 1;
                models += m;
            }
            Ok(Checked::Refused) => {}
            Err(e) => failures.push(format!("{e}\n--- input ---\n{text}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // most generated models parse, so the comparison ran on many
    assert!(formatted >= 150, "{formatted} formatted");
    assert!(models >= 100, "{models} models compared");
}
