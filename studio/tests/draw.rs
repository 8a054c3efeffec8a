//! The drawings, checked from the SVG they emit: the wires of every layered topology up to
//! 7 cells cross exactly as often as the best order of the masses within their layers
//! allows (found here by trying every order, independently of the layout code), which is
//! never for these; a layered array that no order draws without a crossing gets the
//! minimum; the golden SVGs of the thesis's eq 51 array, the five Fig. 33 arrays and a
//! system with a macro-cell; every golden renders to a non-blank PNG (resvg); a 10,000-cell
//! array gives a small summary drawing.

use std::path::{Path, PathBuf};

use cellarray_studio::pictures::draw::{self, SystemOptions};
use cellc::topology::enumerate::{self, Enumerator};
use cellc::topology::Fingerprint;

#[path = "support/render.rs"]
mod render;
use render::render_non_blank;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/draw")
}

fn fp(text: &str) -> Fingerprint {
    let (_, r) = cellc::fingerprint_str("<test>", text);
    r.expect("valid fingerprint")
}

/// Every `<polyline class="wire" … points="…">` of an SVG, as point lists.
fn wires(svg: &str) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for part in svg.split("<polyline class=\"wire\"").skip(1) {
        let pts = part
            .split("points=\"")
            .nth(1)
            .expect("points")
            .split('"')
            .next()
            .unwrap();
        out.push(
            pts.split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').expect("x,y");
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect(),
        );
    }
    out
}

fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    let v = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    if v.abs() < 1e-6 {
        0.0
    } else {
        v
    }
}

/// Proper crossings between segments of different wires (touching at a shared end is not
/// a crossing).
type Pt = (f64, f64);

fn geometric_crossings(ws: &[Vec<Pt>]) -> usize {
    let segs: Vec<(usize, Pt, Pt)> = ws
        .iter()
        .enumerate()
        .flat_map(|(k, w)| w.windows(2).map(move |s| (k, s[0], s[1])))
        .collect();
    let mut n = 0;
    for (i, &(k, a, b)) in segs.iter().enumerate() {
        for &(l, c, d) in &segs[i + 1..] {
            if k == l {
                continue;
            }
            if orient(a, b, c) * orient(a, b, d) < 0.0 && orient(c, d, a) * orient(c, d, b) < 0.0 {
                n += 1;
            }
        }
    }
    n
}

fn all_perms(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![vec![]];
    }
    let mut out = Vec::new();
    for p in all_perms(n - 1) {
        for i in 0..=p.len() {
            let mut q = p.clone();
            q.insert(i, n - 1);
            out.push(q);
        }
    }
    out
}

/// The fewest crossings of any order of the masses within the fingerprint's layers (straight
/// wires between adjacent layers), by trying every combination.
fn brute_force_minimum(f: &Fingerprint) -> usize {
    let t = f.to_topology();
    // masses of each layer, in fingerprint numbering
    let mut layer_of = vec![0usize; t.masses];
    let mut layers: Vec<Vec<usize>> = Vec::new();
    let mut m = 0;
    for (k, l) in f.layers.iter().enumerate() {
        layers.push((m..m + l.len()).collect());
        for slot in layer_of.iter_mut().skip(m).take(l.len()) {
            *slot = k;
        }
        m += l.len();
    }
    let perms: Vec<Vec<Vec<usize>>> = layers.iter().map(|l| all_perms(l.len())).collect();
    let mut choice = vec![0usize; layers.len()];
    let mut best = usize::MAX;
    loop {
        let mut pos = vec![0usize; t.masses];
        for (k, l) in layers.iter().enumerate() {
            for (i, &v) in l.iter().enumerate() {
                pos[v] = perms[k][choice[k]][i];
            }
        }
        let mut c = 0;
        for a in 0..t.cells() {
            for b in a + 1..t.cells() {
                if layer_of[t.left[a]] != layer_of[t.left[b]] {
                    continue;
                }
                let (p, q) = (
                    pos[t.left[a]] as i64 - pos[t.left[b]] as i64,
                    pos[t.right[a]] as i64 - pos[t.right[b]] as i64,
                );
                if p * q < 0 {
                    c += 1;
                }
            }
        }
        best = best.min(c);
        // next combination
        let mut k = 0;
        loop {
            if k == layers.len() {
                return best;
            }
            choice[k] += 1;
            if choice[k] < perms[k].len() {
                break;
            }
            choice[k] = 0;
            k += 1;
        }
    }
}

#[test]
fn layered_topologies_up_to_seven_cells_draw_without_crossings() {
    let mut checked = 0;
    for n in 1..=7 {
        let mut e = Enumerator::range(n, 0, enumerate::count(n));
        while let Some(f) = e.advance() {
            let svg = draw::draw_fingerprint(f).to_svg();
            let ws = wires(&svg);
            assert_eq!(ws.len(), n, "{f}");
            let drawn = geometric_crossings(&ws);
            let best = brute_force_minimum(f);
            assert_eq!(drawn, best, "{f}: {drawn} crossings drawn, {best} possible");
            assert_eq!(drawn, 0, "{f}");
            checked += 1;
        }
    }
    assert_eq!(checked, 1 + 2 + 4 + 9 + 23 + 65 + 199);
}

/// Two masses each sending a cell to each of two masses (a K(2,2) between two layers): no
/// order of the masses avoids one crossing, and the drawing has exactly one.
#[test]
fn a_layered_array_that_needs_a_crossing_gets_the_minimum() {
    let f = fp("[# | 1, 2 | 5, A | 3 ; 2 | 2, 2 | 1, 1 | #]");
    assert_eq!(brute_force_minimum(&f), 1);
    let svg = draw::draw_fingerprint(&f).to_svg();
    assert_eq!(geometric_crossings(&wires(&svg)), 1);
    // and the layout's own count agrees with its geometry
    let lay = draw::topology_layout(&f.to_topology());
    assert_eq!(lay.crossings(), 1);
}

/// Larger arrays (the heuristic ordering): the geometry has exactly the crossings the
/// layout counts, and arrays that a series of single masses makes trivial have none.
#[test]
fn larger_arrays_draw_the_crossings_the_layout_counts() {
    for text in [
        "[# | 1FF | 1FF ; 9 | 9 | #]",
        "[# | 3 | F | F ; 2 | 4 | 4 | #]",
        "[# | 1, 2, 4, 8 | 11, 22, 44, 88 | F ; 4 | 2, 2, 2, 2 | 1, 1, 1, 1 | #]",
        "[# | 1, 2, 4, 8, 10, 20, 40, 80 | 5555, AAAA | FFFF ; 8 | 2, 2, 2, 2, 2, 2, 2, 2 | 8, 8 | #]",
    ] {
        let f = fp(text);
        let t = f.to_topology();
        let lay = draw::topology_layout(&t);
        let svg = draw::draw_fingerprint(&f).to_svg();
        assert_eq!(geometric_crossings(&wires(&svg)), lay.crossings(), "{text}");
    }
    let f = fp("[# | 1FF | 1FF ; 9 | 9 | #]");
    assert_eq!(
        geometric_crossings(&wires(&draw::draw_fingerprint(&f).to_svg())),
        0
    );
}

/// A `connect` array that is not layered (a bridge: one cell between two inner masses)
/// draws with its cell spanning the layers, and the geometry agrees with the layout.
#[test]
fn a_bridge_draws_and_its_crossings_are_counted() {
    let c = cellc::compile_str(
        "<test>",
        "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n\
         array Bridge { cell = Spring; mass = 1.0; connect 1: 1 -> 2; connect 2: 2 -> 4; \
         connect 3: 1 -> 3; connect 4: 3 -> 4; connect 5: 2 -> 3; connect 6: 1 -> 4; }\n",
    );
    assert!(!c.has_errors(), "{}", c.render(false));
    let m = c.module.unwrap();
    let a = m.array("Bridge").unwrap();
    let svg = draw::draw_array(&m, a).to_svg();
    assert!(svg.contains("not layered"), "{svg}");
    let ws = wires(&svg);
    assert_eq!(ws.len(), 6);
    assert_eq!(
        geometric_crossings(&ws),
        draw::topology_layout(&a.topology).crossings()
    );
    assert_eq!(geometric_crossings(&ws), 0);
}

fn module(path: &Path) -> cellc::ir::Module {
    let c = cellc::compile_file(path);
    assert!(!c.has_errors(), "{}", c.render(false));
    c.module.unwrap()
}

#[test]
fn golden_drawings_match_and_render() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let thesis = module(&root.join("examples/thesis6.cell"));
    let analysis = module(&root.join("examples/analysis.cell"));
    let macro_ = module(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/models/macro.cell"));
    let opts = SystemOptions::default();
    let mut cases: Vec<(String, String)> = vec![(
        "thesis6".into(),
        draw::draw_model(&thesis, "Thesis6", &opts)
            .unwrap()
            .to_svg(),
    )];
    for name in [
        "FourParallel",
        "FourSeries",
        "TwoPairs",
        "ThreeThenOne",
        "TenCells",
        "Solenoid18",
    ] {
        cases.push((
            name.to_lowercase(),
            draw::draw_model(&analysis, name, &opts).unwrap().to_svg(),
        ));
    }
    cases.push((
        "macro_system".into(),
        draw::draw_model(&macro_, "Bench3", &opts).unwrap().to_svg(),
    ));
    let open = SystemOptions {
        open: vec!["all".into()],
        ..SystemOptions::default()
    };
    cases.push((
        "macro_system_open".into(),
        draw::draw_model(&macro_, "Bench3", &open).unwrap().to_svg(),
    ));
    cases.push((
        "sheet5".into(),
        draw::draw_sheet("every 5-cell topology", &{
            let mut e = Enumerator::range(5, 0, enumerate::count(5));
            let mut v = Vec::new();
            while let Some(f) = e.advance() {
                v.push(f.clone());
            }
            v
        })
        .to_svg(),
    ));
    let mut failures = Vec::new();
    for (name, svg) in &cases {
        if let Err(e) = testkit::golden::check(&golden_dir().join(format!("{name}.svg")), svg) {
            failures.push(e);
        }
        render_non_blank(name, svg);
    }
    testkit::golden::assert_all(&failures);
    // the same model twice gives the same bytes
    assert_eq!(
        cases[0].1,
        draw::draw_model(&thesis, "Thesis6", &opts)
            .unwrap()
            .to_svg()
    );
    // groups, gains and cell numbers are in the picture as text
    let solenoid = &cases.iter().find(|c| c.0 == "solenoid18").unwrap().1;
    assert!(solenoid.contains("group c1, gain 11.1"));
    for k in 1..=18 {
        assert!(solenoid.contains(&format!(">{k}</text></g>")), "cell {k}");
    }
    let sys = &cases.iter().find(|c| c.0 == "macro_system").unwrap().1;
    assert!(
        sys.contains("macro-cell Stage") && sys.contains("system Stage2"),
        "nested"
    );
}

#[test]
fn a_ten_thousand_cell_array_gets_a_summary() {
    // 100 layers of 100 cells: 99 inner layers of one mass each
    let n = 10_000;
    let t = cellc::topology::Topology {
        masses: 101,
        left: (0..n).map(|c| c / 100).collect(),
        right: (0..n).map(|c| c / 100 + 1).collect(),
    };
    let pic = draw::draw_topology(
        &t,
        &draw::CellStyle::plain(n),
        "big",
        "not drawn cell by cell",
    );
    let svg = pic.to_svg();
    assert!(svg.len() < 100_000, "{} bytes", svg.len());
    assert!(svg.contains("summary: 10000 cells"));
    assert!(!svg.contains("class=\"wire\""));
    render_non_blank("summary", &svg);
    // 10,000 in series: 10,001 masses in as many layers, merged into blocks
    let t = cellc::topology::Topology {
        masses: n + 1,
        left: (0..n).collect(),
        right: (1..=n).collect(),
    };
    let svg = draw::draw_topology(&t, &draw::CellStyle::plain(n), "series", "").to_svg();
    assert!(svg.len() < 100_000, "{} bytes", svg.len());
    assert!(
        svg.contains("10001 masses") || svg.contains("layers 1–"),
        "blocks"
    );
}
