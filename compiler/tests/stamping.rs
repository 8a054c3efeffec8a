//! Stamping against the thesis's worked example (MacNair 2013, §3.5, eqs 51–70): with
//! distinct prime parameters, every entry of A, B, C, D equals the printed closed form.

use cellc::stamp::{stamp, StateSpace};

const KPE: f64 = 2.0;
const KSE: f64 = 3.0;
const KAE: f64 = 5.0;
const BDE: f64 = 7.0;
const PHI: f64 = 11.0;

fn thesis6() -> StateSpace {
    let src = format!(
        "cell DampedHill {{
            param kpe = {KPE}; param kse = {KSE}; param kae = {KAE}; param bde = {BDE};
            input theta; state w = 0.0;
            let ext = xR - xL;
            force = kpe*ext + kae*w + theta;
            der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL);
        }}
        array Thesis6 {{ cell = DampedHill; mass = {PHI}; fingerprint = [# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]; }}"
    );
    let c = cellc::compile_str("thesis6.cell", &src);
    assert!(!c.has_errors(), "{}", c.render(false));
    stamp(c.module.as_ref().unwrap(), "Thesis6").unwrap()
}

fn dense(m: &cellc::stamp::Sparse) -> Vec<Vec<f64>> {
    m.to_dense()
}

fn assert_matrix(name: &str, got: &[Vec<f64>], want: &[Vec<f64>]) {
    assert_eq!(got.len(), want.len(), "{name}: rows");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.len(), w.len(), "{name}: columns of row {i}");
        for (j, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{name}[{i}][{j}] = {a}, thesis says {b}"
            );
        }
    }
}

#[test]
fn names_and_order_follow_eqs_22_and_23() {
    let s = thesis6();
    assert_eq!(
        s.states,
        ["p2", "p3", "p4", "v2", "v3", "v4", "w[1]", "w[2]", "w[3]", "w[4]", "w[5]", "w[6]"]
    );
    let inputs: Vec<String> = ["zL", "zR", "vL", "vR"]
        .iter()
        .map(|s| s.to_string())
        .chain((1..=6).map(|n| format!("theta[{n}]")))
        .collect();
    assert_eq!(s.inputs, inputs);
    assert_eq!(s.outputs, ["F_L", "F_R"]);
    assert!(s.nonlinear.is_empty(), "a linear cell leaves no remainder");
}

#[test]
fn a_equals_eq67() {
    let (p, a, b) = (KPE / PHI, KAE / PHI, KSE / BDE);
    let g = -(KSE + KAE) / BDE;
    let want = vec![
        vec![0., 0., 0., 1., 0., 0., 0., 0., 0., 0., 0., 0.],
        vec![0., 0., 0., 0., 1., 0., 0., 0., 0., 0., 0., 0.],
        vec![0., 0., 0., 0., 0., 1., 0., 0., 0., 0., 0., 0.],
        vec![-3. * p, p, 0., 0., 0., 0., -a, -a, a, 0., 0., 0.],
        vec![p, -3. * p, 2. * p, 0., 0., 0., 0., 0., -a, a, a, 0.],
        vec![0., 2. * p, -3. * p, 0., 0., 0., 0., 0., 0., -a, -a, a],
        vec![b, 0., 0., 1., 0., 0., g, 0., 0., 0., 0., 0.],
        vec![b, 0., 0., 1., 0., 0., 0., g, 0., 0., 0., 0.],
        vec![-b, b, 0., -1., 1., 0., 0., 0., g, 0., 0., 0.],
        vec![0., -b, b, 0., -1., 1., 0., 0., 0., g, 0., 0.],
        vec![0., -b, b, 0., -1., 1., 0., 0., 0., 0., g, 0.],
        vec![0., 0., -b, 0., 0., -1., 0., 0., 0., 0., 0., g],
    ];
    assert_matrix("A", &dense(&thesis6().a), &want);
}

#[test]
fn b_equals_eqs_28_29() {
    // columns zL zR vL vR θ1..θ6; rows p (zero), v (α_a α_d β_a β_d | δ_s), w (ζ_a ζ_d η_a η_d | κ)
    let (p, b, k) = (KPE / PHI, KSE / BDE, -1.0 / BDE);
    let f = 1.0 / PHI;
    let want = vec![
        vec![0.; 10],
        vec![0.; 10],
        vec![0.; 10],
        vec![2. * p, 0., 0., 0., -f, -f, f, 0., 0., 0.],
        vec![0., 0., 0., 0., 0., 0., -f, f, f, 0.],
        vec![0., p, 0., 0., 0., 0., 0., -f, -f, f],
        vec![-b, 0., -1., 0., k, 0., 0., 0., 0., 0.],
        vec![-b, 0., -1., 0., 0., k, 0., 0., 0., 0.],
        vec![0., 0., 0., 0., 0., 0., k, 0., 0., 0.],
        vec![0., 0., 0., 0., 0., 0., 0., k, 0., 0.],
        vec![0., 0., 0., 0., 0., 0., 0., 0., k, 0.],
        vec![0., b, 0., 1., 0., 0., 0., 0., 0., k],
    ];
    assert_matrix("B", &dense(&thesis6().b), &want);
}

#[test]
fn c_and_d_equal_eqs_69_70() {
    let s = thesis6();
    let c = vec![
        vec![2. * KPE, 0., 0., 0., 0., 0., KAE, KAE, 0., 0., 0., 0.],
        vec![0., 0., KPE, 0., 0., 0., 0., 0., 0., 0., 0., -KAE],
    ];
    let d = vec![
        vec![-2. * KPE, 0., 0., 0., 1., 1., 0., 0., 0., 0.],
        vec![0., -KPE, 0., 0., 0., 0., 0., 0., 0., -1.],
    ];
    assert_matrix("C", &dense(&s.c), &c);
    assert_matrix("D", &dense(&s.d), &d);
}

#[test]
fn spellings_of_one_linear_cell_stamp_the_same() {
    let arr = |force: &str| {
        let src = format!("cell C {{ param k = 3.5; input u; force = {force}; }}\narray A {{ cell = C; mass = 2; fingerprint = [# | 3 | 1 ; 2 | 1 | #]; }}");
        let c = cellc::compile_str("c.cell", &src);
        assert!(!c.has_errors(), "{}", c.render(false));
        stamp(c.module.as_ref().unwrap(), "A").unwrap()
    };
    let base = arr("k*(xR - xL) + u");
    for f in [
        "k*xR - k*xL + u",
        "(xR - xL)*k + u",
        "u - (xL - xR)*k",
        "2*k*(xR - xL)/2 + u",
    ] {
        let s = arr(f);
        assert!(s.nonlinear.is_empty(), "{f} left a nonlinear remainder");
        assert_eq!(
            (&s.a, &s.b, &s.c, &s.d),
            (&base.a, &base.b, &base.c, &base.d),
            "{f}"
        );
    }
}
