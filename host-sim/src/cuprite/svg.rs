//! Hand-written SVG figures: the confusion heatmap and the path map, and the opening and
//! escaping every figure of the study shares (the sweep figure is in `sweep/figure.rs`).

use shm_scenarios::cuprite::{CLASS_NAMES, GRID};
use shm_scenarios::grid::Cell;
use std::fmt::Write as _;

/// Mineral colours, in class order.
pub const MINERAL_COLOURS: [&str; 5] = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#a6761d"];
/// Planner colours.
pub const PLANNER_COLOURS: [&str; 6] = [
    "#e41a1c", "#377eb8", "#4daf4a", "#984ea3", "#ff7f00", "#555555",
];

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The opening of a `w` × `h` figure: the `<svg>` element, a white background and `title`
/// centred at (`title_x`, `title_y`).
pub(super) fn begin(w: f64, h: f64, title_x: f64, title_y: f64, title: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{title_x}" y="{title_y}" font-size="14" text-anchor="middle">{}</text>"#,
        esc(title)
    );
    s
}

/// A row-normalised confusion matrix as a heatmap (white → dark blue), values printed in cells.
pub fn heatmap(m: &[Vec<f64>], names: &[&str], title: &str) -> String {
    let n = m.len();
    let cell = 70.0;
    let left = 130.0;
    let top = 60.0;
    let w = left + cell * n as f64 + 20.0;
    let h = top + cell * n as f64 + 110.0;
    let mut s = begin(w, h, w / 2.0, 24.0, title);
    for (i, row) in m.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            let v = v.clamp(0.0, 1.0);
            let r = (255.0 * (1.0 - 0.85 * v)) as u8;
            let g = (255.0 * (1.0 - 0.7 * v)) as u8;
            let b = (255.0 * (1.0 - 0.3 * v)) as u8;
            let x = left + cell * j as f64;
            let y = top + cell * i as f64;
            let _ = writeln!(
                s,
                r##"<rect x="{x}" y="{y}" width="{cell}" height="{cell}" fill="rgb({r},{g},{b})" stroke="#999"/>"##
            );
            let fill = if v > 0.55 { "white" } else { "black" };
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle" fill="{fill}">{v:.2}</text>"#,
                x + cell / 2.0,
                y + cell / 2.0 + 4.0
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="end">{}</text>"#,
            left - 6.0,
            top + cell * i as f64 + cell / 2.0 + 4.0,
            esc(names.get(i).copied().unwrap_or("?"))
        );
    }
    for j in 0..n {
        let x = left + cell * j as f64 + cell / 2.0;
        let y = top + cell * n as f64 + 10.0;
        let _ = writeln!(
            s,
            r#"<text x="{x}" y="{y}" text-anchor="end" transform="rotate(-40 {x} {y})">{}</text>"#,
            esc(names.get(j).copied().unwrap_or("?"))
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">predicted label (rows: true class)</text>"#,
        left + cell * n as f64 / 2.0,
        h - 10.0
    );
    s.push_str("</svg>\n");
    s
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

/// The grid with rocks coloured by mineral and every planner's path (slightly offset so
/// overlapping paths stay visible). y grows to the north (up).
pub fn paths(rocks: &[(Cell, usize)], traces: &[PathTrace], title: &str) -> String {
    let cell = 56.0;
    let margin = 40.0;
    let side = cell * f64::from(GRID);
    let legend = 190.0;
    let w = margin * 2.0 + side + legend;
    let h = margin * 2.0 + side + 20.0;
    let cx = |c: Cell| margin + cell * (f64::from(c.x) + 0.5);
    let cy = |c: Cell| margin + 20.0 + cell * (f64::from(GRID - 1 - c.y) + 0.5);
    let mut s = begin(w, h, margin + side / 2.0, 22.0, title);
    for i in 0..=GRID {
        let p = cell * f64::from(i);
        let _ = writeln!(
            s,
            r##"<line x1="{m}" y1="{a}" x2="{b}" y2="{a}" stroke="#ddd"/><line x1="{c}" y1="{t}" x2="{c}" y2="{bt}" stroke="#ddd"/>"##,
            m = margin,
            a = margin + 20.0 + p,
            b = margin + side,
            c = margin + p,
            t = margin + 20.0,
            bt = margin + 20.0 + side
        );
    }
    for (c, m) in rocks {
        let col = MINERAL_COLOURS.get(*m).copied().unwrap_or("#000");
        let _ = writeln!(
            s,
            r##"<circle cx="{}" cy="{}" r="{}" fill="{col}" stroke="#333"/>"##,
            cx(*c),
            cy(*c),
            cell * 0.3
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle" font-weight="bold">S</text><text x="{}" y="{}" text-anchor="middle" font-weight="bold">G</text>"#,
        cx(Cell::new(0, GRID - 1)),
        cy(Cell::new(0, GRID - 1)) + 4.0,
        cx(Cell::new(GRID - 1, 0)),
        cy(Cell::new(GRID - 1, 0)) + 4.0
    );
    let n = traces.len().max(1) as f64;
    for (k, t) in traces.iter().enumerate() {
        let col = PLANNER_COLOURS[k % PLANNER_COLOURS.len()];
        let off = (k as f64 - (n - 1.0) / 2.0) * 4.0;
        let pts: Vec<String> = t
            .cells
            .iter()
            .map(|&c| format!("{:.1},{:.1}", cx(c) + off, cy(c) + off))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{col}" stroke-width="2.5" stroke-opacity="0.8"/>"#,
            pts.join(" ")
        );
        for &c in &t.senses {
            let _ = writeln!(
                s,
                r#"<rect x="{}" y="{}" width="6" height="6" fill="{col}"/>"#,
                cx(c) + off - 3.0,
                cy(c) + off - 3.0
            );
        }
        let ly = margin + 30.0 + 18.0 * k as f64;
        let lx = margin * 1.5 + side;
        let _ = writeln!(
            s,
            r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{col}" stroke-width="3"/><text x="{}" y="{}">{}</text>"#,
            lx + 24.0,
            lx + 30.0,
            ly + 4.0,
            esc(&t.name)
        );
    }
    let base = margin + 50.0 + 18.0 * traces.len() as f64;
    for (m, name) in CLASS_NAMES.iter().enumerate() {
        let ly = base + 18.0 * m as f64;
        let lx = margin * 1.5 + side;
        let _ = writeln!(
            s,
            r##"<circle cx="{}" cy="{ly}" r="6" fill="{}" stroke="#333"/><text x="{}" y="{}">{name}</text>"##,
            lx + 12.0,
            MINERAL_COLOURS[m],
            lx + 30.0,
            ly + 4.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}">small squares: sensing</text>"#,
        margin * 1.5 + side,
        base + 18.0 * CLASS_NAMES.len() as f64 + 6.0
    );
    s.push_str("</svg>\n");
    s
}
