//! A system drawn: its nodes (fixed, prescribed, ports, masses) and its elements between
//! them, arrays as closed boxes or opened to show their cells, macro-cells with the system
//! they stand for nested inside, and the outputs listed below.
//!
//! A system with a mechanism (generalized coordinates, links, paths) is drawn as its network
//! with its linkage beside it, at a posture ([`draw_mechanism`], drawn by `linkage`).

use std::fmt::Write as _;

use cellc::ir::{ElementKind, Module, NodeKind, System};

use super::layout::{Graph, Layout};
use super::linkage::Linkage;
use super::{draw_array, esc, geometry, n, points, DrawError, Geometry, Picture, Sizes};

/// How deep macro-cells are drawn nested (below that, as closed boxes).
const NEST_DEPTH: usize = 3;
/// The scale of a nested drawing.
const NEST_SCALE: f64 = 0.6;
/// The longest line of the outputs list, in characters.
const OUTPUTS_LINE: usize = 100;

/// Which array elements to draw open, showing their cells, and the posture of a linkage.
#[derive(Clone, Debug, Default)]
pub struct SystemOptions {
    /// Element names to open; `all` opens every array element.
    pub open: Vec<String>,
    /// The posture a mechanism's linkage is drawn at: coordinates by name (radians for a
    /// revolute joint, metres for a prismatic one); the others keep their initial values.
    pub at: Vec<(String, f64)>,
}

impl SystemOptions {
    fn opens(&self, element: &str) -> bool {
        self.open.iter().any(|o| o == element || o == "all")
    }
}

/// The linkage of a system with a mechanism at the posture `at` (see
/// [`SystemOptions::at`]), as [`draw_system`] places it beside the network; `None` for a
/// system without a mechanism.
pub fn draw_mechanism(
    module: &Module,
    sys: &System,
    at: &[(String, f64)],
) -> Result<Option<Picture>, DrawError> {
    if sys.mechanism.is_empty() {
        return Ok(None);
    }
    super::linkage::draw_linkage(module, sys, at).map(Some)
}

/// A name cut to 16 characters (a path end's generated name can be long).
fn short(name: &str) -> String {
    if name.chars().count() <= 16 {
        name.to_string()
    } else {
        format!("{}…", name.chars().take(15).collect::<String>())
    }
}

/// System `name` of `module`.
pub fn draw_system(
    module: &Module,
    name: &str,
    opts: &SystemOptions,
) -> Result<Picture, DrawError> {
    let Some(sys) = module.system(name) else {
        return Err(DrawError::NoSystem {
            name: name.to_string(),
        });
    };
    for o in &opts.open {
        if o != "all"
            && !sys
                .elements
                .iter()
                .any(|e| &e.name == o && matches!(e.kind, ElementKind::Array(_)))
        {
            return Err(DrawError::NoArrayElement {
                open: o.clone(),
                system: name.to_string(),
                arrays: sys
                    .elements
                    .iter()
                    .filter(|e| matches!(e.kind, ElementKind::Array(_)))
                    .map(|e| e.name.clone())
                    .collect(),
            });
        }
    }
    if sys.mechanism.is_empty() && !opts.at.is_empty() {
        return Err(DrawError::PostureWithoutMechanism {
            name: name.to_string(),
        });
    }
    let net = system_picture(module, sys, opts, 0);
    if sys.mechanism.is_empty() {
        return Ok(net);
    }
    // the linkage to the right of the network
    let x = net.width + 20.0;
    let link = Linkage::new(module, sys, &opts.at)?.picture(x, 0.0);
    Ok(Picture {
        width: x + link.width,
        height: net.height.max(link.height),
        body: net.body + &link.body,
    })
}

fn system_picture(module: &Module, sys: &System, opts: &SystemOptions, depth: usize) -> Picture {
    let nodes = sys.nodes.len();
    let lay = Layout::new(&Graph {
        nodes,
        edges: oriented_edges(sys),
        last: None,
    });
    let inner = element_insides(module, sys, opts, depth);
    let labels = element_labels(module, sys);
    let sz = Sizes {
        // room for the name above and the kind below
        node_h: vec![46.0; nodes],
        node_r: vec![14.0; nodes],
        boxes: element_boxes(&labels, &inner),
        wall: vec![false; nodes],
    };
    let head = 44.0;
    let geo = geometry(&lay, &sz, 40.0, head);
    let mut s = String::new();
    write_heading(&mut s, sys);
    write_wires(&mut s, sys, &geo);
    write_nodes(&mut s, sys, &geo);
    write_elements(&mut s, module, sys, &labels, &inner, &geo, &sz.boxes);
    let (y, text_w) = write_outputs(&mut s, sys, geo.top + geo.height + 44.0);
    Picture {
        width: geo.width.max(260.0).max(text_w),
        height: y,
        body: s,
    }
}

/// Every element oriented from the node nearer a held node (fixed, input, port) to the
/// farther, ties by node number: the network is undirected.
fn oriented_edges(sys: &System) -> Vec<(usize, usize)> {
    let nodes = sys.nodes.len();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nodes];
    for e in &sys.elements {
        adj[e.left.index()].push(e.right.index());
        adj[e.right.index()].push(e.left.index());
    }
    let mut dist = vec![usize::MAX; nodes];
    let mut queue = std::collections::VecDeque::new();
    let held = |k: &NodeKind| matches!(k, NodeKind::Fixed | NodeKind::Input | NodeKind::Port);
    let roots: Vec<usize> = match (0..nodes).find(|&v| held(&sys.nodes[v].value)) {
        Some(r) => vec![r],
        None => (0..nodes.min(1)).collect(),
    };
    for r in roots {
        dist[r] = 0;
        queue.push_back(r);
    }
    loop {
        while let Some(v) = queue.pop_front() {
            for &w in &adj[v] {
                if dist[w] == usize::MAX {
                    dist[w] = dist[v] + 1;
                    queue.push_back(w);
                }
            }
        }
        match dist.iter().position(|&d| d == usize::MAX) {
            Some(v) => {
                dist[v] = 0;
                queue.push_back(v);
            }
            None => break,
        }
    }
    let key = |v: usize| (dist[v], v);
    sys.elements
        .iter()
        .map(|e| {
            let (a, b) = (e.left.index(), e.right.index());
            if key(a) <= key(b) {
                (a, b)
            } else {
                (b, a)
            }
        })
        .collect()
}

/// Per element, what its box shows inside: an open array's drawing, a macro-cell's system
/// (down to [`NEST_DEPTH`]), or nothing (a closed box).
fn element_insides(
    module: &Module,
    sys: &System,
    opts: &SystemOptions,
    depth: usize,
) -> Vec<Option<Picture>> {
    sys.elements
        .iter()
        .map(|e| match &e.kind {
            ElementKind::Array(id) if opts.opens(&e.name) => {
                Some(draw_array(module, &module.arrays[*id]))
            }
            ElementKind::Cell(v) => match module.cells[v.cell_type].system {
                Some(sid) if depth < NEST_DEPTH => Some(system_picture(
                    module,
                    &module.systems[sid],
                    &SystemOptions::default(),
                    depth + 1,
                )),
                _ => None,
            },
            _ => None,
        })
        .collect()
}

/// Per element, its name and its kind's line (`array …`, `macro-cell …`, `cell …`).
fn element_labels(module: &Module, sys: &System) -> Vec<(String, String)> {
    sys.elements
        .iter()
        .map(|e| {
            let kind = match &e.kind {
                ElementKind::Array(id) => {
                    let a = &module.arrays[*id];
                    format!("array {} ({} cells)", a.name, a.topology.cells())
                }
                ElementKind::Cell(v) => {
                    let ct = &module.cells[v.cell_type];
                    if ct.system.is_some() {
                        format!("macro-cell {}", ct.name)
                    } else {
                        format!("cell {}", ct.name)
                    }
                }
            };
            (e.name.clone(), kind)
        })
        .collect()
}

/// Per element, its box (width, height): room for its two lines and what it shows inside.
fn element_boxes(labels: &[(String, String)], inner: &[Option<Picture>]) -> Vec<(f64, f64)> {
    labels
        .iter()
        .zip(inner)
        .map(|((a, b), pic)| {
            let tw = 16.0 + 6.6 * a.len().max(b.len()) as f64;
            match pic {
                Some(p) => (
                    tw.max(p.width * NEST_SCALE + 12.0),
                    p.height * NEST_SCALE + 40.0,
                ),
                None => (tw, 36.0),
            }
        })
        .collect()
}

/// The title (`system …`) and the caption line counting nodes, elements and states.
fn write_heading(s: &mut String, sys: &System) {
    let nodes = sys.nodes.len();
    let _ = writeln!(
        s,
        "<text x=\"10\" y=\"18\" font-size=\"15\" font-weight=\"bold\">system {}</text>\n\
         <text x=\"10\" y=\"34\" class=\"caption\">{} node{}, {} element{}, {} state{}</text>",
        esc(&sys.name),
        nodes,
        if nodes == 1 { "" } else { "s" },
        sys.elements.len(),
        if sys.elements.len() == 1 { "" } else { "s" },
        sys.states.len(),
        if sys.states.len() == 1 { "" } else { "s" },
    );
}

/// One polyline per element, along its laid-out path.
fn write_wires(s: &mut String, sys: &System, geo: &Geometry) {
    for (e, pts) in geo.path.iter().enumerate() {
        let _ = writeln!(
            s,
            "<polyline class=\"wire\" data-element=\"{}\" points=\"{}\" fill=\"none\" stroke=\"#555\" stroke-width=\"1.4\"/>",
            esc(&sys.elements[e].name),
            points(pts)
        );
    }
}

/// A node's symbol at (x, y) and the line below it that says what it is.
fn node_shape(kind: &NodeKind, x: f64, y: f64) -> (String, String) {
    match *kind {
        NodeKind::Fixed => (
            format!(
                "<circle cx=\"{x}\" cy=\"{y}\" r=\"7\" fill=\"#333\"/>\
                 <line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#333\" stroke-width=\"2\"/>\
                 <path d=\"M{} {} l-5 6 M{} {} l-5 6 M{} {} l-5 6\" stroke=\"#333\"/>",
                n(x - 10.0),
                n(y + 9.0),
                n(x + 10.0),
                n(y + 9.0),
                n(x - 5.0),
                n(y + 9.0),
                n(x + 1.0),
                n(y + 9.0),
                n(x + 7.0),
                n(y + 9.0),
                x = n(x),
                y = n(y)
            ),
            "fixed".to_string(),
        ),
        NodeKind::Input => (
            format!(
                "<circle cx=\"{x}\" cy=\"{y}\" r=\"9\" fill=\"white\" stroke=\"#a33\" stroke-width=\"2\"/>\
                 <path d=\"M{} {} l10 0 l-4 -3 m4 3 l-4 3\" stroke=\"#a33\" fill=\"none\"/>",
                n(x - 5.0),
                n(y),
                x = n(x),
                y = n(y)
            ),
            "prescribed x, v".to_string(),
        ),
        NodeKind::Port => (
            format!(
                "<rect x=\"{}\" y=\"{}\" width=\"16\" height=\"16\" fill=\"white\" stroke=\"#236\" stroke-width=\"2\"/>",
                n(x - 8.0),
                n(y - 8.0)
            ),
            "port".to_string(),
        ),
        NodeKind::Mass(m) => (
            format!(
                "<circle cx=\"{}\" cy=\"{}\" r=\"11\" fill=\"white\" stroke=\"#222\" stroke-width=\"1.5\"/>",
                n(x),
                n(y)
            ),
            format!("{m} kg"),
        ),
        NodeKind::Coord(_) => (
            format!("<circle cx=\"{}\" cy=\"{}\" r=\"9\" fill=\"#ffd\" stroke=\"#222\"/>", n(x), n(y)),
            "coordinate".to_string(),
        ),
        NodeKind::Path { reference, .. } => (
            format!("<circle cx=\"{}\" cy=\"{}\" r=\"9\" fill=\"#dff\" stroke=\"#222\"/>", n(x), n(y)),
            if reference == 0.0 {
                "path end".to_string()
            } else {
                format!("ref {} mm", n(1000.0 * reference))
            },
        ),
    }
}

/// Every node: its symbol, its name above (a path's end by its path) and its kind below.
fn write_nodes(s: &mut String, sys: &System, geo: &Geometry) {
    for (v, node) in sys.nodes.iter().enumerate() {
        let (x, y) = geo.node[v];
        let (shape, label) = node_shape(&node.value, x, y);
        // a path's end is named by its path, not by its internal node name
        let title = match node.value {
            NodeKind::Path { path, .. } => sys
                .mechanism
                .paths
                .get(path)
                .map_or_else(|| short(&node.name), |p| format!("path {}", p.name)),
            _ => short(&node.name),
        };
        let _ = writeln!(
            s,
            "<g class=\"node\" data-node=\"{}\">{shape}<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-weight=\"bold\">{}</text>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"10\" fill=\"#555\">{}</text></g>",
            esc(&node.name),
            n(x),
            n(y - 16.0),
            esc(&title),
            n(x),
            n(y + 28.0),
            esc(&label)
        );
    }
}

/// Every element's box with its name and kind, and what it shows inside, scaled.
fn write_elements(
    s: &mut String,
    module: &Module,
    sys: &System,
    labels: &[(String, String)],
    inner: &[Option<Picture>],
    geo: &Geometry,
    boxes: &[(f64, f64)],
) {
    for (e, ((name, kind), pic)) in labels.iter().zip(inner).enumerate() {
        let (cx, cy) = geo.center[e];
        let (w, h) = boxes[e];
        let (x0, y0) = (cx - w / 2.0, cy - h / 2.0);
        let fill = match &sys.elements[e].kind {
            ElementKind::Array(_) => "#e8eef7",
            ElementKind::Cell(v) if module.cells[v.cell_type].system.is_some() => "#f4efe4",
            _ => "#ffffff",
        };
        let _ = writeln!(
            s,
            "<g class=\"element\" data-element=\"{}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" rx=\"4\" fill=\"{fill}\" stroke=\"#222\"/>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-weight=\"bold\">{}</text>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"10\">{}</text>",
            esc(name),
            n(x0),
            n(y0),
            n(w),
            n(h),
            n(cx),
            n(y0 + 14.0),
            esc(name),
            n(cx),
            n(y0 + 27.0),
            esc(kind)
        );
        if let Some(p) = pic {
            s.push_str(&p.placed(cx - p.width * NEST_SCALE / 2.0, y0 + 34.0, NEST_SCALE));
        }
        let _ = writeln!(s, "</g>");
    }
}

/// The outputs listed from height `y` down, in lines of at most [`OUTPUTS_LINE`]
/// characters; the height below them and the width of the longest.
fn write_outputs(s: &mut String, sys: &System, mut y: f64) -> (f64, f64) {
    let mut text_w: f64 = 0.0;
    if !sys.outputs.is_empty() {
        // one line, or several of at most OUTPUTS_LINE characters
        let mut lines = vec![String::from("outputs:")];
        for (k, o) in sys.outputs.iter().enumerate() {
            let item = format!(
                " {}{}",
                o.name,
                if k + 1 < sys.outputs.len() { "," } else { "" }
            );
            let last = lines.len() - 1;
            if lines[last].chars().count() + item.chars().count() > OUTPUTS_LINE {
                lines.push(format!("    {}", item.trim_start()));
            } else {
                lines[last].push_str(&item);
            }
        }
        for line in &lines {
            text_w = text_w.max(10.0 + 6.6 * line.chars().count() as f64);
            let _ = writeln!(
                s,
                "<text x=\"10\" y=\"{}\" class=\"outputs\">{}</text>",
                n(y),
                esc(line)
            );
            y += 18.0;
        }
    }
    (y, text_w)
}
