//! Reading the CSV files that `cellc simulate`, SciPy scripts and fmpy write in the tests:
//! a header of names, then rows of numbers.

use std::path::Path;

/// `(names, rows)` of a CSV file with a header; blank lines are skipped. Panics with the
/// file and the bad field on anything that is not a number (this is test code).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or_else(|| panic!("{}: no header", path.display()))
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| {
                    v.trim()
                        .parse::<f64>()
                        .unwrap_or_else(|_| panic!("{}: bad number {v:?}", path.display()))
                })
                .collect()
        })
        .collect();
    (header, rows)
}
