//! The study's figure (plotters, SVG backend; shared pieces in `crate::figure`): for each map,
//! time per step and discounted reward (± 95 % CI) against the observation dimension, SHM and
//! CONT on the same axes.
//!
//! Time is the thread CPU time of the whole episode (planning and belief updates) per step,
//! not wall-clock: the studies run on a shared machine where wall-clock time per step was 5–10×
//! the CPU time and varied between runs. Only where a record has no CPU time (a kernel without
//! the thread CPU clock) does a map fall back to wall-clock planning time, and its
//! axis says so.

use super::Row;
use crate::figure::{
    err, error_bars, font, legend, markers, padded, render, tick_label, title, LegendItem, Marker,
    CAPTION_SIZE, LABEL_SIZE, TICK_SIZE,
};
use plotters::prelude::*;

const SHM_COLOR: RGBColor = RGBColor(0x1f, 0x77, 0xb4);
const CONT_COLOR: RGBColor = RGBColor(0xd6, 0x27, 0x28);
/// Figure width, px.
const W: u32 = 1000;
/// Height of one map's row of panels, px.
const ROW_H: u32 = 330;
/// Title and legend band at the top, px: no panel starts above it.
pub(crate) const HEAD_H: u32 = 96;
/// Horizontal offset of each planner from its dimension, in d: SHM left, CONT right, so the
/// two CI bars of one dimension never overlap.
pub(crate) const DODGE: f64 = 1.0;

/// One planner's points of one map: (d, y, CI half-width).
struct Series {
    color: RGBColor,
    marker: Marker,
    dx: f64,
    points: Vec<(f64, f64, f64)>,
}

/// The SVG document: one row of two panels (time, reward) per map present in `rows`.
pub fn svg(rows: &[Row]) -> String {
    let mut maps: Vec<(&str, usize)> = Vec::new();
    for r in rows {
        if !maps.iter().any(|(m, _)| *m == r.map) {
            maps.push((&r.map, r.rocks));
        }
    }
    let h = HEAD_H + ROW_H * maps.len().max(1) as u32;
    let trials = rows.first().map_or(0, |r| r.trials);
    render(W, h, |root| {
        title(
            root,
            &format!("Extended RockSample: SHM vs continuous POMCPOW (CONT), {trials} trials"),
        )?;
        let (head, body) = root.split_vertically(HEAD_H);
        let items = [
            LegendItem::new("SHM", SHM_COLOR, Marker::Circle),
            LegendItem::new("CONT (POMCPOW)", CONT_COLOR, Marker::Triangle),
        ];
        legend(&head.margin(50, 10, 330, 200), &items, 2)?;
        let panels = body.split_evenly((maps.len().max(1), 2));
        for (k, (map, rocks)) in maps.iter().enumerate() {
            let mut rs: Vec<&Row> = rows.iter().filter(|r| r.map == *map).collect();
            rs.sort_by_key(|r| r.dim);
            let cpu = rs
                .iter()
                .all(|r| r.shm.cpu_ms_per_step > 0.0 && r.cont.cpu_ms_per_step > 0.0);
            let time = |s: &super::PlannerSummary| {
                if cpu {
                    s.cpu_ms_per_step
                } else {
                    s.ms_per_step
                }
            };
            let series = |f: &dyn Fn(&Row) -> (f64, f64, f64)| -> [Series; 2] {
                let shm = Series {
                    color: SHM_COLOR,
                    marker: Marker::Circle,
                    dx: -DODGE,
                    points: rs.iter().map(|r| f(r)).collect(),
                };
                let cont = Series {
                    color: CONT_COLOR,
                    marker: Marker::Triangle,
                    dx: DODGE,
                    points: rs.iter().map(|r| f(&swap(r))).collect(),
                };
                [shm, cont]
            };
            let times = series(&|r| (r.dim as f64, time(&r.shm), 0.0));
            let rewards = series(&|r| (r.dim as f64, r.shm.reward.mean, r.shm.reward.ci95));
            let (ylabel, what) = if cpu {
                ("thread CPU ms / step", "thread CPU time per step")
            } else {
                (
                    "wall-clock ms / step (no CPU time recorded)",
                    "wall-clock planning time per step",
                )
            };
            panel(
                &panels[2 * k],
                &format!("{map}, {rocks} rocks: {what}"),
                ylabel,
                &times,
                true,
            )?;
            panel(
                &panels[2 * k + 1],
                &format!("{map}, {rocks} rocks: discounted reward"),
                "discounted reward (± 95 % CI)",
                &rewards,
                false,
            )?;
        }
        Ok(())
    })
}

/// The row with its planners swapped, so one accessor reads both.
fn swap(r: &Row) -> Row {
    Row {
        shm: r.cont.clone(),
        cont: r.shm.clone(),
        ..r.clone()
    }
}

/// One panel: both planners' points joined by lines, dodged, with capped CI bars where the
/// series has them; y from 0 when `from_zero` (times), else fitted to the bars.
fn panel(
    area: &crate::figure::Area<'_>,
    caption: &str,
    ylabel: &str,
    series: &[Series],
    from_zero: bool,
) -> crate::figure::Drawn {
    let all = || series.iter().flat_map(|s| s.points.iter());
    let lo = all().map(|p| p.1 - p.2).fold(f64::INFINITY, f64::min);
    let hi = all().map(|p| p.1 + p.2).fold(f64::NEG_INFINITY, f64::max);
    let xmax = all().map(|p| p.0).fold(0.0, f64::max);
    let (y0, y1) = if from_zero {
        (0.0, padded(0.0, hi).1)
    } else {
        padded(lo, hi)
    };
    let mut c = ChartBuilder::on(area)
        .caption(caption, font(CAPTION_SIZE))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(0.0..xmax + 5.0, y0..y1)
        .map_err(err)?;
    c.configure_mesh()
        .x_labels(7)
        .y_labels(6)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(LABEL_SIZE))
        .x_desc("observation dimension d")
        .y_desc(ylabel)
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(err)?;
    for s in series {
        let pts: Vec<(f64, f64, f64)> =
            s.points.iter().map(|&(x, y, e)| (x + s.dx, y, e)).collect();
        c.draw_series(LineSeries::new(
            pts.iter().map(|&(x, y, _)| (x, y)),
            s.color.stroke_width(2),
        ))
        .map_err(err)?;
        let bars: Vec<(f64, f64, f64)> = pts
            .iter()
            .filter(|p| p.2 > 0.0)
            .map(|&(x, y, e)| (x, y - e, y + e))
            .collect();
        error_bars(&mut c, &bars, s.color)?;
        let at: Vec<(f64, f64)> = pts.iter().map(|&(x, y, _)| (x, y)).collect();
        markers(&mut c, &at, s.marker, 5, s.color.filled())?;
    }
    Ok(())
}

#[cfg(test)]
#[path = "plot_tests.rs"]
mod tests;
