//! Strain against wind speed: the picture that answers "does this span stay
//! under the limit across the aeolian band, with and without dampers?".

use super::axis::{plottable, Axis, AxisRule};
use super::canvas::{render_captioned, titled, LIMIT, PALETTE};
use super::panel::{draw_panel, HLine, Marker, Panel, Series};
use crate::aeolian::response::{ResonanceResult, SpanResponse};

const TITLE: &str = "Worst clamp strain across the aeolian band";
const Y_DESC: &str = "worst strain / limit";
const X_DESC: &str = "wind speed (m/s)";

/// The worst counted clamp ratio at each resonance against its wind speed,
/// one curve per `(label, response)` (e.g. "bare span", "with dampers"), with
/// the limit (ratio 1) drawn as a red line whose legend row reads "limit"
/// and `limit_label` (e.g. "150 µε pp"), and `caption` (the case: conductor,
/// span, tension, dampers, limit) under the plot.
///
/// The ratio axis is linear from zero when the largest plotted ratio is less
/// than 20 times the smallest positive one, logarithmic otherwise (a bare span
/// ten times over the limit would flatten the damped curve onto the axis);
/// on a log axis a resonance without sustained vibration (ratio 0) sits on
/// the axis floor. Resonances without a counted clamp, or with a non-finite
/// ratio or wind speed, are left out; with nothing left the frame is drawn
/// with "no data".
pub fn response_svg(series: &[(&str, &SpanResponse)], limit_label: &str, caption: &str) -> String {
    let curves: Vec<Series> = series
        .iter()
        .enumerate()
        .map(|(i, (label, response))| Series {
            label: (*label).to_string(),
            color: PALETTE[i % PALETTE.len()],
            marker: Some(Marker::nth(i)),
            points: worst_ratio_by_wind(response),
        })
        .collect();
    let points = || curves.iter().flat_map(|c| c.points.iter().copied());
    let x = AxisRule::spread(0.05, 0.0..8.0).choose(points().map(|p| p.0));
    let y = AxisRule::magnitude(vec![1.0], 0.0..1.2).choose(points().map(|p| p.1));
    let y_desc = match y {
        Axis::Linear(_) => Y_DESC.to_string(),
        Axis::Log(_) => format!("{Y_DESC} (log scale)"),
    };
    let empty = points().next().is_none();
    let label = limit_label.trim();
    let panel = Panel {
        x_desc: X_DESC,
        y_desc: &y_desc,
        x,
        y,
        series: curves,
        hlines: vec![HLine {
            y: 1.0,
            color: LIMIT,
            width: 2,
            label: if label.is_empty() {
                "limit".to_string()
            } else {
                format!("limit {label}")
            },
        }],
        vlines: Vec::new(),
        band: None,
        legend: true,
        note: empty.then_some("no data"),
    };
    render_captioned(900, 540, caption, |root| {
        let area = titled(root, TITLE)?;
        draw_panel(&area, &panel)
    })
}

/// `(wind speed, worst counted ratio)` of each resonance that has one, by wind speed.
fn worst_ratio_by_wind(response: &SpanResponse) -> Vec<(f64, f64)> {
    let mut points: Vec<(f64, f64)> = response
        .resonances
        .iter()
        .filter(|r| plottable(r.wind_speed_m_s))
        .filter_map(|r| worst_counted_ratio(r).map(|ratio| (r.wind_speed_m_s, ratio)))
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points
}

fn worst_counted_ratio(resonance: &ResonanceResult) -> Option<f64> {
    resonance
        .clamps
        .iter()
        .filter(|c| c.counted && plottable(c.ratio))
        .map(|c| c.ratio)
        .reduce(f64::max)
}
