//! The plot of a similarity study (`studies::similarity`): per property, the mean absolute
//! difference of the pairs at each distance, as a share of the property's mean value, one
//! line per run (e.g. N = 7 and a sample at N = 10), with Spearman's ρ in the legend.

use plotters::prelude::*;

use crate::studies::similarity::{Study, PROPERTIES};

/// Four panels (max force, travel, stiffness, MCLU) as SVG text.
pub fn svg(runs: &[(&str, &Study)]) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let colours = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
    ];
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (960, 720)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root
            .titled(
                "Similarity distance against the difference of static properties",
                ("sans-serif", 20),
            )
            .map_err(|x| e(&x))?;
        let panels = root.split_evenly((2, 2));
        for (k, panel) in panels.iter().enumerate() {
            let max_d = runs
                .iter()
                .flat_map(|(_, s)| s.by_distance.iter().map(|a| a.distance))
                .max()
                .unwrap_or(1);
            let rel = |s: &Study, v: f64| v / s.mean_value[k].abs().max(1e-300);
            let max_y = runs
                .iter()
                .flat_map(|(_, s)| s.by_distance.iter().map(|a| rel(s, a.mean_difference[k])))
                .fold(0.0f64, f64::max)
                .max(1e-9);
            let mut chart = ChartBuilder::on(panel)
                .caption(PROPERTIES[k], ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(0f64..f64::from(max_d) + 0.5, 0f64..max_y * 1.1)
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_desc("distance")
                .y_desc("mean |difference| / mean")
                .draw()
                .map_err(|x| e(&x))?;
            for (i, (name, s)) in runs.iter().enumerate() {
                let c = colours[i % colours.len()];
                let pts: Vec<(f64, f64)> = s
                    .by_distance
                    .iter()
                    .map(|a| (f64::from(a.distance), rel(s, a.mean_difference[k])))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(format!("{name} (ρ = {:.2})", s.spearman[k]))
                    .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], c));
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(|x| e(&x))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(out)
}
