//! The amplitude envelope along the span, and the conductor's deflection in
//! each end zone: where the conductor moves most, and what it does at the
//! clamps and dampers.
//!
//! Why both: the loop envelope a⁺ + a⁻ is nearly constant over hundreds of
//! metres (a damper takes a small share of a wave's energy per reflection),
//! so on the span's scale the clamp and the dampers are a pixel at each edge
//! of a filled rectangle. The strain is decided there, so each end zone gets
//! a panel of its own, at a scale where the loops, the clamp and every damper
//! can be read.

use super::axis::{plottable, Axis, AxisRule};
use super::canvas::{render_captioned, titled, Area, DrawResult, FONT, LABEL_PX, PALETTE};
use super::panel::{draw_panel, Band, HLine, Panel, Series, VLine};
use plotters::prelude::*;

const SPAN_X_DESC: &str = "position along the span (m)";
const SPAN_Y_DESC: &str = "amplitude, zero-to-peak (mm)";
const ZONE_Y_DESC: &str = "|w|, zero-to-peak (mm)";
const WIDTH_PX: u32 = 900;
/// Height of the whole-span panel (with the plot's title), and of the row of end-zone panels.
const SPAN_PX: u32 = 400;
const ZONES_PX: u32 = 380;
/// The suspension clamp's mark, and each damper's (dashed).
const CLAMP: RGBColor = RGBColor(0, 0, 0);
const DAMPER: RGBColor = RGBColor(204, 121, 167);

/// What the envelope plot shows.
pub struct EnvelopePlot<'a> {
    pub title: &'a str,
    /// The case, written under the plot.
    pub caption: &'a str,
    /// Loop amplitude along the whole span: positions from end A (m) and
    /// amplitudes zero-to-peak (m).
    pub span_x_m: &'a [f64],
    pub span_amplitude_zp_m: &'a [f64],
    /// The end-zone panels, side by side under the span's; none: the span alone.
    pub ends: &'a [EndZonePlot<'a>],
}

/// One end zone: the conductor's deflection amplitude against the distance
/// from that end's clamp, with the clamp and the dampers marked.
pub struct EndZonePlot<'a> {
    /// The end's name ("end A"), in the panel's title and axis.
    pub end: &'a str,
    pub distance_m: &'a [f64],
    /// |w| zero-to-peak (m) at each distance.
    pub deflection_zp_m: &'a [f64],
    pub marks: &'a [Mark],
}

/// A clamp or a damper in an end zone: a vertical line at `distance_m` from
/// the end's clamp, with its label ("D1 0.57 m").
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    pub distance_m: f64,
    pub label: String,
    pub kind: MarkKind,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkKind {
    SuspensionClamp,
    Damper,
}

/// The whole-span envelope as a shaded band between +a and −a (millimetres,
/// the way the conductor's envelope looks), and under it one panel per end
/// zone with |w| from the clamp past the dampers, every mark drawn as a
/// vertical line with its label. Amplitudes are magnitudes, so the sign of
/// an input value is dropped. Pairs beyond the shorter slice, or with a
/// non-finite value, are skipped; a panel with none left says "no data".
pub fn envelope_svg(plot: &EnvelopePlot) -> String {
    let span = span_panel(plot.span_x_m, plot.span_amplitude_zp_m);
    let x_descs: Vec<String> = plot
        .ends
        .iter()
        .map(|z| format!("distance from the {} clamp (m)", z.end))
        .collect();
    let zones: Vec<(String, Panel)> = plot
        .ends
        .iter()
        .zip(&x_descs)
        .map(|(z, x_desc)| (format!("{}, from its clamp", z.end), zone_panel(z, x_desc)))
        .collect();
    let height = if zones.is_empty() {
        SPAN_PX
    } else {
        SPAN_PX + ZONES_PX
    };
    render_captioned(WIDTH_PX, height, plot.caption, |root| {
        let (top, bottom) = root.split_vertically(SPAN_PX);
        draw_panel(&titled(&top, plot.title)?, &span)?;
        draw_zones(&bottom, &zones)
    })
}

/// The end-zone panels side by side, each under its own title.
fn draw_zones(area: &Area, zones: &[(String, Panel)]) -> DrawResult {
    if zones.is_empty() {
        return Ok(());
    }
    for (sub, (title, panel)) in area.split_evenly((1, zones.len())).iter().zip(zones) {
        let titled = sub.titled(title, (FONT, LABEL_PX + 2))?;
        draw_panel(&titled, panel)?;
    }
    Ok(())
}

/// `(x, |a| in mm)` of the plottable pairs, by x.
fn millimetres(x_m: &[f64], amplitude_m: &[f64]) -> Vec<(f64, f64)> {
    let mut points: Vec<(f64, f64)> = x_m
        .iter()
        .zip(amplitude_m)
        .map(|(&x, &a)| (x, a.abs() * 1e3))
        .filter(|(x, a)| plottable(*x) && plottable(*a))
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points
}

fn span_panel(x_m: &[f64], amplitude_zp_m: &[f64]) -> Panel<'static> {
    let upper = millimetres(x_m, amplitude_zp_m);
    let lower: Vec<(f64, f64)> = upper.iter().map(|&(x, a)| (x, -a)).collect();
    let x = AxisRule::spread(0.0, 0.0..100.0).choose(upper.iter().map(|p| p.0));
    let peak = upper.iter().map(|p| p.1).fold(0.0, f64::max);
    let half = if peak > 0.0 { peak * 1.1 } else { 1.0 };
    let colour = PALETTE[0];
    let note = upper.is_empty().then_some("no data");
    let edge = |label: &str, points: &[(f64, f64)]| Series {
        label: label.to_string(),
        color: colour,
        marker: None,
        points: points.to_vec(),
    };
    Panel {
        x_desc: SPAN_X_DESC,
        y_desc: SPAN_Y_DESC,
        x,
        y: Axis::Linear(-half..half),
        series: vec![edge("+a", &upper), edge("−a", &lower)],
        hlines: vec![HLine {
            y: 0.0,
            color: RGBColor(128, 128, 128),
            width: 1,
            label: String::new(),
        }],
        vlines: Vec::new(),
        band: Some(Band {
            upper,
            lower,
            color: colour,
        }),
        legend: false,
        note,
    }
}

/// |w| against the distance from the clamp, linear from zero (a log axis
/// would make the clamp's zero the whole picture), the x axis starting a
/// little before the clamp so that its mark is not hidden by the axis.
fn zone_panel<'a>(zone: &EndZonePlot, x_desc: &'a str) -> Panel<'a> {
    let points = millimetres(zone.distance_m, zone.deflection_zp_m);
    let marks = zone
        .marks
        .iter()
        .map(|m| m.distance_m)
        .filter(|d| plottable(*d));
    let x = AxisRule::spread(0.03, 0.0..1.0).choose(points.iter().map(|p| p.0).chain(marks));
    let y = AxisRule {
        allow_log: false,
        from_zero: true,
        include: vec![0.0],
        pad: 0.1,
        empty: 0.0..1.0,
    }
    .choose(points.iter().map(|p| p.1));
    let note = points.is_empty().then_some("no data");
    Panel {
        x_desc,
        y_desc: ZONE_Y_DESC,
        x,
        y,
        series: vec![Series {
            label: "|w|".to_string(),
            color: PALETTE[0],
            marker: None,
            points,
        }],
        hlines: Vec::new(),
        vlines: zone.marks.iter().map(vline).collect(),
        band: None,
        legend: false,
        note,
    }
}

fn vline(mark: &Mark) -> VLine {
    let (color, dashed) = match mark.kind {
        MarkKind::SuspensionClamp => (CLAMP, false),
        MarkKind::Damper => (DAMPER, true),
    };
    VLine {
        x: mark.distance_m,
        color,
        dashed,
        label: mark.label.clone(),
    }
}
