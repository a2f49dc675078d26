//! The SVG plots: well-formed, labelled, escaped, and calm on empty or NaN
//! input. Responses are built by hand so that these tests do not depend on
//! the physics.

use stockbridge::aeolian::balance::{BalanceStatus, Powers};
use stockbridge::aeolian::response::{
    ClampId, ClampKind, ClampResult, DamperSide, ResonanceResult, SpanResponse,
};
use stockbridge::fem::impedance::{Impedance, ImpedancePoint};
use stockbridge::plot::{
    envelope_svg, impedance_svg, ratio_bars_svg, response_svg, EndZonePlot, EnvelopePlot, Mark,
    MarkKind,
};

fn clamp(location: ClampId, ratio: f64, counted: bool) -> ClampResult {
    ClampResult {
        location,
        kind: ClampKind::Suspension,
        x_m: 0.0,
        y_b_pp_m: 0.0,
        stress_zp_pa: 0.0,
        strain_zp_ue: 75.0 * ratio,
        strain_pp_ue: 150.0 * ratio,
        ratio,
        counted,
    }
}

/// A resonance at `wind_speed_m_s` whose clamps have these `(ratio, counted)`.
fn resonance(wind_speed_m_s: f64, clamps: &[(f64, bool)]) -> ResonanceResult {
    ResonanceResult {
        frequency_hz: wind_speed_m_s * 5.0,
        wind_speed_m_s,
        y_max_zp_m: 0.01,
        wind_limited: false,
        status: BalanceStatus::Converged,
        clamps: clamps
            .iter()
            .enumerate()
            .map(|(i, &(r, c))| {
                let location = ClampId::Damper {
                    number: i + 1,
                    side: DamperSide::Outer,
                };
                clamp(location, r, c)
            })
            .collect(),
        dampers: Vec::new(),
        power_w: Powers {
            wind: 1.0,
            self_damping: 0.5,
            dampers: 0.5,
        },
        reflection_abs: None,
        envelope_end_mid_ratio: None,
        damper_local: None,
    }
}

/// A response whose worst counted ratio at wind speed `v` is `ratios[i]`.
fn response(points: &[(f64, f64)]) -> SpanResponse {
    SpanResponse::new(
        points
            .iter()
            .map(|&(v, r)| resonance(v, &[(r, true), (r * 0.5, true), (r * 10.0, false)]))
            .collect(),
    )
}

/// Checks what a browser needs: one `<svg>` root, every tag closed in order,
/// no stray `<` in text, every `&` an entity.
fn assert_well_formed(svg: &str) {
    assert!(
        svg.starts_with("<svg"),
        "starts with {:?}",
        &svg[..svg.len().min(40)]
    );
    assert!(
        svg.ends_with("</svg>"),
        "ends with {:?}",
        &svg[svg.len().saturating_sub(40)..]
    );
    assert_eq!(svg.matches("<svg").count(), 1);
    assert_eq!(svg.matches("</svg>").count(), 1);
    let mut open: Vec<&str> = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find('<') {
        assert_entities(&rest[..start]);
        let end = rest[start..].find('>').expect("unterminated tag") + start;
        let tag = &rest[start + 1..end];
        assert!(!tag.contains('<'), "`<` inside a tag: {tag}");
        let name = |t: &str| {
            t.split_whitespace()
                .next()
                .unwrap_or("")
                .trim_end_matches('/')
                .to_string()
        };
        if let Some(closing) = tag.strip_prefix('/') {
            let expected = open.pop().expect("closing tag without opening");
            assert_eq!(expected, closing.trim(), "mismatched tags");
        } else if !tag.ends_with('/') {
            let n = name(tag);
            open.push(&tag[..n.len()]);
        }
        assert_entities(tag);
        rest = &rest[end + 1..];
    }
    assert!(open.is_empty(), "unclosed tags: {open:?}");
}

fn assert_entities(text: &str) {
    for (i, _) in text.match_indices('&') {
        let tail = &text[i..];
        assert!(
            ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                .iter()
                .any(|e| tail.starts_with(e)),
            "bare `&` in {text:?}"
        );
    }
}

/// The `points` attribute of every polyline, as point counts with the stroke colour.
fn polylines(svg: &str) -> Vec<(usize, String)> {
    svg.split("<polyline")
        .skip(1)
        .map(|p| {
            let tag = &p[..p.find('>').unwrap()];
            let attr = |name: &str| {
                let key = format!("{name}=\"");
                let from = tag.find(&key).map(|i| i + key.len()).unwrap_or(0);
                tag[from..from + tag[from..].find('"').unwrap_or(0)].to_string()
            };
            (attr("points").split_whitespace().count(), attr("stroke"))
        })
        .collect()
}

fn bare() -> SpanResponse {
    response(&[(1.0, 2.0), (2.0, 3.5), (3.0, 4.0), (4.0, 2.5), (5.0, 1.5)])
}

fn damped() -> SpanResponse {
    response(&[(1.0, 0.5), (2.0, 0.8), (3.0, 0.9), (4.0, 0.7), (5.0, 0.3)])
}

#[test]
fn response_plot_is_well_formed_and_labelled() {
    let (bare, damped) = (bare(), damped());
    let svg = response_svg(
        &[("bare span", &bare), ("with dampers", &damped)],
        "150 µε pp",
        "a caption",
    );
    assert_well_formed(&svg);
    for text in [
        "wind speed (m/s)",
        "worst strain / limit",
        "150 µε pp",
        "bare span",
        "with dampers",
    ] {
        assert!(svg.contains(text), "missing {text:?}");
    }
    assert!(!svg.contains("no data"));
}

#[test]
fn response_plot_draws_one_line_per_series_in_its_own_colour() {
    let (bare, damped) = (bare(), damped());
    let third = response(&[(1.5, 0.2), (2.5, 0.4), (3.5, 0.3), (4.5, 0.25), (5.5, 0.1)]);
    let svg = response_svg(
        &[
            ("bare", &bare),
            ("one per end", &damped),
            ("two per end", &third),
        ],
        "limit",
        "a caption",
    );
    // Five resonances each: the data lines; the limit and legend samples have two points.
    let lines: Vec<_> = polylines(&svg)
        .into_iter()
        .filter(|(n, _)| *n == 5)
        .collect();
    assert_eq!(lines.len(), 3, "{lines:?}");
    let mut colours: Vec<_> = lines.iter().map(|l| l.1.clone()).collect();
    colours.sort();
    colours.dedup();
    assert_eq!(colours.len(), 3);
}

#[test]
fn response_plot_uses_the_worst_counted_clamp() {
    // An uncounted clamp at 50: were it plotted, the ratios would span more
    // than 20 and turn the axis logarithmic.
    let span = SpanResponse::new(vec![
        resonance(1.0, &[(0.5, true), (50.0, false)]),
        resonance(2.0, &[(0.6, true), (0.4, true)]),
        resonance(3.0, &[(0.7, true)]),
    ]);
    let svg = response_svg(&[("span", &span)], "150 µε pp", "a caption");
    assert_well_formed(&svg);
    assert!(!svg.contains("log scale"));
    assert!(!svg.contains(">\n50\n<"));
}

#[test]
fn response_axis_turns_log_when_ratios_span_twenty() {
    let bare = bare();
    let quiet = response(&[
        (1.0, 0.05),
        (2.0, 0.1),
        (3.0, 0.0),
        (4.0, 0.08),
        (5.0, 0.02),
    ]);
    let svg = response_svg(
        &[("bare span", &bare), ("with dampers", &quiet)],
        "150 µε pp",
        "a caption",
    );
    assert_well_formed(&svg);
    assert!(svg.contains("worst strain / limit (log scale)"));
    // The resonance without vibration (ratio 0) is kept, on the axis floor.
    let lines = polylines(&svg);
    assert_eq!(
        lines.iter().filter(|(n, _)| *n == 5).count(),
        2,
        "{lines:?}"
    );
}

#[test]
fn labels_are_escaped() {
    let bare = bare();
    let svg = response_svg(&[("a <&> \"label\"", &bare)], "<&> pp", "case <&>");
    assert_well_formed(&svg);
    assert!(svg.contains("a &lt;&amp;&gt; &quot;label&quot;"));
    assert!(svg.contains("limit &lt;&amp;&gt; pp"));
    assert!(svg.contains("case &lt;&amp;&gt;"));
    assert!(!svg.contains("<&>"));

    let svg = impedance_svg(&[], "damper <&>", "a caption");
    assert_well_formed(&svg);
    assert!(svg.contains("damper &lt;&amp;&gt;"));
    let svg = span_envelope(&[], &[], "span <&>");
    assert_well_formed(&svg);
    assert!(svg.contains("span &lt;&amp;&gt;"));
    let svg = ratio_bars_svg(&[("<&>".to_string(), 0.5)], 0.9, "designs <&>", "a caption");
    assert_well_formed(&svg);
    assert!(svg.contains("designs &lt;&amp;&gt;"));
    assert!(!svg.contains("<&>"));
}

#[test]
fn empty_responses_draw_a_frame_saying_no_data() {
    let nothing = SpanResponse::new(Vec::new());
    let uncounted = SpanResponse::new(vec![resonance(2.0, &[(0.5, false)])]);
    let broken = SpanResponse::new(vec![
        resonance(f64::NAN, &[(0.5, true)]),
        resonance(3.0, &[(f64::NAN, true), (f64::INFINITY, true)]),
    ]);
    for series in [
        vec![],
        vec![("bare span", &nothing)],
        vec![("bare span", &uncounted), ("with dampers", &broken)],
    ] {
        let svg = response_svg(&series, "150 µε pp", "a caption");
        assert_well_formed(&svg);
        assert!(svg.contains("no data"));
        assert!(svg.contains("wind speed (m/s)"));
        assert!(svg.contains("150 µε pp"));
    }
}

#[test]
fn non_finite_resonances_are_skipped_point_by_point() {
    let mut mixed = response(&[
        (1.0, 2.0),
        (2.0, 3.5),
        (3.0, 4.0),
        (4.0, 2.5),
        (5.0, 1.5),
        (6.0, 1.0),
    ]);
    mixed.resonances[1].clamps[0].ratio = f64::NAN;
    mixed.resonances[1].clamps[1].ratio = f64::NAN;
    mixed.resonances[3].wind_speed_m_s = f64::INFINITY;
    mixed.resonances[5].clamps[0].ratio = 1e300;
    mixed.resonances[5].clamps[1].ratio = 1e300;
    let svg = response_svg(&[("mixed", &mixed)], "limit", "a caption");
    assert_well_formed(&svg);
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    let lines = polylines(&svg);
    assert!(lines.iter().any(|(n, _)| *n == 3), "{lines:?}");
}

fn impedance(frequency_hz: f64, magnitude: f64, phase_deg: f64) -> ImpedancePoint {
    ImpedancePoint {
        frequency_hz,
        impedance_ns_m: Impedance {
            magnitude,
            phase_deg,
        },
        power_w_at_0_1_m_s: 0.005 * magnitude,
    }
}

#[test]
fn impedance_plot_has_magnitude_phase_and_power() {
    let points: Vec<ImpedancePoint> = (0..60)
        .map(|i| {
            let f = 5.0 * 1.06f64.powi(i);
            impedance(
                f,
                50.0 + 400.0 / (1.0 + ((f - 12.0) / 2.0).powi(2)),
                f.ln() * 10.0,
            )
        })
        .collect();
    let svg = impedance_svg(&points, "thesis-4r", "a caption");
    assert_well_formed(&svg);
    for text in [
        "frequency (Hz)",
        "|Z| (N·s/m)",
        "phase (deg)",
        "power at 0.1 m/s (W)",
        "thesis-4r",
    ] {
        assert!(svg.contains(text), "missing {text:?}");
    }
    let lines = polylines(&svg);
    assert_eq!(
        lines.iter().filter(|(n, _)| *n == 60).count(),
        3,
        "{lines:?}"
    );
}

#[test]
fn impedance_plot_survives_nan_zero_and_empty_input() {
    let points = vec![
        impedance(5.0, 0.0, 0.0),
        impedance(f64::NAN, 10.0, 5.0),
        impedance(10.0, f64::NAN, f64::INFINITY),
        impedance(20.0, 30.0, -20.0),
    ];
    let svg = impedance_svg(&points, "odd", "a caption");
    assert_well_formed(&svg);
    assert!(!svg.contains("no data"));
    let svg = impedance_svg(&[], "none", "a caption");
    assert_well_formed(&svg);
    assert_eq!(svg.matches("no data").count(), 3);
    let svg = impedance_svg(&[impedance(12.0, 100.0, 30.0)], "one point", "a caption");
    assert_well_formed(&svg);
}

/// The envelope plot of the span alone, without end zones.
fn span_envelope(x_m: &[f64], amplitude_zp_m: &[f64], title: &str) -> String {
    envelope_svg(&EnvelopePlot {
        title,
        caption: "a caption",
        span_x_m: x_m,
        span_amplitude_zp_m: amplitude_zp_m,
        ends: &[],
    })
}

#[test]
fn envelope_plot_draws_the_band_and_skips_bad_pairs() {
    let x: Vec<f64> = (0..=100).map(|i| i as f64 * 3.72).collect();
    let a: Vec<f64> = x.iter().map(|x| 0.004 * (x / 9.3).sin().abs()).collect();
    let svg = span_envelope(&x, &a, "envelope at 12.3 Hz");
    assert_well_formed(&svg);
    for text in [
        "position along the span (m)",
        "amplitude, zero-to-peak (mm)",
        "envelope at 12.3 Hz",
    ] {
        assert!(svg.contains(text), "missing {text:?}");
    }
    assert!(svg.contains("<polygon"));

    let svg = span_envelope(
        &[0.0, 1.0, f64::NAN, 3.0],
        &[0.001, f64::INFINITY, 0.002],
        "short",
    );
    assert_well_formed(&svg);
    assert!(!svg.contains("no data"));
    let svg = span_envelope(&[1.0, 2.0], &[0.0, 0.0], "still");
    assert_well_formed(&svg);
    let svg = span_envelope(&[f64::NAN], &[0.001], "nothing");
    assert_well_formed(&svg);
    assert!(svg.contains("no data"));
}

#[test]
fn envelope_plot_has_a_panel_per_end_zone_with_every_mark() {
    let x: Vec<f64> = (0..=100).map(|i| i as f64 * 3.72).collect();
    let a = vec![0.0004; x.len()];
    let d: Vec<f64> = (0..=200).map(|i| i as f64 * 0.011).collect();
    let w: Vec<f64> = d.iter().map(|d| 0.0004 * (d / 0.36).sin().abs()).collect();
    let mark = |distance_m: f64, label: &str, kind| Mark {
        distance_m,
        label: label.to_string(),
        kind,
    };
    let a_marks = vec![
        mark(0.0, "suspension clamp", MarkKind::SuspensionClamp),
        mark(0.57, "D1 0.57 m", MarkKind::Damper),
        mark(0.62, "D3 0.62 m", MarkKind::Damper),
    ];
    let b_marks = vec![
        mark(0.0, "suspension clamp", MarkKind::SuspensionClamp),
        mark(1.1, "D2 1.10 m", MarkKind::Damper),
    ];
    let ends = [
        EndZonePlot {
            end: "end A",
            distance_m: &d,
            deflection_zp_m: &w,
            marks: &a_marks,
        },
        EndZonePlot {
            end: "end B",
            distance_m: &[],
            deflection_zp_m: &[],
            marks: &b_marks,
        },
    ];
    let svg = envelope_svg(&EnvelopePlot {
        title: "at 59.13 Hz",
        caption: "conductor acsr-240-40; limit 150 µε pp",
        span_x_m: &x,
        span_amplitude_zp_m: &a,
        ends: &ends,
    });
    assert_well_formed(&svg);
    for text in [
        "end A, from its clamp",
        "end B, from its clamp",
        "distance from the end A clamp (m)",
        "distance from the end B clamp (m)",
        "|w|, zero-to-peak (mm)",
        "D1 0.57 m",
        "D2 1.10 m",
        "D3 0.62 m",
        "conductor acsr-240-40; limit 150 µε pp",
    ] {
        assert!(svg.contains(text), "missing {text:?}");
    }
    assert_eq!(svg.matches(">\nsuspension clamp\n<").count(), 2, "{svg}");
    // End B has marks but no curve.
    assert_eq!(svg.matches("no data").count(), 1);
}

#[test]
fn ratio_bars_show_every_design_with_limit_and_margin() {
    let items = vec![
        ("1 per end".to_string(), 0.82),
        ("2 per end".to_string(), 0.55),
        ("rule of thumb".to_string(), 1.3),
        ("broken".to_string(), f64::NAN),
        ("silent".to_string(), 0.0),
    ];
    let svg = ratio_bars_svg(&items, 0.9, "designs", "a caption");
    assert_well_formed(&svg);
    for text in [
        "1 per end",
        "2 per end",
        "rule of thumb",
        "broken",
        "silent",
        "worst strain / limit",
        "limit",
        "1 − margin = 0.9",
        "no result",
    ] {
        assert!(svg.contains(text), "missing {text:?}");
    }

    for no_margin in [f64::NAN, 1.0, 0.0] {
        let svg = ratio_bars_svg(&items, no_margin, "no margin", "a caption");
        assert_well_formed(&svg);
        assert!(!svg.contains("margin ="));
    }

    let svg = ratio_bars_svg(&[], 0.9, "empty", "a caption");
    assert_well_formed(&svg);
    assert!(svg.contains("no data"));
}
