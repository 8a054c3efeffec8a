//! No input makes the compiler panic: random bytes, random fingerprints and mutated valid
//! models all come back as a model or as diagnostics whose spans lie inside the source.

use proptest::prelude::*;

const SEEDS: [&str; 3] = [
    include_str!("../../examples/thesis6.cell"),
    include_str!("../../examples/tour.cell"),
    include_str!("models/language.cell"),
];

/// Fragments that tend to break parsers and checkers.
const TOKENS: [&str; 34] = [
    ";",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    "#",
    "|",
    ",",
    "..",
    "->",
    ":",
    "=",
    "0",
    "1",
    "99999999999999999999",
    "1e999",
    "FFFFFFFFFFFFFFFFFFFFFFFF",
    "&",
    "xL",
    "t",
    "der(",
    "if(",
    "force",
    "force_left",
    "cell",
    "array",
    "state w;",
    "group g = [1];",
    "é",
    "/*",
    "//",
    "\u{0}",
];

fn assert_sane(name: &str, text: &str) {
    let c = cellc::compile_str(name, text);
    for d in &c.diagnostics {
        for l in &d.labels {
            // a label may point into another file (the prelude's `Spring`, an import)
            let file = c.sources.text(l.span.file);
            assert!(
                l.span.lo <= l.span.hi && l.span.hi <= file.len(),
                "span {:?} out of range ({} bytes) in {:?}",
                l.span,
                file.len(),
                d
            );
            assert!(file.is_char_boundary(l.span.lo) && file.is_char_boundary(l.span.hi));
        }
    }
    // A model and errors never come together; rendering never fails.
    assert_eq!(c.module.is_some(), !c.has_errors());
    let _ = c.render(false);
}

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, usize),
    Duplicate(usize, usize),
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        let at = |p: usize, s: &str| {
            let mut p = p % (s.len() + 1);
            while !s.is_char_boundary(p) {
                p -= 1;
            }
            p
        };
        match *e {
            Edit::Delete(p, n) => {
                let a = at(p, &s);
                let b = at(a + n % 40, &s).max(a);
                s.replace_range(a..b, "");
            }
            Edit::Insert(p, t) => {
                let a = at(p, &s);
                s.insert_str(a, TOKENS[t % TOKENS.len()]);
            }
            Edit::Duplicate(p, n) => {
                let a = at(p, &s);
                let b = at(a + n % 80, &s).max(a);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
        }
    }
    s
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<usize>()).prop_map(|(p, n)| Edit::Delete(p, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(p, t)| Edit::Insert(p, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(p, n)| Edit::Duplicate(p, n)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        assert_sane("random.cell", &text);
    }

    #[test]
    fn random_token_soup_never_panics(toks in proptest::collection::vec(0..TOKENS.len(), 0..60)) {
        let text: String = toks.iter().map(|&t| TOKENS[t]).collect::<Vec<_>>().join(" ");
        assert_sane("soup.cell", &text);
    }

    #[test]
    fn mutated_models_never_panic(seed in 0..SEEDS.len(), edits in proptest::collection::vec(edit(), 1..6)) {
        let text = apply(SEEDS[seed], &edits);
        assert_sane("mutated.cell", &text);
    }

    #[test]
    fn random_fingerprints_never_panic(entries in proptest::collection::vec("[#0-9A-Fa-f&]{0,4}", 0..12),
                                       seps in proptest::collection::vec(0..4usize, 0..12)) {
        let mut text = String::from("[");
        for (i, e) in entries.iter().enumerate() {
            text.push_str(e);
            text.push_str([" | ", ", ", " ; ", " "][seps.get(i).copied().unwrap_or(0)]);
        }
        text.push(']');
        let (sources, r) = cellc::fingerprint_str("fp", &text);
        if let Err(d) = r {
            let _ = sources.render(&d, false);
            for x in &d {
                for l in &x.labels {
                    prop_assert!(l.span.hi <= text.len());
                }
            }
        }
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let deep = format!(
        "cell C {{ force = {}1{}; }}",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    let c = cellc::compile_str("deep.cell", &deep);
    assert!(c.errors().any(|d| d.code == "E0004"), "{}", c.render(false));
    let long = format!("cell C {{ force = 1{}; }}", "+1".repeat(100_000));
    let c = cellc::compile_str("long.cell", &long);
    assert!(c.errors().any(|d| d.code == "E0004"), "{}", c.render(false));
    let minus = format!("cell C {{ force = {}1; }}", "-".repeat(100_000));
    assert!(cellc::compile_str("minus.cell", &minus).has_errors());
}

#[test]
fn seeds_compile() {
    for s in SEEDS {
        let c = cellc::compile_str("seed.cell", s);
        assert!(!c.has_errors(), "{}", c.render(false));
    }
}

/// A mutation that renames the tour's `Spring` (`Spéring`) leaves `Spring(…)` uses pointing
/// at the prelude's cell: its labels are spans of the prelude, not of the mutated text.
#[test]
fn labels_in_other_files_are_checked_against_those_files() {
    let edits = vec![
        Edit::Duplicate(5755862286673406872, 11317241503244081469),
        Edit::Delete(7857888135823341671, 8733144203455799108),
        Edit::Insert(11635807118249875219, 13425459798187622926),
    ];
    assert_sane("mutated.cell", &apply(SEEDS[1], &edits));
}
