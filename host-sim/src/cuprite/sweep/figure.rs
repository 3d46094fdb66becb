//! The sweep's figure (hand-written SVG, with the study's shared opening).

use super::report::SweepReport;
use crate::cuprite::svg::{begin, esc, PLANNER_COLOURS};
use std::fmt::Write as _;

/// The sensor sweep: every planner's IG against the SNR divisor f (log axis, top), and
/// SHM ÷ best non-oracle baseline (bottom), with the paper's pSPIEL IG and 2.5× as dashed
/// references and the paper-matched level ringed.
pub fn svg(r: &SweepReport) -> String {
    let (w, left, right) = (760.0, 70.0, 190.0);
    let (top_y, top_h, bot_y, bot_h) = (50.0, 300.0, 410.0, 170.0);
    let h = bot_y + bot_h + 60.0;
    let pw = w - left - right;
    let xs: Vec<f64> = r
        .levels
        .iter()
        .map(|l| l.divisor.max(1e-9).log2())
        .collect();
    let (x0, x1) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let span = if x1 > x0 { x1 - x0 } else { 1.0 };
    let px = |x: f64| left + pw * (x - x0) / span;
    let ig_max = r
        .levels
        .iter()
        .flat_map(|l| l.planners.iter().map(|p| p.ig.mean + p.ig.ci95))
        .fold(r.paper_pspiel_ig, f64::max)
        .max(1e-9)
        * 1.05;
    let ratio_max = r
        .levels
        .iter()
        .map(|l| l.ratio_to_best_baseline)
        .fold(2.5, f64::max)
        * 1.1;
    let py = |v: f64| top_y + top_h * (1.0 - v / ig_max);
    let pr = |v: f64| bot_y + bot_h * (1.0 - v / ratio_max);
    let title = format!(
        "Cuprite: realised IG against sensor SNR ÷ f ({} trials, seed {})",
        r.trials, r.seed
    );
    let mut s = begin(w, h, left + pw / 2.0, 24.0, &title);
    for (y, hgt) in [(top_y, top_h), (bot_y, bot_h)] {
        let _ = writeln!(
            s,
            r##"<rect x="{left}" y="{y}" width="{pw}" height="{hgt}" fill="none" stroke="#333"/>"##
        );
    }
    for (l, &x) in r.levels.iter().zip(&xs) {
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            px(x),
            bot_y + bot_h + 16.0,
            l.divisor
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">SNR divisor f (SNR = 150/f VNIR, 50/f SWIR)</text>"#,
        left + pw / 2.0,
        bot_y + bot_h + 38.0
    );
    for k in 0..=4 {
        let v = ig_max * f64::from(k) / 4.0;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="end">{v:.2}</text>"#,
            left - 6.0,
            py(v) + 4.0
        );
        let v = ratio_max * f64::from(k) / 4.0;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="end">{v:.1}×</text>"#,
            left - 6.0,
            pr(v) + 4.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="18" y="{}" transform="rotate(-90 18 {})" text-anchor="middle">realised IG (nats)</text>"#,
        top_y + top_h / 2.0,
        top_y + top_h / 2.0
    );
    let _ = writeln!(
        s,
        r#"<text x="18" y="{}" transform="rotate(-90 18 {})" text-anchor="middle">SHM ÷ best baseline</text>"#,
        bot_y + bot_h / 2.0,
        bot_y + bot_h / 2.0
    );
    for (v, y) in [(r.paper_pspiel_ig, py(r.paper_pspiel_ig)), (2.5, pr(2.5))] {
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{y}" x2="{}" y2="{y}" stroke="#888" stroke-dasharray="5,4"/>"##,
            left + pw
        );
        let label = if (v - 2.5).abs() < 1e-12 {
            "paper 2.5×".to_string()
        } else {
            format!("paper pSPIEL {v:.3}")
        };
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" fill="#666">{label}</text>"##,
            left + pw + 12.0,
            y + 4.0
        );
    }
    let names: Vec<String> = r
        .levels
        .first()
        .map(|l| l.planners.iter().map(|p| p.planner.clone()).collect())
        .unwrap_or_default();
    for (k, name) in names.iter().enumerate() {
        let c = PLANNER_COLOURS[k % PLANNER_COLOURS.len()];
        let pts: Vec<String> = r
            .levels
            .iter()
            .zip(&xs)
            .map(|(l, &x)| format!("{:.1},{:.1}", px(x), py(l.ig(name))))
            .collect();
        let dash = if name.contains("oracle") {
            r#" stroke-dasharray="2,3""#
        } else {
            ""
        };
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"{dash}/>"#,
            pts.join(" ")
        );
        let ly = top_y + 10.0 + 18.0 * k as f64;
        let _ = writeln!(
            s,
            r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{c}" stroke-width="2"{dash}/><text x="{}" y="{}">{}</text>"#,
            left + pw + 6.0,
            left + pw + 26.0,
            left + pw + 30.0,
            ly + 4.0,
            esc(name)
        );
    }
    let pts: Vec<String> = r
        .levels
        .iter()
        .zip(&xs)
        .map(|(l, &x)| format!("{:.1},{:.1}", px(x), pr(l.ratio_to_best_baseline)))
        .collect();
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#984ea3" stroke-width="2"/>"##,
        pts.join(" ")
    );
    if let Some((l, &x)) = r.paper_matched.and_then(|i| r.levels.get(i).zip(xs.get(i))) {
        for y in [py(l.ig("pSPIEL")), pr(l.ratio_to_best_baseline)] {
            let _ = writeln!(
                s,
                r##"<circle cx="{}" cy="{y}" r="7" fill="none" stroke="#000"/>"##,
                px(x)
            );
        }
    }
    s.push_str("</svg>\n");
    s
}
