//! Planning the per-variant loops of [`Strategy::Cells`](super::Strategy::Cells): cells
//! grouped by variant and by how they read their ends and inputs, each group one
//! [`Group`] with its packed index table, runs of consecutive cells found where their rows
//! step together.

use cellarray_kernel::model::{Structure, VariantInfo};
use cellarray_kernel::{Local, Slot, StateSpace};

use super::{CellLoops, CellStmt, CellValue, Coef, Group, Table, Values, Vector};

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
pub(super) fn cell_loops(ss: &StateSpace) -> CellLoops {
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
    let remainder_needed = var
        .remainder
        .as_ref()
        .is_some_and(|(_, w)| w.iter().any(|&k| plan.needed(k)));
    let used = plan.used(remainder_needed);
    plan.read_ends(reads, &used);
    let state_cols = plan.read_states(&used);
    plan.read_inputs(ins, &used);
    plan.equations(remainder_needed);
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

    /// Which local symbols the needed equations (and the remainder, if needed: all) read.
    fn used(&self, remainder_needed: bool) -> Vec<bool> {
        let mut used = vec![remainder_needed; self.var.symbols().len()];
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
    /// the remainder and the outputs it adds.
    fn equations(&mut self, remainder_needed: bool) {
        let var = self.var;
        let remainder_outputs =
            |k: usize| var.remainder.as_ref().is_some_and(|(_, w)| w.contains(&k));
        // the force on the right end is the left's negated (a cell's tension pulls both ends):
        // computed once, `e1 = -e0`, the same value to the bit (rounding is symmetric)
        let negated = |a: &[(u32, f64)], b: &[(u32, f64)]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.0 == y.0 && x.1 == -y.1)
        };
        let tension_once = var.eqs.len() > 1
            && self.needed(0)
            && self.needed(1)
            && !remainder_outputs(0)
            && !remainder_outputs(1)
            && !var.eqs[0].is_empty()
            && negated(&var.eqs[0], &var.eqs[1]);
        for (k, eq) in var.eqs.iter().enumerate() {
            if k == 1 && tension_once {
                self.body.push(CellStmt::Neg { eq: 1, of: 0 });
            } else if self.needed(k) {
                self.body.push(CellStmt::Eq {
                    eq: k,
                    terms: eq.clone(),
                    accumulates: remainder_outputs(k),
                });
            }
        }
        if let Some((remainder, which)) = var.remainder.as_ref().filter(|_| remainder_needed) {
            self.body.push(CellStmt::Remainder {
                remainder: *remainder,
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
