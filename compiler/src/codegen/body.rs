//! The numeric body of generated code as a language-neutral plan: the tables and loops the
//! derivative and output functions contain, built once from the stamped model and written
//! out by one writer per language ([`super::c`], [`super::rust`]).
//!
//! The linear part is straight-line statements or static CSR tables with a loop, or (for
//! large arrays) one loop per cell variant (planned in `cells`); the nonlinear remainders are
//! straight-line functions driven by static instance tables. The evaluation order matches
//! the runtime's (`A x`, then `+ B u`, then the remainders, then the tunable masses' row
//! scales) so results agree to rounding.
//!
//! A model with tunable params or delay lines reads them from `p` (an argument of the
//! derivative and output functions, which the C and Rust models keep in their instance):
//! remainders read `p[i]` where the runtime reads `Source::Param(i)`, and `p[np + l]` where it
//! reads `Source::Delay(l)`.
//!
//! A model with a mechanism evaluates its tape first into a local array `mv` (the values of
//! [`cellarray_kernel::MechLayout`] order: the kinematic nodes' positions and velocities,
//! which remainders read where the runtime reads `Source::Aux(i)`, the Jacobian, the mass
//! matrix, the bias, the geometric outputs); remainders add the forces on the kinematic nodes
//! to a local array `fa`; after the mass scales the finish scatters them into the
//! coordinates' velocity rows, adds the bias and solves `M q̈ = Q + h` by Cholesky in the
//! arithmetic order of `cellarray_kernel::mechanism::cholesky_solve` (NaN rows on a failed
//! pivot). Outputs add the geometric outputs and the moments.

use cellarray_kernel::{Mechanism, Source, Sparse, StateSpace, Tape, Target};

pub use super::text::num;

mod cells;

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
    /// one table row, where `inline` and `csr` dispatch every remainder symbol and scatter
    /// target through the generic remainder tables) and compiles in about a tenth of the time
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
    // tunable params and delay lines are read by the remainders and the mass scales, which the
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

/// How the remainder dispatcher reads one symbol of an instance: the value of `SYM_KIND`.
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

/// Which vector a remainder call adds to: the dispatcher's `which` argument and the value of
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

/// The instance tables of the remainder dispatcher, which evaluates every remainder instance and
/// adds its outputs to one [`Which`] vector.
#[derive(Clone, Debug)]
pub struct Dispatch {
    /// `INST_REMAINDER`, `SYM_OFF`, `SYM_KIND`, `SYM_IDX`, `COMBO_OFF`, `COMBO_COL`,
    /// `COMBO_GAIN`, `OUT_OFF`, `TGT_OFF`, `TGT_KIND`, `TGT_ROW`, `TGT_SCALE`.
    pub tables: Vec<Table>,
    pub instances: usize,
    pub remainders: usize,
    /// The most symbols an instance has (at least 1).
    pub max_syms: usize,
    /// The most outputs a remainder has (at least 1).
    pub max_out: usize,
}

impl Dispatch {
    fn new(ss: &StateSpace) -> Dispatch {
        let nl = &ss.nonlinear;
        let mut inst_remainder = Vec::new();
        let (mut sym_off, mut sym_kind, mut sym_idx) = (vec![0usize], Vec::new(), Vec::new());
        let (mut combo_off, mut combo_col, mut combo_gain) = (vec![0usize], Vec::new(), Vec::new());
        let (mut out_off, mut tgt_off) = (vec![0usize], vec![0usize]);
        let (mut tgt_kind, mut tgt_row, mut tgt_scale) = (Vec::new(), Vec::new(), Vec::new());
        for inst in &nl.instances {
            inst_remainder.push(inst.remainder);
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
        let max_out = nl.remainders.iter().map(|t| t.outputs.len()).max();
        use Values::{Index, Kind, Real};
        Dispatch {
            tables: vec![
                Table::new("INST_REMAINDER", Index(inst_remainder)),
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
            remainders: nl.remainders.len(),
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
    /// `e<eq> = Σ coef · s<sym>` (0 without terms); `accumulates` when the remainder's outputs
    /// are added to it.
    Eq {
        eq: usize,
        terms: Vec<(u32, f64)>,
        accumulates: bool,
    },
    /// `e<eq> = -e<of>` (the right end's force of a cell whose left one is `e<of>`).
    Neg { eq: usize, of: usize },
    /// `o = remainder_<remainder>(s0 … s<nsyms - 1>)`, `nout` outputs.
    Remainder {
        remainder: usize,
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
    /// Per-variant loops (which evaluate the remainders in place).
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
    /// The remainders' tapes, each a straight-line function `remainder_<k>`.
    pub remainders: &'a [Tape],
    /// Present when the model has remainder instances.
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
            Linear::Cells(cells::cell_loops(ss))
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
            remainders: if nl.is_empty() { &[] } else { &nl.remainders },
            dispatch: (!nl.is_empty()).then(|| Dispatch::new(ss)),
            mass_scales: (!ms.is_empty()).then_some((&ms.tape, &ms.rows[..])),
            reads_p: ss.has_params_or_delays(),
            mechanism: (!ss.mechanism.is_empty())
                .then(|| MechPlan::new(&ss.mechanism, ss.states.len())),
        }
    }

    /// Whether the derivative calls the dispatcher (the per-variant loops evaluate each
    /// cell's remainder in place).
    pub fn derivative_dispatches(&self) -> bool {
        self.dispatch.is_some() && matches!(self.derivative, Linear::Matrices(_))
    }
}
