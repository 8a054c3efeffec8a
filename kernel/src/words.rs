//! Words for the messages of every crate: endings that agree with a count ("1 cell", "2
//! cells"; "has"/"have") and the "did you mean" of a misspelt name. One definition, so that
//! compiler, runtime and CLI messages read alike.

/// A number for a message: the shortest text that reads back as the same `f64`, in plain
/// form for magnitudes from 1e-5 to below 1e16 (`0.25`, `1420`), in exponent form beyond
/// (`1e308`, `1e-320`, `4.9e-324`), and `NaN`, `inf`, `-inf`. One formatter, so that no
/// message prints a number with hundreds of digits.
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-5..1e16).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `"s"` unless `n` is 1: the ending of a counted noun in a message ("1 cell", "2 cells").
pub fn plural(n: usize) -> &'static str {
    agree(n, "", "s")
}

/// `one` if `n` is 1, else `many`: any word part that agrees with a count ("has"/"have",
/// "y"/"ies", "is"/"are").
pub fn agree(n: usize, one: &'static str, many: &'static str) -> &'static str {
    if n == 1 {
        one
    } else {
        many
    }
}

/// The closest of `candidates` to `name` (edit distance at most 2, or a third of its
/// length; never a candidate the whole of which would have to change): the "did you mean"
/// of the compiler's diagnostics and of the runtime's start values.
pub fn suggest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(2);
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|&(d, c)| d <= limit && d < c.chars().count().max(1))
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// Levenshtein distance between two strings, by characters.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let cur = row[j + 1];
            row[j + 1] = if ca == b[j] {
                prev
            } else {
                1 + prev.min(row[j]).min(row[j + 1])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counted_words_agree() {
        assert_eq!(format!("1 cell{}", plural(1)), "1 cell");
        assert_eq!(format!("0 cell{}", plural(0)), "0 cells");
        assert_eq!(format!("2 cell{}", plural(2)), "2 cells");
        assert_eq!(agree(1, "has", "have"), "has");
        assert_eq!(agree(3, "has", "have"), "have");
    }
}

#[cfg(test)]
mod number_tests {
    use super::number;

    #[test]
    fn numbers_are_short_and_read_back() {
        for (v, text) in [
            (0.0, "0"),
            (0.25, "0.25"),
            (1420.0, "1420"),
            (-2.5e-3, "-0.0025"),
            (1e308, "1e308"),
            (1e-320, "1e-320"),
            (4.9e-324, "5e-324"),
            (1.2345678901234567e20, "1.2345678901234567e20"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(number(v), text);
            if v.is_finite() {
                assert_eq!(number(v).parse::<f64>().unwrap(), v);
            }
        }
        assert!(number(f64::MAX).len() < 30);
    }
}
