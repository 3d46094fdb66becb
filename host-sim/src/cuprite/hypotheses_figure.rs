//! The hypothesis study's figure: mean P(true h) through a mission, per planner, one panel per
//! world generator (plotters, SVG backend; shared pieces in `crate::figure`).

use super::hypotheses::Report;
use super::svg::PLANNER_COLOURS;
use crate::figure::{
    err, font, legend, markers, render, tick_label, title, LegendItem, Marker, CAPTION_SIZE,
    LABEL_SIZE, TICK_SIZE,
};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

const MARKERS: [Marker; 6] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
];
const W: u32 = 1000;
const H: u32 = 1000;
const REF: RGBColor = RGBColor(120, 120, 120);

/// Mean P(true h) after each step (steps past a mission's end carry its final value), for
/// every planner; SHM worlds on top, independent worlds below, the 0.95 line dashed.
pub fn svg(r: &Report) -> String {
    let title_text = format!(
        "Cuprite: P(true hypothesis) through a mission ({} trials per panel, seed {})",
        r.trials, r.seed
    );
    render(W, H, |root| {
        title(root, &title_text)?;
        let (_, rest) = root.split_vertically(48);
        let (leg, rest) = rest.split_vertically(96);
        let names: Vec<String> = r
            .sections
            .first()
            .map(|s| s.mean_p_true_path.iter().map(|(n, _)| n.clone()).collect())
            .unwrap_or_default();
        let mut items: Vec<LegendItem> = names
            .iter()
            .enumerate()
            .map(|(k, n)| LegendItem::new(n.clone(), PLANNER_COLOURS[k % 6], MARKERS[k % 6]))
            .collect();
        items.push(LegendItem {
            dashed: true,
            ..LegendItem::new("P = 0.95", REF, Marker::Line)
        });
        legend(&leg.margin(0, 0, 40, 0), &items, 3)?;
        let panels = rest.split_evenly((r.sections.len().max(1), 1));
        for (sec, area) in r.sections.iter().zip(panels.iter()) {
            let len = sec
                .mean_p_true_path
                .first()
                .map_or(1, |(_, v)| v.len().max(2));
            let x1 = (len - 1) as f64;
            let caption = match sec.worlds {
                super::hypotheses::Worlds::Shm => "worlds drawn from the SHM",
                super::hypotheses::Worlds::Independent => {
                    "worlds drawn independently (mis-specified)"
                }
            };
            let mut c = ChartBuilder::on(area)
                .caption(caption, font(CAPTION_SIZE))
                .margin(12)
                .margin_right(30)
                .x_label_area_size(50)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..x1, 0.4..1.0)
                .map_err(err)?;
            c.configure_mesh()
                .x_labels(10)
                .y_labels(7)
                .x_label_formatter(&|v| tick_label(*v))
                .y_label_formatter(&|v| tick_label(*v))
                .label_style(font(TICK_SIZE))
                .axis_desc_style(font(LABEL_SIZE))
                .x_desc("step")
                .y_desc("mean P(true h)")
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(225, 225, 225))
                .draw()
                .map_err(err)?;
            c.draw_series([DashedPathElement::new(
                vec![(0.0, 0.95), (x1, 0.95)],
                6,
                4,
                REF.stroke_width(2),
            )])
            .map_err(err)?;
            for (k, (_, path)) in sec.mean_p_true_path.iter().enumerate() {
                let col = PLANNER_COLOURS[k % 6];
                let pts: Vec<(f64, f64)> = path
                    .iter()
                    .enumerate()
                    .map(|(x, &y)| (x as f64, y))
                    .collect();
                c.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
                    .map_err(err)?;
                let every: Vec<(f64, f64)> = pts.iter().step_by(4).copied().collect();
                markers(&mut c, &every, MARKERS[k % 6], 5, col.filled())?;
            }
        }
        Ok(())
    })
}
