//! The sweep's figure (plotters, SVG backend; shared pieces in `crate::figure`).

use super::report::SweepReport;
use crate::cuprite::svg::PLANNER_COLOURS;
use crate::figure::{
    decimals, err, error_bars, font, legend, markers, padded, render, tick_label, title,
    LegendItem, Marker, CAPTION_SIZE, LABEL_SIZE, TICK_SIZE,
};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Markers by planner index (with the colours, every planner differs in two ways).
const MARKERS: [Marker; 6] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
];
/// Horizontal offset between neighbouring planners' points, in log2 f, so that CI bars of
/// one level sit side by side instead of on top of each other.
pub(super) const DODGE: f64 = 0.06;
const W: u32 = 1000;
const H: u32 = 900;
const REF: RGBColor = RGBColor(120, 120, 120);

/// The x range in log2 f: the levels with room for the dodged points.
fn x_range(xs: &[f64]) -> (f64, f64) {
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() {
        (lo - 0.5, hi + 0.5)
    } else {
        (-0.5, 0.5)
    }
}

/// The sensor sweep: every planner's realised IG (mean ± 95 % CI, dodged) against the SNR
/// divisor f on a log2 axis (top), and SHM ÷ best non-oracle baseline (bottom, filled where
/// the paired t-test gives p < 0.05). The paper's pSPIEL IG, parity and the paper's 2.5× are
/// drawn as dashed references when they fall inside the data's range, and named as off the
/// axis otherwise (the axes are fitted to the data, not to the references). The paper-matched
/// level is ringed.
pub fn svg(r: &SweepReport) -> String {
    let xs: Vec<f64> = r
        .levels
        .iter()
        .map(|l| l.divisor.max(1e-9).log2())
        .collect();
    let (x0, x1) = x_range(&xs);
    let names: Vec<String> = r
        .levels
        .first()
        .map(|l| l.planners.iter().map(|p| p.planner.clone()).collect())
        .unwrap_or_default();
    let m = names.len().max(1) as f64;
    let dx = |k: usize| (k as f64 - (m - 1.0) / 2.0) * DODGE;
    let (ig_lo, ig_hi) = r
        .levels
        .iter()
        .flat_map(|l| l.planners.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.ig.mean - p.ig.ci95), b.max(p.ig.mean + p.ig.ci95))
        });
    let (y0, y1) = padded(ig_lo, ig_hi);
    let ratios: Vec<f64> = r.levels.iter().map(|l| l.ratio_to_best_baseline).collect();
    let (r0, r1) = padded(
        ratios.iter().copied().fold(1.0, f64::min),
        ratios.iter().copied().fold(1.0, f64::max),
    );
    let title_text = format!(
        "Cuprite: realised IG against sensor SNR ÷ f ({} trials, seed {})",
        r.trials, r.seed
    );
    render(W, H, |root| {
        title(root, &title_text)?;
        let (_, rest) = root.split_vertically(48);
        let (leg, rest) = rest.split_vertically(66);
        let (top, bottom) = rest.split_vertically(500);
        let mut items: Vec<LegendItem> = names
            .iter()
            .enumerate()
            .map(|(k, n)| LegendItem {
                dashed: n.contains("oracle"),
                ..LegendItem::new(n.clone(), PLANNER_COLOURS[k % 6], MARKERS[k % 6])
            })
            .collect();
        items.push(LegendItem {
            dashed: true,
            ..LegendItem::new("paper pSPIEL IG (top), parity (bottom)", REF, Marker::Line)
        });
        legend(&leg.margin(0, 0, 40, 0), &items, 4)?;
        let fmt_f = |v: &f64| tick_label(2f64.powf(*v));
        let keys: Vec<f64> = (x0.ceil() as i64..=x1.floor() as i64)
            .map(|k| k as f64)
            .collect();
        let nx = keys.len().max(1);

        // Top: IG.
        let paper = r.paper_pspiel_ig;
        let paper_in = (y0..=y1).contains(&paper);
        let caption = if paper_in {
            "realised IG, mean ± 95 % CI (ringed: the paper-matched level)".to_string()
        } else {
            format!("realised IG, mean ± 95 % CI (ringed: paper-matched; paper pSPIEL {paper:.3}: off the axis)")
        };
        let mut c = ChartBuilder::on(&top)
            .caption(caption, font(CAPTION_SIZE))
            .margin(12)
            .margin_right(30)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        c.configure_mesh()
            .x_labels(nx)
            .y_labels(8)
            .x_label_formatter(&fmt_f)
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(LABEL_SIZE))
            .y_desc("realised IG (nats)")
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(err)?;
        if paper_in {
            c.draw_series([DashedPathElement::new(
                vec![(x0, paper), (x1, paper)],
                6,
                4,
                REF.stroke_width(2),
            )])
            .map_err(err)?;
        }
        for (k, name) in names.iter().enumerate() {
            let col = PLANNER_COLOURS[k % 6];
            let pts: Vec<(f64, f64, f64)> = r
                .levels
                .iter()
                .zip(&xs)
                .filter_map(|(l, &x)| {
                    let p = l.planners.iter().find(|p| &p.planner == name)?;
                    Some((x + dx(k), p.ig.mean, p.ig.ci95))
                })
                .collect();
            let line: Vec<(f64, f64)> = pts.iter().map(|&(x, y, _)| (x, y)).collect();
            if name.contains("oracle") {
                c.draw_series(DashedLineSeries::new(line, 6, 4, col.stroke_width(2)))
                    .map_err(err)?;
            } else {
                c.draw_series(LineSeries::new(line, col.stroke_width(2)))
                    .map_err(err)?;
            }
            let bars: Vec<(f64, f64, f64)> =
                pts.iter().map(|&(x, y, e)| (x, y - e, y + e)).collect();
            error_bars(&mut c, &bars, col)?;
            let at: Vec<(f64, f64)> = pts.iter().map(|&(x, y, _)| (x, y)).collect();
            markers(&mut c, &at, MARKERS[k % 6], 5, col.filled())?;
        }
        let matched = r.paper_matched.and_then(|i| r.levels.get(i).zip(xs.get(i)));
        if let Some((l, &x)) = matched {
            let k = names.iter().position(|n| n == "pSPIEL").unwrap_or(0);
            c.draw_series([Circle::new(
                (x + dx(k), l.ig("pSPIEL")),
                11,
                BLACK.stroke_width(2),
            )])
            .map_err(err)?;
        }

        // Bottom: the ratio.
        let target_in = (r0..=r1).contains(&2.5);
        let caption = format!(
            "SHM ÷ best non-oracle baseline (filled: paired p < 0.05){}",
            if target_in {
                ""
            } else {
                "; paper 2.5×: off the axis"
            }
        );
        let mut c = ChartBuilder::on(&bottom)
            .caption(caption, font(CAPTION_SIZE))
            .margin(12)
            .margin_right(30)
            .x_label_area_size(60)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, r0..r1)
            .map_err(err)?;
        c.configure_mesh()
            .x_labels(nx)
            .y_labels(6)
            .x_label_formatter(&fmt_f)
            .y_label_formatter(&|v| format!("{v:.d$}×", d = decimals(r0, r1, 6)))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(LABEL_SIZE))
            .x_desc("SNR divisor f (SNR = 150/f VNIR, 50/f SWIR)")
            .y_desc("SHM ÷ best baseline")
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(err)?;
        for v in [1.0, 2.5].into_iter().filter(|v| (r0..=r1).contains(v)) {
            c.draw_series([DashedPathElement::new(
                vec![(x0, v), (x1, v)],
                6,
                4,
                REF.stroke_width(2),
            )])
            .map_err(err)?;
        }
        let shm = PLANNER_COLOURS[3];
        let line: Vec<(f64, f64)> = xs.iter().copied().zip(ratios.iter().copied()).collect();
        c.draw_series(LineSeries::new(line, shm.stroke_width(2)))
            .map_err(err)?;
        let (sig, not): (Vec<_>, Vec<_>) = r
            .levels
            .iter()
            .zip(&xs)
            .partition(|(l, _)| l.p_shm_vs_best_baseline < 0.05);
        let at = |v: Vec<(&super::Level, &f64)>| -> Vec<(f64, f64)> {
            v.into_iter()
                .map(|(l, &x)| (x, l.ratio_to_best_baseline))
                .collect()
        };
        markers(&mut c, &at(sig), Marker::Circle, 6, shm.filled())?;
        let open = at(not);
        markers(&mut c, &open, Marker::Circle, 6, WHITE.filled())?;
        markers(&mut c, &open, Marker::Circle, 6, shm.stroke_width(2))?;
        if let Some((l, &x)) = matched {
            c.draw_series([Circle::new(
                (x, l.ratio_to_best_baseline),
                11,
                BLACK.stroke_width(2),
            )])
            .map_err(err)?;
        }
        Ok(())
    })
}

#[cfg(test)]
#[path = "figure_tests.rs"]
mod tests;
