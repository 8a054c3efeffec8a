//! Words for the messages of every crate: endings that agree with a count ("1 cell", "2
//! cells"; "has"/"have") and the "did you mean" of a misspelt name. One definition, so that
//! compiler, runtime and CLI messages read alike.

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
