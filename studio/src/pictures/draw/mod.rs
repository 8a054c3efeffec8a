//! Drawings of models as SVG: an array (its masses, cells, groups and fingerprint), a system
//! (nodes and elements, arrays open or closed, macro-cells nested, a mechanism's linkage at a
//! posture beside its network), a fingerprint, a sheet of many, and a summary of a model too
//! large to draw one cell at a time.
//!
//! Everything is placed by [`layout`] (layers left to right, few crossings) and written as
//! plain SVG text by this module, so the output is deterministic: the same model gives the
//! same bytes. Each cell's wire is one `<polyline class="wire">` with `data-cell` (its
//! 1-based number), so the geometry can be checked from the file alone.

pub mod layout;
mod linkage;
mod system;

use std::fmt::Write as _;

use cellc::ir::{Array, Module};
use cellc::topology::{Fingerprint, Topology};

pub use linkage::draw_linkage;

use cellc::stamp::StampError;

/// Why a model cannot be drawn. `Display` gives the message `cellc draw` prints.
#[derive(Clone, Debug, PartialEq)]
pub enum DrawError {
    /// No array or system of that name; the models there are.
    NoModel { name: String, models: Vec<String> },
    /// No system of that name.
    NoSystem { name: String },
    /// An array was given a posture.
    PostureOnArray { name: String },
    /// A system without a mechanism was given a posture.
    PostureWithoutMechanism { name: String },
    /// An element to open is not an array element of the system; its array elements.
    NoArrayElement {
        open: String,
        system: String,
        arrays: Vec<String>,
    },
    /// The system has no generalized coordinates, so no linkage.
    NoCoordinates { system: String },
    /// No coordinate of that name; the system's coordinates.
    NoCoordinate {
        system: String,
        name: String,
        coords: Vec<String>,
    },
    /// A coordinate's value is not finite.
    NotFinite { name: String, value: f64 },
    /// A coordinate is given twice.
    GivenTwice { name: String },
    /// The system with the drawing's outputs could not be stamped.
    Stamp(StampError),
    /// A point of the linkage is not finite at the posture.
    PointNotFinite { point: String, posture: String },
    /// A path's length is not finite at the posture.
    PathNotFinite { path: String, posture: String },
    /// A path has more conditional via points than the drawing tries.
    TooManyConditional { path: String, count: usize },
    /// Internal: an output the drawing added is not in the stamped mechanism.
    MissingOutput { row: usize },
    /// Internal: no polyline through a path's points has its stamped length.
    NoPolyline {
        path: String,
        length: f64,
        posture: String,
    },
}

/// `names` joined by commas, or `(none)`.
fn list(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".to_string()
    } else {
        names.join(", ")
    }
}

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DrawError::NoModel { name, models } => write!(
                f,
                "no array or system named `{name}`; the models are: {}",
                list(models)
            ),
            DrawError::NoSystem { name } => write!(f, "no system named `{name}`"),
            DrawError::PostureOnArray { name } => write!(
                f,
                "`{name}` is an array: a posture (--at) applies to a system with a mechanism"
            ),
            DrawError::PostureWithoutMechanism { name } => write!(
                f,
                "`{name}` has no generalized coordinates (no `coord` in the system): a posture \
                 (--at) applies to a system with a mechanism"
            ),
            DrawError::NoArrayElement {
                open,
                system,
                arrays,
            } => write!(
                f,
                "--open `{open}`: system `{system}` has no array element of that name; its array \
                 elements are: {}",
                list(arrays)
            ),
            DrawError::NoCoordinates { system } => write!(
                f,
                "`{system}` has no generalized coordinates (no `coord` in the system): there is no \
                 linkage to put at a posture"
            ),
            DrawError::NoCoordinate {
                system,
                name,
                coords,
            } => write!(
                f,
                "`{system}` has no coordinate `{name}`; its coordinates are: {}",
                coords.join(", ")
            ),
            DrawError::NotFinite { name, value } => {
                write!(f, "coordinate `{name}`: {value} is not a finite number")
            }
            DrawError::GivenTwice { name } => write!(f, "coordinate `{name}` is given twice"),
            DrawError::Stamp(e) => write!(f, "{e}"),
            DrawError::PointNotFinite { point, posture } => write!(
                f,
                "the position of {point} is not finite at the posture {posture}"
            ),
            DrawError::PathNotFinite { path, posture } => write!(
                f,
                "path `{path}` cannot be evaluated at the posture {posture}: its length is not \
                 finite (do two consecutive points coincide there?)"
            ),
            DrawError::TooManyConditional { path, count } => write!(
                f,
                "path `{path}` has {count} conditional via points; the drawing tries their \
                 combinations for at most {}",
                linkage::MAX_CONDITIONAL
            ),
            DrawError::MissingOutput { row } => write!(
                f,
                "internal: the drawing's output {row} is not in the mechanism"
            ),
            DrawError::NoPolyline {
                path,
                length,
                posture,
            } => write!(
                f,
                "internal: path `{path}` has the length {length} at the posture {posture}, \
                 which no polyline through its points has"
            ),
        }
    }
}

impl std::error::Error for DrawError {}
pub use system::{draw_mechanism, draw_system, SystemOptions};

use layout::{Graph, Item, Layout};

/// Arrays with more cells than this are drawn as a summary (layers as blocks).
pub const DRAW_LIMIT: usize = 400;
/// The most layer blocks in a summary drawing (runs of layers are merged beyond it).
const SUMMARY_BLOCKS: usize = 40;

/// Group colours (fills), then the cells in no group.
const PALETTE: [&str; 10] = [
    "#8dd3c7", "#fdb462", "#bebada", "#fb8072", "#80b1d3", "#b3de69", "#fccde5", "#ffed6f",
    "#bc80bd", "#ccebc5",
];
const NO_GROUP: &str = "#f2f2f2";
/// Outline styles that tell cell types apart: (stroke-dasharray, corner radius).
const TYPE_STYLES: [(&str, f64); 4] = [("", 2.0), ("5 3", 2.0), ("2 2", 8.0), ("8 2 2 2", 0.0)];

/// A finished piece of SVG in its own coordinates, `width` × `height` pixels.
#[derive(Clone, Debug)]
pub struct Picture {
    pub width: f64,
    pub height: f64,
    pub body: String,
}

impl Picture {
    /// A standalone SVG document.
    pub fn to_svg(&self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n\
             <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n{}</svg>\n",
            self.body,
            w = n(self.width),
            h = n(self.height)
        )
    }

    /// This picture placed at (x, y), scaled by `s`.
    pub fn placed(&self, x: f64, y: f64, s: f64) -> String {
        format!(
            "<g transform=\"translate({} {}) scale({})\">\n{}</g>\n",
            n(x),
            n(y),
            n(s),
            self.body
        )
    }
}

/// A number as SVG text: at most two decimals, no trailing zeros.
pub(crate) fn n(v: f64) -> String {
    let s = format!("{:.2}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Text escaped for SVG and HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Where the layout puts things, in pixels.
pub(crate) struct Geometry {
    pub node: Vec<(f64, f64)>,
    /// Per edge, its polyline from its lower-layer end to its higher-layer end, through
    /// one slot per gap.
    pub path: Vec<Vec<(f64, f64)>>,
    /// Per edge, the centre of its box (in the first gap it crosses).
    pub center: Vec<(f64, f64)>,
    pub width: f64,
    pub height: f64,
    pub top: f64,
}

/// What the geometry needs to know of the things it places.
pub(crate) struct Sizes {
    /// Node heights and half-widths.
    pub node_h: Vec<f64>,
    pub node_r: Vec<f64>,
    /// Edge boxes (width, height).
    pub boxes: Vec<(f64, f64)>,
    /// Nodes drawn as walls: their wires leave them horizontally at the slot's height.
    pub wall: Vec<bool>,
}

const SEP: f64 = 12.0;
const THIN: f64 = 4.0;

/// An item's height in its column: a node's own, a dummy's thin one.
fn item_h(sz: &Sizes, it: &Item) -> f64 {
    match it {
        Item::Node(v) => sz.node_h[*v],
        Item::Dummy(_) => THIN,
    }
}

/// The height of things stacked with [`SEP`] between them.
fn stack(hs: &mut dyn Iterator<Item = f64>) -> f64 {
    let mut total = 0.0;
    let mut k = 0;
    for h in hs {
        total += h;
        k += 1;
    }
    total + SEP * (k.max(1) - 1) as f64
}

/// The height of edge `e`'s slot in gap `gap`: its box in the first gap it crosses, thin
/// after.
fn slot_h(lay: &Layout, sz: &Sizes, gap: usize, e: usize) -> f64 {
    if lay.span[e].0 == gap {
        sz.boxes[e].1
    } else {
        THIN
    }
}

/// Each layer's x, and the width of the whole: a layer's widest node on either side of it,
/// each gap as wide as its widest box and 56 pixels more.
fn layer_columns(lay: &Layout, sz: &Sizes, margin: f64) -> (Vec<f64>, f64) {
    let layers = lay.order.len();
    let mut layer_x = Vec::with_capacity(layers);
    let max_r = |l: usize| {
        lay.order[l]
            .iter()
            .map(|it| match it {
                Item::Node(v) => sz.node_r[*v],
                Item::Dummy(_) => 0.0,
            })
            .fold(0.0f64, f64::max)
    };
    let mut x = margin + if layers > 0 { max_r(0) } else { 0.0 };
    for l in 0..layers {
        layer_x.push(x);
        if l + 1 < layers {
            let bw = lay.gaps[l]
                .iter()
                .filter(|p| lay.span[p.edge].0 == l)
                .map(|p| sz.boxes[p.edge].0)
                .fold(0.0f64, f64::max);
            x += max_r(l) + max_r(l + 1) + bw + 56.0;
        }
    }
    let width = x + if layers > 0 { max_r(layers - 1) } else { 0.0 } + margin;
    (layer_x, width)
}

/// The polyline of edge `e` through its layers and slots (leaving a wall at the height of
/// the adjacent slot), and the centre of its box.
fn edge_path(
    lay: &Layout,
    sz: &Sizes,
    e: usize,
    layer_x: &[f64],
    item_pos: &std::collections::HashMap<Item, (f64, f64)>,
    slots: &[(f64, f64)],
    top: f64,
) -> (Vec<(f64, f64)>, (f64, f64)) {
    let (la, lb) = lay.span[e];
    let at = |l: usize| -> Item {
        lay.order[l]
            .iter()
            .copied()
            .find(|it| match it {
                Item::Dummy(d) => *d == e,
                Item::Node(v) => lay.layer[*v] == l && ends_of(lay, e, *v, l),
            })
            .unwrap_or(Item::Dummy(e))
    };
    let mut pts = Vec::new();
    #[allow(clippy::needless_range_loop)] // l is a layer number, not only an index
    for l in la..=lb {
        let it = at(l);
        let mut p = item_pos.get(&it).copied().unwrap_or((layer_x[l], top));
        if let Item::Node(v) = it {
            if sz.wall[v] {
                // leave the wall at the height of the adjacent slot
                let k = if l == la { 0 } else { slots.len() - 1 };
                if let Some(s) = slots.get(k) {
                    p.1 = s.1;
                }
            }
        }
        pts.push(p);
        if l < lb {
            if let Some(&s) = slots.get(l - la) {
                pts.push(s);
            }
        }
    }
    let center = slots.first().copied().unwrap_or(pts[0]);
    (pts, center)
}

/// Where `lay` puts everything, in pixels, for things of sizes `sz`, with `margin` left
/// and right and the drawing starting at height `top`.
pub(crate) fn geometry(lay: &Layout, sz: &Sizes, margin: f64, top: f64) -> Geometry {
    let col_h: Vec<f64> = lay
        .order
        .iter()
        .map(|l| stack(&mut l.iter().map(|it| item_h(sz, it))))
        .collect();
    let gap_h: Vec<f64> = lay
        .gaps
        .iter()
        .enumerate()
        .map(|(g, ps)| stack(&mut ps.iter().map(|p| slot_h(lay, sz, g, p.edge))))
        .collect();
    let height = col_h
        .iter()
        .chain(&gap_h)
        .fold(0.0f64, |m, &h| m.max(h))
        .max(24.0);
    // columns
    let (layer_x, width) = layer_columns(lay, sz, margin);
    // items
    let mut item_pos: std::collections::HashMap<Item, (f64, f64)> = Default::default();
    for (l, items) in lay.order.iter().enumerate() {
        let mut y = top + (height - col_h[l]) / 2.0;
        for it in items {
            let h = item_h(sz, it);
            item_pos.insert(*it, (layer_x[l], y + h / 2.0));
            y += h + SEP;
        }
    }
    let edges = sz.boxes.len();
    let mut slots: Vec<Vec<(f64, f64)>> = vec![Vec::new(); edges];
    for (g, ps) in lay.gaps.iter().enumerate() {
        let xm = (layer_x[g] + layer_x[g + 1]) / 2.0;
        let mut y = top + (height - gap_h[g]) / 2.0;
        for p in ps {
            let h = slot_h(lay, sz, g, p.edge);
            slots[p.edge].push((xm, y + h / 2.0));
            y += h + SEP;
        }
    }
    let node: Vec<(f64, f64)> = (0..sz.node_h.len())
        .map(|v| item_pos[&Item::Node(v)])
        .collect();
    let mut path = Vec::with_capacity(edges);
    let mut center = Vec::with_capacity(edges);
    for (e, edge_slots) in slots.iter().enumerate() {
        let (pts, c) = edge_path(lay, sz, e, &layer_x, &item_pos, edge_slots, top);
        center.push(c);
        path.push(pts);
    }
    Geometry {
        node,
        path,
        center,
        width,
        height,
        top,
    }
}

/// Whether node `v` in layer `l` is an end of edge `e` there (the layout keeps which ends
/// an edge has through its span).
fn ends_of(lay: &Layout, e: usize, v: usize, l: usize) -> bool {
    lay.ends[e].0 == v && lay.span[e].0 == l || lay.ends[e].1 == v && lay.span[e].1 == l
}

/// `<polyline>` points.
pub(crate) fn points(pts: &[(f64, f64)]) -> String {
    pts.iter()
        .map(|(x, y)| format!("{},{}", n(*x), n(*y)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// How to draw an array's cells: per cell its type index and its group (if any), and the
/// legend entries.
pub struct CellStyle {
    pub cell_type: Vec<usize>,
    pub group: Vec<Option<usize>>,
    /// Type names (legend shown when more than one).
    pub types: Vec<String>,
    /// Group names with gains.
    pub groups: Vec<(String, f64)>,
}

impl CellStyle {
    /// Every cell the same, in no group.
    pub fn plain(cells: usize) -> CellStyle {
        CellStyle {
            cell_type: vec![0; cells],
            group: vec![None; cells],
            types: Vec::new(),
            groups: Vec::new(),
        }
    }

    /// From an array of a module: cell types by name, the first group of each cell.
    pub fn of(module: &Module, a: &Array) -> CellStyle {
        let mut types: Vec<String> = Vec::new();
        let cell_type = a
            .cell_variant
            .iter()
            .map(|&v| {
                let name = &module.cells[a.variants[v.index()].cell_type.index()].name;
                match types.iter().position(|t| t == name) {
                    Some(i) => i,
                    None => {
                        types.push(name.clone());
                        types.len() - 1
                    }
                }
            })
            .collect();
        let mut group = vec![None; a.topology.cells()];
        let grouped = !a.controls.iter().any(|c| c.name.starts_with("theta["));
        if grouped {
            for (g, c) in a.controls.iter().enumerate() {
                for t in &c.targets {
                    if group[t.cell].is_none() {
                        group[t.cell] = Some(g);
                    }
                }
            }
        }
        CellStyle {
            cell_type,
            group,
            types,
            groups: if grouped {
                a.controls
                    .iter()
                    .map(|c| (c.name.clone(), c.gain))
                    .collect()
            } else {
                Vec::new()
            },
        }
    }
}

/// The caption line of a topology: its fingerprint, or why it has none.
pub fn fingerprint_caption(t: &Topology, given: Option<&Fingerprint>) -> String {
    match given {
        Some(fp) => format!("fingerprint {fp}"),
        None => match Fingerprint::from_topology(t) {
            Some(l) => {
                let renumbered = l.cell_order.iter().enumerate().any(|(i, &c)| i != c)
                    || l.mass_order.iter().enumerate().any(|(i, &m)| i != m);
                format!(
                    "fingerprint {}{}",
                    l.fingerprint,
                    if renumbered {
                        " (cells and masses renumbered)"
                    } else {
                        ""
                    }
                )
            }
            None => "not layered: no fingerprint".to_string(),
        },
    }
}

/// A topology drawn: masses numbered (the ends as walls, the prescribed `zL`, `zR`), cells
/// as boxes with their numbers, groups coloured with a legend, `title` and `caption` above.
/// Above [`DRAW_LIMIT`] cells, the summary instead.
pub fn draw_topology(t: &Topology, style: &CellStyle, title: &str, caption: &str) -> Picture {
    if t.cells() > DRAW_LIMIT {
        return summary(t, title, caption);
    }
    let lay = topology_layout(t);
    let m = t.masses;
    let ends = |v: usize| v == 0 || v + 1 == m;
    let sz = Sizes {
        node_h: (0..m).map(|v| if ends(v) { 6.0 } else { 24.0 }).collect(),
        node_r: (0..m).map(|v| if ends(v) { 10.0 } else { 12.0 }).collect(),
        boxes: (0..t.cells())
            .map(|c| (18.0 + 7.0 * digits(c + 1) as f64, 22.0))
            .collect(),
        wall: (0..m).map(ends).collect(),
    };
    let head = 44.0;
    let geo = geometry(&lay, &sz, 34.0, head);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<text x=\"10\" y=\"18\" font-size=\"15\" font-weight=\"bold\">{}</text>\n\
         <text x=\"10\" y=\"34\" class=\"caption\">{}</text>",
        esc(title),
        esc(caption)
    );
    write_walls(&mut s, &geo, m);
    // wires, then boxes on top
    for (c, pts) in geo.path.iter().enumerate() {
        let _ = writeln!(
            s,
            "<polyline class=\"wire\" data-cell=\"{}\" points=\"{}\" fill=\"none\" stroke=\"#555\" stroke-width=\"1.4\"/>",
            c + 1,
            points(pts)
        );
    }
    write_masses(&mut s, &geo, m);
    write_cells(&mut s, &geo, &sz.boxes, style);
    let y = write_legend(&mut s, style, geo.top + geo.height + 34.0);
    let width = geo
        .width
        .max(20.0 + 7.0 * title.len().max(caption.len()) as f64)
        .max(240.0);
    Picture {
        width,
        height: y + 4.0,
        body: s,
    }
}

/// The two ends of a topology of `m` masses as hatched walls, labelled `zL` and `zR`.
fn write_walls(s: &mut String, geo: &Geometry, m: usize) {
    let (y0, y1) = (geo.top - 8.0, geo.top + geo.height + 8.0);
    for (v, label, dir) in [(0usize, "zL", -1.0), (m - 1, "zR", 1.0)] {
        let x = geo.node[v].0;
        let _ = writeln!(
            s,
            "<g class=\"end\" data-mass=\"{}\"><line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"#333\" stroke-width=\"3\"/>",
            v + 1,
            n(y0),
            n(y1),
            x = n(x)
        );
        let mut y = y0;
        while y < y1 {
            let _ = writeln!(
                s,
                "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#777\"/>",
                n(x),
                n(y + 8.0),
                n(x + dir * 8.0),
                n(y)
            );
            y += 8.0;
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"11\">{} ({label})</text></g>",
            n(x),
            n(y1 + 14.0),
            v + 1
        );
    }
}

/// The inner masses (all but the two ends) as numbered circles.
fn write_masses(s: &mut String, geo: &Geometry, m: usize) {
    for v in 1..m.saturating_sub(1) {
        let (x, y) = geo.node[v];
        let _ = writeln!(
            s,
            "<g class=\"mass\" data-mass=\"{k}\"><circle cx=\"{}\" cy=\"{}\" r=\"11\" fill=\"white\" stroke=\"#222\" stroke-width=\"1.5\"/>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"11\">{k}</text></g>",
            n(x),
            n(y),
            n(x),
            n(y + 4.0),
            k = v + 1
        );
    }
}

/// The cells as numbered boxes, filled by group and outlined by type, with a tooltip.
fn write_cells(s: &mut String, geo: &Geometry, boxes: &[(f64, f64)], style: &CellStyle) {
    for c in 0..boxes.len() {
        let (cx, cy) = geo.center[c];
        let (w, h) = boxes[c];
        let fill = style.group[c].map_or(NO_GROUP, |g| PALETTE[g % PALETTE.len()]);
        let (dash, r) = TYPE_STYLES[style.cell_type[c] % TYPE_STYLES.len()];
        let tip = match (style.types.get(style.cell_type[c]), style.group[c]) {
            (Some(ty), Some(g)) => format!("cell {}: {ty}, group {}", c + 1, style.groups[g].0),
            (Some(ty), None) => format!("cell {}: {ty}", c + 1),
            _ => format!("cell {}", c + 1),
        };
        let _ = writeln!(
            s,
            "<g class=\"cell\" data-cell=\"{k}\"><title>{}</title><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" rx=\"{}\" fill=\"{fill}\" stroke=\"#222\"{}/>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{k}</text></g>",
            esc(&tip),
            n(cx - w / 2.0),
            n(cy - h / 2.0),
            n(w),
            n(h),
            n(r),
            if dash.is_empty() {
                String::new()
            } else {
                format!(" stroke-dasharray=\"{dash}\"")
            },
            n(cx),
            n(cy + 4.0),
            k = c + 1
        );
    }
}

/// The legend from height `top` down: a swatch per group with its gain, then one per cell
/// type when there are several; the height below it.
fn write_legend(s: &mut String, style: &CellStyle, top: f64) -> f64 {
    let mut y = top;
    let mut lines = Vec::new();
    for (i, (name, gain)) in style.groups.iter().enumerate() {
        lines.push((
            format!(
                "<rect x=\"10\" y=\"{}\" width=\"14\" height=\"12\" fill=\"{}\" stroke=\"#222\"/>",
                n(y - 10.0),
                PALETTE[i % PALETTE.len()]
            ),
            format!("group {name}, gain {}", trim(*gain)),
        ));
        y += 17.0;
    }
    if style.types.len() > 1 {
        for (i, name) in style.types.iter().enumerate() {
            let (dash, r) = TYPE_STYLES[i % TYPE_STYLES.len()];
            lines.push((
                format!(
                    "<rect x=\"10\" y=\"{}\" width=\"14\" height=\"12\" rx=\"{}\" fill=\"white\" stroke=\"#222\"{}/>",
                    n(y - 10.0),
                    n(r / 2.0),
                    if dash.is_empty() { String::new() } else { format!(" stroke-dasharray=\"{dash}\"") }
                ),
                format!("cell type {name}"),
            ));
            y += 17.0;
        }
    }
    let mut ly = top;
    for (sw, text) in &lines {
        let _ = writeln!(
            s,
            "<g class=\"legend\">{sw}<text x=\"30\" y=\"{}\">{}</text></g>",
            n(ly),
            esc(text)
        );
        ly += 17.0;
    }
    y
}

fn trim(v: f64) -> String {
    format!("{v}")
}

fn digits(k: usize) -> usize {
    k.to_string().len()
}

/// The layout of an array's masses and cells, its right end alone in the last layer.
pub fn topology_layout(t: &Topology) -> Layout {
    Layout::new(&Graph {
        nodes: t.masses,
        edges: t
            .left
            .iter()
            .copied()
            .zip(t.right.iter().copied())
            .collect(),
        last: Some(t.right_end()),
    })
}

/// An array of a module, drawn with its groups, cell types and fingerprint.
pub fn draw_array(module: &Module, a: &Array) -> Picture {
    let caption = fingerprint_caption(&a.topology, a.fingerprint.as_ref());
    let title = format!(
        "array {}: {} cell{}, {} masses",
        a.name,
        a.topology.cells(),
        if a.topology.cells() == 1 { "" } else { "s" },
        a.topology.masses
    );
    draw_topology(&a.topology, &CellStyle::of(module, a), &title, &caption)
}

/// A fingerprint drawn on its own.
pub fn draw_fingerprint(fp: &Fingerprint) -> Picture {
    let t = fp.to_topology();
    let title = format!(
        "{} cell{}",
        t.cells(),
        if t.cells() == 1 { "" } else { "s" }
    );
    draw_topology(
        &t,
        &CellStyle::plain(t.cells()),
        &title,
        &format!("fingerprint {fp}"),
    )
}

/// Many fingerprints on one sheet, in rows, each captioned with its number and fingerprint.
pub fn draw_sheet(title: &str, fps: &[Fingerprint]) -> Picture {
    let pics: Vec<Picture> = fps
        .iter()
        .enumerate()
        .map(|(i, fp)| {
            let t = fp.to_topology();
            draw_topology(
                &t,
                &CellStyle::plain(t.cells()),
                &format!("{}", i + 1),
                &fp.to_string(),
            )
        })
        .collect();
    let cell_w = pics.iter().fold(0.0f64, |m, p| m.max(p.width));
    let cols = ((1400.0 / cell_w).floor() as usize).clamp(1, 8);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<text x=\"10\" y=\"22\" font-size=\"16\" font-weight=\"bold\">{}</text>",
        esc(title)
    );
    let mut y = 34.0;
    let mut width: f64 = 400.0;
    for row in pics.chunks(cols) {
        let h = row.iter().fold(0.0f64, |m, p| m.max(p.height));
        for (k, p) in row.iter().enumerate() {
            let x = 10.0 + k as f64 * (cell_w + 10.0);
            let _ = writeln!(
                s,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#ddd\"/>",
                n(x),
                n(y),
                n(cell_w),
                n(h)
            );
            s.push_str(&p.placed(x, y, 1.0));
            width = width.max(x + cell_w + 10.0);
        }
        y += h + 10.0;
    }
    Picture {
        width,
        height: y,
        body: s,
    }
}

/// A model too large to draw cell by cell: runs of layers as blocks with their mass and
/// cell counts, and a note.
pub fn summary(t: &Topology, title: &str, caption: &str) -> Picture {
    let g = Graph {
        nodes: t.masses,
        edges: t
            .left
            .iter()
            .copied()
            .zip(t.right.iter().copied())
            .collect(),
        last: Some(t.right_end()),
    };
    let rev = layout::back_edges(&g);
    let oriented: Vec<(usize, usize)> = g
        .edges
        .iter()
        .zip(&rev)
        .map(|(&(a, b), &r)| if r { (b, a) } else { (a, b) })
        .collect();
    let mut layer = layout::longest_path(t.masses, &oriented);
    let l = t.right_end();
    let top = (0..t.masses)
        .filter(|&v| v != l)
        .map(|v| layer[v])
        .max()
        .unwrap_or(0);
    if layer[l] <= top {
        layer[l] = top + 1;
    }
    let layers = layer.iter().copied().max().unwrap_or(0) + 1;
    let mut masses = vec![0usize; layers];
    for &k in &layer {
        masses[k] += 1;
    }
    let mut cells = vec![0usize; layers];
    for &(a, _) in &oriented {
        cells[layer[a]] += 1;
    }
    let per = layers.div_ceil(SUMMARY_BLOCKS).max(1);
    let blocks: Vec<(usize, usize, usize, usize)> = (0..layers)
        .step_by(per)
        .map(|l0| {
            let l1 = (l0 + per).min(layers);
            (
                l0,
                l1,
                masses[l0..l1].iter().sum(),
                cells[l0..l1].iter().sum(),
            )
        })
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<text x=\"10\" y=\"18\" font-size=\"15\" font-weight=\"bold\">{}</text>\n\
         <text x=\"10\" y=\"34\" class=\"caption\">{}</text>\n\
         <text x=\"10\" y=\"52\" class=\"note\" fill=\"#a00\">summary: {} cells are too many to draw one by one (the limit is {DRAW_LIMIT}); layers of masses as blocks, with the cells that leave each</text>",
        esc(title),
        esc(caption),
        t.cells()
    );
    let maxm = masses.iter().copied().max().unwrap_or(1).max(1) as f64;
    let mut x = 20.0;
    for (l0, l1, m, c) in &blocks {
        let h = 30.0 + 170.0 * (*m as f64 / maxm / per as f64).sqrt().min(1.0);
        let y = 70.0 + (200.0 - h) / 2.0;
        let label = if l1 - l0 == 1 {
            format!("layer {}", l0 + 1)
        } else {
            format!("layers {}–{}", l0 + 1, l1)
        };
        let _ = writeln!(
            s,
            "<g class=\"block\"><rect x=\"{}\" y=\"{}\" width=\"70\" height=\"{}\" fill=\"#e8eef7\" stroke=\"#224\"/>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"10\">{label}</text>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"10\">{m} mass{}</text>",
            n(x),
            n(y),
            n(h),
            n(x + 35.0),
            n(y - 4.0),
            n(x + 35.0),
            n(y + h / 2.0 + 4.0),
            if *m == 1 { "" } else { "es" }
        );
        if *c > 0 {
            let _ = write!(
                s,
                "<line x1=\"{}\" y1=\"170\" x2=\"{}\" y2=\"170\" stroke=\"#555\" stroke-width=\"2\"/>\
                 <text x=\"{}\" y=\"164\" text-anchor=\"middle\" font-size=\"10\">{c} cell{}</text>",
                n(x + 70.0),
                n(x + 110.0),
                n(x + 90.0),
                if *c == 1 { "" } else { "s" }
            );
        }
        let _ = writeln!(s, "</g>");
        x += 110.0;
    }
    Picture {
        width: x.max(20.0 + 6.5 * (90 + DRAW_LIMIT.to_string().len()) as f64),
        height: 300.0,
        body: s,
    }
}

/// The named model of a module drawn: an array, or a system (see [`SystemOptions`]).
pub fn draw_model(module: &Module, name: &str, opts: &SystemOptions) -> Result<Picture, DrawError> {
    if let Some(a) = module.array(name) {
        if !opts.at.is_empty() {
            return Err(DrawError::PostureOnArray {
                name: name.to_string(),
            });
        }
        return Ok(draw_array(module, a));
    }
    if module.system(name).is_some() {
        return draw_system(module, name, opts);
    }
    let mut models: Vec<String> = module.arrays.iter().map(|a| a.name.clone()).collect();
    models.extend(module.systems.iter().map(|s| s.name.clone()));
    Err(DrawError::NoModel {
        name: name.to_string(),
        models,
    })
}
