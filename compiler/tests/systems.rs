//! Systems (thesis ch. 4): loads on an array, arrays sharing a node, and hierarchy. The
//! thesis's outside-dynamics example is a golden test; a three-level macro-cell model must
//! equal the same network written flat (eigenvalues and static gains).

use cellc::stamp::{stamp, StateSpace};
use nalgebra::DMatrix;

fn model(path: &str) -> cellc::ir::Module {
    let c = cellc::compile_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(path),
    );
    assert!(!c.has_errors(), "{}", c.render(false));
    c.module.unwrap()
}

fn dense(s: &cellc::stamp::Sparse) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(s.rows, s.cols);
    for &(i, j, v) in &s.entries {
        m[(i, j)] = v;
    }
    m
}

fn idx(names: &[String], n: &str) -> usize {
    names
        .iter()
        .position(|x| x == n)
        .unwrap_or_else(|| panic!("no {n} in {names:?}"))
}

/// Compare with a golden JSON file in `compiler/tests/golden/` (`testkit::golden`).
fn golden(name: &str, ss: &StateSpace) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    let text = serde_json::to_string_pretty(&ss.to_json()).unwrap() + "\n";
    testkit::golden::assert(&path, &text);
}

#[test]
fn outside_dynamics_example_of_section_4_3() {
    let m = model("examples/loads.cell");
    let sys = stamp(&m, "Outside").unwrap();
    golden("outside.json", &sys);
    let arr = stamp(&m, "Thesis6").unwrap();
    let (a, b, c) = (dense(&sys.a), dense(&sys.b), dense(&sys.c));
    let (aa, ab, ac, ad) = (dense(&arr.a), dense(&arr.b), dense(&arr.c), dense(&arr.d));
    let (x, v) = (idx(&sys.states, "tip.x"), idx(&sys.states, "tip.v"));
    let mass = 0.1;
    let (zr, vr) = (idx(&arr.inputs, "zR"), idx(&arr.inputs, "vR"));
    // eqs 165/170: the mass integrates; it feels the array's right-end force F_R / M
    assert_eq!(a[(x, v)], 1.0);
    assert!(
        (a[(v, x)] - ad[(1, zr)] / mass).abs() < 1e-12,
        "ρ(Ż,Z) = -kpe/M (eq 170)"
    );
    assert!((a[(v, x)] + 20.0 / mass).abs() < 1e-12);
    for (i, s) in arr.states.iter().enumerate() {
        let si = idx(&sys.states, &format!("act.{s}"));
        assert!(
            (a[(v, si)] - ac[(1, i)] / mass).abs() < 1e-12,
            "ρ(Ż, X) = λ ξ C (eq 147)"
        );
        // the array's own rows: its end inputs become the tip's states (eqs 140–145)
        assert!((a[(si, x)] - ab[(i, zr)]).abs() < 1e-12);
        assert!((a[(si, v)] - ab[(i, vr)]).abs() < 1e-12);
        for (j, t) in arr.states.iter().enumerate() {
            let sj = idx(&sys.states, &format!("act.{t}"));
            assert_eq!(a[(si, sj)], aa[(i, j)], "array block {s},{t}");
        }
    }
    // the single group drives every cell: B of the system is the array's group column
    let g = idx(&arr.inputs, "all");
    for (i, s) in arr.states.iter().enumerate() {
        assert_eq!(b[(idx(&sys.states, &format!("act.{s}")), 0)], ab[(i, g)]);
    }
    // outputs (eq 166): tip position, and the force on the mass = the array's F_R
    assert_eq!(sys.outputs, ["x", "force"]);
    assert_eq!(c[(0, x)], 1.0);
    assert!((c[(1, x)] - ad[(1, zr)]).abs() < 1e-12);
}

#[test]
fn two_arrays_sharing_a_node_share_its_state() {
    let m = model("examples/loads.cell");
    let s = stamp(&m, "Chain").unwrap();
    assert_eq!(s.states.iter().filter(|n| n.as_str() == "mid.x").count(), 1);
    assert_eq!(s.states.len(), 4 + 2 * 12);
    assert_eq!(s.inputs, ["drive.x", "drive.v", "first.all", "second.all"]);
    // the shared node feels both arrays: the first's right end and the second's left end
    let v = idx(&s.states, "mid.v");
    let a = dense(&s.a);
    assert!(a[(v, idx(&s.states, "first.w[6]"))] != 0.0);
    assert!(a[(v, idx(&s.states, "second.w[1]"))] != 0.0);
}

/// Sorted eigenvalues of a real matrix.
fn eigenvalues(a: &DMatrix<f64>) -> Vec<(f64, f64)> {
    let mut e: Vec<(f64, f64)> = a
        .clone()
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    e.sort_by(|p, q| {
        p.0.partial_cmp(&q.0)
            .unwrap()
            .then(p.1.partial_cmp(&q.1).unwrap())
    });
    e
}

/// `-C A⁻¹ B + D`.
fn static_gain(s: &StateSpace) -> DMatrix<f64> {
    let a = dense(&s.a);
    let x = a.lu().solve(&dense(&s.b)).expect("A invertible");
    dense(&s.d) - dense(&s.c) * x
}

/// The positioner of `examples/pzt_positioner.cell`, written as one flat system.
fn flat_positioner() -> String {
    let mut s = String::from(
        "cell Pzt { param k = 2.0e5; param b = 20.0; input theta; force = k*(xR - xL) + b*(vR - vL) + theta; }\nsystem Flat {\n  node base fixed; node tip fixed; node J mass 1e-2;\n",
    );
    // level 3: four stages between base, o1, o2, o3, J
    let outer = ["base", "o1", "o2", "o3", "J"];
    s += "  node o1, o2, o3 mass 5e-3;\n";
    for st in 0..4 {
        let (l, r) = (outer[st], outer[st + 1]);
        let inner = [
            l.to_string(),
            format!("s{st}a"),
            format!("s{st}b"),
            format!("s{st}c"),
            format!("s{st}j"),
        ];
        s += &format!("  node s{st}a, s{st}b, s{st}c mass 1e-3; node s{st}j mass 2e-3;\n");
        for c in 0..4 {
            s += &format!(
                "  element p{st}{c} = Pzt between {} {};\n",
                inner[c],
                inner[c + 1]
            );
        }
        s += &format!("  element ks{st} = Spring(k = 4e4) between s{st}j {r};\n  element kp{st} = Spring(k = 1e4) between {l} {r};\n");
    }
    s += "  element ks = Spring(k = 1e4) between J tip;\n  element kp = Spring(k = 2e3) between base tip;\n  output force = tip.force;\n}\n";
    s
}

#[test]
fn hierarchy_is_exact() {
    let m = model("examples/pzt_positioner.cell");
    let h = stamp(&m, "Positioner").unwrap();
    let c = cellc::compile_str("flat.cell", &flat_positioner());
    assert!(!c.has_errors(), "{}", c.render(false));
    let f = stamp(c.module.as_ref().unwrap(), "Flat").unwrap();
    assert_eq!(h.states.len(), f.states.len());
    assert_eq!(h.states.len(), 40);
    // The same matrix up to a renumbering of states: map every flat state to its name in
    // the hierarchy and compare all entries.
    let map = |flat: &str| -> String {
        let (node, q) = flat.split_once('.').unwrap();
        let pv = if q == "x" { "p" } else { "v" };
        match node {
            "J" => format!("j.{q}"),
            o if o.starts_with('o') => format!("arr.{pv}{}", o[1..].parse::<usize>().unwrap() + 1),
            sn => {
                let st: usize = sn[1..2].parse().unwrap();
                match &sn[2..] {
                    "j" => format!("arr.j.{q}[{}]", st + 1),
                    m => format!(
                        "arr.arr.{pv}{}[{}]",
                        2 + (m.as_bytes()[0] - b'a') as usize,
                        st + 1
                    ),
                }
            }
        }
    };
    let perm: Vec<usize> = f.states.iter().map(|n| idx(&h.states, &map(n))).collect();
    let (ah, af) = (dense(&h.a), dense(&f.a));
    for i in 0..af.nrows() {
        for j in 0..af.ncols() {
            let (x, y) = (ah[(perm[i], perm[j])], af[(i, j)]);
            assert!(
                (x - y).abs() <= 1e-12 * y.abs(),
                "A[{}][{}]: {x} vs {y}",
                f.states[i],
                f.states[j]
            );
        }
    }
    // Hence the same spectrum. Computed eigenvalues of this stiff, far-from-normal matrix
    // carry roundoff of ~1e-8 of the spectral radius, so compare at that level.
    let (eh, ef) = (eigenvalues(&ah), eigenvalues(&af));
    let radius = eh.iter().map(|p| p.0.hypot(p.1)).fold(0.0, f64::max);
    for (p, q) in eh.iter().zip(&ef) {
        assert!(
            (p.0 - q.0).abs() <= 1e-7 * radius && (p.1 - q.1).abs() <= 1e-7 * radius,
            "{p:?} vs {q:?}"
        );
    }
    // one broadcast input in the hierarchy = all sixteen PZT inputs of the flat network
    let (gh, gf) = (static_gain(&h), static_gain(&f));
    assert_eq!(gh.ncols(), 1);
    assert_eq!(gf.ncols(), 16);
    let total: f64 = gf.row(0).iter().sum();
    assert!(
        (gh[(0, 0)] - total).abs() <= 1e-9 * total.abs(),
        "{} vs {total}",
        gh[(0, 0)]
    );
    assert!(gh[(0, 0)].abs() > 1e-3, "the positioner pulls on its tip");
}

fn errors(src: &str) -> String {
    let c = cellc::compile_str("s.cell", src);
    assert!(c.has_errors(), "expected errors in:\n{src}");
    c.render(false)
}

#[test]
fn ill_posed_systems_are_rejected_with_located_errors() {
    let cell = "cell Spring2 { param k = 1; force = k*(xR - xL); }\n";
    let e = errors(&format!(
        "{cell}system S {{ node a fixed; node b mass 0; element s = Spring2 between a b; }}"
    ));
    assert!(
        e.contains("E0216") && e.contains("a mass must be positive"),
        "{e}"
    );
    let e = errors(&format!(
        "{cell}system S {{ node a fixed; node b; element s = Spring2 between a b; }}"
    ));
    assert!(
        e.contains("E0230") && e.contains("massless junctions are future work"),
        "{e}"
    );
    let e = errors(&format!("{cell}system S {{ node a fixed; node b mass 1; node c mass 1; element s = Spring2 between a b; }}"));
    assert!(
        e.contains("E0233")
            && e.contains("node `c` of system `S` has no element")
            && e.contains("s.cell:2:46"),
        "{e}"
    );
    let e = errors(&format!(
        "{cell}system S {{ node a mass 1; node b mass 1; element s = Spring2 between a b; }}"
    ));
    assert!(
        e.contains("E0234") && e.contains("nothing holds nodes `a`, `b`"),
        "{e}"
    );
    let e = errors(&format!("{cell}system S {{ node a fixed; node b mass 1; element s = Spring2 between a b; }}\ncell M = system S;"));
    assert!(
        e.contains("E0238") && e.contains("has 0 port nodes; a macro-cell needs exactly two"),
        "{e}"
    );
    let e = errors(&format!(
        "{cell}system S {{ node a fixed; node b mass 1; element s = Spring2 between a a; }}"
    ));
    assert!(e.contains("E0232"), "{e}");
    let e = errors(&format!("{cell}system S {{ node a fixed; node b mass 1; element s = Sprung between a b; output y = c.x; }}"));
    assert!(
        e.contains("E0204") && e.contains("did you mean `Spring`?") && e.contains("E0231"),
        "{e}"
    );
    // a macro-cell whose system contains an array made of that macro-cell
    let e = errors(&format!("{cell}system S {{ node l port; node r port; element a = A between l r; }}\ncell M = system S;\narray A {{ cell = M; mass = 1; fingerprint = [# | 1 ; 1 | #]; }}"));
    assert!(
        e.contains("E0120") && e.contains("depends on itself"),
        "{e}"
    );
}

/// `cell D = C(…) input p;`: the param becomes an input the equations read; a param other
/// params are computed from cannot.
#[test]
fn a_preset_turns_a_param_into_an_input() {
    let src =
        "cell C { param k = 2; param lam = 0.5; param twice = 2*k; force = k*(xR - xL) + lam; }
cell D = C(k = 3) input lam;
array A { cell = D; connect 1: 1 -> 2; group g = [1] drives lam; }";
    let c = cellc::compile_str("preset.cell", src);
    assert!(!c.has_errors(), "{}", c.render(false));
    let m = c.module.unwrap();
    let d = m.cell("D").unwrap();
    assert_eq!(
        d.inputs.iter().map(|i| i.name.as_str()).collect::<Vec<_>>(),
        ["lam"]
    );
    let ss = cellc::stamp::stamp(&m, "A").unwrap();
    // inputs zL, zR, vL, vR, g: F_L = 3 (zR − zL) + g
    let y = ss.output(0.0, &[], &[0.0, 0.1, 0.0, 0.0, 7.0]);
    assert!((y[0] - (0.3 + 7.0)).abs() < 1e-12, "{y:?}");
    for (bad, says) in [
        ("cell E = C input nope;", "has no param `nope`"),
        ("cell E = C input k;", "`twice` is computed from it"),
    ] {
        let c = cellc::compile_str("bad.cell", &format!("{src}\n{bad}"));
        let text = c.render(false);
        assert!(
            c.has_errors() && text.contains(says) && text.contains("E0246"),
            "{text}"
        );
    }
}
