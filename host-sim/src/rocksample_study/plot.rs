//! Hand-written SVG of the study: for each map, time per step and reward (± 95 % CI) against
//! the observation dimension, SHM and CONT on the same axes. No plotting dependency.

use super::Row;
use std::fmt::Write as _;

const PANEL_W: f64 = 380.0;
const PANEL_H: f64 = 250.0;
const MARGIN_L: f64 = 62.0;
const MARGIN_R: f64 = 16.0;
const MARGIN_T: f64 = 30.0;
const MARGIN_B: f64 = 42.0;
const SHM_COLOR: &str = "#1f77b4";
const CONT_COLOR: &str = "#d62728";

/// Round tick spacing for a range of width `span` with about `n` ticks.
fn tick_step(span: f64, n: f64) -> f64 {
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return 1.0;
    }
    let raw = span / n;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

struct Series<'a> {
    name: &'a str,
    color: &'a str,
    /// Dashed line (the CPU-time series).
    dashed: bool,
    /// (x, y, y_err)
    points: Vec<(f64, f64, f64)>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[allow(clippy::too_many_arguments)]
fn panel(
    out: &mut String,
    x0: f64,
    y0: f64,
    title: &str,
    ylabel: &str,
    series: &[Series<'_>],
    from_zero: bool,
) {
    let all = series.iter().flat_map(|s| s.points.iter());
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y, e) in all {
        xmin = xmin.min(x);
        xmax = xmax.max(x);
        ymin = ymin.min(y - e);
        ymax = ymax.max(y + e);
    }
    if xmin > xmax {
        return;
    }
    if from_zero {
        ymin = ymin.min(0.0);
    }
    if (ymax - ymin).abs() < 1e-9 {
        ymax = ymin + 1.0;
    }
    let pad = 0.06 * (ymax - ymin);
    let (ymin, ymax) = (
        if from_zero && ymin >= 0.0 {
            0.0
        } else {
            ymin - pad
        },
        ymax + pad,
    );
    let (xmin, xmax) = (0.0f64.min(xmin), xmax + 2.0);
    let pw = PANEL_W - MARGIN_L - MARGIN_R;
    let ph = PANEL_H - MARGIN_T - MARGIN_B;
    let sx = |x: f64| x0 + MARGIN_L + (x - xmin) / (xmax - xmin) * pw;
    let sy = |y: f64| y0 + MARGIN_T + (ymax - y) / (ymax - ymin) * ph;
    let _ = writeln!(
        out,
        r##"<rect x="{:.1}" y="{:.1}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="#444"/>"##,
        x0 + MARGIN_L,
        y0 + MARGIN_T
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="13" text-anchor="middle" font-weight="bold">{}</text>"#,
        x0 + MARGIN_L + pw / 2.0,
        y0 + 18.0,
        esc(title)
    );
    // Y ticks.
    let step = tick_step(ymax - ymin, 5.0);
    let mut t = (ymin / step).ceil() * step;
    while t <= ymax + 1e-9 {
        let y = sy(t);
        let _ = writeln!(
            out,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{}</text>"##,
            x0 + MARGIN_L,
            x0 + MARGIN_L + pw,
            x0 + MARGIN_L - 4.0,
            y + 3.5,
            trim_num(t)
        );
        t += step;
    }
    // X ticks at the dimensions.
    let mut xs: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    for &x in &xs {
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" font-size="10" text-anchor="middle">{}</text>"#,
            sx(x),
            y0 + MARGIN_T + ph + 14.0,
            trim_num(x)
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">observation dimension d</text>"#,
        x0 + MARGIN_L + pw / 2.0,
        y0 + PANEL_H - 10.0
    );
    let (lx, ly) = (x0 + 14.0, y0 + MARGIN_T + ph / 2.0);
    let _ = writeln!(
        out,
        r#"<text x="{lx:.1}" y="{ly:.1}" font-size="11" text-anchor="middle" transform="rotate(-90 {lx:.1} {ly:.1})">{}</text>"#,
        esc(ylabel)
    );
    for (k, s) in series.iter().enumerate() {
        let pts: Vec<String> = s
            .points
            .iter()
            .map(|&(x, y, _)| format!("{:.1},{:.1}", sx(x), sy(y)))
            .collect();
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2"{}/>"#,
            pts.join(" "),
            s.color,
            if s.dashed {
                r#" stroke-dasharray="5,3""#
            } else {
                ""
            }
        );
        for &(x, y, e) in &s.points {
            if e > 0.0 {
                let _ = writeln!(
                    out,
                    r#"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="{3}" stroke-width="1"/>"#,
                    sx(x),
                    sy(y - e),
                    sy(y + e),
                    s.color
                );
            }
            let _ = writeln!(
                out,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{}"/>"#,
                sx(x),
                sy(y),
                s.color
            );
        }
        // Legend.
        let lx = x0 + MARGIN_L + 8.0;
        let ly = y0 + MARGIN_T + 12.0 + 14.0 * k as f64;
        let _ = writeln!(
            out,
            r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{}" stroke-width="2"{}/><text x="{:.1}" y="{:.1}" font-size="10">{}</text>"#,
            lx + 16.0,
            s.color,
            if s.dashed {
                r#" stroke-dasharray="5,3""#
            } else {
                ""
            },
            lx + 20.0,
            ly + 3.5,
            esc(s.name)
        );
    }
}

fn trim_num(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// The SVG document: one row of two panels (time, reward) per map present in `rows`.
pub fn svg(rows: &[Row]) -> String {
    let mut maps: Vec<(&str, usize)> = Vec::new();
    for r in rows {
        if !maps.iter().any(|(m, _)| *m == r.map) {
            maps.push((&r.map, r.rocks));
        }
    }
    let width = 2.0 * PANEL_W;
    let height = PANEL_H * maps.len().max(1) as f64 + 30.0;
    let mut out = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif">"#
    );
    out.push('\n');
    let _ = writeln!(
        out,
        r#"<rect width="100%" height="100%" fill="white"/><text x="{:.1}" y="18" font-size="14" text-anchor="middle">Extended RockSample: SHM vs continuous POMCPOW (CONT)</text>"#,
        width / 2.0
    );
    for (k, (map, rocks)) in maps.iter().enumerate() {
        let mut rs: Vec<&Row> = rows.iter().filter(|r| r.map == *map).collect();
        rs.sort_by_key(|r| r.dim);
        let mut time = vec![
            Series {
                name: "SHM, wall-clock",
                color: SHM_COLOR,
                dashed: false,
                points: rs
                    .iter()
                    .map(|r| (r.dim as f64, r.shm.ms_per_step, 0.0))
                    .collect(),
            },
            Series {
                name: "CONT (POMCPOW), wall-clock",
                color: CONT_COLOR,
                dashed: false,
                points: rs
                    .iter()
                    .map(|r| (r.dim as f64, r.cont.ms_per_step, 0.0))
                    .collect(),
            },
        ];
        if rs
            .iter()
            .all(|r| r.shm.cpu_ms_per_step > 0.0 && r.cont.cpu_ms_per_step > 0.0)
        {
            time.push(Series {
                name: "SHM, thread CPU",
                color: SHM_COLOR,
                dashed: true,
                points: rs
                    .iter()
                    .map(|r| (r.dim as f64, r.shm.cpu_ms_per_step, 0.0))
                    .collect(),
            });
            time.push(Series {
                name: "CONT, thread CPU",
                color: CONT_COLOR,
                dashed: true,
                points: rs
                    .iter()
                    .map(|r| (r.dim as f64, r.cont.cpu_ms_per_step, 0.0))
                    .collect(),
            });
        }
        let reward = [
            Series {
                name: "SHM",
                color: SHM_COLOR,
                dashed: false,
                points: rs
                    .iter()
                    .map(|r| (r.dim as f64, r.shm.reward.mean, r.shm.reward.ci95))
                    .collect(),
            },
            Series {
                name: "CONT (POMCPOW)",
                color: CONT_COLOR,
                dashed: false,
                points: rs
                    .iter()
                    .map(|r| (r.dim as f64, r.cont.reward.mean, r.cont.reward.ci95))
                    .collect(),
            },
        ];
        let y0 = 30.0 + PANEL_H * k as f64;
        panel(
            &mut out,
            0.0,
            y0,
            &format!("{map}, {rocks} rocks: time per step"),
            "ms / step",
            &time,
            true,
        );
        panel(
            &mut out,
            PANEL_W,
            y0,
            &format!("{map}, {rocks} rocks: discounted reward"),
            "reward (± 95% CI)",
            &reward,
            false,
        );
    }
    out.push_str("</svg>\n");
    out
}
