//! What every figure shares: plotters on its SVG backend, the font sizes, 95 % CI error bars
//! with caps, and a legend drawn in its own area so that it can never cover data.
//!
//! The SVG backend writes `<text>` elements and lets the viewer lay them out, so plotters is
//! built without a font rasteriser (`ttf`, `ab_glyph`): its built-in estimate of text widths is
//! only used to size label areas, which the figures set explicitly anyway.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor;

/// A drawing area on the SVG string backend.
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// The result of drawing: plotters' errors as text.
pub(crate) type Drawn = Result<(), String>;

/// Font family of every figure.
pub(crate) const FONT: &str = "sans-serif";
/// Font sizes in plotters units (the SVG backend writes `size / 1.24` px).
pub(crate) const TITLE_SIZE: f64 = 24.0;
/// Panel captions.
pub(crate) const CAPTION_SIZE: f64 = 20.0;
/// Axis descriptions and legend entries.
pub(crate) const LABEL_SIZE: f64 = 19.0;
/// Tick labels.
pub(crate) const TICK_SIZE: f64 = 17.0;
/// Half the width of an error bar's cap, px.
pub(crate) const CAP_HALF_PX: i32 = 5;

/// Any displayable error as text (plotters' error types are generic over the backend).
pub(crate) fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Runs `draw` on a white `w` × `h` SVG and returns the document. If plotters fails, the
/// figure says so in place of the plot (callers write files, they have no error path).
pub(crate) fn render(w: u32, h: u32, draw: impl FnOnce(&Area<'_>) -> Drawn) -> String {
    let mut s = String::new();
    let res = {
        let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(err)
            .and_then(|()| draw(&root))
            .and_then(|()| root.present().map_err(err))
    };
    match res {
        Ok(()) => s,
        Err(e) => format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\">\
             <text x=\"10\" y=\"20\">figure failed: {}</text></svg>\n",
            e.replace('&', "&amp;").replace('<', "&lt;")
        ),
    }
}

/// A text style of `size` in the figures' font.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// A bold text style of `size` in the figures' font.
pub(crate) fn bold(size: f64) -> TextStyle<'static> {
    (FONT, size, FontStyle::Bold).into_font().color(&BLACK)
}

/// Draws `text` centred at the top of `area` (the figure title).
pub(crate) fn title(area: &Area<'_>, text: &str) -> Drawn {
    let (w, _) = area.dim_in_pixel();
    let style = font(TITLE_SIZE).pos(text_anchor::Pos::new(
        text_anchor::HPos::Center,
        text_anchor::VPos::Top,
    ));
    area.draw(&Text::new(text.to_string(), (w as i32 / 2, 8), style))
        .map_err(err)
}

/// The marker of a series, drawn the same way in the plot and in the legend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Marker {
    /// Filled circle.
    Circle,
    /// Filled triangle.
    Triangle,
    /// Filled square.
    Square,
    /// A line segment only.
    Line,
}

/// One legend entry.
#[derive(Clone, Debug)]
pub(crate) struct LegendItem {
    /// Text.
    pub label: String,
    /// Colour of the line and marker.
    pub color: RGBColor,
    /// Marker drawn on the line (or alone, with `line` false).
    pub marker: Marker,
    /// Whether a line segment is drawn through the marker.
    pub line: bool,
    /// Whether that line is dashed.
    pub dashed: bool,
}

impl LegendItem {
    /// A line with `marker`, solid.
    pub(crate) fn new(label: impl Into<String>, color: RGBColor, marker: Marker) -> Self {
        LegendItem {
            label: label.into(),
            color,
            marker,
            line: true,
            dashed: false,
        }
    }
}

/// A chart on numeric axes, as every figure builds.
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws `marker` of `size` px in `style` at each of `points` (data coordinates).
pub(crate) fn markers(
    c: &mut Chart<'_, '_>,
    points: &[(f64, f64)],
    marker: Marker,
    size: i32,
    style: ShapeStyle,
) -> Drawn {
    let p = points.iter().copied();
    match marker {
        Marker::Circle => c.draw_series(p.map(|at| Circle::new(at, size, style))),
        Marker::Triangle => c.draw_series(p.map(|at| TriangleMarker::new(at, size + 1, style))),
        Marker::Square => c.draw_series(p.map(|at| {
            EmptyElement::at(at) + Rectangle::new([(-size, -size), (size, size)], style)
        })),
        Marker::Line => return Ok(()),
    }
    .map(|_| ())
    .map_err(err)
}

/// Draws `marker` of `size` px at pixel `(x, y)` on `area`.
pub(crate) fn draw_marker(
    area: &Area<'_>,
    (x, y): (i32, i32),
    marker: Marker,
    size: i32,
    color: RGBColor,
) -> Drawn {
    let style = color.filled();
    match marker {
        Marker::Circle => area.draw(&Circle::new((x, y), size, style)),
        Marker::Triangle => area.draw(&TriangleMarker::new((x, y), size + 1, style)),
        Marker::Square => area.draw(&Rectangle::new(
            [(x - size, y - size), (x + size, y + size)],
            style,
        )),
        Marker::Line => Ok(()),
    }
    .map_err(err)
}

/// Lays `items` out in rows of `columns` entries across `area` (its own area, outside every
/// plot) and draws them.
pub(crate) fn legend(area: &Area<'_>, items: &[LegendItem], columns: usize) -> Drawn {
    let (w, _) = area.dim_in_pixel();
    let columns = columns.max(1);
    let col_w = w as i32 / columns as i32;
    let row_h = 28;
    for (k, it) in items.iter().enumerate() {
        let x = col_w * (k % columns) as i32 + 10;
        let y = row_h * (k / columns) as i32 + row_h / 2;
        if it.line && it.dashed {
            area.draw(&DashedPathElement::new(
                vec![(x, y), (x + 34, y)],
                6,
                4,
                it.color.stroke_width(3),
            ))
            .map_err(err)?;
        } else if it.line {
            area.draw(&PathElement::new(
                vec![(x, y), (x + 34, y)],
                it.color.stroke_width(3),
            ))
            .map_err(err)?;
        }
        draw_marker(area, (x + 17, y), it.marker, 6, it.color)?;
        let style = font(LABEL_SIZE).pos(text_anchor::Pos::new(
            text_anchor::HPos::Left,
            text_anchor::VPos::Center,
        ));
        area.draw(&Text::new(it.label.clone(), (x + 44, y), style))
            .map_err(err)?;
    }
    Ok(())
}

/// The y range shown for values spanning `[lo, hi]`: 6 % of the span added on each side (so
/// markers and caps do not touch the frame), and a non-empty range for a single value.
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 1e-12 {
        0.06 * span
    } else {
        0.1 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// Draws error bars (`x`, `lo`, `hi`) in data coordinates with caps of `CAP_HALF_PX` px each
/// side (a cap in pixels stays visible however wide the axis is).
pub(crate) fn error_bars(
    c: &mut Chart<'_, '_>,
    bars: &[(f64, f64, f64)],
    color: RGBColor,
) -> Drawn {
    let style = color.stroke_width(2);
    c.draw_series(
        bars.iter()
            .map(|&(x, lo, hi)| PathElement::new(vec![(x, lo), (x, hi)], style)),
    )
    .map_err(err)?;
    c.draw_series(bars.iter().flat_map(|&(x, lo, hi)| {
        [lo, hi].map(|y| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(-CAP_HALF_PX, 0), (CAP_HALF_PX, 0)], style)
        })
    }))
    .map_err(err)?;
    Ok(())
}

/// A number as a tick label: no trailing zeros, no "-0".
pub(crate) fn tick_label(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// Decimals that tell apart ticks about `(hi - lo) / n` apart, so that one axis's labels all
/// carry the same number of decimals ("1.10", "1.08", not "1.1", "1.08").
pub(crate) fn decimals(lo: f64, hi: f64, n: usize) -> usize {
    let raw = (hi - lo) / n.max(1) as f64;
    if raw.is_finite() && raw > 0.0 {
        (-raw.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        0
    }
}

/// Parsing of the SVG the figures write, for the tests: elements and their attributes.
#[cfg(test)]
pub(crate) mod parse {
    /// The `<tag …>` elements of `svg` as attribute lists, with the text content for `<text>`.
    pub(crate) fn elements(svg: &str, tag: &str) -> Vec<Element> {
        let open = format!("<{tag} ");
        let mut out = Vec::new();
        let mut rest = svg;
        while let Some(i) = rest.find(&open) {
            rest = &rest[i + open.len()..];
            let end = rest.find('>').unwrap_or(rest.len());
            let head = &rest[..end];
            let mut attrs = Vec::new();
            for part in head.split("\" ") {
                if let Some((k, v)) = part.split_once("=\"") {
                    attrs.push((
                        k.trim().to_string(),
                        v.trim_end_matches(['"', '/']).to_string(),
                    ));
                }
            }
            let text = if head.ends_with('/') {
                String::new()
            } else {
                let body = &rest[end + 1..];
                body[..body.find('<').unwrap_or(body.len())]
                    .trim()
                    .to_string()
            };
            out.push(Element { attrs, text });
        }
        out
    }

    /// One element.
    #[derive(Debug, Clone)]
    pub(crate) struct Element {
        /// Attributes in order.
        pub attrs: Vec<(String, String)>,
        /// Text content (for `<text>`).
        pub text: String,
    }

    impl Element {
        /// An attribute's value.
        pub(crate) fn get(&self, k: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(a, _)| a == k)
                .map(|(_, v)| v.as_str())
        }

        /// A numeric attribute (NaN when absent).
        pub(crate) fn num(&self, k: &str) -> f64 {
            self.get(k).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
        }

        /// The points of a `<polyline>`.
        pub(crate) fn points(&self) -> Vec<(f64, f64)> {
            self.get("points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect()
        }
    }

    /// Whether `v` is a whole multiple of `step` (the tests check separately that `step` is
    /// 1, 2 or 5 × 10^k).
    pub(crate) fn is_round(v: f64, step: f64) -> bool {
        let m = v / step;
        (m - m.round()).abs() < 1e-6
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn padding_keeps_the_data_and_adds_little() {
        let (lo, hi) = padded(2.0, 4.0);
        assert!(lo < 2.0 && lo > 1.8 && hi > 4.0 && hi < 4.2);
        let (lo, hi) = padded(3.0, 3.0);
        assert!(lo < 3.0 && hi > 3.0 && hi - lo < 1.0);
        assert_eq!(padded(f64::NAN, 1.0), (0.0, 1.0));
    }

    #[test]
    fn error_bars_have_two_caps_each() {
        let svg = render(200, 200, |root| {
            let mut c = ChartBuilder::on(root)
                .build_cartesian_2d(0.0..10.0, 0.0..10.0)
                .map_err(err)?;
            error_bars(&mut c, &[(2.0, 1.0, 3.0), (5.0, 4.0, 8.0)], BLACK)
        });
        let lines = parse::elements(&svg, "polyline");
        let caps = lines
            .iter()
            .filter(|l| {
                let p = l.points();
                p.len() == 2 && p[0].1 == p[1].1 && (p[1].0 - p[0].0).abs() == 10.0
            })
            .count();
        let bars = lines
            .iter()
            .filter(|l| {
                let p = l.points();
                p.len() == 2 && p[0].0 == p[1].0
            })
            .count();
        assert_eq!((bars, caps), (2, 4), "{svg}");
    }

    #[test]
    fn decimals_follow_the_tick_spacing() {
        assert_eq!(decimals(0.98, 1.13, 6), 2);
        assert_eq!(decimals(0.0, 3.8, 8), 1);
        assert_eq!(decimals(0.0, 50.0, 6), 0);
        assert_eq!(decimals(1.0, 1.0, 6), 0);
    }

    #[test]
    fn tick_labels_are_trimmed() {
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(-0.0001), "0");
    }
}
