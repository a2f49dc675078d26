//! The optimiser's designs side by side: one horizontal bar per design (best
//! per damper count, rules of thumb…) at its worst strain ratio, against the
//! limit and the margin the engineer asked for. A legend under the chart says
//! what the colours and the two lines mean, so the chart reads on its own
//! when filed.

use super::axis::{plottable, AxisRule};
use super::canvas::{
    render_captioned, shorten, text_width_px, tick, titled, Area, DrawResult, DESC_PX, FONT,
    LABEL_PX, LIMIT, MARGIN,
};
use super::panel::in_area;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const X_DESC: &str = "worst strain / limit";
const NAME_CHARS: usize = 36;
const ROW_PX: u32 = 34;
/// Bars within the margin (amber between the margin line and the limit, red over it).
const WITHIN: RGBColor = RGBColor(0, 158, 115);
/// Height of the legend strip under the chart: two rows.
const LEGEND_PX: u32 = 64;
const LEGEND_ROW_PX: i32 = 26;

/// One bar per `(name, worst ratio)`, first at the top, coloured green
/// below `margin_line`, amber between it and the limit, red over the limit,
/// with its value written at its end. `margin_line` is where the dashed
/// margin line goes, `1 − margin` (0.9 for the optimiser's margin 0.1); one
/// outside (0, 1) or non-finite draws no margin line. The limit is the red
/// line at 1. The axis is always linear from zero: bar lengths on a log
/// axis would mislead. A design whose ratio is not finite keeps its row,
/// marked "no result", so a failed evaluation is seen rather than hidden.
/// Under the chart, a legend of the three colours and the two lines, then
/// `caption` (the case).
pub fn ratio_bars_svg(
    items: &[(String, f64)],
    margin_line: f64,
    title: &str,
    caption: &str,
) -> String {
    let margin_at =
        (plottable(margin_line) && margin_line > 0.0 && margin_line < 1.0).then_some(margin_line);
    let rows = items.len();
    let chart_px = 150 + ROW_PX * rows.max(4) as u32;
    render_captioned(900, chart_px + LEGEND_PX, caption, |root| {
        let (chart, legend) = root.split_vertically(chart_px);
        draw(&titled(&chart, title)?, items, margin_at)?;
        draw_legend(&legend, &legend_rows(margin_at))
    })
}

/// What a legend item shows beside its text.
enum Swatch {
    /// A bar's colour.
    Fill(RGBColor),
    /// A line's colour and dash.
    Line { color: RGBColor, dashed: bool },
}

/// The legend's two rows: the bar colours, then the lines. Without a
/// margin line there is no amber band, and green means within the limit.
fn legend_rows(margin_at: Option<f64>) -> [Vec<(Swatch, String)>; 2] {
    let over = (Swatch::Fill(LIMIT), "over the limit (> 1)".to_string());
    let limit = Swatch::Line {
        color: LIMIT,
        dashed: false,
    };
    match margin_at {
        Some(m) => [
            vec![
                (
                    Swatch::Fill(WITHIN),
                    format!("within the margin (≤ {})", tick(m)),
                ),
                (
                    Swatch::Fill(MARGIN),
                    "between the margin line and the limit".to_string(),
                ),
                over,
            ],
            vec![
                (
                    Swatch::Line {
                        color: MARGIN,
                        dashed: true,
                    },
                    format!("dashed: margin line at 1 − margin = {}", tick(m)),
                ),
                (limit, "solid: limit, ratio 1".to_string()),
            ],
        ],
        None => [
            vec![
                (Swatch::Fill(WITHIN), "within the limit (≤ 1)".to_string()),
                over,
            ],
            vec![(limit, "solid: limit, ratio 1".to_string())],
        ],
    }
}

/// The legend rows left to right from the chart's left edge.
fn draw_legend(area: &Area, rows: &[Vec<(Swatch, String)>; 2]) -> DrawResult {
    let text = (FONT, LABEL_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in rows.iter().enumerate() {
        let y = 12 + LEGEND_ROW_PX * r as i32;
        let mut x = 24;
        for (swatch, label) in row {
            match swatch {
                Swatch::Fill(colour) => {
                    area.draw(&Rectangle::new(
                        [(x, y - 7), (x + 22, y + 7)],
                        colour.filled(),
                    ))?;
                }
                Swatch::Line { color, dashed } => {
                    let style = color.stroke_width(2);
                    if *dashed {
                        for k in 0..2 {
                            let from = x + 13 * k;
                            area.draw(&PathElement::new(vec![(from, y), (from + 8, y)], style))?;
                        }
                    } else {
                        area.draw(&PathElement::new(vec![(x, y), (x + 22, y)], style))?;
                    }
                }
            }
            area.draw(&Text::new(label.clone(), (x + 30, y), text.clone()))?;
            x += 30 + text_width_px(label, LABEL_PX) as i32 + 28;
        }
    }
    Ok(())
}

fn draw(area: &Area, items: &[(String, f64)], margin_at: Option<f64>) -> DrawResult {
    let n = items.len();
    let x = AxisRule {
        allow_log: false,
        from_zero: true,
        include: std::iter::once(1.0).chain(margin_at).collect(),
        pad: 0.12,
        empty: 0.0..1.2,
    }
    .choose(items.iter().map(|i| i.1))
    .range();
    let names: Vec<String> = items.iter().map(|i| shorten(&i.0, NAME_CHARS)).collect();
    let name_px = names
        .iter()
        .map(|s| text_width_px(s, LABEL_PX))
        .max()
        .unwrap_or(0);
    let top = n.max(1) as f64;

    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_top(30)
        .margin_right(24)
        .x_label_area_size(52)
        .y_label_area_size(name_px + 24)
        .build_cartesian_2d(x.clone(), 0.0..top)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .x_desc(X_DESC)
        .x_labels(9)
        .x_label_formatter(&|v| tick(*v))
        .label_style((FONT, LABEL_PX))
        .axis_desc_style((FONT, DESC_PX))
        .draw()?;

    let style = |h: HPos, colour: &RGBColor| {
        (FONT, LABEL_PX)
            .into_font()
            .color(colour)
            .pos(Pos::new(h, VPos::Center))
    };
    // Names and line labels lie outside the plotting area, which would clip
    // them: they are drawn on `area`, at the plotting area's pixels.
    let plot = chart.plotting_area().clone();
    let at = |x: f64, y: f64| in_area(area, plot.map_coordinate(&(x, y)));
    for (row, ((_, ratio), name)) in items.iter().zip(&names).enumerate() {
        let centre = top - row as f64 - 0.5;
        let (px, py) = at(x.start, centre);
        area.draw(&Text::new(
            name.clone(),
            (px - 8, py),
            style(HPos::Right, &BLACK),
        ))?;
        if !plottable(*ratio) {
            chart.plotting_area().draw(
                &(EmptyElement::at((0.0, centre))
                    + Text::new("no result", (6, 0), style(HPos::Left, &LIMIT))),
            )?;
            continue;
        }
        let colour = if *ratio > 1.0 {
            LIMIT
        } else if margin_at.is_some_and(|m| *ratio > m) {
            MARGIN
        } else {
            WITHIN
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [(0.0, centre - 0.32), (*ratio, centre + 0.32)],
            colour.filled(),
        )))?;
    }

    let label_style = |h: HPos, colour: &RGBColor| {
        (FONT, LABEL_PX)
            .into_font()
            .color(colour)
            .pos(Pos::new(h, VPos::Bottom))
    };
    if let Some(m) = margin_at {
        chart.draw_series(DashedLineSeries::new(
            [(m, 0.0), (m, top)],
            8,
            5,
            MARGIN.stroke_width(2),
        ))?;
        let (px, py) = at(m, top);
        area.draw(&Text::new(
            format!("1 − margin = {}", tick(m)),
            (px - 4, py - 4),
            label_style(HPos::Right, &MARGIN),
        ))?;
    }
    chart.draw_series(LineSeries::new(
        [(1.0, 0.0), (1.0, top)],
        LIMIT.stroke_width(2),
    ))?;
    let (px, py) = at(1.0, top);
    area.draw(&Text::new(
        "limit",
        (px + 4, py - 4),
        label_style(HPos::Left, &LIMIT),
    ))?;

    // Values last, on a white ground, so that the lines do not strike them out.
    for (row, (_, ratio)) in items.iter().enumerate() {
        if !plottable(*ratio) {
            continue;
        }
        let value = tick(*ratio);
        let w = text_width_px(&value, LABEL_PX) as i32;
        let half = LABEL_PX as i32 / 2 + 1;
        chart.plotting_area().draw(
            &(EmptyElement::at((ratio.max(0.0), top - row as f64 - 0.5))
                + Rectangle::new([(3, -half), (w + 9, half)], WHITE.mix(0.85).filled())
                + Text::new(value, (6, 0), style(HPos::Left, &BLACK))),
        )?;
    }

    if n == 0 {
        let plot = chart.plotting_area().strip_coord_spec();
        let (w, h) = plot.dim_in_pixel();
        let note = (FONT, DESC_PX + 3)
            .into_font()
            .color(&BLACK.mix(0.6))
            .pos(Pos::new(HPos::Center, VPos::Center));
        plot.draw(&Text::new("no data", (w as i32 / 2, h as i32 / 2), note))?;
    }
    Ok(())
}
