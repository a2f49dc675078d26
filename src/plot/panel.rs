//! One chart panel: axes with ticks and descriptions, line series with
//! markers, horizontal reference lines, vertical marks (a clamp, a damper)
//! labelled at their top, an optional shaded band, a legend to the right of
//! the plotting area and an optional note ("no data") in its centre. The
//! response, impedance and envelope plots are all made of these.
//!
//! With a legend, a reference line's label is a legend row rather than text
//! on the line: written on the line it sat under the curves that cross it.

use super::axis::{log_ticks, plottable, Axis};
use super::canvas::{shorten, text_width_px, tick, Area, DrawResult, DESC_PX, FONT, LABEL_PX};
use plotters::coord::combinators::{BindKeyPoints, LogCoord, WithKeyPoints};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;

/// Longest legend label, in characters.
const LEGEND_CHARS: usize = 28;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Marker {
    Circle,
    Triangle,
    Square,
    Cross,
}

impl Marker {
    /// A different shape for each series, so that series differ without colour too.
    pub(crate) fn nth(i: usize) -> Marker {
        [
            Marker::Circle,
            Marker::Triangle,
            Marker::Square,
            Marker::Cross,
        ][i % 4]
    }
}

pub(crate) struct Series {
    pub label: String,
    pub color: RGBColor,
    pub marker: Option<Marker>,
    pub points: Vec<(f64, f64)>,
}

/// A horizontal line across the panel.
pub(crate) struct HLine {
    pub y: f64,
    pub color: RGBColor,
    pub width: u32,
    /// A legend row when the panel has a legend, else drawn above the line's
    /// right end; none when empty.
    pub label: String,
}

/// A vertical line across the panel at `x`, its label at the top beside it
/// (staggered downward where labels would overlap).
pub(crate) struct VLine {
    pub x: f64,
    pub color: RGBColor,
    pub dashed: bool,
    pub label: String,
}

/// One legend row: a line sample, with the series' marker if it has one.
struct LegendEntry {
    label: String,
    color: RGBColor,
    width: u32,
    marker: Option<Marker>,
}

/// A shaded region between two curves sharing their abscissae.
pub(crate) struct Band {
    pub upper: Vec<(f64, f64)>,
    pub lower: Vec<(f64, f64)>,
    pub color: RGBColor,
}

pub(crate) struct Panel<'a> {
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub hlines: Vec<HLine>,
    pub vlines: Vec<VLine>,
    pub band: Option<Band>,
    pub legend: bool,
    pub note: Option<&'a str>,
}

impl Panel<'_> {
    /// The legend's rows: every series, then every labelled reference line.
    fn legend_entries(&self) -> Vec<LegendEntry> {
        if !self.legend {
            return Vec::new();
        }
        let series = self.series.iter().map(|s| LegendEntry {
            label: shorten(&s.label, LEGEND_CHARS),
            color: s.color,
            width: 2,
            marker: s.marker,
        });
        let lines = self
            .hlines
            .iter()
            .filter(|l| !l.label.is_empty())
            .map(|l| LegendEntry {
                label: shorten(&l.label, LEGEND_CHARS),
                color: l.color,
                width: l.width,
                marker: None,
            });
        series.chain(lines).collect()
    }

    /// Pixels kept right of the plotting area for the legend.
    fn legend_width(&self) -> u32 {
        let entries = self.legend_entries();
        if entries.is_empty() {
            return 0;
        }
        let widest = entries
            .iter()
            .map(|e| text_width_px(&e.label, LABEL_PX))
            .max()
            .unwrap_or(0);
        widest + 80
    }

    /// The points of `series` as drawn: plottable ones only, placed on the axes.
    fn placed(&self, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
        points
            .iter()
            .filter(|(x, y)| plottable(*x) && plottable(*y))
            .map(|&(x, y)| (self.x.place(x), self.y.place(y)))
            .collect()
    }
}

/// Draws `panel` filling `area`.
pub(crate) fn draw_panel(area: &Area, panel: &Panel) -> DrawResult {
    let (x, y) = (panel.x.range(), panel.y.range());
    match (&panel.x, &panel.y) {
        (Axis::Linear(_), Axis::Linear(_)) => draw_in(area, x, y, panel),
        (Axis::Linear(_), Axis::Log(_)) => draw_in(area, x, log_spec(y), panel),
        (Axis::Log(_), Axis::Linear(_)) => draw_in(area, log_spec(x), y, panel),
        (Axis::Log(_), Axis::Log(_)) => draw_in(area, log_spec(x), log_spec(y), panel),
    }
}

fn log_spec(range: Range<f64>) -> WithKeyPoints<LogCoord<f64>> {
    let (bold, light) = log_ticks(&range);
    range
        .log_scale()
        .with_key_points(bold)
        .with_light_points(light)
}

fn draw_in<X, Y>(area: &Area, x_spec: X, y_spec: Y, p: &Panel) -> DrawResult
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(16 + p.legend_width())
        .x_label_area_size(52)
        .y_label_area_size(78)
        .build_cartesian_2d(x_spec, y_spec)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc)
        .y_desc(p.y_desc)
        .x_labels(9)
        .y_labels(7)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style((FONT, LABEL_PX))
        .axis_desc_style((FONT, DESC_PX))
        .draw()?;

    if let Some(band) = &p.band {
        let mut outline = p.placed(&band.upper);
        outline.extend(p.placed(&band.lower).into_iter().rev());
        if outline.len() >= 3 {
            chart.draw_series(std::iter::once(Polygon::new(
                outline,
                band.color.mix(0.18).filled(),
            )))?;
        }
    }

    let x_range = p.x.range();
    for line in p.hlines.iter().filter(|l| plottable(l.y)) {
        let y = p.y.place(line.y);
        chart.draw_series(LineSeries::new(
            [(x_range.start, y), (x_range.end, y)],
            line.color.stroke_width(line.width),
        ))?;
        if line.label.is_empty() || p.legend {
            continue;
        }
        let style = (FONT, LABEL_PX)
            .into_font()
            .color(&line.color)
            .pos(Pos::new(HPos::Right, VPos::Bottom));
        chart.plotting_area().draw(
            &(EmptyElement::at((x_range.end, y)) + Text::new(line.label.clone(), (-6, -4), style)),
        )?;
    }

    for s in &p.series {
        let points = p.placed(&s.points);
        chart.draw_series(LineSeries::new(points.clone(), s.color.stroke_width(2)))?;
        if let Some(m) = s.marker {
            draw_markers(&mut chart, &points, m, s.color)?;
        }
    }

    draw_vlines(&mut chart, p)?;

    let entries = p.legend_entries();
    if !entries.is_empty() {
        let plot = chart.plotting_area();
        let (w, _) = plot.dim_in_pixel();
        let (x, y) = plot.get_base_pixel();
        draw_legend(area, in_area(area, (x + w as i32, y)), &entries)?;
    }

    if let Some(note) = p.note {
        let plot = chart.plotting_area().strip_coord_spec();
        let (w, h) = plot.dim_in_pixel();
        let style = (FONT, DESC_PX + 3)
            .into_font()
            .color(&BLACK.mix(0.6))
            .pos(Pos::new(HPos::Center, VPos::Center));
        plot.draw(&Text::new(note, (w as i32 / 2, h as i32 / 2), style))?;
    }
    Ok(())
}

fn draw_markers<X, Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, Cartesian2d<X, Y>>,
    points: &[(f64, f64)],
    marker: Marker,
    color: RGBColor,
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let at = points.iter().copied();
    match marker {
        Marker::Circle => {
            chart.draw_series(at.map(|p| Circle::new(p, 4, color.filled())))?;
        }
        Marker::Triangle => {
            chart.draw_series(at.map(|p| TriangleMarker::new(p, 6, color.filled())))?;
        }
        Marker::Square => {
            chart.draw_series(at.map(|p| {
                EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], color.filled())
            }))?;
        }
        Marker::Cross => {
            chart.draw_series(at.map(|p| Cross::new(p, 5, color.stroke_width(2))))?;
        }
    }
    Ok(())
}

/// Each vertical mark as a line over the plot's height, its label at the
/// top (placed by [`place_labels`]).
fn draw_vlines<X, Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, Cartesian2d<X, Y>>,
    p: &Panel,
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let (x_range, y_range) = (p.x.range(), p.y.range());
    let mut marks: Vec<&VLine> = p
        .vlines
        .iter()
        .filter(|v| plottable(v.x) && x_range.contains(&v.x))
        .collect();
    marks.sort_by(|a, b| a.x.total_cmp(&b.x));
    for mark in &marks {
        let ends = [(mark.x, y_range.start), (mark.x, y_range.end)];
        let style = mark.color.stroke_width(2);
        if mark.dashed {
            chart.draw_series(DashedLineSeries::new(ends, 6, 4, style))?;
        } else {
            chart.draw_series(LineSeries::new(ends, style))?;
        }
    }
    let plot = chart.plotting_area();
    let labelled: Vec<&VLine> = marks.into_iter().filter(|m| !m.label.is_empty()).collect();
    let top_px = |m: &VLine| plot.map_coordinate(&(m.x, y_range.end)).0;
    let x_px: Vec<i32> = labelled.iter().map(|m| top_px(m)).collect();
    let places = place_labels(&labelled, &x_px, plot.get_pixel_range().0.end);
    for (mark, place) in labelled.iter().zip(places) {
        let label = label_box(mark, place);
        let text = (FONT, LABEL_PX)
            .into_font()
            .color(&mark.color)
            .pos(Pos::new(label.anchor, VPos::Top));
        plot.draw(
            &(EmptyElement::at((mark.x, y_range.end))
                + Rectangle::new(label.ground, WHITE.mix(0.85).filled())
                + Text::new(mark.label.clone(), label.at, text)),
        )?;
    }
    Ok(())
}

/// Where a mark's label goes: its row from the top, and which side of the line.
#[derive(Debug, Clone, Copy)]
struct LabelPlace {
    row: usize,
    left: bool,
}

/// Rows of one label height from the top of the plot.
const MARK_ROW_PX: i32 = LABEL_PX as i32 + 4;

/// Labels of marks at pixel columns `x_px` (ascending): right of the line,
/// or left of it near the right edge `right_px`; each in the top row where
/// it clears the label before it, else a new row lower.
fn place_labels(marks: &[&VLine], x_px: &[i32], right_px: i32) -> Vec<LabelPlace> {
    let mut row_ends: Vec<i32> = Vec::new();
    marks
        .iter()
        .zip(x_px)
        .map(|(mark, &px)| {
            let width = text_width_px(&mark.label, LABEL_PX) as i32;
            let left = px + width + 10 > right_px;
            let (from, to) = if left {
                (px - width - 8, px)
            } else {
                (px, px + width + 8)
            };
            let row = row_ends
                .iter()
                .position(|&end| end < from)
                .unwrap_or(row_ends.len());
            if row == row_ends.len() {
                row_ends.push(to);
            } else {
                row_ends[row] = to;
            }
            LabelPlace { row, left }
        })
        .collect()
}

/// A mark's label in pixels from the mark's top end: its light ground (so
/// that a curve under it does not strike it out), where the text starts and
/// which way it is anchored.
struct LabelBox {
    ground: [(i32, i32); 2],
    at: (i32, i32),
    anchor: HPos,
}

fn label_box(mark: &VLine, place: LabelPlace) -> LabelBox {
    let width = text_width_px(&mark.label, LABEL_PX) as i32;
    let top = 4 + MARK_ROW_PX * place.row as i32;
    let bottom = top + MARK_ROW_PX - 3;
    if place.left {
        LabelBox {
            ground: [(-width - 6, top - 1), (-2, bottom)],
            at: (-4, top),
            anchor: HPos::Right,
        }
    } else {
        LabelBox {
            ground: [(2, top - 1), (width + 6, bottom)],
            at: (4, top),
            anchor: HPos::Left,
        }
    }
}

/// The legend, in the margin right of the plotting area. Drawn by hand on the
/// panel's area: plotters clips every element to the area it is drawn on, so
/// its own legend would have to sit inside the plotting area, over the data.
fn draw_legend(area: &Area, plot_right_top: (i32, i32), entries: &[LegendEntry]) -> DrawResult {
    let (x0, y0) = (plot_right_top.0 + 16, plot_right_top.1 + 4);
    let widest = entries
        .iter()
        .map(|e| text_width_px(&e.label, LABEL_PX))
        .max()
        .unwrap_or(0) as i32;
    let row = LABEL_PX as i32 + 8;
    let (w, h) = (widest + 54, row * entries.len() as i32 + 8);
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        BLACK.mix(0.4),
    ))?;
    for (i, entry) in entries.iter().enumerate() {
        let at = (x0 + 8, y0 + 4 + row * i as i32 + row / 2);
        draw_glyph(area, at, entry)?;
        let style = (FONT, LABEL_PX)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new(entry.label.clone(), (at.0 + 38, at.1), style))?;
    }
    Ok(())
}

/// A legend sample at `at`: a short line with the entry's marker on it.
fn draw_glyph(area: &Area, at: (i32, i32), entry: &LegendEntry) -> DrawResult {
    let color = entry.color;
    let line = EmptyElement::at(at)
        + PathElement::new(vec![(0, 0), (28, 0)], color.stroke_width(entry.width));
    match entry.marker {
        None => area.draw(&line)?,
        Some(Marker::Circle) => area.draw(&(line + Circle::new((14, 0), 4, color.filled())))?,
        Some(Marker::Triangle) => {
            area.draw(&(line + TriangleMarker::new((14, 0), 6, color.filled())))?
        }
        Some(Marker::Square) => {
            area.draw(&(line + Rectangle::new([(10, -4), (18, 4)], color.filled())))?
        }
        Some(Marker::Cross) => {
            area.draw(&(line + Cross::new((14, 0), 5, color.stroke_width(2))))?
        }
    }
    Ok(())
}

/// Where a point of the plotting area lies in `area`'s own pixels.
pub(crate) fn in_area(area: &Area, backend: (i32, i32)) -> (i32, i32) {
    let (ax, ay) = area.get_base_pixel();
    (backend.0 - ax, backend.1 - ay)
}
