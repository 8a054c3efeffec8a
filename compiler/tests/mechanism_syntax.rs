//! The language front end of mechanisms: a system with generalized coordinates, a planar
//! linkage, points, paths, energies, elements placed `along` coordinates and paths, and
//! outputs written as expressions; named parameterised cell types; the constant `pi`.
//!
//! The expected IR values are written out here from the model text (lengths, default joint
//! points, normalised axes, node and state order), not read back from the compiler; the
//! bad-input tests check each error's code, message and `file:line:col`.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::f64::consts::PI;
use std::path::Path;

use cellc::ast::{BinOp, CmpOp};
use cellc::ir::{self, Expr, Joint, MVar, NodeKind, OutputKind, Var};
use cellc::Compilation;

fn examples() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples")
}

/// Compile `src` as if it were a file in `examples/` (so `import "lib/…"` works).
fn compile(src: &str) -> Compilation {
    cellc::driver::compile_str_in("m.cell", src, &examples(), None)
}

fn ok(src: &str) -> ir::Module {
    let c = compile(src);
    assert!(!c.has_errors(), "{}", c.render(false));
    c.module.unwrap()
}

/// Compile `src` and require an error `code` whose message contains `msg` with its primary
/// label at `loc` (`m.cell:LINE:COL`); returns the rendered diagnostics.
fn err(src: &str, code: &str, msg: &str, loc: &str) -> String {
    let c = compile(src);
    let rendered = c.render(false);
    let hit = c.diagnostics.iter().any(|d| {
        d.code == code
            && d.message.contains(msg)
            && d.primary_span()
                .is_some_and(|s| c.sources.location(s) == loc)
    });
    assert!(
        hit,
        "expected {code} {msg:?} at {loc}\n--- source ---\n{src}\n--- got ---\n{rendered}"
    );
    assert!(c.module.is_none(), "an error must leave no module");
    // every error is located and says how to fix it (a non-finite value is its own
    // explanation)
    for d in c
        .diagnostics
        .iter()
        .filter(|d| d.code == code && code != "E0118")
    {
        assert!(d.primary_span().is_some(), "{rendered}");
        assert!(
            d.notes
                .iter()
                .any(|n| n.starts_with("help:") || n.starts_with("note:")),
            "{code} without a help line:\n{rendered}"
        );
    }
    rendered
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

const ARM: &str = r#"
import "lib/haeufle2014.cell";
cell MEF = Haeufle2014(Fmax = 1420, lCEopt = 0.092, l_SEE0 = 0.182);
system ArmMechanics {
    param L_u = 0.335;
    gravity = 9.80665;
    coord psi = 76.4*pi/180;
    coord phi = 61.1*pi/180 rate 0 limits [0, 2.8];
    node base fixed;
    node tip mass 0.1;
    coord s = 0.1 limits [-1, 1] rate 0.5;
    link upper revolute psi { length = L_u; com = 0.146; mass = 2.10; inertia = 0.024; }
    link fore revolute phi on upper { length = 0.263; com = 0.179; mass = 1.65; inertia = 0.025; }
    link rod prismatic s on fore axis world (2, 0) { mass = 0.3; gravity = 0; }
    link arm2 revolute q2 on rod at (0.1, 0.2) { mass = 1; }
    coord q2 = 0;
    point hand on fore at (0, -0.263);
    point mef_o on upper at (0.010, 0.038 - 0.146);
    point mef_e1 on fore at (-0.02, 0.01);
    point mef_e2 on fore at (-0.02, -0.02);
    point mef_i on fore at (0.003, -0.05);
    point pivot on ground at (0.5, 0);
    path mef = mef_o, mef_e1 wraps fore, mef_e2 wraps upper, mef_i;
    path reach = pivot, hand;
    element flexor = MEF along mef ref 0.274;
    element spring_l = Spring(k = 2) between tip base;
    element flexor2 = Haeufle2014(Fmax = 1000) along mef ref 0.274;
    element cord = Spring(k = 3) along reach;
    element joint_spring = Spring(k = 1) along phi;
    element motor = Torque along psi;
    kinetic = 0.5*0.3*(vx(hand)^2 + vz(hand)^2);
    potential = 0.3*9.80665*z(hand);
    output psi = psi;
    output hand_x = x(hand);
    output l_mef = length(mef);
    output r_mef = arm(mef, phi);
    output M_flex = moment(flexor, phi);
    output F_flex = flexor.force_left;
    output tip_x = tip.x;
    output rates = rate(mef) + rate(psi) - vz(hand) * L_u;
}
"#;

#[test]
fn the_arm_checks_into_the_ir_it_is_written_as() {
    let m = ok(ARM);
    let s = m.system("ArmMechanics").unwrap();
    let mech = &s.mechanism;
    assert_eq!(mech.gravity, 9.80665);

    // coordinates: in statement order, init/rate/limits as written
    let names: Vec<&str> = mech.coords.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["psi", "phi", "s", "q2"]);
    assert!(close(mech.coords[0].value.init, 76.4 * PI / 180.0));
    assert_eq!(mech.coords[0].value.rate, 0.0);
    assert_eq!(mech.coords[0].value.limits, None);
    assert!(close(mech.coords[1].value.init, 61.1 * PI / 180.0));
    assert_eq!(mech.coords[1].value.limits, Some((0.0, 2.8)));
    assert_eq!(mech.coords[2].value.init, 0.1);
    assert_eq!(mech.coords[2].value.rate, 0.5);
    assert_eq!(mech.coords[2].value.limits, Some((-1.0, 1.0)));

    // links: parents, joints (default joint point: the parent's far end), properties
    let l = |n: &str| &mech.links.iter().find(|l| l.name == n).unwrap().value;
    let upper = l("upper");
    assert_eq!(upper.parent, None);
    assert_eq!(
        upper.joint,
        Joint::Revolute {
            coord: 0,
            at: [0.0, 0.0]
        }
    );
    assert_eq!(
        (
            upper.length,
            upper.com,
            upper.mass,
            upper.inertia,
            upper.gravity
        ),
        (0.335, 0.146, 2.10, 0.024, 1.0)
    );
    let fore = l("fore");
    assert_eq!(fore.parent, Some(0));
    assert_eq!(
        fore.joint,
        Joint::Revolute {
            coord: 1,
            at: [0.0, -0.335]
        }
    );
    assert_eq!(
        (fore.length, fore.com, fore.mass, fore.inertia, fore.gravity),
        (0.263, 0.179, 1.65, 0.025, 1.0)
    );
    let rod = l("rod");
    assert_eq!(rod.parent, Some(1));
    assert_eq!(
        rod.joint,
        Joint::Prismatic {
            coord: 2,
            at: [0.0, -0.263],
            axis: [1.0, 0.0],
            world: true
        }
    );
    assert_eq!(
        (rod.length, rod.com, rod.mass, rod.inertia, rod.gravity),
        (0.0, 0.0, 0.3, 0.0, 0.0)
    );
    // a coordinate declared after the link that turns on it; an explicit joint point
    let arm2 = l("arm2");
    assert_eq!(arm2.parent, Some(2));
    assert_eq!(
        arm2.joint,
        Joint::Revolute {
            coord: 3,
            at: [0.1, 0.2]
        }
    );

    // points and paths
    let p = |n: &str| mech.points.iter().position(|p| p.name == n).unwrap();
    assert_eq!(
        mech.points[p("hand")].value,
        ir::Point {
            link: Some(1),
            at: [0.0, -0.263]
        }
    );
    let o = &mech.points[p("mef_o")].value;
    assert_eq!(o.link, Some(0));
    assert!(close(o.at[0], 0.010) && close(o.at[1], 0.038 - 0.146));
    assert_eq!(
        mech.points[p("pivot")].value,
        ir::Point {
            link: None,
            at: [0.5, 0.0]
        }
    );
    let mef = &mech.paths[0];
    assert_eq!(mef.name, "mef");
    let pts: Vec<(usize, Option<usize>)> = mef
        .value
        .points
        .iter()
        .map(|q| (q.point, q.wraps))
        .collect();
    assert_eq!(
        pts,
        [
            (p("mef_o"), None),
            (p("mef_e1"), Some(1)),
            (p("mef_e2"), Some(0)),
            (p("mef_i"), None)
        ]
    );

    // energies: params folded, mechanism values as Var::Mech
    let hand = p("hand");
    let kin = &mech.kinetic.as_ref().unwrap().value;
    let v = |x: f64, z: f64| {
        kin.eval(&|var| match var {
            Var::Mech(MVar::PointVX(i)) if i == hand => x,
            Var::Mech(MVar::PointVZ(i)) if i == hand => z,
            _ => f64::NAN,
        })
    };
    assert!(close(v(1.0, 2.0), 0.5 * 0.3 * 5.0));
    let pot = &mech.potential.as_ref().unwrap().value;
    let z = pot.eval(&|var| match var {
        Var::Mech(MVar::PointZ(i)) if i == hand => 2.0,
        _ => f64::NAN,
    });
    assert!(close(z, 0.3 * 9.80665 * 2.0));

    // nodes: declared ones and coordinates in statement order, then the hidden ground,
    // then one node per (path, reference)
    let nodes: Vec<(&str, NodeKind)> = s.nodes.iter().map(|n| (n.name.as_str(), n.value)).collect();
    assert_eq!(
        nodes,
        [
            ("psi", NodeKind::Coord(0)),
            ("phi", NodeKind::Coord(1)),
            ("base", NodeKind::Fixed),
            ("tip", NodeKind::Mass(0.1)),
            ("s", NodeKind::Coord(2)),
            ("q2", NodeKind::Coord(3)),
            ("ground", NodeKind::Fixed),
            (
                "mef@0.274",
                NodeKind::Path {
                    path: 0,
                    reference: 0.274
                }
            ),
            (
                "reach@0",
                NodeKind::Path {
                    path: 1,
                    reference: 0.0
                }
            ),
        ]
    );
    let el = |n: &str| s.elements.iter().find(|e| e.name == n).unwrap();
    let ends = |n: &str| (el(n).left.index(), el(n).right.index());
    assert_eq!(ends("flexor"), (6, 7));
    assert_eq!(ends("flexor2"), (6, 7));
    assert_eq!(ends("cord"), (6, 8));
    assert_eq!(ends("joint_spring"), (6, 1));
    assert_eq!(ends("motor"), (6, 0));
    assert_eq!(ends("spring_l"), (3, 2));

    // states: positions of masses and coordinates in node order, their velocities, then
    // the elements' states
    assert_eq!(
        s.states,
        [
            "psi.q",
            "phi.q",
            "tip.x",
            "s.q",
            "q2.q",
            "psi.rate",
            "phi.rate",
            "tip.v",
            "s.rate",
            "q2.rate",
            "flexor.lCE",
            "flexor.gamma",
            "flexor2.lCE",
            "flexor2.gamma"
        ]
    );
    assert_eq!(s.controls, ["flexor.u", "flexor2.u", "motor.tau"]);

    // outputs
    let out = |n: &str| s.outputs.iter().find(|o| o.name == n).unwrap().value;
    let mech_out = |n: &str| match out(n) {
        OutputKind::Mech(k) => &s.mech_outputs[k],
        other => panic!("{n}: {other:?}"),
    };
    assert_eq!(mech_out("psi"), &Expr::Var(Var::Mech(MVar::Coord(0))));
    assert_eq!(
        mech_out("hand_x"),
        &Expr::Var(Var::Mech(MVar::PointX(hand)))
    );
    assert_eq!(mech_out("l_mef"), &Expr::Var(Var::Mech(MVar::Length(0))));
    assert_eq!(
        mech_out("r_mef"),
        &Expr::Var(Var::Mech(MVar::MomentArm(0, 1)))
    );
    let flexor = s.elements.iter().position(|e| e.name == "flexor").unwrap();
    assert_eq!(out("M_flex"), OutputKind::Moment(ir::ElementId(flexor), 1));
    assert_eq!(
        out("F_flex"),
        OutputKind::Force(ir::ElementId(flexor), ir::End::Left)
    );
    assert_eq!(out("tip_x"), OutputKind::NodeX(ir::NodeId(3)));
    let rates = mech_out("rates").eval(&|var| match var {
        Var::Mech(MVar::LengthRate(0)) => 1.0,
        Var::Mech(MVar::Rate(0)) => 10.0,
        Var::Mech(MVar::PointVZ(i)) if i == hand => 100.0,
        _ => f64::NAN,
    });
    assert!(close(rates, 11.0 - 100.0 * 0.335));
    assert_eq!(s.mech_outputs.len(), 5);
}

#[test]
fn a_mechanism_alone_needs_no_nodes_or_elements() {
    let m = ok("system Pendulum {
        gravity = 9.81;
        coord q = 0.5;
        link bob revolute q { length = 1; com = 1; mass = 2; }
        output q = q;
    }");
    let s = m.system("Pendulum").unwrap();
    assert_eq!(s.states, ["q.q", "q.rate"]);
    let nodes: Vec<NodeKind> = s.nodes.iter().map(|n| n.value).collect();
    assert_eq!(nodes, [NodeKind::Coord(0)]);
    assert!(s.elements.is_empty());
}

#[test]
fn a_mechanism_written_as_energies() {
    // a mass on a rail, written with energies only; a parameter shadows nothing here
    let m = ok("system Rail {
        param m = 2;
        coord x = 0 rate 1;
        kinetic = 0.5*m*rate(x)^2;
        potential = 0.5*10*x^2;
        output e = 0.5*m*rate(x)^2 + 0.5*10*x^2;
    }");
    let s = m.system("Rail").unwrap();
    let k = &s.mechanism.kinetic.as_ref().unwrap().value;
    let val = k.eval(&|v| match v {
        Var::Mech(MVar::Rate(0)) => 3.0,
        _ => f64::NAN,
    });
    assert_eq!(val, 0.5 * 2.0 * 9.0);
    assert!(s.mechanism.links.is_empty());
}

#[test]
fn one_d_systems_keep_their_nodes_and_may_name_one_ground() {
    // `ground` is the world only in a system with a mechanism
    let m = ok("system Bench {
        node ground fixed; node tip mass 0.1;
        element k = Spring(k = 2) between tip ground;
        output x = tip.x;
    }");
    let s = m.system("Bench").unwrap();
    assert_eq!(s.states, ["tip.x", "tip.v"]);
    assert!(s.mechanism.is_empty());
    assert!(s.mech_outputs.is_empty());
}

// ------------------------------------------------------------------------------------------
// named parameterised cell types

#[test]
fn a_named_cell_type_copies_its_base_with_new_defaults() {
    let m = ok(r#"
import "lib/haeufle2014.cell";
cell M2 = Haeufle2014(lCEopt = 0.1, l_SEE0 = 0.2);
cell M3 = M2(Fmax = 100);
array A { cell = M3(lCEopt = 0.12); mass = 0.01; fingerprint = [# | 1 ; 1 | #]; }
system S { node a fixed; node b mass 1; element m = M2 between a b; element n = M3 between b a; }
"#);
    let base = m.cell("Haeufle2014").unwrap();
    let m2 = m.cell("M2").unwrap();
    let m3 = m.cell("M3").unwrap();
    let val = |ct: &ir::CellType, p: &str| {
        let i = ct.params.iter().position(|q| q.name == p).unwrap();
        ct.eval_params(&[])[i]
    };
    // the derived param follows the new defaults: l_MTU0 = lCEopt + l_SEE0
    assert!(close(val(base, "l_MTU0"), 0.092 + 0.182));
    assert!(close(val(m2, "l_MTU0"), 0.1 + 0.2));
    assert_eq!(val(m2, "Fmax"), 1420.0);
    assert_eq!(val(m3, "Fmax"), 100.0);
    assert!(close(val(m3, "dF_SEE0"), 0.4 * 100.0));
    assert!(close(val(m3, "l_MTU0"), 0.3));
    assert_eq!(m2.states.len(), base.states.len());
    assert_eq!(m2.steady, base.steady);
    // usable in an array (with further settings) and as an element
    let a = m.array("A").unwrap();
    let v = a.variant_of(0);
    let i = |p: &str| base.params.iter().position(|q| q.name == p).unwrap();
    assert_eq!(m.cells[v.cell_type].name, "M3");
    assert!(close(v.params[i("l_MTU0")], 0.12 + 0.2));
    assert_eq!(v.params[i("Fmax")], 100.0);
    let s = m.system("S").unwrap();
    assert_eq!(
        s.states,
        ["b.x", "b.v", "m.lCE", "m.gamma", "n.lCE", "n.gamma"]
    );
}

#[test]
fn named_cell_type_errors() {
    let cell = "cell Hill { param k = 1; param c = 2*k; force = c*(xR - xL); }\n";
    err(
        &format!("{cell}cell H2 = Hil(k = 2);"),
        "E0244",
        "unknown cell type `Hil`",
        "m.cell:2:11",
    );
    err(
        &format!("{cell}cell H2 = Hill(kk = 2);"),
        "E0205",
        "cell `Hill` has no param `kk`",
        "m.cell:2:16",
    );
    let r = err(
        &format!("{cell}system Two {{ node l port; node r port; element k = Hill between l r; }}\ncell Stage = system Two;\ncell S2 = Stage(k = 1);"),
        "E0245",
        "`Stage` is a macro-cell",
        "m.cell:4:11",
    );
    assert!(r.contains("system `Two`"), "{r}");
    err(
        &format!("{cell}cell H2 = Hill(k = tip);"),
        "E0206",
        "must be a constant",
        "m.cell:2:20",
    );
    err(
        &format!("{cell}cell H2 = Hill(k = 1/0);"),
        "E0118",
        "evaluates to inf",
        "m.cell:2:20",
    );
    // a named type whose base is broken reports nothing more
    let c = compile("cell Bad { force = nope; }\ncell B2 = Bad(k = 1);");
    assert_eq!(c.diagnostics.len(), 1, "{}", c.render(false));
}

// ------------------------------------------------------------------------------------------
// `pi`

#[test]
fn pi_is_a_constant_everywhere_unless_a_param_shadows_it() {
    let m = ok("cell C { param w = 2*pi; force = sin(pi*xR) + w; }
        cell D { param pi = 3; param w = 2*pi; force = w*xR; }
        array A { param m = pi/100; cell = C(w = pi); mass = m; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }
        system S { param pi = 4; coord q = pi; link l revolute q { mass = 1; inertia = pi; } }
        system T { coord q = pi/2; link l revolute q { mass = 1; } output y = q - pi; }");
    let c = m.cell("C").unwrap();
    assert!(close(c.eval_params(&[])[0], 2.0 * PI));
    let d = m.cell("D").unwrap();
    assert_eq!(d.eval_params(&[])[1], 6.0);
    let a = m.array("A").unwrap();
    assert!(close(a.mass[1].unwrap(), PI / 100.0));
    assert!(close(a.variant_of(0).params[0], PI));
    // in the force: sin(pi*xR) + w is pi*1 inside the sine at xR = 1
    let ir::Forces::Tension(f) = &c.forces else {
        panic!()
    };
    let v = f.eval(&|var| match var {
        Var::XR => 0.5,
        Var::Param(0) => 0.0,
        _ => f64::NAN,
    });
    assert!(close(v, 1.0));
    let s = m.system("S").unwrap();
    assert_eq!(s.mechanism.coords[0].value.init, 4.0);
    assert_eq!(s.mechanism.links[0].value.inertia, 4.0);
    let t = m.system("T").unwrap();
    assert!(close(t.mechanism.coords[0].value.init, PI / 2.0));
    let y = t.mech_outputs[0].eval(&|var| match var {
        Var::Mech(MVar::Coord(0)) => PI,
        _ => f64::NAN,
    });
    assert_eq!(y, 0.0);
}

// ------------------------------------------------------------------------------------------
// bad input: every check, located

/// A system holding `body` (one statement per line, from line 2) after a small linkage.
fn sys(body: &[&str]) -> String {
    let mut s = String::from("system S {\n");
    for l in body {
        s.push_str(l);
        s.push('\n');
    }
    s.push_str("}\n");
    s
}

const BASE: [&str; 4] = [
    "    coord q = 0;",
    "    link a revolute q { length = 0.3; mass = 1; inertia = 0.1; }",
    "    point p on a at (0, -0.3);",
    "    point o on ground at (0.1, 0);",
];

fn with(extra: &[&str]) -> String {
    let mut v: Vec<&str> = BASE.to_vec();
    v.extend_from_slice(extra);
    sys(&v)
}

#[test]
fn unknown_names_are_located_with_suggestions() {
    // lines: 2 coord, 3 link a, 4 point p, 5 point o, 6… extra
    let r = err(
        &with(&[
            "    coord phi = 0;",
            "    link b revolute phii on a { mass = 1; }",
        ]),
        "E0250",
        "unknown coordinate `phii`",
        "m.cell:7:21",
    );
    assert!(r.contains("did you mean `phi`?"), "{r}");
    let r = err(
        &with(&[
            "    coord r = 0;",
            "    link upper revolute r on a { mass = 1; }",
            "    point h on uper at (0, 0);",
        ]),
        "E0250",
        "unknown link `uper`",
        "m.cell:8:16",
    );
    assert!(r.contains("did you mean `upper`?"), "{r}");
    err(
        &with(&["    point h on b at (0, 0);"]),
        "E0250",
        "unknown link `b`",
        "m.cell:6:16",
    );
    err(
        &with(&["    path m = o, pp;"]),
        "E0250",
        "unknown point `pp`",
        "m.cell:6:17",
    );
    err(
        &with(&["    path m = o, p wraps b, p;"]),
        "E0250",
        "unknown link `b`",
        "m.cell:6:25",
    );
    err(
        &with(&["    element e = Spring along m;"]),
        "E0250",
        "unknown coordinate or path `m`",
        "m.cell:6:30",
    );
    err(
        &with(&["    output y = x(pq);"]),
        "E0250",
        "unknown point `pq`",
        "m.cell:6:18",
    );
    err(
        &with(&["    output y = length(pq);"]),
        "E0250",
        "unknown path `pq`",
        "m.cell:6:23",
    );
    err(
        &with(&["    output y = arm(zz, q);"]),
        "E0250",
        "unknown path `zz`",
        "m.cell:6:20",
    );
    let r = err(
        &with(&["    coord phi = 0;", "    output y = phii + 1;"]),
        "E0250",
        "unknown name `phii` in output `y`",
        "m.cell:7:16",
    );
    assert!(r.contains("did you mean `phi`?"), "{r}");
    err(
        &with(&[
            "    path m = o, p;",
            "    element e = Spring along m;",
            "    output y = moment(ee, q);",
        ]),
        "E0250",
        "unknown element `ee`",
        "m.cell:8:23",
    );
}

#[test]
fn names_of_the_wrong_kind() {
    err(
        &with(&["    point h on p at (0, 0);"]),
        "E0251",
        "`p` is a point, not a link",
        "m.cell:6:16",
    );
    err(
        &with(&["    node n mass 1;", "    element e = Spring along n;"]),
        "E0251",
        "`n` is a node, not a coordinate or path",
        "m.cell:7:30",
    );
    err(
        &with(&["    node n fixed;", "    element e = Spring between n q;"]),
        "E0251",
        "`q` is a coordinate, not a node",
        "m.cell:7:34",
    );
    err(
        &with(&["    element e = Spring along q ref 0.1;"]),
        "E0251",
        "`ref` is for a path",
        "m.cell:6:36",
    );
    err(
        &with(&["    output y = p;"]),
        "E0251",
        "cannot read point `p`",
        "m.cell:6:16",
    );
    err(
        &with(&["    output y = x(q);"]),
        "E0251",
        "`q` is a coordinate, not a point",
        "m.cell:6:18",
    );
    err(
        &with(&["    output y = q.x;"]),
        "E0236",
        "a coordinate has no `x`",
        "m.cell:6:16",
    );
    err(
        &with(&["    output y = a.x;"]),
        "E0251",
        "`a` is a link: it has no fields",
        "m.cell:6:16",
    );
    err(
        &with(&["    path m = o, p wraps ground, p;"]),
        "E0251",
        "`ground` has no joint",
        "m.cell:6:25",
    );
    err(
        &with(&["    node ground fixed;"]),
        "E0101",
        "`ground` is a reserved name",
        "m.cell:6:10",
    );
    err(
        &with(&["    node a fixed;"]),
        "E0102",
        "`a` is declared twice",
        "m.cell:6:10",
    );
}

#[test]
fn linkage_errors() {
    err(
        &with(&["    link b revolute q on a { mass = 1; }"]),
        "E0252",
        "coordinate `q` is driven by two joints",
        "m.cell:6:21",
    );
    let r = err(
        &sys(&[
            "    coord q = 0; coord r = 0; coord s = 0;",
            "    link a revolute q on c { mass = 1; }",
            "    link b revolute r on a { mass = 1; }",
            "    link c revolute s on b { mass = 1; }",
        ]),
        "E0253",
        "form a joint loop",
        "m.cell:3:26",
    );
    assert!(r.contains("`a` → `c` → `b`"), "{r}");
    err(
        &sys(&[
            "    coord q = 0;",
            "    link a revolute q on a { mass = 1; }",
        ]),
        "E0253",
        "`a`",
        "m.cell:3:26",
    );
    err(
        &with(&[
            "    coord r = 0;",
            "    link b prismatic r on a axis (0, 0) { mass = 1; }",
        ]),
        "E0256",
        "the axis of link `b` is zero",
        "m.cell:7:34",
    );
    err(
        &with(&[
            "    coord r = 0;",
            "    link b prismatic r on a { mass = 1; }",
        ]),
        "E0256",
        "has no axis",
        "m.cell:7:12",
    );
    err(
        &with(&[
            "    coord r = 0;",
            "    link b revolute r on a axis (1, 0) { mass = 1; }",
        ]),
        "E0256",
        "it has no axis",
        "m.cell:7:33",
    );
    err(
        &with(&[
            "    coord r = 0;",
            "    link b revolute r on a { mass = -1; }",
        ]),
        "E0257",
        "the mass of link `b` is negative",
        "m.cell:7:37",
    );
    err(
        &with(&[
            "    coord r = 0;",
            "    link b revolute r on a { inertia = -0.1; }",
        ]),
        "E0257",
        "the inertia of link `b` is negative",
        "m.cell:7:40",
    );
    let r = err(
        &with(&[
            "    coord r = 0;",
            "    link b revolute r on a { mas = 1; }",
        ]),
        "E0258",
        "a link has no property `mas`",
        "m.cell:7:30",
    );
    assert!(r.contains("did you mean `mass`?"), "{r}");
    err(
        &with(&[
            "    coord r = 0;",
            "    link b revolute r on a { mass = 1; mass = 2; }",
        ]),
        "E0263",
        "given twice",
        "m.cell:7:40",
    );
}

#[test]
fn coordinate_errors() {
    err(
        &sys(&[
            "    coord q = 0 limits [1, -1];",
            "    link a revolute q { mass = 1; }",
        ]),
        "E0259",
        "reversed",
        "m.cell:2:17",
    );
    err(
        &sys(&[
            "    coord q = 2 limits [-1, 1];",
            "    link a revolute q { mass = 1; }",
        ]),
        "E0259",
        "outside its limits",
        "m.cell:2:15",
    );
    let r = err(
        &with(&["    coord lone = 0;"]),
        "E0254",
        "coordinate `lone` has no inertia",
        "m.cell:6:11",
    );
    assert!(r.contains("help:"), "{r}");
    // an element alone is enough for the front end (the mass matrix is the stamping's)
    ok(&with(&[
        "    coord r = 0;",
        "    element t = Torque along r;",
    ]));
    // and so is an energy
    ok(&with(&["    coord r = 0;", "    kinetic = rate(r)^2;"]));
    err(
        &sys(&[
            "    tunable param k = 1;",
            "    coord q = k;",
            "    link a revolute q { mass = 1; }",
        ]),
        "E0241",
        "must be a constant",
        "m.cell:3:15",
    );
    err(
        &sys(&["    coord q = nope;", "    link a revolute q { mass = 1; }"]),
        "E0206",
        "must be a constant",
        "m.cell:2:15",
    );
}

#[test]
fn path_errors() {
    err(
        &with(&["    path m = o;"]),
        "E0255",
        "path `m` has 1 point",
        "m.cell:6:5",
    );
    err(
        &with(&["    path m = o wraps a, p;"]),
        "E0255",
        "the first point of path `m` cannot be conditional",
        "m.cell:6:14",
    );
    err(
        &with(&["    path m = o, p wraps a;"]),
        "E0255",
        "the last point of path `m` cannot be conditional",
        "m.cell:6:17",
    );
}

#[test]
fn expression_and_output_errors() {
    err(
        &with(&["    kinetic = xL^2;"]),
        "E0262",
        "the kinetic energy cannot read `xL`",
        "m.cell:6:15",
    );
    err(
        &with(&["    potential = t*z(p);"]),
        "E0262",
        "the potential energy cannot read `t`",
        "m.cell:6:17",
    );
    err(
        &with(&["    potential = vz(p)^2;"]),
        "E0262",
        "the potential energy cannot read rates",
        "m.cell:6:17",
    );
    err(
        &with(&["    output y = delay(x(p), 0.1);"]),
        "E0262",
        "cannot use `delay`",
        "m.cell:6:16",
    );
    err(
        &with(&["    kinetic = 1; kinetic = 2;"]),
        "E0263",
        "`kinetic` is given twice",
        "m.cell:6:18",
    );
    err(
        &with(&["    gravity = 1;", "    gravity = 2;"]),
        "E0263",
        "`gravity` is given twice",
        "m.cell:7:5",
    );
    err(
        &with(&["    output y = x(p + 1);"]),
        "E0264",
        "must be the name of a point",
        "m.cell:6:18",
    );
    err(
        &with(&["    output y = arm(p);"]),
        "E0115",
        "`arm` takes 2 arguments",
        "m.cell:6:16",
    );
    err(
        &with(&["    tunable param k = 1;", "    output y = k*x(p);"]),
        "E0241",
        "must be a constant",
        "m.cell:7:16",
    );
    err(
        &with(&[
            "    node n fixed; node m mass 1;",
            "    element e = Spring between n m;",
            "    output y = moment(e, q);",
        ]),
        "E0260",
        "element `e` is not placed along",
        "m.cell:8:23",
    );
    err(
        &with(&[
            "    element e = Torque along q;",
            "    output y = 2*moment(e, q);",
        ]),
        "E0260",
        "can only be a whole output",
        "m.cell:7:18",
    );
    err(
        &with(&["    element e = Torque along q;", "    output y = e + 1;"]),
        "E0251",
        "cannot read element `e`",
        "m.cell:7:16",
    );
}

#[test]
fn a_mechanism_cannot_be_a_macro_cell() {
    let src = "system Arm {\n    node l port; node r port;\n    element k = Spring between l r;\n    coord q = 0;\n    link a revolute q { mass = 1; }\n}\ncell ArmCell = system Arm;\n";
    let r = err(src, "E0261", "system `Arm` has a mechanism", "m.cell:7:23");
    assert!(
        r.contains("4 │     coord q = 0;") && r.contains("part of its mechanism"),
        "{r}"
    );
}

#[test]
fn syntax_errors_name_the_mechanism_statements() {
    let c = compile("system S { coord q = 0 rate; }");
    let r = c.render(false);
    assert!(c.diagnostics.iter().any(|d| d.code == "E0001"), "{r}");
    assert!(r.contains("an expression"), "{r}");
    let c = compile("system S { coord q = 0; link a hinge q { } }");
    let r = c.render(false);
    assert!(r.contains("`revolute` or `prismatic`"), "{r}");
    let c = compile("system S { coord q = 0; wobble = 3; }");
    let r = c.render(false);
    assert!(r.contains("a mechanism statement"), "{r}");
}

/// The example arm's kinetic energy is written with `^`; keep the imports honest.
#[test]
fn output_expressions_lower_operators_as_cells_do() {
    let m = ok("system S { coord q = 1; kinetic = rate(q)^2; output y = if(q < 2, q^2, 0); }");
    let s = m.system("S").unwrap();
    let Expr::If(op, parts) = &s.mech_outputs[0] else {
        panic!("{:?}", s.mech_outputs[0])
    };
    assert_eq!(*op, CmpOp::Lt);
    assert!(matches!(&parts[2], Expr::Bin(BinOp::Pow, _, _)));
}

/// The README's tour of mechanisms compiles (with the muscle library and the named type it
/// uses), and its named cell type line too.
#[test]
fn the_readme_mechanism_example_checks() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../README.md"))
            .unwrap();
    let block = |after: &str| {
        let at = readme
            .find(after)
            .unwrap_or_else(|| panic!("no {after:?} in README"));
        let rest = &readme[at..];
        let start = rest.find("```\n").unwrap() + 4;
        let len = rest[start..].find("```").unwrap();
        rest[start..start + len].to_string()
    };
    let preset = block("A **named cell type**");
    let system = block("### Mechanisms");
    let m = ok(&format!(
        "import \"lib/haeufle2014.cell\";\n{preset}\n{system}"
    ));
    let s = m.system("ArmMechanics").unwrap();
    assert_eq!(s.mechanism.links.len(), 3);
    assert_eq!(s.mechanism.paths[0].value.points[1].wraps, Some(1));
    assert!(m.cell("MEF").is_some());
}

// ------------------------------------------------------------------------------------------
// no panic on broken mechanisms

const SEED: &str = "cell Hill { param k = 1; param c = 2*k; input u; force = c*(xR - xL) + u; }
cell MEF = Hill(k = 2);
system Arm {
    param L = 0.3;
    gravity = 9.81;
    coord psi = 0.5 limits [-1, 2];
    coord phi = 0.2 rate 0.1;
    coord s = 0;
    node base fixed; node tip mass 0.1;
    link upper revolute psi { length = L; com = 0.1; mass = 2; inertia = 0.02; }
    link fore revolute phi on upper at (0, -L) { length = 0.25; mass = 1; }
    link rod prismatic s on fore axis world (1, 0) { mass = 0.3; gravity = 0; }
    point hand on fore at (0, -0.25);
    point o on ground at (0.1, 0);
    point v on upper at (0.02, -0.2);
    path p = o, v wraps upper, hand;
    element m = MEF along p ref 0.2;
    element t = Torque along psi;
    element k = Spring between tip base;
    kinetic = 0.5*rate(s)^2;
    potential = z(hand);
    output a = arm(p, phi);
    output f = moment(m, phi);
    output x = x(hand) + length(p) + rate(p);
    output y = tip.x;
}
";

const MECH_TOKENS: [&str; 22] = [
    ";", "{", "}", "(", ")", "[", "]", ",", "=", "0", "-1", "ground", "wraps", "along", "on", "at",
    "axis", "world", "coord", "link", "rate(", "moment(",
];

fn assert_sane(text: &str) {
    let c = compile(text);
    for d in &c.diagnostics {
        for l in &d.labels {
            // a label may point into another file (the prelude's `Torque`, `Spring`)
            let file = c.sources.text(l.span.file);
            assert!(l.span.lo <= l.span.hi && l.span.hi <= file.len(), "{d:?}");
            assert!(file.is_char_boundary(l.span.lo) && file.is_char_boundary(l.span.hi));
        }
    }
    assert_eq!(c.module.is_some(), !c.has_errors());
    let _ = c.render(false);
}

#[test]
fn the_seed_checks() {
    let m = ok(SEED);
    assert_eq!(m.system("Arm").unwrap().mechanism.links.len(), 3);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 1500, failure_persistence: None, ..Default::default() })]

    #[test]
    fn mutated_mechanisms_never_panic(edits in proptest::collection::vec((0usize..2000, 0usize..60, 0usize..3), 1..6)) {
        let mut s = SEED.to_string();
        for (p, n, kind) in edits {
            let at = p % (s.len() + 1);
            match kind {
                0 => {
                    let b = (at + n % 30).min(s.len());
                    s.replace_range(at..b, "");
                }
                1 => s.insert_str(at, MECH_TOKENS[n % MECH_TOKENS.len()]),
                _ => {
                    let b = (at + n).min(s.len());
                    let piece = s[at..b].to_string();
                    s.insert_str(b, &piece);
                }
            }
        }
        assert_sane(&s);
    }
}

// ------------------------------------------------------------------------------------------
// through the stamping: the text's arm moves as the textbook double pendulum

/// `M q̈ + c + G = Q` of a double pendulum of rigid bodies (ψ from hanging down, φ
/// relative), solved for q̈; `q` the generalized forces of the elements.
fn double_pendulum(x: [f64; 4], q: [f64; 2]) -> [f64; 2] {
    let (l1, d1, m1, i1, d2, m2, i2, g) = (0.335, 0.146, 2.10, 0.024, 0.179, 1.65, 0.025, 9.80665);
    let [psi, phi, dpsi, dphi] = x;
    let m11 = i1 + m1 * d1 * d1 + i2 + m2 * (l1 * l1 + d2 * d2 + 2.0 * l1 * d2 * phi.cos());
    let m12 = i2 + m2 * (d2 * d2 + l1 * d2 * phi.cos());
    let m22 = i2 + m2 * d2 * d2;
    let h = m2 * l1 * d2 * phi.sin();
    let c1 = -h * (2.0 * dpsi * dphi + dphi * dphi);
    let c2 = h * dpsi * dpsi;
    let g1 = m1 * g * d1 * psi.sin() + m2 * g * (l1 * psi.sin() + d2 * (psi + phi).sin());
    let g2 = m2 * g * d2 * (psi + phi).sin();
    let (r1, r2) = (q[0] - c1 - g1, q[1] - c2 - g2);
    let det = m11 * m22 - m12 * m12;
    [(m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det]
}

#[test]
fn the_arm_written_as_text_stamps_into_the_double_pendulum() {
    let k = 3.0;
    for &(x, tau) in &[
        ([1.3334, 1.0664, 0.0, 0.0], 0.0),
        ([0.3, 2.1, 1.7, -2.4], 1.5),
        ([-0.8, 0.2, -3.0, 5.0], -4.0),
    ] {
        let src = format!(
            "system Arm {{
                gravity = 9.80665;
                coord psi = {} rate {};
                coord phi = {} rate {};
                link upper revolute psi {{ length = 0.335; com = 0.146; mass = 2.10; inertia = 0.024; }}
                link fore revolute phi on upper {{ length = 0.263; com = 0.179; mass = 1.65; inertia = 0.025; }}
                element motor = Torque along psi;
                element spring = Spring(k = {k}) along phi;
                output psi = psi;
            }}",
            x[0], x[2], x[1], x[3]
        );
        let m = ok(&src);
        let ss = cellc::stamp::stamp(&m, "Arm").expect("stamps");
        assert_eq!(ss.states, ["psi.q", "phi.q", "psi.rate", "phi.rate"]);
        assert_eq!(ss.x0, x.to_vec());
        let dx = ss.derivatives(0.0, &ss.x0, &[tau]);
        // the torque drives ψ; the spring along φ pulls it back: Q = (τ, −k φ)
        let want = double_pendulum(x, [tau, -k * x[1]]);
        assert!(
            (dx[0] - x[2]).abs() < 1e-14 && (dx[1] - x[3]).abs() < 1e-14,
            "{dx:?}"
        );
        for c in 0..2 {
            assert!(
                (dx[2 + c] - want[c]).abs() < 1e-11 * want[c].abs().max(1.0),
                "q̈{c} = {} want {} at {x:?}",
                dx[2 + c],
                want[c]
            );
        }
        assert_eq!(ss.output(0.0, &ss.x0, &[tau])[0], x[0]);
    }
}

/// A pendulum with a spring along a path from a fixed point to its bob, and a second bob
/// written as energy terms of a point: q̈ by hand, with the path's length and its derivative
/// written out (l = |p − o|, p = (sin q, −cos q)).
#[test]
fn a_path_element_and_energy_terms_stamp_as_written() {
    let (k, r, mk, g) = (40.0, 0.5, 0.7, 9.81);
    let (m, d, i) = (2.0, 0.8, 0.1);
    for q in [0.3_f64, -1.1, 2.0] {
        let src = format!(
            "system P {{
                gravity = {g};
                coord q = {q};
                link bob revolute q {{ length = 1; com = {d}; mass = {m}; inertia = {i}; }}
                point p on bob at (0, -1);
                point o on ground at (1, 0);
                path c = o, p;
                element s = Spring(k = {k}) along c ref {r};
                kinetic = 0.5*{mk}*(vx(p)^2 + vz(p)^2);
                potential = {mk}*{g}*z(p);
                output l = length(c);
                output a = arm(c, q);
                output mom = moment(s, q);
            }}"
        );
        let model = ok(&src);
        let ss = cellc::stamp::stamp(&model, "P").expect("stamps");
        let (px, pz) = (q.sin(), -q.cos());
        let l = ((px - 1.0).powi(2) + pz * pz).sqrt();
        let dl = ((px - 1.0) * q.cos() + pz * q.sin()) / l;
        let moment = -k * (l - r) * dl;
        let qdd = (moment - m * g * d * q.sin() - mk * g * q.sin()) / (m * d * d + i + mk);
        let dx = ss.derivatives(0.0, &ss.x0, &[]);
        assert!(
            (dx[1] - qdd).abs() < 1e-11 * qdd.abs().max(1.0),
            "q̈ = {} want {qdd}",
            dx[1]
        );
        let y = ss.output(0.0, &ss.x0, &[]);
        assert!((y[0] - l).abs() < 1e-12, "{y:?}");
        assert!((y[1] + dl).abs() < 1e-12, "{y:?}");
        assert!((y[2] - moment).abs() < 1e-10, "{y:?} vs {moment}");
    }
}
