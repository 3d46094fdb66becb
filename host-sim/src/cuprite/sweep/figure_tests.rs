//! Tests of the sweep figure, on the SVG it writes.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;
use crate::cuprite::sweep::{Level, PlannerIg};
use crate::figure::parse::{elements, Element};
use crate::stats::MeanCi;

fn level(f: f64, igs: &[(&str, f64, f64)], ratio: f64) -> Level {
    Level {
        divisor: f,
        snr_vnir: 150.0 / f,
        snr_swir: 50.0 / f,
        dims: 7,
        heldout_accuracy: 0.9,
        chlorite_correct_at_rock: 0.9,
        mean_correct_at_rock: 0.9,
        planners: igs
            .iter()
            .map(|&(n, m, c)| PlannerIg {
                planner: n.into(),
                ig: MeanCi {
                    mean: m,
                    ci95: c,
                    n: 100,
                },
            })
            .collect(),
        best_baseline: "pSPIEL".into(),
        ratio_to_best_baseline: ratio,
        ratio_to_best_oracle: 1.0,
        p_shm_vs_best_baseline: 0.01,
        shm_median_step_ms: 5.0,
    }
}

/// The two-level sweep of the complaint: every IG near 3.
fn two_levels() -> SweepReport {
    let igs = [
        ("pSPIEL", 3.3, 0.09),
        ("SHM-POMDP", 3.5, 0.11),
        ("Greedy (oracle)", 3.1, 0.1),
    ];
    SweepReport {
        command: "test".into(),
        trials: 100,
        seed: 1,
        sims: 1000,
        levels: vec![level(1.0, &igs, 1.06), level(2.0, &igs, 1.07)],
        paper_matched: Some(1),
        paper_pspiel_ig: 0.305,
    }
}

fn numbers(texts: &[Element], anchor: &str, suffix: &str) -> Vec<f64> {
    texts
        .iter()
        .filter(|t| t.get("text-anchor") == Some(anchor))
        .filter_map(|t| t.text.strip_suffix(suffix)?.parse::<f64>().ok())
        .collect()
}

#[test]
fn y_axis_is_fitted_to_the_data_with_round_ticks() {
    let svg = svg(&two_levels());
    let texts = elements(&svg, "text");
    // Right-aligned plain numbers are the IG axis's ticks (the ratio axis's end in "×").
    let ticks = numbers(&texts, "end", "");
    assert!(ticks.len() >= 3, "{ticks:?}");
    let (lo, hi) = (3.1 - 0.1, 3.5 + 0.11);
    for &t in &ticks {
        assert!(t >= lo - 0.1 && t <= hi + 0.1, "tick {t} outside the data");
    }
    let step = ticks[1] - ticks[0];
    let mag = 10f64.powf(step.log10().floor());
    assert!(
        [1.0, 2.0, 5.0]
            .iter()
            .any(|n| (step / mag - n).abs() < 1e-6),
        "step {step}"
    );
    for &t in &ticks {
        assert!(crate::figure::parse::is_round(t, step), "{t}");
    }
    // The paper's 0.305 is far below: named, not drawn by stretching the axis.
    assert!(texts.iter().any(|t| t.text.contains("off the axis")));
}

#[test]
fn x_ticks_are_the_powers_of_two() {
    let svg = svg(&two_levels());
    let xt = numbers(&elements(&svg, "text"), "middle", "");
    assert_eq!(xt, vec![1.0, 2.0, 1.0, 2.0], "both panels label f = 1, 2");
}

#[test]
fn every_planner_has_a_capped_ci_bar_at_its_own_x() {
    let r = two_levels();
    let svg = svg(&r);
    let colours: Vec<String> = PLANNER_COLOURS[..3]
        .iter()
        .map(|c| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2))
        .collect();
    let lines: Vec<Vec<(f64, f64)>> = elements(&svg, "polyline")
        .iter()
        .filter(|l| colours.iter().any(|c| Some(c.as_str()) == l.get("stroke")))
        .map(Element::points)
        .filter(|p| p.len() == 2)
        .collect();
    let bars: Vec<&Vec<(f64, f64)>> = lines
        .iter()
        .filter(|p| p[0].0 == p[1].0 && (p[0].1 - p[1].1).abs() > 2.0)
        .collect();
    assert_eq!(bars.len(), 6, "3 planners × 2 levels");
    let mut xs: Vec<f64> = bars.iter().map(|p| p[0].0).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    assert_eq!(xs.len(), 6, "no two bars share an x");
    for b in &bars {
        for y in [b[0].1, b[1].1] {
            let capped = lines.iter().any(|c| {
                c[0].1 == y
                    && c[1].1 == y
                    && (c[0].0 + c[1].0) / 2.0 == b[0].0
                    && (c[1].0 - c[0].0).abs() >= 8.0
            });
            assert!(capped, "bar at x {} lacks a cap at {y}", b[0].0);
        }
    }
}
