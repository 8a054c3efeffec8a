//! The picture of a fit ([`crate::control::fit`]): for every measured column a panel of the
//! measurements (dots) against the model at the fitted values (a line), over time, as SVG.

use plotters::prelude::*;

use crate::control::fit::FitResult;

/// The panels of `result`, one below the other, titled `title`.
pub fn fit_svg(result: &FitResult, title: &str) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let n = result.columns.len().max(1);
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (900, 60 + 300 * n as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(|x| e(&x))?;
        let panels = root.split_evenly((n, 1));
        let t = &result.t;
        let (t0, t1) = (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(1.0),
        );
        for (panel, c) in panels.iter().zip(&result.columns) {
            let all = c.measured.iter().chain(&c.fitted).filter(|v| v.is_finite());
            let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
            let (lo, hi) = if lo.is_finite() {
                (lo, hi)
            } else {
                (-1.0, 1.0)
            };
            let pad = ((hi - lo) * 0.05).max(1e-9 * lo.abs().max(1.0));
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("{} ({}): residual RMS {:.3e}", c.name, c.target, c.rms),
                    ("sans-serif", 16),
                )
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(70)
                .build_cartesian_2d(t0..t1.max(t0 + 1e-12), (lo - pad)..(hi + pad))
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(c.name.as_str())
                .draw()
                .map_err(|x| e(&x))?;
            let dots = t
                .iter()
                .zip(&c.measured)
                .map(|(&a, &b)| Circle::new((a, b), 2, BLUE.filled()));
            chart
                .draw_series(dots)
                .map_err(|x| e(&x))?
                .label("measured")
                .legend(|(x, y)| Circle::new((x, y), 3, BLUE.filled()));
            let line = LineSeries::new(
                t.iter().copied().zip(c.fitted.iter().copied()),
                RED.stroke_width(2),
            );
            chart
                .draw_series(line)
                .map_err(|x| e(&x))?
                .label("fitted")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x - 8, y), (x + 8, y)], RED.stroke_width(2))
                });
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
