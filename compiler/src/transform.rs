//! IR → IR transforms for the static analysis: the [`Layout`] the runtime's analysis reads
//! from an array, the array left when cells break ([`sub_array`]), one cell on its own
//! ([`lone_cell`]), a cell type with params set ([`cell_variant`]) as a one-cell array
//! ([`one_cell_array`]) and a two-port system as the one cell of an array
//! ([`two_port_array`]).
//!
//! Each builds the checked model directly (what sema would give for the same declaration),
//! so nothing is written out as `.cell` text and compiled again.

use cellarray_kernel::layout::{Layout, SubArray};

use crate::diagnostics::Span;
use crate::ir::{Array, CellType, CellVariant, Control, Forces, Module, Named, NodeKind};
use crate::ir::{CellTypeId, ControlTarget, Expr, System, SystemId, VariantId};
use crate::topology::{Fingerprint, Topology};

/// The layout the runtime's analysis needs: topology and, per control, the cells it drives.
pub fn layout(a: &Array) -> Layout {
    Layout {
        masses: a.topology.masses,
        left: a.topology.left.clone(),
        right: a.topology.right.clone(),
        control_cells: a
            .controls
            .iter()
            .map(|c| {
                let mut cells: Vec<usize> = c.targets.iter().map(|t| t.cell).collect();
                cells.dedup();
                cells
            })
            .collect(),
        cell_kind: cell_kinds(a),
    }
}

/// Each cell's kind for [`Layout::cell_kind`]: its variant and how its private controls (the
/// controls that drive it alone) reach it — which inputs, with which gain. Two cells of one
/// kind between the same masses and with the same shared controls are then interchangeable
/// (swapping them with their private controls maps the array onto itself).
fn cell_kinds(a: &Array) -> Vec<usize> {
    /// How a private control reaches its cell: the inputs, the gain's bits.
    type Private = (Vec<usize>, u64);
    let n = a.topology.cells();
    let mut private: Vec<Vec<Private>> = vec![Vec::new(); n];
    for c in &a.controls {
        let Some(first) = c.targets.first() else {
            continue;
        };
        if c.targets.iter().all(|t| t.cell == first.cell) && first.cell < n {
            let mut inputs: Vec<usize> = c.targets.iter().map(|t| t.input).collect();
            inputs.sort_unstable();
            private[first.cell].push((inputs, c.gain.to_bits()));
        }
    }
    let mut ids: std::collections::HashMap<(usize, Vec<Private>), usize> =
        std::collections::HashMap::new();
    a.cell_variant
        .iter()
        .zip(private)
        .map(|(v, mut p)| {
            p.sort_unstable();
            let next = ids.len();
            *ids.entry((v.index(), p)).or_insert(next)
        })
        .collect()
}

/// The array restricted to the cells and masses of `sub` (controls keep their order; a
/// control whose cells are all gone drives nothing).
pub fn sub_array(a: &Array, sub: &SubArray) -> Array {
    let mut new_cell = vec![usize::MAX; a.topology.cells()];
    for (i, &c) in sub.cells.iter().enumerate() {
        new_cell[c] = i;
    }
    let mut b = a.clone();
    b.topology = Topology {
        masses: sub.layout.masses,
        left: sub.layout.left.clone(),
        right: sub.layout.right.clone(),
    };
    b.fingerprint = None;
    b.cell_variant = sub.cells.iter().map(|&c| a.cell_variant[c]).collect();
    b.mass = sub.masses.iter().map(|&m| a.mass[m]).collect();
    for c in &mut b.controls {
        c.targets = c
            .targets
            .iter()
            .filter(|t| new_cell[t.cell] != usize::MAX)
            .map(|t| ControlTarget {
                cell: new_cell[t.cell],
                ..*t
            })
            .collect();
    }
    b
}

/// Array `a` with only cell `c`, between the two ends (its controls keep their names and
/// order; those that do not drive `c` drive nothing).
pub fn lone_cell(a: &Array, c: usize) -> Array {
    sub_array(
        a,
        &SubArray {
            cells: vec![c],
            masses: vec![0, a.topology.masses - 1],
            layout: Layout::lone_cell(),
        },
    )
}

/// The total gain with which the controls drive each cell of `a`.
pub fn cell_gains(a: &Array) -> Vec<f64> {
    let mut gain = vec![0.0; a.topology.cells()];
    for c in &a.controls {
        for t in &c.targets {
            gain[t.cell] += c.gain;
        }
    }
    gain
}

/// `[# | 1 ; 1 | #]`: one cell between the two ends.
fn one_cell_fingerprint() -> Fingerprint {
    Fingerprint::from_rows(&[vec!["#"], vec!["1"]], &[vec!["1"], vec!["#"]])
        .expect("the one-cell fingerprint is valid")
}

/// The array `name` of one cell of `variant` (a variant of `model.cells[variant.cell_type]`)
/// between the two ends, as `array name { cell = …; fingerprint = [# | 1 ; 1 | #]; }`
/// declares it: without groups, so one control per input of the cell, named `input[1]`.
pub fn one_cell_array(model: &Module, name: &str, span: Span, variant: CellVariant) -> Array {
    let ct = &model.cells[variant.cell_type];
    let controls = ct
        .inputs
        .iter()
        .enumerate()
        .map(|(i, inp)| Control {
            name: format!("{}[1]", inp.name),
            span,
            targets: vec![ControlTarget { cell: 0, input: i }],
            gain: 1.0,
        })
        .collect();
    let fp = one_cell_fingerprint();
    Array {
        name: name.to_string(),
        span,
        topology: fp.to_topology(),
        fingerprint: Some(fp),
        variants: vec![variant],
        cell_variant: vec![VariantId(0)],
        mass: vec![None, None],
        controls,
        params: vec![],
        mass_tunable: vec![],
    }
}

/// Why a cell type with params set has no variant.
#[derive(Clone, Debug, PartialEq)]
pub enum VariantError {
    /// No cell type of this name; the model's cell types are listed.
    UnknownCell { cell: String, known: Vec<String> },
    /// The cell type has no param of this name; its params are listed.
    UnknownParam {
        cell: String,
        param: String,
        known: Vec<String>,
    },
    /// A param is set twice.
    Twice { param: String },
    /// A param evaluates to a value that is not a finite number.
    NotFinite { param: String, value: f64 },
    /// The variant cannot start (an equation is not finite at rest): sema's message.
    CannotStart { message: String },
}

impl std::fmt::Display for VariantError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = |names: &[String]| {
            if names.is_empty() {
                "(none)".to_string()
            } else {
                names
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        };
        match self {
            VariantError::UnknownCell { cell, known } => write!(
                f,
                "unknown cell type `{cell}`; the cell types are {}",
                list(known)
            ),
            VariantError::UnknownParam { cell, param, known } => write!(
                f,
                "cell `{cell}` has no param `{param}`; its params are {}",
                list(known)
            ),
            VariantError::Twice { param } => write!(f, "param `{param}` is set twice"),
            VariantError::NotFinite { param, value } => {
                write!(f, "param `{param}` evaluates to {value}")
            }
            VariantError::CannotStart { message } => f.write_str(message),
        }
    }
}

/// The variant of cell type `cell` with params `settings` (by name) and the others at their
/// defaults: its params evaluated in order, its initial state from them.
pub fn cell_variant(
    model: &Module,
    cell: &str,
    settings: &[(String, f64)],
) -> Result<CellVariant, VariantError> {
    let Some(ti) = model.cells.iter().position(|c| c.name == cell) else {
        return Err(VariantError::UnknownCell {
            cell: cell.to_string(),
            known: model.cells.iter().map(|c| c.name.clone()).collect(),
        });
    };
    let ct = &model.cells[ti];
    let mut overrides = Vec::new();
    for (k, (name, value)) in settings.iter().enumerate() {
        let Some(pi) = ct.params.iter().position(|p| &p.name == name) else {
            return Err(VariantError::UnknownParam {
                cell: cell.to_string(),
                param: name.clone(),
                known: ct.params.iter().map(|p| p.name.clone()).collect(),
            });
        };
        if settings[..k].iter().any(|(n, _)| n == name) {
            return Err(VariantError::Twice {
                param: name.clone(),
            });
        }
        overrides.push((pi, *value));
    }
    let params = ct.eval_params(&overrides);
    if let Some((p, &value)) = ct.params.iter().zip(&params).find(|(_, v)| !v.is_finite()) {
        return Err(VariantError::NotFinite {
            param: p.name.clone(),
            value,
        });
    }
    let init = ct
        .states
        .iter()
        .map(|st| {
            st.value.eval(&|v| match v {
                crate::ir::Var::Param(j) => params.get(j).copied().unwrap_or(f64::NAN),
                _ => f64::NAN,
            })
        })
        .collect();
    let variant = CellVariant {
        cell_type: CellTypeId(ti),
        params,
        init,
        tunable: vec![],
    };
    // the check sema runs on every variant of an array: its equations are finite at rest
    let start = crate::sema::can_start::check(ct, &variant, ct.span, &format!("cell `{cell}`"));
    if let Some(d) = start.first() {
        return Err(VariantError::CannotStart {
            message: d.message.clone(),
        });
    }
    Ok(variant)
}

/// Why a system cannot be the one cell of an array.
#[derive(Clone, Debug, PartialEq)]
pub enum TwoPortError {
    /// No system of this name.
    Unknown,
    /// The system does not have exactly two `port` nodes.
    Ports,
    /// The system has an `input` node (a macro-cell's only prescribed nodes are its ports).
    InputNode,
}

/// The macro-cell type `name` standing for system `si` (`cell name = system S;`): its inputs
/// are the system's controls, its states the system's states.
fn macro_cell(s: &System, si: SystemId, name: &str) -> CellType {
    let named = |n: &String| Named {
        name: n.clone(),
        span: s.span,
        value: (),
    };
    CellType {
        name: name.to_string(),
        span: s.span,
        params: vec![],
        inputs: s.controls.iter().map(named).collect(),
        states: s
            .states
            .iter()
            .map(|n| Named {
                name: n.clone(),
                span: s.span,
                value: Expr::Const(0.0),
            })
            .collect(),
        steady: vec![],
        lets: vec![],
        forces: Forces::Tension(Expr::Const(0.0)),
        der: vec![],
        system: Some(si),
        eq_spans: Default::default(),
    }
}

/// `model` with system `system` (two `port` nodes, its ends) as the one cell of a new array
/// `name`: a macro-cell type `{name}Cell` of the system, and the array of one such cell
/// whose controls are the system's.
pub fn two_port_array(model: &Module, system: &str, name: &str) -> Result<Module, TwoPortError> {
    let si = model.system_id(system).ok_or(TwoPortError::Unknown)?;
    let s = &model.systems[si];
    if s.ports().is_none() {
        return Err(TwoPortError::Ports);
    }
    if s.nodes.iter().any(|n| n.value == NodeKind::Input) {
        return Err(TwoPortError::InputNode);
    }
    let mut m = model.clone();
    m.cells.push(macro_cell(s, si, &format!("{name}Cell")));
    let variant = CellVariant {
        cell_type: CellTypeId(m.cells.len() - 1),
        params: vec![],
        init: vec![0.0; s.states.len()],
        tunable: vec![],
    };
    let array = one_cell_array(&m, name, s.span, variant);
    m.arrays.push(array);
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(src: &str) -> Module {
        let c = crate::compile_str("t.cell", src);
        assert!(!c.has_errors(), "{}", c.render(false));
        c.module.expect("a model")
    }

    const SRC: &str = "
cell Spring2 { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
array A {
  cell = Spring2; mass = 0.5;
  cell 3 = Spring2(k = 4);
  fingerprint = [# | 3 | 1 | 1 ; 2 | 1 | 1 | #];
  group g1 = [1, 2]; group g2 = [3, 4] gain 2;
}
system Pair {
  node left port; node right port; node mid mass 0.1;
  element s1 = Spring2 between left mid;
  element s2 = Spring2(k = 3) between mid right;
}
array Same { cell = Spring2; mass = 1; fingerprint = [# | 1 ; 1 | #]; }
array Wrapped { cell = PairCell; mass = 1; fingerprint = [# | 1 ; 1 | #]; }
cell PairCell = system Pair;
";

    #[test]
    fn layout_lists_the_cells_of_each_control() {
        let m = model(SRC);
        let a = m.array("A").unwrap();
        let l = layout(a);
        assert_eq!(l.masses, a.topology.masses);
        assert_eq!(l.left, a.topology.left);
        assert_eq!(l.right, a.topology.right);
        assert_eq!(l.control_cells, vec![vec![0, 1], vec![2, 3]]);
        assert_eq!(
            l.cell_kind,
            a.cell_variant.iter().map(|v| v.index()).collect::<Vec<_>>()
        );
        assert_eq!(cell_gains(a), vec![1.0, 1.0, 2.0, 2.0]);
    }

    #[test]
    fn sub_array_renumbers_cells_masses_and_controls() {
        let m = model(SRC);
        let a = m.array("A").unwrap();
        // keep cells 2 and 3 (0-based), a chain from the left end to the right end
        let b = lone_cell(a, 2);
        assert_eq!(b.topology.masses, 2);
        assert_eq!(
            (b.topology.left.clone(), b.topology.right.clone()),
            (vec![0], vec![1])
        );
        assert_eq!(b.cell_variant, vec![a.cell_variant[2]]);
        assert_eq!(b.mass, vec![None, None]);
        assert!(b.fingerprint.is_none());
        assert_eq!(b.controls.len(), 2, "controls keep their order");
        assert!(b.controls[0].targets.is_empty());
        assert_eq!(
            b.controls[1].targets,
            vec![ControlTarget { cell: 0, input: 0 }]
        );
        assert_eq!(b.controls[1].gain, 2.0);
    }

    /// Stamped the same as written: names, matrices, structure.
    fn same_state_space(m1: &Module, n1: &str, m2: &Module, n2: &str) {
        let a = crate::stamp::stamp(m1, n1).expect("stamps");
        let b = crate::stamp::stamp(m2, n2).expect("stamps");
        assert_eq!(a.states, b.states);
        assert_eq!(a.inputs, b.inputs);
        assert_eq!(a.outputs, b.outputs);
        for (x, y) in [(&a.a, &b.a), (&a.b, &b.b), (&a.c, &b.c), (&a.d, &b.d)] {
            assert_eq!(x.to_dense(), y.to_dense());
        }
        assert_eq!(a.structure.cells.len(), b.structure.cells.len());
    }

    #[test]
    fn one_cell_array_is_the_declared_one_cell_array() {
        let m = model(SRC);
        let written = m.array("Same").unwrap();
        let built = one_cell_array(&m, "Same", written.span, written.variants[0].clone());
        assert_eq!(built.topology, written.topology);
        assert_eq!(built.fingerprint, written.fingerprint);
        assert_eq!(built.variants, written.variants);
        assert_eq!(built.cell_variant, written.cell_variant);
        assert_eq!(built.mass, written.mass);
        let names = |a: &Array| {
            a.controls
                .iter()
                .map(|c| c.name.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&built), names(written));
        let mut m2 = m.clone();
        let ai = m2.arrays.iter().position(|a| a.name == "Same").unwrap();
        m2.arrays[ai] = built;
        same_state_space(&m, "Same", &m2, "Same");
    }

    #[test]
    fn cell_variant_is_the_variant_sema_gives() {
        let m = model(SRC);
        let a = m.array("A").unwrap();
        let set = cell_variant(&m, "Spring2", &[("k".into(), 4.0)]).unwrap();
        assert_eq!(&set, a.variant_of(2));
        let default = cell_variant(&m, "Spring2", &[]).unwrap();
        assert_eq!(&default, a.variant_of(0));
        assert!(matches!(
            cell_variant(&m, "Nope", &[]),
            Err(VariantError::UnknownCell { .. })
        ));
        let e = cell_variant(&m, "Spring2", &[("q".into(), 1.0)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cell `Spring2` has no param `q`; its params are `k`"
        );
        let e = cell_variant(&m, "Spring2", &[("k".into(), 1.0), ("k".into(), 2.0)]);
        assert_eq!(e.unwrap_err(), VariantError::Twice { param: "k".into() });
        let e = cell_variant(&m, "Spring2", &[("k".into(), f64::INFINITY)]);
        assert!(matches!(e, Err(VariantError::NotFinite { .. })));
        // a variant whose equations are not finite at rest is refused, as sema refuses it
        // in an array
        let m = model("cell Inv { param k = 1.0; input theta; force = (xR - xL) + theta + 1/k; }");
        assert!(cell_variant(&m, "Inv", &[]).is_ok());
        let e = cell_variant(&m, "Inv", &[("k".into(), 0.0)]);
        assert!(matches!(e, Err(VariantError::CannotStart { .. })), "{e:?}");
    }

    #[test]
    fn two_port_array_is_the_declared_macro_cell_array() {
        let m = model(SRC);
        let w = two_port_array(&m, "Pair", "Wrap").expect("a two-port system");
        assert_eq!(w.cells.len(), m.cells.len() + 1);
        assert_eq!(w.cells.last().unwrap().name, "WrapCell");
        let a = w.array("Wrap").unwrap();
        let written = m.array("Wrapped").unwrap();
        assert_eq!(a.variants[0].init, written.variants[0].init);
        assert_eq!(a.controls.len(), written.controls.len());
        same_state_space(&m, "Wrapped", &w, "Wrap");
    }

    #[test]
    fn two_port_array_refuses_other_systems() {
        let m = model(
            "system Open { node a port; node b mass 1; element s = Spring between a b; }
system In { node a port; node b port; node c input;
  element s = Spring between a b; element r = Spring between b c; }",
        );
        assert_eq!(
            two_port_array(&m, "Nope", "W").unwrap_err(),
            TwoPortError::Unknown
        );
        assert_eq!(
            two_port_array(&m, "Open", "W").unwrap_err(),
            TwoPortError::Ports
        );
        assert_eq!(
            two_port_array(&m, "In", "W").unwrap_err(),
            TwoPortError::InputNode
        );
    }
}
