//! The SVG canvas every plot draws on, and what the plots share: colours,
//! fonts, tick labels, the caption strip naming the case, and the fallback
//! picture when drawing fails.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Series colours (Okabe–Ito, readable by most colour-blind viewers); red is
/// kept for the limit.
pub(crate) const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];
pub(crate) const LIMIT: RGBColor = RGBColor(200, 0, 0);
pub(crate) const MARGIN: RGBColor = RGBColor(230, 120, 0);
pub(crate) const FONT: &str = "sans-serif";
/// Font sizes as plotters takes them (its SVG backend writes `size / 1.24`).
pub(crate) const TITLE_PX: u32 = 24;
pub(crate) const DESC_PX: u32 = 18;
pub(crate) const LABEL_PX: u32 = 16;

/// Draws on a white `width` × `height` canvas and returns the SVG text, or a
/// plain picture saying why when plotters reports an error (it should not
/// with an in-memory backend, but a plot must never take a response down).
pub(crate) fn render(width: u32, height: u32, draw: impl FnOnce(&Area) -> DrawResult) -> String {
    let mut svg = String::new();
    let outcome = {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(Into::into)
            .and_then(|()| draw(&root))
            .and_then(|()| root.present().map_err(Into::into))
    };
    match outcome {
        Ok(()) => {
            let end = svg.trim_end().len();
            svg.truncate(end);
            svg
        }
        Err(e) => fallback(width, height, &format!("plot failed: {e}")),
    }
}

/// Font size of the caption, and the pixels each of its lines takes.
pub(crate) const CAPTION_PX: u32 = 15;
const CAPTION_LINE_PX: u32 = 20;
/// Space left and right of the caption, and above and below it.
const CAPTION_MARGIN_PX: u32 = 12;

/// Draws as [`render`] does on a canvas `width` wide: the plot in the top
/// `height` pixels and `caption` (wrapped to the width) in a strip below,
/// so that a plot filed away from its answer still says which case it shows.
pub(crate) fn render_captioned(
    width: u32,
    height: u32,
    caption: &str,
    draw: impl FnOnce(&Area) -> DrawResult,
) -> String {
    let lines = caption_lines(caption, width.saturating_sub(2 * CAPTION_MARGIN_PX));
    let strip = if lines.is_empty() {
        0
    } else {
        lines.len() as u32 * CAPTION_LINE_PX + 2 * CAPTION_MARGIN_PX
    };
    render(width, height + strip, |root| {
        let (plot, foot) = root.split_vertically(height);
        draw_caption(&foot, &lines)?;
        draw(&plot)
    })
}

/// `caption` cut at spaces into lines no wider than `width_px` (by
/// [`text_width_px`]). A line ends after a clause (a word ending in `,` or
/// `;`) where one lies in its second half, so that "1.10 m" or "D1
/// thesis-4r" is not split; a word longer than a line keeps a line of its own.
pub(crate) fn caption_lines(caption: &str, width_px: u32) -> Vec<String> {
    let words: Vec<&str> = caption.split_whitespace().collect();
    let width = |from: usize, to: usize| text_width_px(&words[from..to].join(" "), CAPTION_PX);
    let mut lines = Vec::new();
    let mut start = 0;
    while start < words.len() {
        let mut end = start + 1;
        while end < words.len() && width(start, end + 1) <= width_px {
            end += 1;
        }
        if end < words.len() {
            let clause_end = (start + 1..=end)
                .rev()
                .find(|&k| words[k - 1].ends_with([',', ';']))
                .filter(|&k| 2 * width(start, k) >= width_px);
            end = clause_end.unwrap_or(end);
        }
        lines.push(words[start..end].join(" "));
        start = end;
    }
    lines
}

/// The caption's lines, left-aligned under a thin rule.
fn draw_caption(area: &Area, lines: &[String]) -> DrawResult {
    if lines.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let m = CAPTION_MARGIN_PX as i32;
    area.draw(&PathElement::new(
        vec![(m, 4), (w as i32 - m, 4)],
        BLACK.mix(0.3),
    ))?;
    let style = (FONT, CAPTION_PX)
        .into_font()
        .color(&BLACK.mix(0.8))
        .pos(Pos::new(HPos::Left, VPos::Top));
    for (i, line) in lines.iter().enumerate() {
        let y = m + i as i32 * CAPTION_LINE_PX as i32;
        area.draw(&Text::new(line.clone(), (m, y), style.clone()))?;
    }
    Ok(())
}

/// The area below `title`, written across the top of `root` (cut short
/// rather than run off the canvas).
pub(crate) fn titled<'a>(
    root: &Area<'a>,
    title: &str,
) -> Result<Area<'a>, Box<dyn std::error::Error>> {
    Ok(root.titled(&shorten(title, 90), (FONT, TITLE_PX))?)
}

/// A minimal SVG carrying one message.
fn fallback(width: u32, height: u32, message: &str) -> String {
    format!(
        "<svg width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" \
         xmlns=\"http://www.w3.org/2000/svg\">\n\
         <rect x=\"0\" y=\"0\" width=\"{width}\" height=\"{height}\" fill=\"#FFFFFF\"/>\n\
         <text x=\"{x}\" y=\"{y}\" text-anchor=\"middle\" font-family=\"{FONT}\" \
         font-size=\"16\">{text}</text>\n</svg>",
        x = width / 2,
        y = height / 2,
        text = escape(message),
    )
}

/// Escapes text for SVG character data and attribute values. Plotters
/// escapes what it draws; this is for the SVG written here by hand.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            other => out.push(other),
        }
    }
    out
}

/// A tick label with about three significant digits and no trailing zeros:
/// "0", "0.25", "1.5", "150", "1e-4".
pub(crate) fn tick(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() {
        return String::new();
    }
    if a < 1e-9 {
        return "0".to_string();
    }
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.0e}");
    }
    let decimals = (2.0 - a.log10().floor()).clamp(0.0, 4.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A label cut to `max` characters so that a long name cannot push the plot
/// off the canvas.
pub(crate) fn shorten(label: &str, max: usize) -> String {
    if label.chars().count() <= max {
        label.to_string()
    } else {
        let mut s: String = label.chars().take(max.saturating_sub(1)).collect();
        s.push('…');
        s
    }
}

/// Rough width in pixels of `text` at plotters size `px`, on the generous
/// side (plotters' own estimate without a font file is also per character).
pub(crate) fn text_width_px(text: &str, px: u32) -> u32 {
    (text.chars().count() as f64 * f64::from(px) * 0.48).ceil() as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_like_an_engineer_writes_them() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-2.7e-17), "0");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(1.5), "1.5");
        assert_eq!(tick(1.0), "1");
        assert_eq!(tick(150.0), "150");
        assert_eq!(tick(-45.0), "-45");
        assert_eq!(tick(0.001), "0.001");
        assert_eq!(tick(1e-4), "1e-4");
    }

    #[test]
    fn captions_wrap_at_spaces_within_the_width() {
        let caption = "acsr-240-40, span 372 m, tension 17280 N (20 % RTS), limit 150 µε pp";
        let lines = caption_lines(caption, 200);
        assert!(lines.len() > 1, "{lines:?}");
        assert_eq!(lines.join(" "), caption);
        assert!(lines
            .iter()
            .all(|l| text_width_px(l, CAPTION_PX) <= 200 || !l.contains(' ')));
        assert!(caption_lines("  ", 200).is_empty());
        // A line ends after a clause rather than between a number and its unit.
        let lines = caption_lines("aaaa aaaa aaaa, bbbb 1.10 m", 170);
        assert_eq!(lines, ["aaaa aaaa aaaa,", "bbbb 1.10 m"]);
    }

    #[test]
    fn escape_and_shorten() {
        assert_eq!(escape("a<&>\"'"), "a&lt;&amp;&gt;&quot;&apos;");
        assert_eq!(shorten("abcdef", 4), "abc…");
        assert_eq!(shorten("abc", 4), "abc");
    }
}
