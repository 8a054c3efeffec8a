//! Plots of a design space: the static properties of many topologies (a sweep of
//! `enumerate --analyze`, or the CSV it wrote) as max force against travel and stiffness
//! against travel, coloured by MCLU (or by the similarity distance to a chosen array, when
//! the run measured one: a `distance` column), with the Pareto front of (max force, travel), both
//! maximised, marked; the points a filter kept highlighted among all analysed; and the
//! thesis's Fig. 33 arrays labelled when they are in the set.
//!
//! Above [`DENSITY_LIMIT`] points a plot shows density instead of one mark per point: a
//! fixed grid of bins, each shaded by how many points fall in it and coloured by the MCLU
//! most of them have, so the file size does not grow with the number of points.

use std::path::{Path, PathBuf};

use cellc::topology::{canon, Fingerprint};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Above this many points, plots are binned.
pub const DENSITY_LIMIT: usize = 50_000;
/// Bins of a density plot, across and up.
const BINS: (usize, usize) = (150, 100);

/// The columns a design plot needs.
pub const NEEDED: [&str; 5] = ["fingerprint", "max_force", "travel", "stiffness", "mclu"];

/// One analysed topology.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignPoint {
    pub max_force: f64,
    pub travel: f64,
    pub stiffness: f64,
    pub mclu: u32,
    /// The similarity distance to a chosen array, when the run measured one: the plots are
    /// then coloured by it instead of by MCLU.
    pub distance: Option<u32>,
    /// Kept by the run's filter (every point, when there was none).
    pub kept: bool,
    /// Which of the thesis's Fig. 33 arrays it is (index into [`FIG33`]).
    pub fig33: Option<u8>,
}

/// The points of a run, and whether a filter chose some of them.
#[derive(Clone, Debug, Default)]
pub struct Design {
    pub points: Vec<DesignPoint>,
    pub filtered: bool,
}

/// The thesis's Fig. 33 arrays (forced unit springs; `examples/analysis.cell`).
pub const FIG33: [(&str, &str); 5] = [
    ("A", "[# | F ; 4 | #]"),
    ("B", "[# | 1 | 1 | 1 | 1 ; 1 | 1 | 1 | 1 | #]"),
    ("C", "[# | 3 | 3 ; 2 | 2 | #]"),
    ("D", "[# | 7 | 1 ; 3 | 1 | #]"),
    ("E", "[# | 3 | F | F ; 2 | 4 | 4 | #]"),
];

/// Recognises the Fig. 33 arrays up to renumbering (their canonical certificates).
pub struct Fig33 {
    certs: Vec<(usize, canon::Certificate)>,
}

impl Default for Fig33 {
    fn default() -> Self {
        Self::new()
    }
}

impl Fig33 {
    pub fn new() -> Fig33 {
        let certs = FIG33
            .iter()
            .map(|(_, text)| {
                let (_, r) = cellc::fingerprint_str("<fig33>", text);
                let t = r.expect("the Fig. 33 fingerprints are valid").to_topology();
                (t.cells(), canon::certificate(&t))
            })
            .collect();
        Fig33 { certs }
    }

    /// Whether fingerprint text (its back row summed, without parsing) has as many cells as
    /// some Fig. 33 array.
    pub fn cells_may_match(&self, text: &str) -> bool {
        let Some((_, back)) = text.split_once(';') else {
            return false;
        };
        let cells: usize = back
            .split(|c: char| !c.is_ascii_digit())
            .filter_map(|d| d.parse::<usize>().ok())
            .sum();
        self.certs.iter().any(|(c, _)| *c == cells)
    }

    /// Whether a topology of `cells` cells can be a Fig. 33 array.
    pub fn has_cells(&self, cells: usize) -> bool {
        self.certs.iter().any(|(c, _)| *c == cells)
    }

    /// Which Fig. 33 array `fp` is, if any.
    pub fn which(&self, fp: &Fingerprint) -> Option<u8> {
        let cells = fp.cells();
        if !self.certs.iter().any(|(c, _)| *c == cells) {
            return None;
        }
        let cert = canon::certificate(&fp.to_topology());
        self.certs
            .iter()
            .position(|(c, k)| *c == cells && *k == cert)
            .map(|i| i as u8)
    }
}

/// Indices of the points on the Pareto front of (max force, travel), both maximised: no
/// other point is at least as good in both and better in one. Values within a relative
/// 1e-9 of each other count as equal (sweeps compute the same travel with rounding noise).
/// Sorted by travel.
pub fn pareto(points: &[DesignPoint]) -> Vec<usize> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300);
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].max_force.is_finite() && points[i].travel.is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        let (p, q) = (&points[a], &points[b]);
        q.max_force
            .total_cmp(&p.max_force)
            .then(q.travel.total_cmp(&p.travel))
            .then(a.cmp(&b))
    });
    let mut front: Vec<usize> = Vec::new();
    let mut best = f64::NEG_INFINITY;
    let mut last: Option<(f64, f64)> = None;
    let mut k = 0;
    while k < idx.len() {
        // a run of (nearly) equal max forces: only its largest travel can be on the front
        let f = points[idx[k]].max_force;
        let mut end = k;
        while end < idx.len() && close(points[idx[end]].max_force, f) {
            end += 1;
        }
        let run = &idx[k..end];
        let top = run
            .iter()
            .map(|&i| points[i].travel)
            .fold(f64::NEG_INFINITY, f64::max);
        if best == f64::NEG_INFINITY || (top > best && !close(top, best)) {
            best = top;
            last = Some((f, top));
            front.extend(
                run.iter()
                    .copied()
                    .filter(|&i| close(points[i].travel, top)),
            );
        } else if let Some((lf, lt)) = last {
            // the same values as a front point: not dominated either
            front.extend(
                run.iter()
                    .copied()
                    .filter(|&i| close(points[i].max_force, lf) && close(points[i].travel, lt)),
            );
        }
        k = end;
    }
    front.sort_by(|&a, &b| {
        points[a]
            .travel
            .total_cmp(&points[b].travel)
            .then(a.cmp(&b))
    });
    front
}

/// Why a design CSV cannot be read or its plots drawn. `Display` gives the message
/// `cellc plot-design` and `cellc enumerate --plot` print.
#[derive(Debug)]
pub enum DesignError {
    /// The CSV's header cannot be read.
    Header { source: String, error: csv::Error },
    /// Columns a plot needs are missing; the header there is.
    MissingColumns {
        source: String,
        missing: Vec<String>,
        header: Vec<String>,
    },
    /// A record cannot be read.
    Record { source: String, error: csv::Error },
    /// A value a plot needs is not a finite number (`line` from 1, the header's).
    NotANumber {
        source: String,
        line: usize,
        value: String,
        column: String,
    },
    /// The design has no points.
    NoPoints,
    /// plotters could not draw (its message).
    Plot(String),
    /// The folder for the plots cannot be made, or a plot cannot be written (the one
    /// output rule: `cellarray::files::write`).
    Write(cellarray::files::WriteError),
}

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignError::Header { source, error } => {
                write!(f, "{source}: cannot read the header: {error}")
            }
            DesignError::MissingColumns {
                source,
                missing,
                header,
            } => write!(
                f,
                "{source}: the design CSV has no column{} {}; a plot needs the columns {} (as \
                 `cellc enumerate N --analyze` writes them); its header is `{}`",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", "),
                NEEDED.join(", "),
                header.join(",")
            ),
            DesignError::Record { source, error } => write!(f, "{source}: {error}"),
            DesignError::NotANumber {
                source,
                line,
                value,
                column,
            } => write!(
                f,
                "{source}:{line}: `{value}` in column {column} is not a finite number"
            ),
            DesignError::NoPoints => f.write_str("there are no points to plot"),
            DesignError::Plot(message) => f.write_str(message),
            DesignError::Write(error) => error.fmt(f),
        }
    }
}

impl std::error::Error for DesignError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DesignError::Header { error, .. } | DesignError::Record { error, .. } => Some(error),
            DesignError::Write(error) => Some(error),
            _ => None,
        }
    }
}

/// Whether a CSV row (the header, the row's values) is highlighted.
pub type Keep<'a> = &'a dyn Fn(&[String], &[f64]) -> bool;

/// Read a design CSV (`enumerate --analyze` output). `keep` gets the header and a row's
/// values (NaN where a value is not a number) and tells whether the row is highlighted.
pub fn read_csv(
    reader: impl std::io::Read,
    source: &str,
    keep: Option<Keep<'_>>,
) -> Result<Design, DesignError> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(reader);
    let header: Vec<String> = r
        .headers()
        .map_err(|error| DesignError::Header {
            source: source.to_string(),
            error,
        })?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    let missing: Vec<String> = NEEDED
        .iter()
        .filter(|c| !header.iter().any(|h| h == *c))
        .map(|c| c.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(DesignError::MissingColumns {
            source: source.to_string(),
            missing,
            header,
        });
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap_or(0);
    let (cf, cm, ct, cs, cu) = (
        col("fingerprint"),
        col("max_force"),
        col("travel"),
        col("stiffness"),
        col("mclu"),
    );
    let cd = header.iter().position(|h| h == "distance");
    let fig = Fig33::new();
    let mut d = Design {
        points: Vec::new(),
        filtered: keep.is_some(),
    };
    let mut values = vec![f64::NAN; header.len()];
    let mut rec = csv::StringRecord::new();
    let mut line = 1usize;
    loop {
        match r.read_record(&mut rec) {
            Ok(false) => break,
            Ok(true) => {}
            Err(error) => {
                return Err(DesignError::Record {
                    source: source.to_string(),
                    error,
                })
            }
        }
        line += 1;
        for (k, v) in values.iter_mut().enumerate() {
            *v = rec
                .get(k)
                .and_then(|s| s.trim().parse().ok())
                .unwrap_or(f64::NAN);
        }
        let num = |c: usize, name: &str| -> Result<f64, DesignError> {
            let v = values[c];
            if v.is_finite() {
                Ok(v)
            } else {
                Err(DesignError::NotANumber {
                    source: source.to_string(),
                    line,
                    value: rec.get(c).unwrap_or("").to_string(),
                    column: name.to_string(),
                })
            }
        };
        let (mf, tr, st, mc) = (
            num(cm, "max_force")?,
            num(ct, "travel")?,
            num(cs, "stiffness")?,
            num(cu, "mclu")?,
        );
        let fp_text = rec.get(cf).unwrap_or("");
        let mut fig33 = None;
        // only parse the fingerprint of rows with as many cells as a Fig. 33 array
        if fig.cells_may_match(fp_text) {
            let (_, fp) = cellc::fingerprint_str("<csv>", fp_text);
            if let Ok(fp) = fp {
                fig33 = fig.which(&fp);
            }
        }
        d.points.push(DesignPoint {
            max_force: mf,
            travel: tr,
            stiffness: st,
            mclu: mc.max(0.0) as u32,
            distance: cd
                .map(|c| values[c])
                .filter(|v| v.is_finite() && *v >= 0.0)
                .map(|v| v as u32),
            kept: keep.is_none_or(|k| k(&header, &values)),
            fig33,
        });
    }
    Ok(d)
}

/// The colour of an MCLU value.
fn mclu_color(m: u32) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    C[(m.saturating_sub(1) as usize) % C.len()]
}

/// What the marks are coloured by: the similarity distance when every point has one, else
/// MCLU. Keys run from `first` to `last`.
#[derive(Clone, Copy)]
struct Colouring {
    distance: bool,
    first: u32,
    last: u32,
}

impl Colouring {
    fn of(d: &Design) -> Colouring {
        let distance = !d.points.is_empty() && d.points.iter().all(|p| p.distance.is_some());
        let last = d
            .points
            .iter()
            .map(|p| Colouring::key_of(p, distance))
            .max();
        Colouring {
            distance,
            first: u32::from(!distance),
            last: last.unwrap_or(1),
        }
    }

    fn key_of(p: &DesignPoint, distance: bool) -> u32 {
        if distance {
            p.distance.unwrap_or(0)
        } else {
            p.mclu
        }
    }

    fn key(&self, p: &DesignPoint) -> u32 {
        Colouring::key_of(p, self.distance)
    }

    /// MCLU's eight colours; a distance on a ramp from dark violet (0) to yellow (the
    /// largest), through teal.
    fn color(&self, k: u32) -> RGBColor {
        if !self.distance {
            return mclu_color(k);
        }
        let t = if self.last == 0 {
            0.0
        } else {
            f64::from(k) / f64::from(self.last)
        };
        let stops = [
            (68.0, 1.0, 84.0),
            (33.0, 145.0, 140.0),
            (253.0, 231.0, 37.0),
        ];
        let (a, b, u) = if t < 0.5 {
            (stops[0], stops[1], t * 2.0)
        } else {
            (stops[1], stops[2], t * 2.0 - 1.0)
        };
        let mix = |x: f64, y: f64| (x + (y - x) * u).round() as u8;
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }

    fn label(&self, k: u32) -> String {
        if self.distance {
            format!("distance {k}")
        } else {
            format!("MCLU {k}")
        }
    }
}

/// Which two properties a plot shows.
#[derive(Clone, Copy)]
enum Axes {
    ForceTravel,
    StiffnessTravel,
}

fn xy(p: &DesignPoint, a: Axes) -> (f64, f64) {
    match a {
        Axes::ForceTravel => (p.travel, p.max_force),
        Axes::StiffnessTravel => (p.travel, p.stiffness),
    }
}

/// Write `force_travel.svg` and `stiffness_travel.svg` into `dir` (made when its parent
/// exists); gives their paths.
pub fn plot(d: &Design, title: &str, dir: &Path) -> Result<Vec<PathBuf>, DesignError> {
    cellarray::files::ensure_output_dir(dir).map_err(DesignError::Write)?;
    let mut out = Vec::new();
    for (name, axes) in [
        ("force_travel.svg", Axes::ForceTravel),
        ("stiffness_travel.svg", Axes::StiffnessTravel),
    ] {
        let svg = plot_svg(d, title, axes)?;
        let path = dir.join(name);
        cellarray::files::write_whole(&path, svg.as_bytes()).map_err(DesignError::Write)?;
        out.push(path);
    }
    Ok(out)
}

/// The max force–travel plot as SVG text (for the report).
pub fn force_travel_svg(d: &Design, title: &str) -> Result<String, DesignError> {
    plot_svg(d, title, Axes::ForceTravel)
}

/// The plot's chart: SVG, travel across and max force or stiffness up.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The plot's ranges (x0, x1, y0, y1): the finite points' extent, 5 % added on each side.
fn plot_ranges(d: &Design, axes: Axes) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &d.points {
        let (x, y) = xy(p, axes);
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let pad = |a: f64, b: f64| ((b - a) * 0.05).max(1e-9 * a.abs().max(1.0));
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    (x0 - px, x1 + px, y0 - py, y1 + py)
}

/// A plotters error as a design error.
fn plot_error(x: &dyn std::fmt::Display) -> DesignError {
    DesignError::Plot(x.to_string())
}

/// The points binned: per bin a rectangle shaded by its count and coloured by the MCLU most
/// of its kept points have (grey when none is kept).
fn draw_density(
    chart: &mut Chart,
    d: &Design,
    axes: Axes,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Result<(), DesignError> {
    let e = plot_error;
    let grey = RGBColor(190, 190, 190);
    let (bx, by) = BINS;
    // per bin: count, kept count, and counts per colour key (MCLU capped at 8 colours)
    let c = Colouring::of(d);
    let keys = if c.distance { c.last as usize + 1 } else { 9 };
    let mut count = vec![0u32; bx * by];
    let mut kept = vec![0u32; bx * by];
    let mut per = vec![vec![0u32; keys]; bx * by];
    for p in &d.points {
        let (x, y) = xy(p, axes);
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let i = (((x - x0) / (x1 - x0) * bx as f64) as usize).min(bx - 1);
        let j = (((y - y0) / (y1 - y0) * by as f64) as usize).min(by - 1);
        let k = j * bx + i;
        count[k] += 1;
        if p.kept {
            kept[k] += 1;
            per[k][(c.key(p) as usize).min(keys - 1)] += 1;
        }
    }
    let top = count.iter().copied().max().unwrap_or(1).max(1) as f64;
    let mut rects = Vec::new();
    for j in 0..by {
        for i in 0..bx {
            let k = j * bx + i;
            if count[k] == 0 {
                continue;
            }
            let shade = 0.25 + 0.75 * ((count[k] as f64).ln_1p() / top.ln_1p());
            let color = if kept[k] > 0 {
                let m = (0..keys)
                    .max_by_key(|&m| (per[k][m], std::cmp::Reverse(m)))
                    .unwrap_or(1);
                c.color(m as u32)
            } else {
                grey
            };
            let (ax, ay) = (
                x0 + (x1 - x0) * i as f64 / bx as f64,
                y0 + (y1 - y0) * j as f64 / by as f64,
            );
            rects.push(Rectangle::new(
                [
                    (ax, ay),
                    (ax + (x1 - x0) / bx as f64, ay + (y1 - y0) / by as f64),
                ],
                color.mix(shade).filled(),
            ));
        }
    }
    chart.draw_series(rects).map_err(|x| e(&x))?;
    Ok(())
}

/// One mark per point: those a filter dropped grey, the kept ones by MCLU, each in the
/// legend; `origin` is where the legend-only grey mark goes.
fn draw_marks(
    chart: &mut Chart,
    d: &Design,
    axes: Axes,
    max_mclu: u32,
    origin: (f64, f64),
) -> Result<(), DesignError> {
    let e = plot_error;
    let grey = RGBColor(190, 190, 190);
    if d.filtered {
        chart
            .draw_series(
                d.points
                    .iter()
                    .filter(|p| !p.kept)
                    .map(|p| Circle::new(xy(p, axes), 3, grey.filled())),
            )
            .map_err(|x| e(&x))?;
    }
    let colouring = Colouring::of(d);
    for m in colouring.first
        ..=colouring
            .last
            .max(max_mclu * u32::from(!colouring.distance))
    {
        if !d.points.iter().any(|p| p.kept && colouring.key(p) == m) {
            continue;
        }
        let c = colouring.color(m);
        let s = chart
            .draw_series(
                d.points
                    .iter()
                    .filter(|p| p.kept && colouring.key(p) == m)
                    .map(|p| Circle::new(xy(p, axes), 3, c.mix(0.8).filled())),
            )
            .map_err(|x| e(&x))?;
        s.label(colouring.label(m))
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
    }
    if d.filtered {
        chart
            .draw_series(std::iter::once(Circle::new(origin, 0, grey.filled())))
            .map_err(|x| e(&x))?
            .label("not kept by --where")
            .legend(move |(x, y)| Circle::new((x, y), 4, grey.filled()));
    }
    Ok(())
}

/// The density plot's legend: one entry per MCLU (up to 8) some kept point has, drawn as
/// an invisible mark at `origin`.
fn draw_density_legend(
    chart: &mut Chart,
    d: &Design,
    max_mclu: u32,
    origin: (f64, f64),
) -> Result<(), DesignError> {
    let e = plot_error;
    let colouring = Colouring::of(d);
    let last = if colouring.distance {
        colouring.last
    } else {
        max_mclu.min(8)
    };
    for m in colouring.first..=last {
        if !d.points.iter().any(|p| p.kept && colouring.key(p) == m) {
            continue;
        }
        let c = colouring.color(m);
        chart
            .draw_series(std::iter::once(Circle::new(origin, 0, c.filled())))
            .map_err(|x| e(&x))?
            .label(format!("{} (most in bin)", colouring.label(m)))
            .legend(move |(x, y)| Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], c.filled()));
    }
    Ok(())
}

/// The Pareto front of (max force, travel) as a line through circled marks, topologies
/// with the same values one mark.
fn draw_pareto(chart: &mut Chart, d: &Design, axes: Axes) -> Result<(), DesignError> {
    let e = plot_error;
    let front = pareto(&d.points);
    let mut pts: Vec<(f64, f64)> = front.iter().map(|&i| xy(&d.points[i], axes)).collect();
    // topologies with the same values are one mark
    pts.dedup_by(|a, b| {
        (a.0 - b.0).abs() <= 1e-9 * a.0.abs().max(1e-300)
            && (a.1 - b.1).abs() <= 1e-9 * a.1.abs().max(1e-300)
    });
    chart
        .draw_series(LineSeries::new(pts.clone(), BLACK.stroke_width(1)))
        .map_err(|x| e(&x))?
        .label(format!(
            "Pareto front ({} topologies, {} distinct)",
            front.len(),
            pts.len()
        ))
        .legend(|(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], BLACK));
    chart
        .draw_series(
            pts.iter()
                .map(|&p| Circle::new(p, 5, BLACK.stroke_width(1))),
        )
        .map_err(|x| e(&x))?;
    Ok(())
}

/// The Fig. 33 arrays among the points, each boxed and labelled once.
fn draw_fig33(chart: &mut Chart, d: &Design, axes: Axes) -> Result<(), DesignError> {
    let e = plot_error;
    let mut seen = [false; 5];
    for p in &d.points {
        if let Some(k) = p.fig33 {
            if std::mem::replace(&mut seen[k as usize], true) {
                continue;
            }
            let at = xy(p, axes);
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(at)
                        + Rectangle::new([(-5, -5), (5, 5)], BLACK.stroke_width(2))
                        + Text::new(
                            format!("Fig. 33 {}", FIG33[k as usize].0),
                            (7, -14),
                            ("sans-serif", 13),
                        ),
                ))
                .map_err(|x| e(&x))?;
        }
    }
    Ok(())
}

fn plot_svg(d: &Design, title: &str, axes: Axes) -> Result<String, DesignError> {
    let e = plot_error;
    if d.points.is_empty() {
        return Err(DesignError::NoPoints);
    }
    let (x0, x1, y0, y1) = plot_ranges(d, axes);
    let ylabel = match axes {
        Axes::ForceTravel => "max force",
        Axes::StiffnessTravel => "stiffness",
    };
    let max_mclu = d.points.iter().map(|p| p.mclu).max().unwrap_or(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let density = d.points.len() > DENSITY_LIMIT;
        let caption = format!(
            "{title}: {ylabel} against travel ({} topologies{}{})",
            d.points.len(),
            if d.filtered {
                format!(", {} kept", d.points.iter().filter(|p| p.kept).count())
            } else {
                String::new()
            },
            if density { ", binned" } else { "" }
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("travel (against max force / 2)")
            .y_desc(ylabel)
            .draw()
            .map_err(|x| e(&x))?;
        if density {
            draw_density(&mut chart, d, axes, (x0, x1, y0, y1))?;
            draw_density_legend(&mut chart, d, max_mclu, (x0, y0))?;
        } else {
            draw_marks(&mut chart, d, axes, max_mclu, (x0, y0))?;
        }
        if let Axes::ForceTravel = axes {
            draw_pareto(&mut chart, d, axes)?;
        }
        // the Fig. 33 arrays, labelled
        draw_fig33(&mut chart, d, axes)?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(f: f64, t: f64) -> DesignPoint {
        DesignPoint {
            max_force: f,
            travel: t,
            stiffness: 1.0,
            mclu: 1,
            distance: None,
            kept: true,
            fig33: None,
        }
    }

    /// The front against the definition: a point is on it iff no other point dominates it.
    #[test]
    fn pareto_front_is_the_non_dominated_points() {
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 33) % 20) as f64
        };
        for _ in 0..30 {
            let pts: Vec<DesignPoint> = (0..60).map(|_| pt(rnd(), rnd())).collect();
            let mut front = pareto(&pts);
            front.sort();
            let brute: Vec<usize> = (0..pts.len())
                .filter(|&i| {
                    !pts.iter().any(|q| {
                        q.max_force >= pts[i].max_force
                            && q.travel >= pts[i].travel
                            && (q.max_force > pts[i].max_force || q.travel > pts[i].travel)
                    })
                })
                .collect();
            assert_eq!(front, brute);
        }
    }

    #[test]
    fn fig33_arrays_are_recognised_renumbered() {
        let f = Fig33::new();
        let (_, fp) = cellc::fingerprint_str("t", "[# | 3 | 1 ; 2 | 1 | #]");
        assert_eq!(f.which(&fp.unwrap()), None);
        // D with its layers' masses given in another order is still D; its mirror is not
        let (_, fp) = cellc::fingerprint_str("t", "[# | 7 | 1 ; 3 | 1 | #]");
        assert_eq!(f.which(&fp.unwrap()), Some(3));
        let (_, fp) = cellc::fingerprint_str("t", "[# | 1 | 7 ; 1 | 3 | #]");
        assert_eq!(f.which(&fp.unwrap()), None);
    }
}
