//! The study's figures other than the sweep's: the LDA confusion heatmap and the path map
//! (plotters, SVG backend; shared pieces in `crate::figure`).

use crate::figure::{
    bold, err, font, legend, render, title, Area, Drawn, LegendItem, Marker, LABEL_SIZE, TICK_SIZE,
};
use plotters::prelude::*;
use plotters::style::text_anchor;
use shm_scenarios::cuprite::{CHLORITE, CLASS_NAMES, GOAL, GRID, START};
use shm_scenarios::grid::Cell;

/// Mineral colours, in class order (ColorBrewer Set2: lighter than the planners' Set1, so a
/// path drawn across a rock stays visible).
pub const MINERAL_COLOURS: [RGBColor; 5] = [
    RGBColor(0x66, 0xc2, 0xa5),
    RGBColor(0xfc, 0x8d, 0x62),
    RGBColor(0x8d, 0xa0, 0xcb),
    RGBColor(0xe7, 0x8a, 0xc3),
    RGBColor(0xe5, 0xc4, 0x94),
];
/// Planner colours, in table order (ColorBrewer Set1 and a grey).
pub const PLANNER_COLOURS: [RGBColor; 6] = [
    RGBColor(0xe4, 0x1a, 0x1c),
    RGBColor(0x37, 0x7e, 0xb8),
    RGBColor(0x4d, 0xaf, 0x4a),
    RGBColor(0x98, 0x4e, 0xa3),
    RGBColor(0xff, 0x7f, 0x00),
    RGBColor(0x55, 0x55, 0x55),
];
/// Side of a grid cell, metres (the scenario's 10 × 10 cells of 100 m, `scenarios/src/cuprite`).
pub const CELL_METRES: f64 = 100.0;

/// A row-normalised confusion matrix as a heatmap (white → dark blue), values printed in cells,
/// true class down the side, predicted class along the bottom.
pub fn heatmap(m: &[Vec<f64>], names: &[&str], title_text: &str) -> String {
    let n = m.len().max(1);
    let cell = 118u32;
    let (left, bottom, top) = (170u32, 64u32, 60u32);
    let (w, h) = (left + cell * n as u32 + 30, top + cell * n as u32 + bottom);
    render(w, h, |root| {
        title(root, title_text)?;
        let name = |i: usize| names.get(i).copied().unwrap_or("?").to_string();
        let body = root.margin(top, 0, 0, 30);
        let mut c = ChartBuilder::on(&body)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(-0.5..n as f64 - 0.5, -0.5..n as f64 - 0.5)
            .map_err(err)?;
        // Cell (row i, column j) is centred at (j, n - 1 - i): the ticks fall on the centres.
        let at = |v: f64| v.round().clamp(0.0, (n - 1) as f64) as usize;
        let xf = |v: &f64| name(at(*v));
        let yf = |v: &f64| name(n - 1 - at(*v));
        c.configure_mesh()
            .disable_mesh()
            .x_labels(n)
            .y_labels(n)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .x_label_style(font(TICK_SIZE))
            .y_label_style(font(TICK_SIZE))
            .axis_desc_style(font(LABEL_SIZE))
            .x_desc("predicted class")
            .y_desc("true class")
            .draw()
            .map_err(err)?;
        for (i, row) in m.iter().enumerate() {
            let y = (n - 1 - i) as f64;
            for (j, &v) in row.iter().enumerate() {
                let v = v.clamp(0.0, 1.0);
                let fill = RGBColor(
                    (255.0 * (1.0 - 0.85 * v)) as u8,
                    (255.0 * (1.0 - 0.7 * v)) as u8,
                    (255.0 * (1.0 - 0.3 * v)) as u8,
                );
                let x = j as f64;
                let corners = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
                c.draw_series([
                    Rectangle::new(corners, fill.filled()),
                    Rectangle::new(corners, RGBColor(150, 150, 150)),
                ])
                .map_err(err)?;
                let ink = if v > 0.55 { WHITE } else { BLACK };
                let style = font(LABEL_SIZE).color(&ink).pos(centre());
                c.draw_series([Text::new(format!("{v:.2}"), (x, y), style)])
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}

fn centre() -> text_anchor::Pos {
    text_anchor::Pos::new(text_anchor::HPos::Center, text_anchor::VPos::Center)
}

/// One planner's trajectory for the path figure.
#[derive(Clone, Debug)]
pub struct PathTrace {
    /// Planner name.
    pub name: String,
    /// Cells visited, in order (start first).
    pub cells: Vec<Cell>,
    /// Cells from which a sensing action was taken.
    pub senses: Vec<Cell>,
}

/// Map side, px (the plotting area is square: one cell is `MAP_PX / GRID` px).
const MAP_PX: u32 = 600;
/// Legend column width, px.
const LEGEND_PX: u32 = 330;

/// The grid with rocks coloured by mineral and every planner's path (each offset a little so
/// that shared stretches stay visible), sensing positions as squares, start and goal as large
/// labelled squares. Axes count grid cells (x east, y north); the scale bar and legend sit in a
/// column right of the map, so nothing covers the map.
pub fn paths(rocks: &[(Cell, usize)], traces: &[PathTrace], title_text: &str) -> String {
    let (left, bottom, top) = (64u32, 64u32, 60u32);
    let w = left + MAP_PX + 30 + LEGEND_PX;
    let h = top + MAP_PX + bottom + 10;
    render(w, h, |root| {
        title(root, title_text)?;
        let body = root.margin(top, 10, 0, 0);
        let (map, side) = body.split_horizontally(left + MAP_PX + 20);
        let g = f64::from(GRID);
        let mut c = ChartBuilder::on(&map)
            .margin_right(20)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(-0.5..g - 0.5, -0.5..g - 0.5)
            .map_err(err)?;
        c.configure_mesh()
            .disable_mesh()
            .x_labels(GRID as usize)
            .y_labels(GRID as usize)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .x_label_style(font(TICK_SIZE))
            .y_label_style(font(TICK_SIZE))
            .axis_desc_style(font(LABEL_SIZE))
            .x_desc("x (grid cell, east)")
            .y_desc("y (grid cell, north)")
            .draw()
            .map_err(err)?;
        let grey = RGBColor(205, 205, 205);
        c.draw_series((0..=GRID).flat_map(|i| {
            let p = f64::from(i) - 0.5;
            [
                PathElement::new(vec![(p, -0.5), (p, g - 0.5)], grey),
                PathElement::new(vec![(-0.5, p), (g - 0.5, p)], grey),
            ]
        }))
        .map_err(err)?;
        let px_per_cell = {
            let (a, b) = (c.backend_coord(&(0.0, 0.0)), c.backend_coord(&(1.0, 0.0)));
            b.0 - a.0
        };
        let r_px = (0.3 * f64::from(px_per_cell)) as i32;
        c.draw_series(rocks.iter().flat_map(|(cell, m)| {
            let col = MINERAL_COLOURS.get(*m).copied().unwrap_or(BLACK);
            let at = (f64::from(cell.x), f64::from(cell.y));
            // The target mineral gets a heavy ring: it must stand out from the planners' colours.
            let ring = if *m == CHLORITE { 4 } else { 1 };
            [
                Circle::new(at, r_px, col.filled()),
                Circle::new(at, r_px, RGBColor(40, 40, 40).stroke_width(ring)),
            ]
        }))
        .map_err(err)?;
        let n = traces.len().max(1) as f64;
        for (k, t) in traces.iter().enumerate() {
            let col = PLANNER_COLOURS[k % PLANNER_COLOURS.len()];
            let off = (k as f64 - (n - 1.0) / 2.0) * 0.07;
            let at = |c: &Cell| (f64::from(c.x) + off, f64::from(c.y) - off);
            c.draw_series([PathElement::new(
                t.cells.iter().map(at).collect::<Vec<_>>(),
                col.stroke_width(3),
            )])
            .map_err(err)?;
            c.draw_series(t.senses.iter().map(|s| {
                EmptyElement::at(at(s))
                    + Rectangle::new([(-4, -4), (4, 4)], col.filled())
                    + Rectangle::new([(-4, -4), (4, 4)], WHITE.stroke_width(1))
            }))
            .map_err(err)?;
        }
        // Start and goal last, over the paths' ends, so that they are never hidden.
        for (cell, label) in [(START, "S"), (GOAL, "G")] {
            let (x, y) = (f64::from(cell.x), f64::from(cell.y));
            let corners = [(x - 0.36, y - 0.36), (x + 0.36, y + 0.36)];
            c.draw_series([
                Rectangle::new(corners, WHITE.filled()),
                Rectangle::new(corners, BLACK.stroke_width(3)),
            ])
            .map_err(err)?;
            c.draw_series([Text::new(label, (x, y), bold(30.0).pos(centre()))])
                .map_err(err)?;
        }
        path_legend(&side, traces, px_per_cell)
    })
}

/// The path map's legend column: planners, minerals, markers and a 200 m scale bar.
fn path_legend(side: &Area<'_>, traces: &[PathTrace], px_per_cell: i32) -> Drawn {
    let mut items: Vec<LegendItem> = traces
        .iter()
        .enumerate()
        .map(|(k, t)| {
            LegendItem::new(
                t.name.clone(),
                PLANNER_COLOURS[k % PLANNER_COLOURS.len()],
                Marker::Square,
            )
        })
        .collect();
    items.extend(
        CLASS_NAMES
            .iter()
            .zip(MINERAL_COLOURS)
            .map(|(n, c)| LegendItem {
                label: if n == &CLASS_NAMES[CHLORITE] {
                    format!("rock: {n} (heavy ring)")
                } else {
                    format!("rock: {n}")
                },
                color: c,
                marker: Marker::Circle,
                line: false,
                dashed: false,
            }),
    );
    let rows = items.len() as i32;
    legend(side, &items, 1)?;
    let y = 28 * rows + 20;
    let hint = font(LABEL_SIZE).pos(text_anchor::Pos::new(
        text_anchor::HPos::Left,
        text_anchor::VPos::Center,
    ));
    side.draw(&Text::new(
        "squares on a path: sensing",
        (10, y),
        hint.clone(),
    ))
    .map_err(err)?;
    side.draw(&Text::new("S start, G goal", (10, y + 28), hint.clone()))
        .map_err(err)?;
    let cells = 2;
    let len = px_per_cell * cells;
    let yb = y + 72;
    side.draw(&PathElement::new(
        vec![(10, yb - 6), (10, yb), (10 + len, yb), (10 + len, yb - 6)],
        BLACK.stroke_width(3),
    ))
    .map_err(err)?;
    side.draw(&Text::new(
        format!("{:.0} m ({cells} cells)", CELL_METRES * f64::from(cells)),
        (20 + len, yb - 4),
        hint,
    ))
    .map_err(err)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::figure::parse::elements;

    fn trace() -> PathTrace {
        PathTrace {
            name: "A".into(),
            cells: vec![START, Cell::new(1, GRID - 1), Cell::new(1, GRID - 2)],
            senses: vec![Cell::new(1, GRID - 1)],
        }
    }

    #[test]
    fn path_map_has_cell_ticks_a_scale_bar_and_big_start_goal_markers() {
        let svg = paths(&[(Cell::new(3, 3), 0)], &[trace()], "t");
        let texts = elements(&svg, "text");
        for k in 0..GRID {
            let label = k.to_string();
            assert!(
                texts.iter().filter(|t| t.text == label).count() >= 2,
                "tick {k} on both axes"
            );
        }
        assert!(texts.iter().any(|t| t.text.starts_with("200 m")));
        let s = texts.iter().find(|t| t.text == "S").unwrap();
        assert!(s.num("font-size") >= 20.0);
        // Start and goal boxes: squares of most of a cell, with a heavy outline.
        let boxes = elements(&svg, "rect")
            .into_iter()
            .filter(|r| r.get("fill") == Some("none") && r.num("width") > 30.0)
            .count();
        assert!(boxes >= 2, "{boxes}");
    }

    #[test]
    fn legend_is_right_of_the_map() {
        let svg = paths(&[(Cell::new(9, 9), 1)], &[trace()], "t");
        let map_right = 64.0 + f64::from(MAP_PX) + 20.0;
        let legend = elements(&svg, "text")
            .into_iter()
            .find(|t| t.text.starts_with("rock: chlorite"))
            .unwrap();
        assert!(legend.num("x") > map_right);
        // Every rock and path point is left of it.
        for c in elements(&svg, "circle") {
            if c.num("r") > 8.0 {
                assert!(c.num("cx") + c.num("r") < map_right);
            }
        }
    }

    #[test]
    fn heatmap_prints_every_value_and_labels_both_axes() {
        let m = vec![vec![0.9, 0.1], vec![0.25, 0.75]];
        let svg = heatmap(&m, &["chlorite", "other"], "t");
        let texts: Vec<String> = elements(&svg, "text").into_iter().map(|t| t.text).collect();
        for v in [
            "0.90",
            "0.10",
            "0.25",
            "0.75",
            "true class",
            "predicted class",
        ] {
            assert!(texts.iter().any(|t| t == v), "{v}");
        }
        assert_eq!(texts.iter().filter(|t| *t == "chlorite").count(), 2);
    }
}
