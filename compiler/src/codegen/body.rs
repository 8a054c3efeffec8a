//! The numeric body of generated code as a language-neutral plan: the tables and loops the
//! derivative and output functions contain, built once from the stamped model and written
//! out by one writer per language ([`super::c`], [`super::rust`]).
//!
//! The linear part is straight-line statements or static CSR tables with a loop, or (for
//! large arrays) one loop per cell variant; the nonlinear kernels are straight-line
//! functions driven by static instance tables. The evaluation order matches the runtime's
//! (`A x`, then `+ B u`, then the kernels, then the tunable masses' row scales) so results
//! agree to rounding.
//!
//! A model with tunable params or delay lines reads them from `p` (an argument of the
//! derivative and output functions, which the C and Rust models keep in their instance):
//! kernels read `p[i]` where the runtime reads `Source::Param(i)`, and `p[np + l]` where it
//! reads `Source::Delay(l)`.
//!
//! A model with a mechanism evaluates its tape first into a local array `mv` (the values of
//! [`cellarray_kernel::MechLayout`] order: the kinematic nodes' positions and velocities,
//! which kernels read where the runtime reads `Source::Aux(i)`, the Jacobian, the mass
//! matrix, the bias, the geometric outputs); kernels add the forces on the kinematic nodes
//! to a local array `fa`; after the mass scales the finish scatters them into the
//! coordinates' velocity rows, adds the bias and solves `M q̈ = Q + h` by Cholesky in the
//! arithmetic order of `cellarray_kernel::mechanism::cholesky_solve` (NaN rows on a failed
//! pivot). Outputs add the geometric outputs and the moments.

use cellarray_kernel::model::{Structure, VariantInfo};
use cellarray_kernel::{Local, Mechanism, Slot, Source, Sparse, StateSpace, Tape, Target};

pub use super::text::num;

/// How to write the linear part.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Strategy {
    /// One statement per row with the coefficients inline: small models.
    Inline,
    /// Static CSR arrays and a loop: large models stay small in source and fast to compile.
    Csr,
    /// One loop per cell variant (identical cells share their constants, which sit in the
    /// code), over index tables of the cells' masses, states and inputs: the derivative
    /// costs what a hand-written loop over cells costs. Outputs use CSR.
    Cells,
}

impl Strategy {
    /// Per-variant loops for a model with nonlinear cells whenever they can express it;
    /// else inline up to 2,000 nonzeros; beyond, per-variant loops when every cell input has
    /// at most one driver, else CSR.
    ///
    /// The rules are measured (BENCHMARKS.md, "Generated code against CasADi"): with
    /// nonlinear cells `cells` executes 0.68–0.74 of `inline`'s instructions per RK4 step at
    /// every size tried (1 to 1,000 cells: one loop per variant with the cell's indices in
    /// one table row, where `inline` and `csr` dispatch every kernel symbol and scatter
    /// target through the generic kernel tables) and compiles in about a tenth of the time
    /// at 1,000 cells; for linear models `inline` executes 0.6–0.7 of `cells`' instructions
    /// while small.
    pub fn auto(ss: &StateSpace) -> Strategy {
        let cells = cells_supported(ss);
        if cells && !ss.nonlinear.is_empty() {
            Strategy::Cells
        } else if ss.a.nnz() + ss.b.nnz() + ss.c.nnz() + ss.d.nnz() <= 2000 {
            Strategy::Inline
        } else if cells {
            Strategy::Cells
        } else {
            Strategy::Csr
        }
    }
}

/// Whether the per-variant loops can express the model: every cell input has at most one
/// driving model input, and the structure is present.
pub fn cells_supported(ss: &StateSpace) -> bool {
    // tunable params and delay lines are read by the kernels and the mass scales, which the
    // loops lack; so are the mechanism's kinematic nodes
    !ss.has_params_or_delays()
        && ss.mechanism.is_empty()
        && !ss.structure.cells.is_empty()
        && ss
            .structure
            .cells
            .iter()
            .all(|c| c.inputs.iter().all(|d| d.len() <= 1))
}

/// A vector of the generated functions' signature (named alike in both languages).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Vector {
    X,
    U,
    Dx,
    Y,
}

impl Vector {
    pub fn name(self) -> &'static str {
        match self {
            Vector::X => "x",
            Vector::U => "u",
            Vector::Dx => "dx",
            Vector::Y => "y",
        }
    }
}

/// The values of a static table.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Indices and offsets (C `int`, Rust `usize`).
    Index(Vec<usize>),
    /// Small codes ([`SymKind`], [`Which`]; C `unsigned char`, Rust `u8`).
    Kind(Vec<u8>),
    Real(Vec<f64>),
    /// Rows of indices of equal length, one per cell (C `int[n][k]`, Rust `[[usize; k]; n]`).
    Rows(Vec<Vec<usize>>),
}

/// A static table, named without the model's prefix.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub name: String,
    pub values: Values,
}

impl Table {
    fn new(name: impl Into<String>, values: Values) -> Table {
        Table {
            name: name.into(),
            values,
        }
    }
}

/// `out = M v`, or `out += M v` when `add`.
#[derive(Clone, Debug)]
pub struct MatVec {
    /// The matrix's name (`A`), which names its tables.
    pub name: &'static str,
    pub rows: usize,
    pub v: Vector,
    pub out: Vector,
    pub add: bool,
    pub form: Form,
}

#[derive(Clone, Debug)]
pub enum Form {
    /// One statement per row; the terms `(column, coefficient)` of each row.
    Inline(Vec<Vec<(usize, f64)>>),
    /// Tables `<name>_PTR`, `<name>_IDX`, `<name>_VAL` and a loop over the rows.
    Csr([Table; 3]),
}

impl MatVec {
    fn new(
        strategy: Strategy,
        m: &Sparse,
        name: &'static str,
        v: Vector,
        out: Vector,
        add: bool,
    ) -> MatVec {
        let form = match strategy {
            Strategy::Inline => {
                let mut rows = vec![Vec::new(); m.rows];
                for &(i, j, val) in &m.entries {
                    rows[i].push((j, val));
                }
                Form::Inline(rows)
            }
            Strategy::Csr | Strategy::Cells => {
                let mut ptr = vec![0usize; m.rows + 1];
                for &(i, _, _) in &m.entries {
                    ptr[i + 1] += 1;
                }
                for i in 0..m.rows {
                    ptr[i + 1] += ptr[i];
                }
                Form::Csr([
                    Table::new(format!("{name}_PTR"), Values::Index(ptr)),
                    Table::new(
                        format!("{name}_IDX"),
                        Values::Index(m.entries.iter().map(|e| e.1).collect()),
                    ),
                    Table::new(
                        format!("{name}_VAL"),
                        Values::Real(m.entries.iter().map(|e| e.2).collect()),
                    ),
                ])
            }
        };
        MatVec {
            name,
            rows: m.rows,
            v,
            out,
            add,
            form,
        }
    }

    /// Its tables (none inline).
    pub fn tables(&self) -> &[Table] {
        match &self.form {
            Form::Inline(_) => &[],
            Form::Csr(t) => t,
        }
    }
}

/// How the kernel dispatcher reads one symbol of an instance: the value of `SYM_KIND`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum SymKind {
    /// `x[SYM_IDX]`.
    State,
    /// Σ `COMBO_GAIN · u[COMBO_COL]` over combination `SYM_IDX`.
    Inputs,
    Zero,
    Time,
    /// `p[SYM_IDX]`: a tunable param or a delay line's value.
    P,
    /// `mv[SYM_IDX]`: a kinematic node's position or velocity, from the mechanism's tape.
    Aux,
}

impl SymKind {
    /// Its code in the generated tables.
    pub fn code(self) -> u8 {
        match self {
            SymKind::State => 0,
            SymKind::Inputs => 1,
            SymKind::Zero => 2,
            SymKind::Time => 3,
            SymKind::P => 4,
            SymKind::Aux => 5,
        }
    }
}

/// Which vector a kernel call adds to: the dispatcher's `which` argument and the value of
/// `TGT_KIND`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Which {
    Deriv,
    Output,
    /// The delay lines' inputs.
    Delay,
    /// The forces on the mechanism's kinematic nodes (`fa`): added whatever the call's
    /// `which` is (never passed as `which`).
    Aux,
}

impl Which {
    /// Its code in the generated tables and calls.
    pub fn code(self) -> u8 {
        match self {
            Which::Deriv => 0,
            Which::Output => 1,
            Which::Delay => 2,
            Which::Aux => 3,
        }
    }
}

/// The instance tables of the kernel dispatcher, which evaluates every kernel instance and
/// adds its outputs to one [`Which`] vector.
#[derive(Clone, Debug)]
pub struct Dispatch {
    /// `INST_KERNEL`, `SYM_OFF`, `SYM_KIND`, `SYM_IDX`, `COMBO_OFF`, `COMBO_COL`,
    /// `COMBO_GAIN`, `OUT_OFF`, `TGT_OFF`, `TGT_KIND`, `TGT_ROW`, `TGT_SCALE`.
    pub tables: Vec<Table>,
    pub instances: usize,
    pub kernels: usize,
    /// The most symbols an instance has (at least 1).
    pub max_syms: usize,
    /// The most outputs a kernel has (at least 1).
    pub max_out: usize,
}

impl Dispatch {
    fn new(ss: &StateSpace) -> Dispatch {
        let nl = &ss.nonlinear;
        let mut inst_kernel = Vec::new();
        let (mut sym_off, mut sym_kind, mut sym_idx) = (vec![0usize], Vec::new(), Vec::new());
        let (mut combo_off, mut combo_col, mut combo_gain) = (vec![0usize], Vec::new(), Vec::new());
        let (mut out_off, mut tgt_off) = (vec![0usize], vec![0usize]);
        let (mut tgt_kind, mut tgt_row, mut tgt_scale) = (Vec::new(), Vec::new(), Vec::new());
        for inst in &nl.instances {
            inst_kernel.push(inst.kernel);
            for s in &inst.syms {
                let (kind, idx) = match s {
                    Source::State(j) => (SymKind::State, *j),
                    Source::Inputs(cols) => {
                        let combo = combo_off.len() - 1;
                        for &(c, g) in cols {
                            combo_col.push(c);
                            combo_gain.push(g);
                        }
                        combo_off.push(combo_col.len());
                        (SymKind::Inputs, combo)
                    }
                    Source::Zero => (SymKind::Zero, 0),
                    Source::Time => (SymKind::Time, 0),
                    Source::Param(i) => (SymKind::P, *i),
                    Source::Delay(l) => (SymKind::P, ss.delay_index(*l)),
                    Source::Aux(i) => (SymKind::Aux, *i),
                };
                sym_kind.push(kind.code());
                sym_idx.push(idx);
            }
            sym_off.push(sym_kind.len());
            for targets in &inst.targets {
                for &(t, scale) in targets {
                    let (kind, row) = match t {
                        Target::Deriv(r) => (Which::Deriv, r),
                        Target::Output(r) => (Which::Output, r),
                        Target::Delay(l) => (Which::Delay, l),
                        Target::Aux(k) => (Which::Aux, k),
                    };
                    tgt_kind.push(kind.code());
                    tgt_row.push(row);
                    tgt_scale.push(scale);
                }
                tgt_off.push(tgt_kind.len());
            }
            out_off.push(tgt_off.len() - 1);
        }
        let max_syms = nl.instances.iter().map(|i| i.syms.len()).max();
        let max_out = nl.kernels.iter().map(|t| t.outputs.len()).max();
        use Values::{Index, Kind, Real};
        Dispatch {
            tables: vec![
                Table::new("INST_KERNEL", Index(inst_kernel)),
                Table::new("SYM_OFF", Index(sym_off)),
                Table::new("SYM_KIND", Kind(sym_kind)),
                Table::new("SYM_IDX", Index(sym_idx)),
                Table::new("COMBO_OFF", Index(combo_off)),
                Table::new("COMBO_COL", Index(combo_col)),
                Table::new("COMBO_GAIN", Real(combo_gain)),
                Table::new("OUT_OFF", Index(out_off)),
                Table::new("TGT_OFF", Index(tgt_off)),
                Table::new("TGT_KIND", Kind(tgt_kind)),
                Table::new("TGT_ROW", Index(tgt_row)),
                Table::new("TGT_SCALE", Real(tgt_scale)),
            ],
            instances: nl.instances.len(),
            kernels: nl.kernels.len(),
            max_syms: max_syms.unwrap_or(1).max(1),
            max_out: max_out.unwrap_or(1).max(1),
        }
    }
}

/// A factor per cell of a loop: one shared constant, or a table indexed by the cell.
#[derive(Clone, Debug, PartialEq)]
pub enum Coef {
    Const(f64),
    Table(String),
}

/// The value of one local symbol of a cell in a per-variant loop. `col` is a column of the
/// group's packed index row `r`.
#[derive(Clone, Debug, PartialEq)]
pub enum CellValue {
    Zero,
    Time,
    /// `x[r[col]]` or `u[r[col]]`.
    Read(Vector, usize),
    /// `gain · u[r[col]]`, no gain written when `None` (exactly 1).
    Input {
        col: usize,
        gain: Option<Coef>,
    },
}

/// One statement of a per-variant loop's body, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum CellStmt {
    /// `s<sym> = value`.
    Sym { sym: usize, value: CellValue },
    /// `e<eq> = Σ coef · s<sym>` (0 without terms); `accumulates` when the kernel's outputs
    /// are added to it.
    Eq {
        eq: usize,
        terms: Vec<(u32, f64)>,
        accumulates: bool,
    },
    /// `e<eq> = -e<of>` (the right end's force of a cell whose left one is `e<of>`).
    Neg { eq: usize, of: usize },
    /// `o = kernel_<kernel>(s0 … s<nsyms - 1>)`, `nout` outputs.
    Kernel {
        kernel: usize,
        nsyms: usize,
        nout: usize,
    },
    /// `e<eq> += o[out]`.
    AddOutput { eq: usize, out: usize },
    /// `dx[r[col]] += e<eq> · inv_mass`: the force on a free end.
    Force {
        col: usize,
        eq: usize,
        inv_mass: Coef,
    },
    /// `dx[r[col]] = e<eq>`: a cell state's derivative.
    Rate { col: usize, eq: usize },
}

/// One loop of a per-variant derivative: the cells of one variant that read their ends and
/// inputs alike.
#[derive(Clone, Debug)]
pub struct Group {
    /// Rows of the index table: cells, or runs of cells when `runs` is set.
    pub cells: usize,
    /// `G<i>_IDX` (the packed rows `r`; `i` counts the groups, skipped ones too), then the
    /// per-cell factors the body names.
    pub tables: Vec<Table>,
    pub body: Vec<CellStmt>,
    /// Runs of consecutive cells (a layer of a layered array): each row of `G<i>_IDX` is a
    /// run's first cell, with the run's length in column `runs.len()`; column `col` of
    /// the run's cell `j` is `r[col] + j` where `runs[col]` (the cells' own states), else
    /// `r[col]` for every cell of the run (the shared ends and inputs). The reads of the
    /// shared columns are made once per run and the forces on the shared ends summed in a
    /// local, in the cells' order (so the sums are the per-cell loop's, bit for bit).
    pub runs: Option<Vec<bool>>,
}

impl Group {
    /// The name of its packed index table.
    pub fn idx_table(&self) -> &str {
        &self.tables[0].name
    }

    /// Whether column `col` steps with the cell inside a run (so is read per cell).
    pub fn per_cell(&self, col: usize) -> bool {
        self.runs.as_ref().is_some_and(|r| r[col])
    }

    /// The index expression of column `col` for the current cell.
    pub fn at(&self, col: usize) -> String {
        if self.per_cell(col) {
            format!("r[{col}] + j")
        } else {
            format!("r[{col}]")
        }
    }

    /// Whether a statement of the body is made once per run (before the cells' loop).
    pub fn per_run(&self, s: &CellStmt) -> bool {
        self.runs.is_some()
            && match s {
                CellStmt::Sym { value, .. } => match value {
                    CellValue::Zero | CellValue::Time => true,
                    CellValue::Read(_, col) | CellValue::Input { col, .. } => !self.per_cell(*col),
                },
                _ => false,
            }
    }

    /// The columns whose force is summed in a local `a<col>` over a run.
    pub fn summed(&self) -> Vec<usize> {
        if self.runs.is_none() {
            return vec![];
        }
        self.body
            .iter()
            .filter_map(|s| match s {
                CellStmt::Force { col, .. } => Some(*col),
                _ => None,
            })
            .collect()
    }
}

/// The stepping columns of a group's runs, and each run as `(first cell, length)`.
type Runs = (Vec<bool>, Vec<(usize, usize)>);

/// Runs of consecutive cells whose columns either stay or step by one together: the
/// stepping columns (from the first two cells; the cells' own state columns must step,
/// the force columns must stay) and the runs as `(first cell, length)`; `None` when the
/// runs would average fewer than 4 cells.
fn runs_of(cols: &[Vec<usize>], force_cols: &[usize], state_cols: &[usize]) -> Option<Runs> {
    let n = cols.first().map_or(0, |c| c.len());
    if n < 4 {
        return None;
    }
    let step: Vec<bool> = cols.iter().map(|c| c[1] == c[0] + 1).collect();
    if force_cols.iter().any(|&c| step[c]) || state_cols.iter().any(|&c| !step[c]) {
        return None;
    }
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for c in 0..n {
        let continues = c > 0
            && cols
                .iter()
                .zip(&step)
                .all(|(col, &st)| col[c] == col[c - 1] + usize::from(st));
        match runs.last_mut() {
            Some(run) if continues => run.1 += 1,
            _ => runs.push((c, 1)),
        }
    }
    (runs.len() * 4 <= n).then_some((step, runs))
}

/// The derivative as per-variant loops.
#[derive(Clone, Debug)]
pub struct CellLoops {
    /// `FREE`: `[position, velocity]` states of every free node (`dp = v`, `dv` from 0).
    pub free: Option<Table>,
    pub free_nodes: usize,
    pub groups: Vec<Group>,
}

/// The linear part of the derivative.
#[derive(Clone, Debug)]
pub enum Linear {
    /// `dx = A x`, `dx += B u`.
    Matrices(Box<[MatVec; 2]>),
    /// Per-variant loops (which evaluate the kernels in place).
    Cells(CellLoops),
}

/// The mechanism's part of the body: its tape into `mv`, the forces `fa`, the finish and
/// the outputs it adds (see the module documentation).
#[derive(Clone, Debug)]
pub struct MechPlan<'a> {
    /// Over the states (symbol j < `nx`: `x[j]`) and the tunable params (`p[j − nx]`).
    pub tape: &'a Tape,
    pub nx: usize,
    /// Length of `mv` (the tape's outputs) and of `fa` (the kinematic nodes; at least 1).
    pub values: usize,
    pub forces: usize,
    /// `(velocity row, kinematic node, mv index)`: `dx[row] += fa[node] · mv[index]`, in
    /// the runtime's order.
    pub scatter: Vec<(usize, usize, usize)>,
    /// The velocity row of each coordinate (the unknowns of the solve, in order).
    pub rows: Vec<usize>,
    /// Where the mass matrix's lower triangle (row by row) and the bias start in `mv`.
    pub mass: usize,
    pub bias: usize,
    /// `(output row, mv index)`: `y[row] += mv[index]`.
    pub outputs: Vec<(usize, usize)>,
    /// `(output row, kinematic node, mv index)`: `y[row] += fa[node] · mv[index]`.
    pub moments: Vec<(usize, usize, usize)>,
}

impl<'a> MechPlan<'a> {
    fn new(m: &'a Mechanism, nx: usize) -> MechPlan<'a> {
        let lay = m.layout();
        MechPlan {
            tape: &m.tape,
            nx,
            values: m.tape.outputs.len(),
            forces: m.n_aux.max(1),
            scatter: m
                .jac
                .iter()
                .enumerate()
                .map(|(e, &(k, c))| (m.coords[c].1, k, lay.jac + e))
                .collect(),
            rows: m.coords.iter().map(|c| c.1).collect(),
            mass: lay.mass,
            bias: lay.bias,
            outputs: m
                .outputs
                .iter()
                .enumerate()
                .map(|(k, &row)| (row, lay.outputs + k))
                .collect(),
            moments: m
                .moments
                .iter()
                .map(|&(row, e)| (row, m.jac[e].0, lay.jac + e))
                .collect(),
        }
    }

    /// Number of coordinates.
    pub fn n(&self) -> usize {
        self.rows.len()
    }

    /// Length of the mass matrix's lower triangle.
    pub fn n_lower(&self) -> usize {
        self.n() * (self.n() + 1) / 2
    }
}

/// The whole numeric body.
#[derive(Clone, Debug)]
pub struct Body<'a> {
    pub derivative: Linear,
    /// `y = C x`, `y += D u`.
    pub outputs: [MatVec; 2],
    /// The kernels' tapes, each a straight-line function `kernel_<k>`.
    pub kernels: &'a [Tape],
    /// Present when the model has kernel instances.
    pub dispatch: Option<Dispatch>,
    /// The tunable inverse masses (a tape `inv_mass` of the params) and the velocity rows
    /// each scales.
    pub mass_scales: Option<(&'a Tape, &'a [usize])>,
    /// The functions take `p` (tunable params, then the delay lines' values).
    pub reads_p: bool,
    /// Present when the model has generalized coordinates.
    pub mechanism: Option<MechPlan<'a>>,
}

impl<'a> Body<'a> {
    /// Plan the body of `ss` with `strategy` (a `Cells` the loops cannot express is CSR).
    pub fn plan(ss: &'a StateSpace, strategy: Strategy) -> Body<'a> {
        let (strategy, out_strategy) = match strategy {
            Strategy::Cells if !cells_supported(ss) => (Strategy::Csr, Strategy::Csr),
            Strategy::Cells => (Strategy::Cells, Strategy::Csr),
            s => (s, s),
        };
        let derivative = if strategy == Strategy::Cells {
            Linear::Cells(cell_loops(ss))
        } else {
            Linear::Matrices(Box::new([
                MatVec::new(strategy, &ss.a, "A", Vector::X, Vector::Dx, false),
                MatVec::new(strategy, &ss.b, "B", Vector::U, Vector::Dx, true),
            ]))
        };
        let outputs = [
            MatVec::new(out_strategy, &ss.c, "C", Vector::X, Vector::Y, false),
            MatVec::new(out_strategy, &ss.d, "D", Vector::U, Vector::Y, true),
        ];
        let nl = &ss.nonlinear;
        let ms = &ss.mass_scales;
        Body {
            derivative,
            outputs,
            kernels: if nl.is_empty() { &[] } else { &nl.kernels },
            dispatch: (!nl.is_empty()).then(|| Dispatch::new(ss)),
            mass_scales: (!ms.is_empty()).then_some((&ms.tape, &ms.rows[..])),
            reads_p: ss.has_params_or_delays(),
            mechanism: (!ss.mechanism.is_empty())
                .then(|| MechPlan::new(&ss.mechanism, ss.states.len())),
        }
    }

    /// Whether the derivative calls the dispatcher (the per-variant loops evaluate each
    /// cell's kernel in place).
    pub fn derivative_dispatches(&self) -> bool {
        self.dispatch.is_some() && matches!(self.derivative, Linear::Matrices(_))
    }
}

/// How one cell reads a symbol: from the state, from an input, or 0.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
enum Read {
    X,
    U,
    Zero,
}

fn read_of(s: Slot) -> (Read, usize) {
    match s {
        Slot::X(j) => (Read::X, j),
        Slot::U(j) => (Read::U, j),
        Slot::Zero => (Read::Zero, 0),
    }
}

/// What groups cells into one loop: variant, how the four end symbols are read, whether
/// each end is free, and whether each input is driven.
type Signature = (usize, [Read; 4], bool, bool, Vec<Read>);

/// The per-variant loops.
///
/// Cells are grouped by variant and by how they read their ends and inputs (state, input or
/// nothing; free or prescribed ends). Each group is one loop whose body holds the variant's
/// constants inline and reads one packed row of indices per cell (`[[usize; K]; N]`, so a
/// row read needs no bounds check in Rust).
fn cell_loops(ss: &StateSpace) -> CellLoops {
    let st = &ss.structure;
    // free nodes: dp = v, dv starts at 0
    let free: Vec<Vec<usize>> = st
        .nodes
        .iter()
        .filter_map(|n| match (n.x, n.v, n.inv_mass) {
            (Slot::X(x), Slot::X(v), Some(_)) => Some(vec![x, v]),
            _ => None,
        })
        .collect();
    let mut groups: Vec<(Signature, Vec<usize>)> = Vec::new();
    for (ci, c) in st.cells.iter().enumerate() {
        let (l, r) = (&st.nodes[c.left], &st.nodes[c.right]);
        let reads = [
            read_of(l.x).0,
            read_of(r.x).0,
            read_of(l.v).0,
            read_of(r.v).0,
        ];
        let ins: Vec<Read> = c
            .inputs
            .iter()
            .map(|d| if d.is_empty() { Read::Zero } else { Read::U })
            .collect();
        let sig: Signature = (
            c.variant,
            reads,
            l.inv_mass.is_some(),
            r.inv_mass.is_some(),
            ins,
        );
        match groups.iter_mut().find(|g| g.0 == sig) {
            Some(g) => g.1.push(ci),
            None => groups.push((sig, vec![ci])),
        }
    }
    CellLoops {
        free_nodes: free.len(),
        free: (!free.is_empty()).then(|| Table::new("FREE", Values::Rows(free))),
        groups: groups
            .iter()
            .enumerate()
            .filter_map(|(gi, (sig, cells))| group(ss, gi, sig, cells))
            .collect(),
    }
}

/// One group's loop; `None` when it moves nothing (stateless cells between prescribed
/// nodes).
fn group(ss: &StateSpace, gi: usize, sig: &Signature, cells: &[usize]) -> Option<Group> {
    let st = &ss.structure;
    let (vi, reads, lfree, rfree, ins) = sig;
    let var = &st.variants[*vi];
    let mut plan = GroupPlan {
        st,
        var,
        cells,
        g: format!("G{gi}_"),
        lfree: *lfree,
        rfree: *rfree,
        cols: Vec::new(),
        float_tables: Vec::new(),
        body: Vec::new(),
    };
    // equations whose value goes somewhere: forces on free ends, every state's derivative
    if !(0..var.eqs.len()).any(|k| plan.needed(k)) {
        return None;
    }
    let kernel_needed = var
        .kernel
        .as_ref()
        .is_some_and(|(_, w)| w.iter().any(|&k| plan.needed(k)));
    let used = plan.used(kernel_needed);
    plan.read_ends(reads, &used);
    let state_cols = plan.read_states(&used);
    plan.read_inputs(ins, &used);
    plan.equations(kernel_needed);
    plan.forces();
    Some(plan.finish(&state_cols))
}

/// A group's loop under construction: its cells, the packed index columns, the per-cell
/// factor tables and the body so far.
struct GroupPlan<'a> {
    st: &'a Structure,
    var: &'a VariantInfo,
    cells: &'a [usize],
    /// The prefix of the group's table names, `G{gi}_`.
    g: String,
    /// Whether the cells' left and right ends are free nodes.
    lfree: bool,
    rfree: bool,
    /// One per packed column: each cell's value.
    cols: Vec<Vec<usize>>,
    float_tables: Vec<Table>,
    body: Vec<CellStmt>,
}

impl GroupPlan<'_> {
    /// Whether equation `k`'s value goes somewhere: a force on a free end, a state's rate.
    fn needed(&self, k: usize) -> bool {
        k >= 2 || (k == 0 && self.lfree) || (k == 1 && self.rfree)
    }

    /// Add a packed column; its index.
    fn col(&mut self, values: Vec<usize>) -> usize {
        self.cols.push(values);
        self.cols.len() - 1
    }

    /// Which local symbols the needed equations (and the kernel, if needed: all) read.
    fn used(&self, kernel_needed: bool) -> Vec<bool> {
        let mut used = vec![kernel_needed; self.var.symbols().len()];
        for (k, eq) in self.var.eqs.iter().enumerate() {
            if self.needed(k) {
                for &(sym, _) in eq {
                    used[sym as usize] = true;
                }
            }
        }
        used
    }

    /// Read the ends (xL, xR, vL, vR) and the time, those that are used.
    fn read_ends(&mut self, reads: &[Read; 4], used: &[bool]) {
        let st = self.st;
        let slot_of = |ci: usize, k: usize| {
            let c = &st.cells[ci];
            let node = &st.nodes[if k.is_multiple_of(2) { c.left } else { c.right }];
            if k < 2 {
                node.x
            } else {
                node.v
            }
        };
        for k in 0..4 {
            if !used[k] {
                continue;
            }
            let value = match reads[k] {
                Read::Zero => CellValue::Zero,
                src => {
                    let r = self.col(
                        self.cells
                            .iter()
                            .map(|&ci| read_of(slot_of(ci, k)).1)
                            .collect(),
                    );
                    CellValue::Read(if src == Read::X { Vector::X } else { Vector::U }, r)
                }
            };
            self.body.push(CellStmt::Sym { sym: k, value });
        }
        let t = self.var.symbols().id(Local::T) as usize;
        if used[t] {
            self.body.push(CellStmt::Sym {
                sym: t,
                value: CellValue::Time,
            });
        }
    }

    /// Read the used states; every state's column (the rates write them all).
    fn read_states(&mut self, used: &[bool]) -> Vec<usize> {
        let (st, syms) = (self.st, self.var.symbols());
        let mut state_cols = Vec::new();
        for q in 0..self.var.states {
            let r = self.col(
                self.cells
                    .iter()
                    .map(|&ci| st.cells[ci].states[q])
                    .collect(),
            );
            let sym = syms.id(Local::State(q)) as usize;
            if used[sym] {
                self.body.push(CellStmt::Sym {
                    sym,
                    value: CellValue::Read(Vector::X, r),
                });
            }
            state_cols.push(r);
        }
        state_cols
    }

    /// Read the used inputs, each with its gain (a constant, or a table when the cells'
    /// gains differ).
    fn read_inputs(&mut self, ins: &[Read], used: &[bool]) {
        let (st, syms) = (self.st, self.var.symbols());
        for (i, rd) in ins.iter().enumerate() {
            let sym = syms.id(Local::Input(i)) as usize;
            if !used[sym] {
                continue;
            }
            let value = match rd {
                Read::U => {
                    let r = self.col(
                        self.cells
                            .iter()
                            .map(|&ci| st.cells[ci].inputs[i][0].0)
                            .collect(),
                    );
                    let gains: Vec<f64> = self
                        .cells
                        .iter()
                        .map(|&ci| st.cells[ci].inputs[i][0].1)
                        .collect();
                    let gain = if gains.iter().all(|&v| v == gains[0]) {
                        (gains[0] != 1.0).then_some(Coef::Const(gains[0]))
                    } else {
                        let name = format!("{}GAIN{i}", self.g);
                        self.float_tables
                            .push(Table::new(name.clone(), Values::Real(gains)));
                        Some(Coef::Table(name))
                    };
                    CellValue::Input { col: r, gain }
                }
                _ => CellValue::Zero,
            };
            self.body.push(CellStmt::Sym { sym, value });
        }
    }

    /// The needed equations (the right end's force as the left's negated when it is), then
    /// the kernel and the outputs it adds.
    fn equations(&mut self, kernel_needed: bool) {
        let var = self.var;
        let kernel_outputs = |k: usize| var.kernel.as_ref().is_some_and(|(_, w)| w.contains(&k));
        // the force on the right end is the left's negated (a cell's tension pulls both ends):
        // computed once, `e1 = -e0`, the same value to the bit (rounding is symmetric)
        let negated = |a: &[(u32, f64)], b: &[(u32, f64)]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.0 == y.0 && x.1 == -y.1)
        };
        let tension_once = var.eqs.len() > 1
            && self.needed(0)
            && self.needed(1)
            && !kernel_outputs(0)
            && !kernel_outputs(1)
            && !var.eqs[0].is_empty()
            && negated(&var.eqs[0], &var.eqs[1]);
        for (k, eq) in var.eqs.iter().enumerate() {
            if k == 1 && tension_once {
                self.body.push(CellStmt::Neg { eq: 1, of: 0 });
            } else if self.needed(k) {
                self.body.push(CellStmt::Eq {
                    eq: k,
                    terms: eq.clone(),
                    accumulates: kernel_outputs(k),
                });
            }
        }
        if let Some((kernel, which)) = var.kernel.as_ref().filter(|_| kernel_needed) {
            self.body.push(CellStmt::Kernel {
                kernel: *kernel,
                nsyms: var.symbols().len(),
                nout: which.len().max(1),
            });
            for (j, &k) in which.iter().enumerate() {
                if self.needed(k) {
                    self.body.push(CellStmt::AddOutput { eq: k, out: j });
                }
            }
        }
    }

    /// The forces on the free ends, each over its node's inverse mass (a constant, or a
    /// table when the cells' masses differ).
    fn forces(&mut self) {
        let st = self.st;
        for (k, free_end) in [(0usize, self.lfree), (1usize, self.rfree)] {
            if !free_end {
                continue;
            }
            let side = if k == 0 { "L" } else { "R" };
            let (rows, invm): (Vec<usize>, Vec<f64>) = self
                .cells
                .iter()
                .map(|&ci| {
                    let c = &st.cells[ci];
                    let node = &st.nodes[if k == 0 { c.left } else { c.right }];
                    let v = match node.v {
                        Slot::X(j) => j,
                        _ => unreachable!("free nodes have velocity states"),
                    };
                    (v, node.inv_mass.unwrap_or(0.0))
                })
                .unzip();
            let r = self.col(rows);
            let inv_mass = if invm.iter().all(|&m| m == invm[0]) {
                Coef::Const(invm[0])
            } else {
                let name = format!("{}INVM{side}", self.g);
                self.float_tables
                    .push(Table::new(name.clone(), Values::Real(invm)));
                Coef::Table(name)
            };
            self.body.push(CellStmt::Force {
                col: r,
                eq: k,
                inv_mass,
            });
        }
    }

    /// The states' rates, then the group with its packed index rows: one per run of cells
    /// where the cells' rows step together (and no per-cell factor table needs the cell's
    /// number), else per cell.
    fn finish(mut self, state_cols: &[usize]) -> Group {
        for (q, &r) in state_cols.iter().enumerate() {
            self.body.push(CellStmt::Rate { col: r, eq: 2 + q });
        }
        let GroupPlan {
            cells,
            g,
            cols,
            float_tables,
            body,
            ..
        } = self;
        let force_cols: Vec<usize> = body
            .iter()
            .filter_map(|s| match s {
                CellStmt::Force { col, .. } => Some(*col),
                _ => None,
            })
            .collect();
        let runs = if float_tables.is_empty() {
            runs_of(&cols, &force_cols, state_cols)
        } else {
            None
        };
        let (rows, runs): (Vec<Vec<usize>>, _) = match runs {
            Some((step, runs)) => (
                runs.iter()
                    .map(|&(c, len)| cols.iter().map(|col| col[c]).chain([len]).collect())
                    .collect(),
                Some(step),
            ),
            None => (
                (0..cells.len())
                    .map(|c| cols.iter().map(|col| col[c]).collect())
                    .collect(),
                None,
            ),
        };
        let n_rows = rows.len();
        let mut tables = vec![Table::new(format!("{g}IDX"), Values::Rows(rows))];
        tables.extend(float_tables);
        Group {
            cells: n_rows,
            tables,
            body,
            runs,
        }
    }
}
