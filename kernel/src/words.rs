//! Words that agree with a count, for the messages of every crate ("1 cell", "2 cells";
//! "has"/"have"). One definition, so that compiler, runtime and CLI messages read alike.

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
