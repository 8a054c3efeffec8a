//! Identifiers for generated code: model and variable names mangled deterministically into
//! valid, non-clashing C and Rust identifiers (the original names stay in string tables and
//! in the FMU's variable names).

use std::collections::HashSet;

const C_KEYWORDS: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "_Bool",
    "_Complex",
    "_Imaginary",
];
const RUST_KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
    // primitive types, which a struct of the same name would shadow
    "bool", "char", "str", "f32", "f64", "i8", "i16", "i32", "i64", "i128", "isize", "u8", "u16",
    "u32", "u64", "u128", "usize",
];

/// `w[3]` → `w_3`, `act.g1` → `act_g1`; a leading digit gets `v_`; keywords get a `_`
/// suffix.
pub fn mangle(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    let s = s.trim_matches('_').to_string();
    let mut s = if s.is_empty() { "v".to_string() } else { s };
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s = format!("v_{s}");
    }
    if C_KEYWORDS.contains(&s.as_str()) || RUST_KEYWORDS.contains(&s.as_str()) {
        s.push('_');
    }
    s
}

/// Mangle every name, making clashes unique with `_2`, `_3`, … in order of appearance.
pub fn mangle_all(names: &[String]) -> Vec<String> {
    let mut seen = HashSet::new();
    names
        .iter()
        .map(|n| {
            let base = mangle(n);
            let mut m = base.clone();
            let mut k = 2;
            while !seen.insert(m.clone()) {
                m = format!("{base}_{k}");
                k += 1;
            }
            m
        })
        .collect()
}

/// A string literal for C and Rust alike.
pub fn string_literal(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_ascii_graphic() || c == ' ' => out.push(c),
            c => out.push_str(&format!("\\x{:02x}", c as u32 & 0xff)),
        }
    }
    out.push('"');
    out
}

/// An XML attribute value.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mangling_is_valid_and_unique() {
        assert_eq!(mangle("w[3]"), "w_3");
        assert_eq!(mangle("act.g1"), "act_g1");
        assert_eq!(mangle("3x"), "v_3x");
        assert_eq!(mangle("for"), "for_");
        assert_eq!(mangle("θ"), "v");
        let m = mangle_all(&["a.b".into(), "a_b".into(), "a[b]".into()]);
        assert_eq!(m, ["a_b", "a_b_2", "a_b_3"]);
    }
}
