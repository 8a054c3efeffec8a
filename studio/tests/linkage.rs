//! The linkage drawings of `examples/arm26.cell`, checked from the SVG they emit: golden
//! files of `ArmMechanics` and `Arm26` at two postures each (for `Arm26`, one where MSA's
//! conditional via point is in use and one where it is not), rendered to a non-blank PNG;
//! the elbow and the hand where the closed-form trigonometry of the arm's link lengths puts
//! them; every path drawn through exactly the via points the wrapping rule uses, the rule
//! and every point's position written out here from the numbers of the example file;
//! postures that are not the model's are errors; the report shows the linkage.

use std::path::PathBuf;

use cellarray_studio::pictures::draw::{self, SystemOptions};

#[path = "support/render.rs"]
mod render;
use render::render_non_blank;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/draw")
}

fn arm26() -> cellc::ir::Module {
    let c = cellc::compile_file(&root().join("examples/arm26.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    c.module.unwrap()
}

fn deg(v: f64) -> f64 {
    v * std::f64::consts::PI / 180.0
}

/// A drawing of `model` at `at` (degrees), and the posture it shows (radians).
struct Case {
    golden: &'static str,
    model: &'static str,
    psi: f64,
    phi: f64,
    svg: String,
}

fn draw_at(m: &cellc::ir::Module, model: &str, at: &[(&str, f64)]) -> Result<String, String> {
    let opts = SystemOptions {
        at: at.iter().map(|&(n, v)| (n.to_string(), deg(v))).collect(),
        ..SystemOptions::default()
    };
    draw::draw_model(m, model, &opts)
        .map(|p| p.to_svg())
        .map_err(|e| e.to_string())
}

/// (golden name, model, --at in degrees, the posture in degrees).
type Spec = (
    &'static str,
    &'static str,
    &'static [(&'static str, f64)],
    f64,
    f64,
);

/// The four drawings: (golden name, model, --at in degrees, the posture in degrees).
fn cases() -> Vec<Case> {
    let m = arm26();
    let spec: [Spec; 4] = [
        ("arm_mechanics", "ArmMechanics", &[], 76.4, 61.1),
        (
            "arm_mechanics_30_90",
            "ArmMechanics",
            &[("psi", 30.0), ("phi", 90.0)],
            30.0,
            90.0,
        ),
        ("arm26", "Arm26", &[], 57.0, 70.0),
        ("arm26_psi_minus20", "Arm26", &[("psi", -20.0)], -20.0, 70.0),
    ];
    spec.iter()
        .map(|&(golden, model, at, psi, phi)| Case {
            golden,
            model,
            psi: deg(psi),
            phi: deg(phi),
            svg: draw_at(&m, model, at).unwrap(),
        })
        .collect()
}

/// The tag (`<…>`) that contains `needle`.
fn tag<'a>(svg: &'a str, needle: &str) -> &'a str {
    let at = svg
        .find(needle)
        .unwrap_or_else(|| panic!("no `{needle}` in the drawing"));
    let start = svg[..=at].rfind('<').unwrap();
    let end = at + svg[at..].find('>').unwrap();
    &svg[start..=end]
}

fn attr<'a>(tag: &'a str, name: &str) -> &'a str {
    let key = format!(" {name}=\"");
    let at = tag
        .find(&key)
        .unwrap_or_else(|| panic!("no {name} in {tag}"))
        + key.len();
    &tag[at..at + tag[at..].find('"').unwrap()]
}

fn num(tag: &str, name: &str) -> f64 {
    attr(tag, name).parse().unwrap()
}

/// The drawing's world origin (pixels) and scale (pixels per metre).
fn frame(svg: &str) -> (f64, f64, f64) {
    let g = tag(svg, "<g class=\"linkage\"");
    (
        num(g, "data-origin-x"),
        num(g, "data-origin-y"),
        num(g, "data-scale"),
    )
}

/// World (x, z) in metres to the drawing's pixels: x right, z up.
fn to_px(svg: &str, p: [f64; 2]) -> (f64, f64) {
    let (ox, oy, s) = frame(svg);
    (ox + s * p[0], oy - s * p[1])
}

fn close(name: &str, got: (f64, f64), want: (f64, f64)) {
    let d = (got.0 - want.0).abs().max((got.1 - want.1).abs());
    assert!(
        d <= 1e-6,
        "{name}: drawn at {got:?}, expected {want:?} ({d:e} px off)"
    );
}

/// `R(θ)(x, z)`: the counter-clockwise rotation.
fn rot(t: f64, p: [f64; 2]) -> [f64; 2] {
    [
        p[0] * t.cos() - p[1] * t.sin(),
        p[0] * t.sin() + p[1] * t.cos(),
    ]
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

/// The arm's links (examples/arm26.cell): the upper arm 0.335 m from the shoulder at the
/// origin, the forearm 0.263 m from the elbow; hanging down at psi = phi = 0.
const L_UPPER: f64 = 0.335;
const L_FORE: f64 = 0.263;

fn elbow(psi: f64) -> [f64; 2] {
    [L_UPPER * psi.sin(), -L_UPPER * psi.cos()]
}

fn hand(psi: f64, phi: f64) -> [f64; 2] {
    add(
        elbow(psi),
        [L_FORE * (psi + phi).sin(), -L_FORE * (psi + phi).cos()],
    )
}

#[test]
fn linkage_goldens_match_and_render() {
    let drawn = cases();
    let mut failures = Vec::new();
    for c in &drawn {
        if let Err(e) =
            testkit::golden::check(&golden_dir().join(format!("{}.svg", c.golden)), &c.svg)
        {
            failures.push(e);
        }
        render_non_blank(c.golden, &c.svg);
    }
    testkit::golden::assert_all(&failures);
    // the same drawing twice is the same bytes
    assert_eq!(drawn[3].svg, cases()[3].svg);
    // the posture, the legend and gravity are in the picture as text; no note that the
    // linkage is missing
    let arm = &drawn[2].svg;
    assert!(arm.contains("psi = 57°, phi = 70°"), "caption");
    assert!(drawn[0].svg.contains("psi = 76.4°, phi = 61.1°"));
    assert!(drawn[3].svg.contains("psi = -20°, phi = 70°"));
    assert!(arm.contains("path msa: MSA,") && arm.contains("path beesr: BEESR,"));
    assert!(arm.contains("g = 9.80665 m/s²"));
    assert!(!arm.contains("not drawn yet"));
    // the network is drawn beside the linkage
    assert!(arm.contains("system Arm26") && arm.contains("data-element=\"MSA\""));
}

#[test]
fn elbow_and_hand_are_where_the_trigonometry_puts_them() {
    for c in cases() {
        let name = format!("{} {}", c.golden, c.model);
        let shoulder = tag(&c.svg, "data-joint=\"upper\"");
        close(
            &format!("{name}: shoulder"),
            (num(shoulder, "cx"), num(shoulder, "cy")),
            to_px(&c.svg, [0.0, 0.0]),
        );
        let e = tag(&c.svg, "data-joint=\"fore\"");
        close(
            &format!("{name}: elbow"),
            (num(e, "cx"), num(e, "cy")),
            to_px(&c.svg, elbow(c.psi)),
        );
        let h = tag(&c.svg, "<g class=\"point\" data-point=\"hand\"");
        let h = tag(&c.svg[c.svg.find(h).unwrap()..], "<circle");
        close(
            &format!("{name}: hand"),
            (num(h, "cx"), num(h, "cy")),
            to_px(&c.svg, hand(c.psi, c.phi)),
        );
        // the links are bars from joint to joint and to the hand
        let fore = tag(&c.svg, "<line class=\"link\" data-link=\"fore\"");
        close(
            &format!("{name}: forearm's end"),
            (num(fore, "x2"), num(fore, "y2")),
            to_px(&c.svg, hand(c.psi, c.phi)),
        );
        // and the scale is undone to metres as well
        let (ox, oy, s) = frame(&c.svg);
        let want = hand(c.psi, c.phi);
        let back = ((num(h, "cx") - ox) / s, (oy - num(h, "cy")) / s);
        assert!((back.0 - want[0]).abs() < 1e-9 && (back.1 - want[1]).abs() < 1e-9);
    }
}

/// Where a point of Arm26 is: its link (0 ground, 1 upper arm, 2 forearm) and its place in
/// that link's frame (examples/arm26.cell, with d_u = 0.146 and d_f = 0.179).
fn arm26_point(name: &str) -> (usize, [f64; 2]) {
    let (du, df) = (0.146, 0.179);
    match name {
        "mef_o" => (1, [0.010, 0.038 - du]),
        "mef_1" => (1, [0.000, -0.132 - du]),
        "mef_2" => (2, [0.010, 0.135 - df]),
        "mef_i" => (2, [0.010, 0.120 - df]),
        "mee_o" => (1, [-0.022, 0.0605 - du]),
        "mee_1" => (1, [-0.0225, -0.165 - du]),
        "mee_2" => (2, [0.000, 0.1975 - df]),
        "mee_i" => (2, [-0.0225, 0.1925 - df]),
        "msa_o" => (0, [0.000, 0.050]),
        "msa_1" => (0, [0.025, 0.040]),
        "msa_2" => (1, [0.020, 0.100 - du]),
        "msa_i" => (1, [0.010, 0.045 - du]),
        "msr_o" => (0, [-0.030, 0.050]),
        "msr_1" => (0, [-0.040, -0.010]),
        "msr_2" => (1, [-0.020, 0.100 - du]),
        "msr_i" => (1, [-0.010, 0.045 - du]),
        "befsa_o" => (0, [0.020, 0.030]),
        "befsa_1" => (1, [0.018, -0.1425 - du]),
        "befsa_2" => (2, [0.012, 0.125 - df]),
        "befsa_i" => (2, [0.012, 0.120 - df]),
        "beesr_o" => (0, [-0.020, -0.030]),
        "beesr_1" => (1, [-0.0225, -0.165 - du]),
        "beesr_2" => (2, [0.000, 0.1975 - df]),
        "beesr_i" => (2, [-0.0225, 0.1925 - df]),
        _ => panic!("{name}"),
    }
}

fn world(name: &str, psi: f64, phi: f64) -> [f64; 2] {
    let (link, at) = arm26_point(name);
    match link {
        0 => at,
        1 => rot(psi, at),
        _ => add(elbow(psi), rot(psi + phi, at)),
    }
}

/// `(b − a) × (p − a)`: which side of the line from a to b the point p is on.
fn side(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// The wrapping rule: a via point is used while the straight line from the last point in use
/// to the insertion passes between it and the joint it wraps — the point on the side of that
/// line opposite to the joint's side in the zero configuration (ψ = φ = 0, the same two
/// points placed there). Arm26's paths are origin, two via points that wrap the same joint,
/// insertion.
fn used_points(path: &str, psi: f64, phi: f64) -> Vec<String> {
    let joint = |psi: f64| match path {
        "msa" | "msr" => [0.0, 0.0],
        _ => elbow(psi),
    };
    let name = |s: &str| format!("{path}_{s}");
    let insertion = world(&name("i"), psi, phi);
    let mut used = vec![name("o")];
    let mut last = name("o");
    for via in ["1", "2"] {
        let p = world(&name(via), psi, phi);
        let from = world(&last, psi, phi);
        let zero = side(
            world(&last, 0.0, 0.0),
            world(&name("i"), 0.0, 0.0),
            joint(0.0),
        );
        if side(from, insertion, p) * zero < 0.0 {
            used.push(name(via));
            last = name(via);
        }
    }
    used.push(name("i"));
    used
}

#[test]
fn via_points_are_drawn_exactly_when_the_wrapping_rule_uses_them() {
    let mut msa = Vec::new();
    let (mut on, mut off) = (0, 0);
    for c in cases().into_iter().filter(|c| c.model == "Arm26") {
        for path in ["mef", "mee", "msa", "msr", "befsa", "beesr"] {
            let want = used_points(path, c.psi, c.phi);
            let line = tag(&c.svg, &format!("data-path=\"{path}\""));
            let names: Vec<&str> = attr(line, "data-points").split(' ').collect();
            assert_eq!(names, want, "{}: path {path}", c.golden);
            // the polyline's vertices are those points, where they are
            let pts: Vec<(f64, f64)> = attr(line, "points")
                .split(' ')
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            assert_eq!(pts.len(), want.len(), "{}: path {path}", c.golden);
            for (got, w) in pts.iter().zip(&want) {
                close(
                    &format!("{}: {path} through {w}", c.golden),
                    *got,
                    to_px(&c.svg, world(w, c.psi, c.phi)),
                );
            }
            on += want.len() - 2;
            off += 4 - want.len();
            if path == "msa" {
                msa.push(want);
            }
        }
    }
    // MSA's second via point is used at psi = -20° and not at psi = 57° (it switches at
    // 14.57°, where the line from msa_1 to the insertion passes through it)
    assert_eq!(msa[0], ["msa_o", "msa_1", "msa_i"]);
    assert_eq!(msa[1], ["msa_o", "msa_1", "msa_2", "msa_i"]);
    assert!(on > 0 && off > 0, "both kinds of via point are exercised");
}

#[test]
fn postures_that_are_not_the_models_are_errors() {
    let m = arm26();
    let e = draw_at(&m, "Arm26", &[("elbow", 10.0)]).unwrap_err();
    assert!(
        e.contains("no coordinate `elbow`") && e.contains("psi, phi"),
        "{e}"
    );
    let e = draw::draw_model(
        &m,
        "Arm26",
        &SystemOptions {
            at: vec![("psi".into(), f64::NAN)],
            ..SystemOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("not a finite number"), "{e}");
    let e = draw_at(&m, "Arm26", &[("psi", 1.0), ("psi", 2.0)]).unwrap_err();
    assert!(e.contains("given twice"), "{e}");
    // a posture for an array, or for a system without coordinates
    let c = cellc::compile_str(
        "<test>",
        "array A { cell = Spring; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }\n\
         system S { node a fixed; node b mass 1; element k = Spring(k = 2) between a b; }\n",
    );
    assert!(!c.has_errors(), "{}", c.render(false));
    let s = c.module.unwrap();
    let e = draw_at(&s, "A", &[("psi", 1.0)]).unwrap_err();
    assert!(e.contains("is an array"), "{e}");
    let e = draw_at(&s, "S", &[("psi", 1.0)]).unwrap_err();
    assert!(e.contains("no generalized coordinates"), "{e}");
    assert!(draw_at(&s, "S", &[]).unwrap().contains("system S"));
}

/// The report of a model with a mechanism shows the drawing with its linkage.
#[test]
fn the_report_shows_the_linkage() {
    let m = arm26();
    let html = cellarray_studio::pictures::report::build(
        &m,
        &cellarray_studio::pictures::report::ReportOptions {
            file: "examples/arm26.cell".into(),
            model: "ArmMechanics".into(),
            t_end: 0.05,
            dt: 0.001,
            open: Vec::new(),
        },
    )
    .unwrap();
    let svg = draw_at(&m, "ArmMechanics", &[]).unwrap();
    assert!(svg.contains("linkage of ArmMechanics"));
    assert!(html.contains(&cellarray_studio::pictures::report::base64(svg.as_bytes())));
}

/// Prismatic joints (tests/models/slider.cell): a cart on a rail along the world's x, a pole
/// on it, a rod sliding along the pole's own axis. The blocks, the pole's joint and the tip
/// are where the closed form puts them, at the initial posture and another one.
#[test]
fn prismatic_joints_are_rails_with_blocks_where_the_closed_form_puts_them() {
    let c = cellc::compile_file(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/models/slider.cell"),
    );
    assert!(!c.has_errors(), "{}", c.render(false));
    let m = c.module.unwrap();
    let mut failures = Vec::new();
    for (golden, s, th, r) in [
        ("slider", 0.1, 0.5, 0.05),
        ("slider_moved", -0.2, -1.1, 0.2),
    ] {
        let opts = SystemOptions {
            at: vec![("s".into(), s), ("th".into(), th), ("r".into(), r)],
            ..SystemOptions::default()
        };
        let svg = draw::draw_model(&m, "Slider", &opts).unwrap().to_svg();
        if let Err(e) = testkit::golden::check(&golden_dir().join(format!("{golden}.svg")), &svg) {
            failures.push(e);
        }
        render_non_blank(golden, &svg);
        let (sin, cos) = (th.sin(), th.cos());
        let cart = tag(&svg, "data-joint=\"cart\"");
        close(
            "cart",
            (num(cart, "data-x"), num(cart, "data-y")),
            to_px(&svg, [s, 0.0]),
        );
        let pole = tag(&svg, "data-joint=\"pole\"");
        close(
            "pole",
            (num(pole, "cx"), num(pole, "cy")),
            to_px(&svg, [s, 0.0]),
        );
        let rod = tag(&svg, "data-joint=\"rod\"");
        close(
            "rod",
            (num(rod, "data-x"), num(rod, "data-y")),
            to_px(&svg, [s + (0.4 + r) * sin, -(0.4 + r) * cos]),
        );
        let tip = [s + (0.5 + r) * sin, -(0.5 + r) * cos];
        let line = tag(&svg, "data-path=\"pull\"");
        let end = attr(line, "points").split(' ').nth(1).unwrap();
        let (x, y) = end.split_once(',').unwrap();
        close(
            "tip",
            (x.parse().unwrap(), y.parse().unwrap()),
            to_px(&svg, tip),
        );
        let length: f64 = attr(line, "data-length").parse().unwrap();
        let want = ((tip[0] + 0.3).powi(2) + (tip[1] + 0.2).powi(2)).sqrt();
        assert!((length - want).abs() < 1e-12, "{length} vs {want}");
        // the caption gives the rail's travel in metres and the angle in degrees
        assert!(svg.contains(&format!("s = {s} m, th = ")), "caption");
        assert!(svg.contains("class=\"rail\" data-link=\"cart\""));
    }
    testkit::golden::assert_all(&failures);
}

/// The point labels of every drawing, read back from the SVG: no two overlap, and none
/// covers a point's dot (boxes at 0.58 em per character, 9 px type; the labels crowd
/// around the shoulder and the elbow in the arm).
#[test]
fn point_labels_do_not_overlap_each_other_or_the_points() {
    for c in cases() {
        let mut boxes = Vec::new();
        let mut dots = Vec::new();
        for g in c.svg.split("<g class=\"point\"").skip(1) {
            let g = &g[..g.find("</g>").unwrap()];
            let circle = tag(g, "<circle");
            dots.push((
                attr(circle, "cx").parse::<f64>().unwrap(),
                attr(circle, "cy").parse::<f64>().unwrap(),
            ));
            let Some(at) = g.find("<text") else { continue };
            let text = tag(&g[at..], "<text");
            let body = &g[at + text.len()..g.find("</text>").unwrap()];
            let (x, y): (f64, f64) = (
                attr(text, "x").parse().unwrap(),
                attr(text, "y").parse().unwrap(),
            );
            let w = 0.58 * 9.0 * body.chars().count() as f64;
            // the baseline is 2 px above the box's bottom, the box 11 px high
            boxes.push((body.to_string(), x, y + 2.0 - 11.0, w, 11.0));
        }
        assert!(
            c.model != "Arm26" || boxes.len() > 20,
            "{}: {} labels",
            c.golden,
            boxes.len()
        );
        let overlap = |a: (f64, f64, f64, f64), b: (f64, f64, f64, f64)| {
            let w = (a.0 + a.2).min(b.0 + b.2) - a.0.max(b.0);
            let h = (a.1 + a.3).min(b.1 + b.3) - a.1.max(b.1);
            w > 0.5 && h > 0.5
        };
        for (i, a) in boxes.iter().enumerate() {
            for b in &boxes[i + 1..] {
                assert!(
                    !overlap((a.1, a.2, a.3, a.4), (b.1, b.2, b.3, b.4)),
                    "{}: labels `{}` and `{}` overlap",
                    c.golden,
                    a.0,
                    b.0
                );
            }
            for &(x, y) in &dots {
                assert!(
                    !overlap((a.1, a.2, a.3, a.4), (x - 3.0, y - 3.0, 6.0, 6.0)),
                    "{}: label `{}` covers the point at ({x}, {y})",
                    c.golden,
                    a.0
                );
            }
        }
    }
}
