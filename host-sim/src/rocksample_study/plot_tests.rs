//! Tests of the RockSample figure, on the SVG it writes.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;
use crate::figure::parse::{elements, Element};
use crate::rocksample_study::PlannerSummary;
use crate::stats::MeanCi;

fn planner(reward: f64, ci: f64, wall: f64, cpu: f64) -> PlannerSummary {
    let m = MeanCi {
        mean: reward,
        ci95: ci,
        n: 10,
    };
    PlannerSummary {
        reward: m,
        total_reward: m,
        ms_per_step: wall,
        max_step_ms: wall,
        cpu_ms_per_step: cpu,
        steps: 20.0,
        branches: 2.0,
        depth: 3.0,
        exited: 10,
        deprivations: 0,
    }
}

fn rows(cpu: bool) -> Vec<Row> {
    [5, 10, 30, 50]
        .iter()
        .map(|&d| {
            let c = if cpu { 1.0 + d as f64 / 25.0 } else { 0.0 };
            Row {
                map: "5x5".into(),
                rocks: 4,
                dim: d,
                trials: 10,
                cont: planner(14.5, 1.1, 12.0, c * 1.3),
                shm: planner(15.4, 1.2, 9.0, c),
                p_value: 0.01,
                time_ratio: 0.7,
            }
        })
        .collect()
}

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

fn coloured(es: &[Element], c: RGBColor) -> impl Iterator<Item = &Element> {
    let h = hex(c);
    es.iter()
        .filter(move |e| e.get("stroke") == Some(h.as_str()))
}

#[test]
fn the_two_planners_ci_bars_sit_at_different_x_with_caps() {
    let svg = svg(&rows(true));
    let lines = elements(&svg, "polyline");
    let bars = |c: RGBColor| -> Vec<(f64, f64, f64)> {
        coloured(&lines, c)
            .map(Element::points)
            .filter(|p| p.len() == 2 && p[0].0 == p[1].0)
            .map(|p| (p[0].0, p[0].1, p[1].1))
            .collect()
    };
    let (s, c) = (bars(SHM_COLOR), bars(CONT_COLOR));
    assert_eq!((s.len(), c.len()), (4, 4), "one reward bar per dimension");
    for (a, b) in s.iter().zip(&c) {
        assert!(
            b.0 - a.0 >= 6.0,
            "SHM at {} and CONT at {} overlap",
            a.0,
            b.0
        );
    }
    for (x, y1, y2) in s.iter().chain(&c) {
        for y in [y1, y2] {
            let caps = lines
                .iter()
                .map(Element::points)
                .filter(|p| p.len() == 2 && p[0].1 == *y && p[1].1 == *y)
                .filter(|p| (p[0].0 + p[1].0) / 2.0 == *x && p[1].0 - p[0].0 >= 8.0)
                .count();
            assert_eq!(caps, 1, "cap at ({x}, {y})");
        }
    }
}

#[test]
fn the_legend_is_above_every_panel_and_data_point() {
    let svg = svg(&rows(true));
    let texts = elements(&svg, "text");
    let label = texts.iter().find(|t| t.text == "SHM").unwrap();
    assert!(label.num("y") < f64::from(HEAD_H));
    let circles = elements(&svg, "circle");
    let shm = hex(SHM_COLOR);
    let data: Vec<&Element> = circles
        .iter()
        .filter(|c| c.get("fill") == Some(shm.as_str()))
        .collect();
    let in_head = data
        .iter()
        .filter(|c| c.num("cy") < f64::from(HEAD_H))
        .count();
    assert_eq!(
        in_head, 1,
        "only the legend's own marker is in the head band"
    );
    assert_eq!(data.len(), 1 + 2 * 4, "legend + time and reward points");
    // Panel captions start below the head band too.
    let cap = texts.iter().find(|t| t.text.contains("rocks:")).unwrap();
    assert!(cap.num("y") >= f64::from(HEAD_H));
}

#[test]
fn time_is_thread_cpu_and_falls_back_to_wall_clock_by_name() {
    let with = svg(&rows(true));
    assert!(with.contains("thread CPU ms / step"));
    assert!(!with.contains("wall-clock"));
    let without = svg(&rows(false));
    assert!(without.contains("wall-clock ms / step (no CPU time recorded)"));
}

#[test]
fn reward_axis_is_fitted_to_the_bars_with_round_ticks() {
    let svg = svg(&rows(true));
    let ticks: Vec<f64> = elements(&svg, "text")
        .iter()
        .filter(|t| t.get("text-anchor") == Some("end"))
        .filter_map(|t| t.text.parse().ok())
        .filter(|v: &f64| *v > 10.0)
        .collect();
    assert!(ticks.len() >= 3, "{ticks:?}");
    let (lo, hi) = (14.5 - 1.1, 15.4 + 1.2);
    let pad = 0.1 * (hi - lo);
    for &t in &ticks {
        assert!(t >= lo - pad && t <= hi + pad, "{t}");
    }
    let step = ticks[1] - ticks[0];
    for &t in &ticks {
        assert!(crate::figure::parse::is_round(t, step));
    }
    let mag = 10f64.powf(step.log10().floor());
    assert!([1.0, 2.0, 5.0]
        .iter()
        .any(|n| (step / mag - n).abs() < 1e-6));
}
