//! The design report: one self-contained HTML page for a model (pictures inline as data
//! URIs, no script or style from elsewhere, so it opens without a network): its drawing, the
//! state-space sizes and the sparsity pattern of A, the static, stochastic and robustness
//! properties with their plots (for a nonlinear model, why they are absent and its
//! linearisation at the initial state instead), a step response, and beside each number the
//! `cellc` command that reproduces it.
//!
//! Each property is an element with `data-key` (the key of `cellc analyze --format json`)
//! and `data-value` (the number in full), its text the number to six significant digits. A
//! small inline script marks on the root element how many of the page's images rendered
//! (`data-images-rendered="k/n"`), which the browser test reads.

use std::fmt::Write as _;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{SparseModel, StateSpace};
use cellc::ir::Module;
use plotters::prelude::*;

use crate::pictures::draw::{self, esc, DrawError, SystemOptions};
use crate::studies::analysis::{analyze_array, resolve, Report};

/// Why the report cannot be built. `Display` gives the message `cellc report` prints.
#[derive(Clone, Debug, PartialEq)]
pub enum ReportError {
    /// The model cannot be drawn.
    Draw(DrawError),
    /// The model cannot be stamped.
    Stamp(cellc::stamp::StampError),
    /// A plot has no finite point.
    NothingToPlot,
    /// plotters could not draw (its message).
    Plot(String),
}

impl std::fmt::Display for ReportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReportError::Draw(e) => write!(f, "{e}"),
            ReportError::Stamp(e) => write!(f, "{e}"),
            ReportError::NothingToPlot => f.write_str("nothing to plot"),
            ReportError::Plot(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for ReportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReportError::Draw(e) => Some(e),
            _ => None,
        }
    }
}

/// What the report is of, and how to say where it came from.
pub struct ReportOptions {
    /// The file as the commands should name it.
    pub file: String,
    pub model: String,
    /// The step response: its length (s) and step (s).
    pub t_end: f64,
    pub dt: f64,
    pub open: Vec<String>,
}

/// Base64 (standard alphabet, padded).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn img(svg: &str, alt: &str) -> String {
    format!(
        "<img alt=\"{}\" src=\"data:image/svg+xml;base64,{}\">",
        esc(alt),
        base64(svg.as_bytes())
    )
}

/// A number to six significant digits.
pub fn six(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&e) {
        format!("{v:.5e}")
    } else {
        let d = (5 - e).max(0) as usize;
        format!("{v:.d$}")
    }
}

fn cmd(c: &str) -> String {
    format!("<pre class=\"cmd\">$ {}</pre>", esc(c))
}

fn quote(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "._/-".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The sparsity pattern of a matrix as SVG: one square per entry, or bins when large.
pub fn sparsity_svg(m: &cellc::stamp::Sparse, title: &str) -> String {
    let (r, c) = (m.rows.max(1), m.cols.max(1));
    let bins = 240usize;
    let (br, bc) = (r.min(bins), c.min(bins));
    let cell = (360.0f64 / br.max(bc) as f64).clamp(1.0, 24.0);
    let (w, h) = (bc as f64 * cell + 20.0, br as f64 * cell + 40.0);
    let mut hit = vec![false; br * bc];
    for &(i, j, v) in &m.entries {
        if v != 0.0 {
            hit[(i * br / r) * bc + j * bc / c] = true;
        }
    }
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\
         <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/><text x=\"10\" y=\"16\">{}</text>\
         <rect x=\"10\" y=\"30\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888\"/>",
        esc(title),
        bc as f64 * cell,
        br as f64 * cell
    );
    for i in 0..br {
        for j in 0..bc {
            if hit[i * bc + j] {
                let _ = write!(
                    s,
                    "<rect x=\"{}\" y=\"{}\" width=\"{cell}\" height=\"{cell}\" fill=\"#124\"/>",
                    10.0 + j as f64 * cell,
                    30.0 + i as f64 * cell
                );
            }
        }
    }
    s.push_str("</svg>");
    s
}

fn line_plot(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<String, ReportError> {
    let e = |x: &dyn std::fmt::Display| ReportError::Plot(x.to_string());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, pts) in series {
        for &(x, y) in pts {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        return Err(ReportError::NothingToPlot);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-9 * y0.abs().max(1.0));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .draw()
            .map_err(|x| e(&x))?;
        for (k, (name, pts)) in series.iter().enumerate() {
            let c = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x - 8, y), (x + 8, y)], c.stroke_width(2))
                });
        }
        if series.len() > 1 || !series.iter().all(|s| s.0.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// One property row: its label, JSON key and value.
fn prop(s: &mut String, label: &str, key: &str, v: f64) {
    let _ = writeln!(
        s,
        "<tr><td>{}</td><td class=\"num\" data-key=\"{key}\" data-value=\"{v}\">{}</td></tr>",
        esc(label),
        six(v)
    );
}

/// One number as a table cell, keyed by its path in `cellc analyze --format json`.
fn cell(key: &str, v: f64) -> String {
    format!(
        "<td class=\"num\" data-key=\"{key}\" data-value=\"{v}\">{}</td>",
        six(v)
    )
}

/// An integer property row.
fn prop_int(s: &mut String, label: &str, key: &str, v: usize) {
    let _ = writeln!(
        s,
        "<tr><td>{}</td><td class=\"num\" data-key=\"{key}\" data-value=\"{v}\">{v}</td></tr>",
        esc(label)
    );
}

/// The state-space section of `ss` (sizes, nonzeros, the pattern of A).
fn state_space_section(s: &mut String, ss: &StateSpace, what: &str) {
    let _ = writeln!(
        s,
        "<table><tr><th></th><th>size</th><th>nonzeros</th></tr>\
         <tr><td>states</td><td class=\"num\" data-key=\"states\" data-value=\"{}\">{}</td><td></td></tr>\
         <tr><td>inputs</td><td class=\"num\" data-key=\"inputs\" data-value=\"{}\">{}</td><td></td></tr>\
         <tr><td>outputs</td><td class=\"num\" data-key=\"outputs\" data-value=\"{}\">{}</td><td></td></tr>",
        ss.states.len(),
        ss.states.len(),
        ss.inputs.len(),
        ss.inputs.len(),
        ss.outputs.len(),
        ss.outputs.len()
    );
    for (name, m) in [("A", &ss.a), ("B", &ss.b), ("C", &ss.c), ("D", &ss.d)] {
        let _ = writeln!(
            s,
            "<tr><td>{name}</td><td>{}×{}</td><td class=\"num\" data-key=\"nnz_{name}\" data-value=\"{}\">{}</td></tr>",
            m.rows,
            m.cols,
            m.nnz(),
            m.nnz()
        );
    }
    s.push_str("</table>\n");
    if !ss.nonlinear.is_empty() {
        let _ = writeln!(
            s,
            "<p>{} cell{} with nonlinear remainders (not part of the matrices).</p>",
            ss.nonlinear.instances.len(),
            if ss.nonlinear.instances.len() == 1 {
                ""
            } else {
                "s"
            }
        );
    }
    s.push_str(&img(
        &sparsity_svg(
            &ss.a,
            &format!(
                "sparsity of {what} ({}×{}, {} nonzeros)",
                ss.a.rows,
                ss.a.cols,
                ss.a.nnz()
            ),
        ),
        &format!("sparsity of {what}"),
    ));
}

/// The report page.
pub fn build(module: &Module, o: &ReportOptions) -> Result<String, ReportError> {
    let name = &o.model;
    let file = quote(&o.file);
    let model_q = quote(name);
    let pic = draw::draw_model(
        module,
        name,
        &SystemOptions {
            open: o.open.clone(),
            ..SystemOptions::default()
        },
    )
    .map_err(ReportError::Draw)?;
    let ss = cellc::stamp::stamp(module, name).map_err(ReportError::Stamp)?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\" data-images-rendered=\"\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n\
         <title>{t}: design report</title>\n<style>\n\
         body {{ font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }}\n\
         table {{ border-collapse: collapse; margin: 0.5em 0; }} td, th {{ border: 1px solid #ccc; padding: 3px 8px; }}\n\
         td.num {{ text-align: right; font-family: monospace; }} pre.cmd {{ background: #f4f4f4; padding: 6px; overflow-x: auto; }}\n\
         img {{ max-width: 100%; border: 1px solid #eee; margin: 0.5em 0; }} .note {{ color: #a00; }}\n\
         </style>\n</head>\n<body>\n<h1>{t}</h1>\n<p>Model <code>{t}</code> of <code>{f}</code>, by cellc {v}.</p>",
        t = esc(name),
        f = esc(&o.file),
        v = env!("CARGO_PKG_VERSION")
    );
    // drawing
    s.push_str("<h2>Drawing</h2>\n");
    s.push_str(&img(&pic.to_svg(), &format!("drawing of {name}")));
    s.push_str(&cmd(&format!(
        "cellc draw {file} --model {model_q} --out {}.svg",
        name
    )));
    // state space
    s.push_str("<h2>State space</h2>\n");
    state_space_section(&mut s, &ss, "A");
    s.push_str(&cmd(&format!(
        "cellc matrices {file} --model {model_q} --format json"
    )));
    // properties
    s.push_str("<h2>Static, stochastic and robustness properties</h2>\n");
    let analysed = resolve(module.clone(), name).and_then(|(m, n)| analyze_array(&m, &n));
    match analysed {
        Ok(r) => properties(&mut s, &r, &file, &model_q)?,
        Err(e) => {
            let _ = writeln!(
                s,
                "<p class=\"note\" id=\"no-properties\">Not computed: {}</p>",
                esc(&e.to_string())
            );
            if !ss.nonlinear.is_empty() {
                let u = vec![0.0; ss.inputs.len()];
                let lin = ss.linearize(0.0, &ss.x0, &u);
                s.push_str("<h3>Linearisation at the initial state (inputs 0, t = 0)</h3>\n");
                state_space_section(&mut s, &lin, "the linearised A");
                s.push_str(&cmd(&format!(
                    "cellc linearize {file} --model {model_q} --format json"
                )));
            }
        }
    }
    // step response
    s.push_str("<h2>Step response</h2>\n");
    step_response(&mut s, &ss, o, &file, &model_q);
    s.push_str(
        "<script>\nwindow.addEventListener('load', function () {\n  var imgs = Array.prototype.slice.call(document.images);\n  \
         var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;\n  \
         document.documentElement.setAttribute('data-images-rendered', ok + '/' + imgs.length);\n});\n</script>\n</body>\n</html>\n",
    );
    Ok(s)
}

fn properties(s: &mut String, r: &Report, file: &str, model: &str) -> Result<(), ReportError> {
    let p = &r.props;
    let rb = &r.robustness;
    s.push_str("<table><tr><th>property</th><th>value</th></tr>\n");
    prop(s, "stiffness", "stiffness", p.stiffness);
    prop(s, "max force", "max_force", p.max_force);
    prop(
        s,
        "free displacement",
        "free_displacement",
        p.free_displacement,
    );
    prop(s, "travel (load max force / 2)", "travel", p.travel);
    prop(s, "tension at rest", "offset", p.offset);
    prop(
        s,
        "RAF (required actuator force)",
        "required_actuator_force",
        r.raf_rad.0,
    );
    prop(
        s,
        "RAD (required actuator displacement)",
        "required_actuator_displacement",
        r.raf_rad.1,
    );
    prop_int(s, "MCLU", "mclu", rb.mclu);
    prop_int(s, "critical cell", "critical_cell", rb.critical_cell + 1);
    prop(
        s,
        "critical cell loss",
        "critical_cell_loss",
        rb.critical_cell_loss,
    );
    s.push_str("</table>\n");
    // robustness: the worst forces with k cells broken
    if !rb.wfff.is_empty() {
        s.push_str(
            "<h3>Worst first failures</h3>\n<table><tr><th>cells broken</th><th>which</th>\
             <th>max force</th><th>loss</th><th>stiffness</th></tr>\n",
        );
        for (i, w) in rb.wfff.iter().enumerate() {
            let cells: Vec<String> = w.broken.iter().map(|c| (c + 1).to_string()).collect();
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td>{}{}</td>{}{}{}</tr>",
                w.k,
                cells.join(", "),
                if w.exact { "" } else { " (heuristic)" },
                cell(&format!("wfff.{i}.max_force"), w.max_force),
                cell(&format!("wfff.{i}.loss"), w.loss),
                cell(&format!("wfff.{i}.stiffness"), w.stiffness),
            );
        }
        s.push_str("</table>\n");
    }
    // stochastic: every control on with probability p
    s.push_str(
        "<h3>Broadcast control</h3>\n<table><tr><th>p</th><th>mean tension</th><th>variance</th>\
         <th>mean / max force</th><th>variance / max force²</th></tr>\n",
    );
    for (i, b) in r.broadcast.iter().enumerate() {
        let _ = writeln!(
            s,
            "<tr><td>{}</td>{}{}{}{}</tr>",
            b.p,
            cell(&format!("broadcast.{i}.mean"), b.mean),
            cell(&format!("broadcast.{i}.variance"), b.variance),
            cell(&format!("broadcast.{i}.mean_normalized"), b.mean_normalized),
            cell(
                &format!("broadcast.{i}.variance_normalized"),
                b.variance_normalized
            ),
        );
    }
    s.push_str("</table>\n");
    s.push_str(&cmd(&format!(
        "cellc analyze {file} --model {model} --format json"
    )));
    // variance against p, recruitment
    let maxf = p.max_force;
    let curve: Vec<(f64, f64)> = (0..=100)
        .map(|i| {
            let q = i as f64 / 100.0;
            let (_, v) = cellarray::analysis::stochastic::moments(&p.sensitivity, 0.0, q);
            (q, v / (maxf * maxf))
        })
        .collect();
    s.push_str(&img(
        &line_plot(
            "broadcast variance",
            "input probability p",
            "variance / max_force²",
            &[(String::new(), curve)],
        )?,
        "broadcast variance",
    ));
    let mut stairs = Vec::new();
    for st in &r.recruitment {
        let x = st.level as f64;
        if let Some(&(_, y)) = stairs.last() {
            stairs.push((x, y));
        }
        stairs.push((x, st.tension));
    }
    s.push_str(&img(
        &line_plot(
            "recruitment",
            "command level (groups on)",
            "tension",
            &[(String::new(), stairs)],
        )?,
        "recruitment",
    ));
    s.push_str(&cmd(&format!(
        "cellc analyze {file} --model {model} --format text --plot plots/"
    )));
    Ok(())
}

fn step_response(s: &mut String, ss: &StateSpace, o: &ReportOptions, file: &str, model: &str) {
    if ss.outputs.is_empty() {
        s.push_str("<p class=\"note\">The model has no outputs to plot.</p>\n");
        return;
    }
    let controls = ss.n_controls.min(ss.inputs.len());
    let first = ss.inputs.len() - controls;
    let step = Signal::parse("step(0, 1)").ok();
    let signals: Vec<Option<Signal>> = (0..ss.inputs.len())
        .map(|i| if i >= first { step.clone() } else { None })
        .collect();
    let mut rt = SparseModel::new(ss);
    let mut drive = Drive { signals };
    let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); ss.outputs.len()];
    let every = ((o.t_end / o.dt) as usize / 1000).max(1);
    let r = simulate(
        &mut rt,
        &mut drive,
        Method::Trapezoid { dt: o.dt },
        o.t_end,
        every,
        &mut |t, _x, y| {
            for (k, v) in y.iter().enumerate() {
                series[k].push((t, *v));
            }
        },
        &mut |_| {},
    );
    let _ = writeln!(
        s,
        "<p>Every control input ({}) steps from 0 to 1 at t = 0; {} s by the trapezoidal rule, step {} s.</p>",
        esc(&ss.inputs[first..].join(", ")),
        o.t_end,
        o.dt
    );
    match r {
        Ok(_) => {
            let named: Vec<(String, Vec<(f64, f64)>)> =
                ss.outputs.iter().cloned().zip(series).collect();
            match line_plot(
                &format!("{}: step response", ss.model),
                "t (s)",
                "outputs",
                &named,
            ) {
                Ok(svg) => s.push_str(&img(&svg, "step response")),
                Err(e) => {
                    let _ = writeln!(s, "<p class=\"note\">No plot: {}</p>", esc(&e.to_string()));
                }
            }
        }
        Err(e) => {
            let _ = writeln!(
                s,
                "<p class=\"note\">The run failed: {}</p>",
                esc(&format!("{e:?}"))
            );
        }
    }
    s.push_str(&cmd(&format!(
        "cellc simulate {file} --model {model} --t-end {} --dt {} --method trapezoid --all-inputs 'step(0, 1)' --plot step.svg",
        o.t_end, o.dt
    )));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_examples() {
        for (a, b) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(a.as_bytes()), b);
        }
    }

    #[test]
    fn six_significant_digits() {
        assert_eq!(six(1.0), "1.00000");
        assert_eq!(six(1234.5678), "1234.57");
        assert_eq!(six(0.000123456789), "0.000123457");
        assert_eq!(six(2.5e-7), "2.50000e-7");
        assert_eq!(six(0.0), "0");
    }
}
