//! The model the benchmarks share: N damped Hill cells (thesis eqs 10–12, the parameters of
//! its §6.2.2) in layers of ten in parallel, joined in series by 15.83 g masses.

/// The cell type, as `.cell` text.
pub const CELL: &str = "cell DampedHill {
    param kpe = 20.0; param kse = 386.52; param kae = 1000.0; param bde = 500.0;
    input theta; state w = 0.0; let ext = xR - xL;
    force = kpe*ext + kae*w + theta;
    der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL);
}
";

/// The fingerprint of `n` cells as layers of ten: `[# | 3FF | … ; 10 | 10 | … | #]`.
pub fn fingerprint(n: usize) -> String {
    let layers = n / 10;
    let front = std::iter::once("#".to_string())
        .chain((0..layers).map(|_| "3FF".to_string()))
        .collect::<Vec<_>>()
        .join(" | ");
    let back = (0..layers)
        .map(|_| "10".to_string())
        .chain(std::iter::once("#".to_string()))
        .collect::<Vec<_>>()
        .join(" | ");
    format!("[{front} ; {back}]")
}

/// The `.cell` text of array `Big` with `n` cells and `groups` (e.g. `group all = [1..n];`).
pub fn source(n: usize, groups: &str) -> String {
    format!(
        "{CELL}array Big {{ cell = DampedHill; mass = 0.01583; fingerprint = {}; {groups} }}\n",
        fingerprint(n)
    )
}

/// Array `Big` of `n` cells with one group driving all of them, stamped.
pub fn stamped(n: usize) -> cellc::stamp::StateSpace {
    let c = cellc::compile_str("big.cell", &source(n, &format!("group all = [1..{n}];")));
    cellc::stamp::stamp(c.module.as_ref().expect("compiles"), "Big").expect("stamps")
}
