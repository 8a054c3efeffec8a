//! A small mechanism model for the tests of several crates, built as IR by hand (so that it
//! does not depend on the `.cell` syntax for mechanisms): a two-link arm under gravity
//! (shoulder `psi`, elbow `phi`) with one path from the ground over a conditional via point
//! on the upper arm to the forearm; along the path a linear spring (the prelude's `Spring`)
//! and a nonlinear `Tendon` cell with a state and a control input; a damper on each
//! coordinate. Outputs: the coordinate `phi` (as `elbow_angle`: an FMU's variable names
//! must not repeat a state's), the path's length, its moment arm about `phi`, a point's x,
//! the tendon's force and the moments of the spring, the tendon and the elbow damper.

use cellc::diagnostics::Span;
use cellc::ir::{
    CellVariant, Coord, Element, ElementId, ElementKind, End, Expr, Joint, Link, MVar, Mechanism,
    Module, Named, NodeId, NodeKind, OutputKind, Path, PathPoint, Point, System, Var,
};
use cellc::stamp::StateSpace;

/// The cells of the arm's elements besides the prelude's.
pub const CELLS: &str = "
cell Tendon {
    param k = 400.0;
    param c = 3.0;
    param fmax = 30.0;
    input a;
    state w = 0.1;
    let stretch = xR - xL;
    force = k*stretch + c*(vR - vL)*(1 + w^2) + fmax*a*w;
    der(w) = 20*(a - w) + 0.5*tanh(vR - vL);
}
cell ReflexTendon {
    param k = 400.0;
    param c = 3.0;
    param fmax = 30.0;
    param kp = 2.0;
    input a;
    state w = 0.1;
    let stretch = xR - xL;
    force = k*stretch + c*(vR - vL) + fmax*a*w;
    der(w) = 20*(a + kp*(delay(stretch, 0.01) - 0.1) - w);
}
";

fn named<T>(name: &str, value: T) -> Named<T> {
    Named {
        name: name.into(),
        span: Span::default(),
        value,
    }
}

fn link(parent: Option<usize>, coord: usize, at: [f64; 2], l: f64, d: f64, m: f64, i: f64) -> Link {
    Link {
        parent,
        joint: Joint::Revolute { coord, at },
        length: l,
        com: d,
        mass: m,
        inertia: i,
        gravity: 1.0,
    }
}

/// The arm's module, starting at `(psi, phi)` with `rates`; `fore_mass` is the forearm's
/// mass (0 gives a mass matrix that is not positive definite).
pub fn module(psi: f64, phi: f64, rates: [f64; 2], fore_mass: f64) -> Module {
    module_with(psi, phi, rates, fore_mass, "Tendon")
}

/// [`module`] with the tendon of cell type `tendon` (`Tendon`, or `ReflexTendon`, whose
/// state reads its stretch 10 ms ago through a delay line).
pub fn module_with(psi: f64, phi: f64, rates: [f64; 2], fore_mass: f64, tendon: &str) -> Module {
    let c = cellc::compile_str("<arm cells>", CELLS);
    assert!(!c.has_errors(), "{}", c.render(false));
    let mut m = c.module.expect("the cells compile");
    let cell = |name: &str, overrides: &[(usize, f64)]| {
        let id = m.cells.iter().position(|c| c.name == name).expect(name);
        let ct = &m.cells[id];
        let params = ct.eval_params(overrides);
        let init = ct
            .states
            .iter()
            .map(|s| {
                s.value.eval(&|v| match v {
                    Var::Param(j) => params[j],
                    _ => f64::NAN,
                })
            })
            .collect();
        ElementKind::Cell(CellVariant {
            cell_type: cellc::ir::CellTypeId(id),
            params,
            init,
            tunable: Vec::new(),
        })
    };
    let element = |name: &str, kind: ElementKind, left: usize, right: usize| Element {
        name: name.into(),
        span: Span::default(),
        kind,
        left: NodeId(left),
        right: NodeId(right),
    };
    let elements = vec![
        element("spring", cell("Spring", &[(0, 200.0)]), 0, 3),
        element("tendon", cell(tendon, &[]), 0, 4),
        element("elbow", cell("Damper", &[(0, 0.05)]), 0, 2),
        element("shoulder", cell("Damper", &[(0, 0.08)]), 0, 1),
    ];
    let coord = |init: f64, rate: f64| Coord {
        init,
        rate,
        limits: None,
    };
    let point = |link: Option<usize>, at: [f64; 2]| Point { link, at };
    let mechanism = Mechanism {
        coords: vec![
            named("psi", coord(psi, rates[0])),
            named("phi", coord(phi, rates[1])),
        ],
        gravity: 9.80665,
        links: vec![
            named(
                "upper",
                link(None, 0, [0.0, 0.0], 0.335, 0.146, 2.10, 0.024),
            ),
            named(
                "fore",
                link(
                    Some(0),
                    1,
                    [0.0, -0.335],
                    0.263,
                    0.179,
                    fore_mass,
                    if fore_mass == 0.0 { 0.0 } else { 0.025 },
                ),
            ),
        ],
        points: vec![
            named("o", point(None, [0.02, 0.03])),
            named("v", point(Some(0), [0.018, -0.1425])),
            named("i", point(Some(1), [0.012, -0.059])),
        ],
        paths: vec![named(
            "p",
            Path {
                points: vec![
                    PathPoint {
                        point: 0,
                        wraps: None,
                    },
                    PathPoint {
                        point: 1,
                        wraps: Some(1),
                    },
                    PathPoint {
                        point: 2,
                        wraps: None,
                    },
                ],
            },
        )],
        kinetic: None,
        potential: None,
    };
    let mvar = |v: MVar| Expr::Var(Var::Mech(v));
    let sys = System {
        name: "Arm".into(),
        span: Span::default(),
        nodes: vec![
            named("base", NodeKind::Fixed),
            named("psi", NodeKind::Coord(0)),
            named("phi", NodeKind::Coord(1)),
            named(
                "spring_end",
                NodeKind::Path {
                    path: 0,
                    reference: 0.25,
                },
            ),
            named(
                "tendon_end",
                NodeKind::Path {
                    path: 0,
                    reference: 0.2,
                },
            ),
        ],
        elements,
        outputs: vec![
            named("elbow_angle", OutputKind::NodeX(NodeId(2))),
            named("len", OutputKind::Mech(0)),
            named("arm", OutputKind::Mech(1)),
            named("ix", OutputKind::Mech(2)),
            named("tendon.force", OutputKind::Force(ElementId(1), End::Right)),
            named("spring.moment", OutputKind::Moment(ElementId(0), 1)),
            named("tendon.moment", OutputKind::Moment(ElementId(1), 0)),
            named("elbow.moment", OutputKind::Moment(ElementId(2), 1)),
        ],
        controls: vec!["tendon.a".into()],
        states: vec![
            "psi".into(),
            "phi".into(),
            "psi.rate".into(),
            "phi.rate".into(),
            "tendon.w".into(),
        ],
        params: vec![],
        mass_tunable: vec![],
        mechanism,
        mech_outputs: vec![
            mvar(MVar::Length(0)),
            mvar(MVar::MomentArm(0, 1)),
            mvar(MVar::PointX(2)),
        ],
    };
    m.systems.push(sys);
    m
}

/// The arm stamped, at a posture where the via point is in use, moving.
pub fn arm() -> StateSpace {
    arm_at(0.4, 1.2, [0.5, -0.8], 1.65)
}

/// The arm stamped from [`module`].
pub fn arm_at(psi: f64, phi: f64, rates: [f64; 2], fore_mass: f64) -> StateSpace {
    cellc::stamp::stamp(&module(psi, phi, rates, fore_mass), "Arm")
        .unwrap_or_else(|e| panic!("the arm stamps: {e}"))
}
