//! Every topology of N cells analysed for its static properties: the core of `cellc
//! enumerate N --analyze` and of the Python package's topology table.
//!
//! Each topology becomes an array of one cell type (default: a forced spring of stiffness 1,
//! as in the thesis's Fig. 33; any affine cell or macro-cell with one input) with one
//! control per cell. The cell is stamped once ([`Analyser::new`]); an analyser then builds
//! every topology's static network from it and analyses it with one
//! `cellarray::analysis::Sweep` workspace (force function by sparse LU, MCLU by max-flow,
//! broadcast variance), allocating nothing per topology. Front ends split the deterministic
//! list into ranges ([`analyse_range`]) and run them in parallel or on other machines; the
//! rows of a range come out in list order.

use std::fmt::Write as _;

use cellarray::analysis;
use cellc::diagnostics::Span;
use cellc::ir::Module;
use cellc::stamp::StampError;
use cellc::topology::enumerate::Enumerator;
use cellc::topology::Fingerprint;
use cellc::transform::{self, VariantError};

/// A cell reference that does not parse or whose params are not constants: the located
/// diagnostics, rendered against the text.
#[derive(Clone, Debug, PartialEq)]
pub struct CellRefError {
    pub rendered: String,
}

impl std::fmt::Display for CellRefError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.rendered)
    }
}

impl std::error::Error for CellRefError {}

/// Why the sweep's cell cannot be analysed. Whole sentences (with the located diagnostics
/// of the cell text or reference) naming no front end's flags.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepError {
    /// The cell types do not compile: their rendered diagnostics (`None`: no module and no
    /// diagnostics).
    CellsDoNotCompile(Option<String>),
    /// The inner mass is not a positive finite number.
    Mass(f64),
    /// The cell reference does not parse.
    CellRef { cell: String, error: CellRefError },
    /// The cell reference names no variant of the cell types.
    Variant { cell: String, error: VariantError },
    /// The cell type has other than one input.
    Inputs { cell_type: String, inputs: usize },
    /// The one-cell array could not be stamped.
    Stamp(StampError),
    /// The runtime cannot analyse the stamped cell.
    Analysis(analysis::AnalysisError),
}

impl std::fmt::Display for SweepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SweepError::CellsDoNotCompile(Some(rendered)) => {
                write!(f, "the cell for the sweep does not compile:\n{rendered}")
            }
            SweepError::CellsDoNotCompile(None) => {
                f.write_str("the cell for the sweep does not compile")
            }
            SweepError::Mass(m) => {
                write!(f, "the inner mass must be a positive mass (kg), not {m}")
            }
            SweepError::CellRef { cell, error } => {
                write!(f, "`{cell}` is not a cell reference:\n\n{error}")
            }
            SweepError::Variant { cell, error } => write!(f, "`{cell}`: {error}"),
            SweepError::Inputs { cell_type, inputs } => write!(
                f,
                "the cell `{cell_type}` must have exactly one input for the sweep (it has {inputs})"
            ),
            SweepError::Stamp(e) => write!(f, "{e}"),
            SweepError::Analysis(e) => write!(f, "the cell for the sweep cannot be analysed: {e}"),
        }
    }
}

impl std::error::Error for SweepError {}

/// The name of the array each topology is written into.
const TEMPLATE: &str = "SweepTopology";

/// The properties of one topology, in column order.
pub const COLUMNS: [&str; 8] = [
    "stiffness",
    "max_force",
    "free_displacement",
    "travel",
    "mclu",
    "variance_normalized",
    "masses",
    "layers",
];

/// One topology's properties, in [`COLUMNS`] order.
pub type Row = [f64; 8];

/// The cell types of a sweep given no cell file: the forced spring of the thesis's Fig. 33.
pub const DEFAULT_CELLS: &str =
    "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n";

/// A cell reference `Name` or `Name(p = v, …)` as after `cell =` in an array, each `v` a
/// constant expression: the cell type name and the params it sets. An error is the located
/// diagnostic, rendered against the text (shown as file `shown`).
pub fn parse_cell_ref(
    shown: &str,
    text: &str,
) -> Result<(String, Vec<(String, f64)>), CellRefError> {
    let mut sources = cellc::diagnostics::SourceMap::new();
    let file = sources.add(shown, text);
    let rendered = |d: Vec<cellc::diagnostics::Diagnostic>| CellRefError {
        rendered: sources.render(&d, false),
    };
    let r = cellc::syntax::parse_cell_ref(file, text).map_err(|d| rendered(vec![d]))?;
    let mut settings = Vec::new();
    let mut errs = Vec::new();
    for (p, e) in &r.params {
        // a value that is not finite is an error of `constant` already (E0118)
        match cellc::sema::constant(e, &format!("the value of `{}`", p.name)) {
            Ok(v) => settings.push((p.name.clone(), v)),
            Err(mut d) => errs.append(&mut d),
        }
    }
    if !errs.is_empty() {
        return Err(rendered(errs));
    }
    Ok((r.cell.name.clone(), settings))
}

/// What every position of the swept topologies holds.
#[derive(Clone, Debug)]
pub struct SweepCell<'a> {
    /// `(name shown in diagnostics, text)` of the cell types; `None`: [`DEFAULT_CELLS`].
    pub cells: Option<(&'a str, &'a str)>,
    /// The cell reference, e.g. `Spring(k = 2)`.
    pub cell: &'a str,
    /// The value of every inner mass, kg.
    pub mass: f64,
}

impl Default for SweepCell<'_> {
    fn default() -> Self {
        SweepCell {
            cells: None,
            cell: "Spring",
            mass: 1.0,
        }
    }
}

/// The template model: the cell types, and the one-cell array `SweepTopology` of the
/// sweep's cell (built in the IR by `cellc::transform`). Errors are whole sentences (with
/// the located diagnostics of the cell text or reference) naming no front end's flags.
fn template(c: &SweepCell) -> Result<Module, SweepError> {
    let compiled = match c.cells {
        Some((name, text)) => cellc::compile_str(name, text),
        None => cellc::compile_str("<sweep cells>", DEFAULT_CELLS),
    };
    if compiled.has_errors() {
        return Err(SweepError::CellsDoNotCompile(Some(compiled.render(false))));
    }
    let Some(mut model) = compiled.module else {
        return Err(SweepError::CellsDoNotCompile(None));
    };
    if !(c.mass > 0.0 && c.mass.is_finite()) {
        return Err(SweepError::Mass(c.mass));
    }
    let (cell, settings) = parse_cell_ref("cell", c.cell).map_err(|error| SweepError::CellRef {
        cell: c.cell.to_string(),
        error,
    })?;
    let variant =
        transform::cell_variant(&model, &cell, &settings).map_err(|error| SweepError::Variant {
            cell: c.cell.to_string(),
            error,
        })?;
    let ct = &model.cells[variant.cell_type];
    if ct.inputs.len() != 1 {
        return Err(SweepError::Inputs {
            cell_type: ct.name.clone(),
            inputs: ct.inputs.len(),
        });
    }
    let array = transform::one_cell_array(&model, TEMPLATE, Span::default(), variant);
    model.arrays.push(array);
    Ok(model)
}

/// Analyses topologies one after another with one workspace; clone one per thread.
#[derive(Clone)]
pub struct Analyser {
    sweep: analysis::Sweep,
}

impl Analyser {
    /// The analyser of `cell`'s topologies: the cell compiled and stamped once.
    pub fn new(cell: &SweepCell) -> Result<Analyser, SweepError> {
        let model = template(cell)?;
        let ss = cellc::stamp::stamp(&model, TEMPLATE).map_err(SweepError::Stamp)?;
        let sweep = analysis::Sweep::new(&ss).map_err(SweepError::Analysis)?;
        Ok(Analyser { sweep })
    }

    /// One topology's properties (allocates nothing); `None` when it cannot be analysed
    /// (e.g. zero stiffness).
    pub fn analyse(&mut self, fp: &Fingerprint) -> Option<Row> {
        let layers = fp
            .layers
            .iter()
            .map(|l| l.iter().map(|m| (m.front.as_deref(), m.back)));
        let r = self.sweep.analyse_layers(layers).ok()?;
        Some(row(&r, fp.layers.len() as f64 - 1.0))
    }

    /// Any topology's properties, layered or not (`layers` is NaN when it is not layered);
    /// `None` when it cannot be analysed.
    pub fn analyse_topology(&mut self, t: &cellc::topology::Topology) -> Option<Row> {
        let r = self.sweep.analyse(t.masses, &t.left, &t.right).ok()?;
        let layers = Fingerprint::from_topology(t)
            .map_or(f64::NAN, |l| l.fingerprint.layers.len() as f64 - 1.0);
        Some(row(&r, layers))
    }
}

/// A sweep row in [`COLUMNS`] order.
fn row(r: &analysis::SweepRow, layers: f64) -> Row {
    [
        r.stiffness,
        r.max_force,
        r.free_displacement,
        r.travel,
        r.mclu as f64,
        r.variance_normalized,
        r.masses as f64,
        layers,
    ]
}

/// `start..end` in consecutive ranges of at most 2,048 fingerprints: the units of work a
/// front end hands its threads, in list order. Made as they are taken, so a range of 10^30
/// fingerprints costs nothing up front.
pub fn chunks(start: u128, end: u128) -> impl Iterator<Item = (u128, u128)> {
    const CHUNK: u128 = 2048;
    (0..end.saturating_sub(start).div_ceil(CHUNK)).map(move |k| {
        let a = start + k * CHUNK;
        (a, a.saturating_add(CHUNK).min(end))
    })
}

/// Fingerprints `start..end` analysed in parallel, the one loop of `cellc enumerate
/// --analyze` and Python's `topology_table`: the range is cut into [`chunks`], `visit(
/// analyser, a, b)` runs on each chunk on rayon's threads (each thread with its own clone of
/// `analyser`), and `done` receives the chunks' results in list order, 64 chunks at a time;
/// when it returns `false` the sweep stops there.
#[cfg(feature = "parallel")]
pub fn par_chunks<T: Send>(
    analyser: &Analyser,
    start: u128,
    end: u128,
    visit: impl Fn(&mut Analyser, u128, u128) -> T + Sync + Send,
    mut done: impl FnMut(Vec<T>) -> bool,
) {
    use rayon::prelude::*;
    let mut all = chunks(start, end);
    loop {
        let batch: Vec<(u128, u128)> = all.by_ref().take(64).collect();
        if batch.is_empty() {
            return;
        }
        let results: Vec<T> = batch
            .par_iter()
            .map_init(|| analyser.clone(), |an, &(a, b)| visit(an, a, b))
            .collect();
        if !done(results) {
            return;
        }
    }
}

/// The analysed rows of fingerprints `start..end` of the list of `n`-cell topologies, in
/// list order, with their fingerprints as text; and how many could not be analysed (they
/// are left out).
pub fn analyse_range(
    analyser: &mut Analyser,
    n: usize,
    start: u128,
    end: u128,
) -> (Vec<(String, Row)>, usize) {
    let mut e = Enumerator::range(n, start, end);
    let mut rows = Vec::new();
    let mut failed = 0;
    while let Some(fp) = e.advance() {
        match analyser.analyse(fp) {
            Some(row) => {
                let mut text = String::new();
                write_fingerprint(&mut text, fp);
                rows.push((text, row));
            }
            None => failed += 1,
        }
    }
    (rows, failed)
}

/// Append `fp` as text (its `Display`, which builds no intermediate strings).
pub fn write_fingerprint(out: &mut String, fp: &Fingerprint) {
    let _ = write!(out, "{fp}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_are_made_as_they_are_taken() {
        // 1.25e28 fingerprints (N = 40): nothing is listed up front
        let total = cellc::topology::enumerate::count(40);
        let mut c = chunks(0, total);
        assert_eq!(c.next(), Some((0, 2048)));
        assert_eq!(c.next(), Some((2048, 4096)));
        let last = chunks(total - 3000, total).last();
        assert_eq!(last, Some((total - 3000 + 2048, total)));
        assert_eq!(chunks(5, 5).next(), None);
    }

    #[test]
    fn cell_refs() {
        let p = |s: &str| parse_cell_ref("--cell", s);
        assert_eq!(p("Spring"), Ok(("Spring".into(), vec![])));
        assert_eq!(p(" Spring() "), Ok(("Spring".into(), vec![])));
        assert_eq!(
            p("Hill(k = 2.5, b=-1e-3)"),
            Ok(("Hill".into(), vec![("k".into(), 2.5), ("b".into(), -1e-3)]))
        );
        assert_eq!(
            p("Spring(k = 2*3 - 1)"),
            Ok(("Spring".into(), vec![("k".into(), 5.0)]))
        );
        let e = p("Spring(k = x)").unwrap_err().rendered;
        assert!(e.contains("E0206") && e.contains("--cell:1:12"), "{e}");
        assert!(p("Spring(k = 2").is_err());
        assert!(p("Spring(k)").is_err());
        assert!(p("Spring(k = inf)").is_err());
        assert!(p("2Spring").is_err());
        assert!(p("Spring; array X {}").is_err());
    }

    #[test]
    fn fingerprint_text_reads_back_and_has_the_documented_form() {
        for n in 1..=7 {
            let mut e = Enumerator::range(n, 0, u128::MAX);
            let mut text = String::new();
            let mut count = 0;
            while let Some(fp) = e.advance() {
                text.clear();
                write_fingerprint(&mut text, fp);
                let back = cellc::fingerprint_str("<sweep>", &text)
                    .1
                    .expect("reads back");
                assert_eq!(&back, fp, "{text}");
                count += 1;
            }
            assert!(count > 0);
        }
        // masks wider than one hex digit, and several masses per layer
        let fp = Fingerprint::from_rows(
            &[vec!["#"], vec!["1", "E", "10"], vec!["1F"]],
            &[vec!["5"], vec!["1", "3", "1"], vec!["#"]],
        )
        .expect("valid");
        let mut text = String::new();
        write_fingerprint(&mut text, &fp);
        assert_eq!(text, "[# | 1, E, 10 | 1F ; 5 | 1, 3, 1 | #]");
    }

    #[test]
    fn a_range_is_its_part_of_the_whole_list_in_order() {
        let mut a = Analyser::new(&SweepCell::default()).expect("the default cell");
        let total = cellc::topology::enumerate::count(5);
        let (whole, failed) = analyse_range(&mut a, 5, 0, total);
        assert_eq!(failed, 0);
        assert_eq!(whole.len() as u128, total);
        let mid = total / 3;
        let (mut parts, _) = analyse_range(&mut a, 5, 0, mid);
        parts.extend(analyse_range(&mut a, 5, mid, total).0);
        assert_eq!(parts, whole);
        // five unit springs in series: stiffness 1/5
        let series = whole
            .iter()
            .find(|(fp, _)| fp == "[# | 1 | 1 | 1 | 1 | 1 ; 1 | 1 | 1 | 1 | 1 | #]")
            .expect("the series chain is listed");
        assert!((series.1[0] - 0.2).abs() < 1e-12, "{:?}", series.1);
    }
}
