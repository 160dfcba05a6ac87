//! Line plots: several named curves with a legend, labelled axes with round ticks and a title.
//! One y axis: to compare curves of different scales, normalise them before plotting.

use super::axes::{Axis, Frame, Style};
use super::canvas::{Canvas, Color, TextStyle, WHITE};
use super::font::{self, HAlign, VAlign};
use image::RgbImage;

/// The colours given to series without one, in order (Tableau 10).
pub fn palette(i: usize) -> Color {
    colorous::TABLEAU10[i % colorous::TABLEAU10.len()].as_array()
}

/// One named curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Its name in the legend; empty to leave it out of the legend.
    pub name: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values, as many as x; a non-finite value breaks the curve.
    pub y: Vec<f64>,
    /// Colour; `None` takes the next of [`palette`].
    pub color: Option<Color>,
    /// Line width in px.
    pub width: f32,
    /// Dashed instead of solid (tells curves apart in greyscale print).
    pub dashed: bool,
}

impl Series {
    /// A solid curve 2.5 px wide in the next palette colour.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series {
            name: name.into(),
            x,
            y,
            color: None,
            width: 2.5,
            dashed: false,
        }
    }

    /// The same curve in `color`.
    pub fn with_color(mut self, color: Color) -> Series {
        self.color = Some(color);
        self
    }

    /// The same curve, dashed.
    pub fn dashed(mut self) -> Series {
        self.dashed = true;
        self
    }

    /// The same curve, `width` px wide.
    pub fn with_width(mut self, width: f32) -> Series {
        self.width = width;
        self
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The inside corner that covers the fewest curve points (upper right on a tie).
    #[default]
    Best,
    /// Inside, upper right.
    UpperRight,
    /// Inside, upper left.
    UpperLeft,
    /// Inside, lower left.
    LowerLeft,
    /// Inside, lower right.
    LowerRight,
    /// No legend.
    Hidden,
}

/// How to draw a line plot.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlotOptions {
    /// Title above the plot; empty for none.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// x range; `None`: the data's range.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None`: the data's range with 5 % margins.
    pub y_range: Option<(f64, f64)>,
    /// x values are degrees (ticks at 15, 30, 45, 90° where they fit).
    pub x_degrees: bool,
    /// Size of the plot area in px [width, height].
    pub plot_size: [u32; 2],
    /// Font size of tick labels and legend in px.
    pub font_size: f32,
    /// Light grid lines at the ticks.
    pub grid: bool,
    /// Legend placement.
    pub legend: LegendPosition,
}

impl Default for LinePlotOptions {
    fn default() -> LinePlotOptions {
        LinePlotOptions {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_range: None,
            y_range: None,
            x_degrees: false,
            plot_size: [640, 400],
            font_size: 20.0,
            grid: true,
            legend: LegendPosition::Best,
        }
    }
}

/// The range of the finite values of `values`, or `None`.
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |r, v| match r {
        None => Some((v, v)),
        Some((a, b)) => Some((a.min(v), b.max(v))),
    })
}

/// Widens an empty range so it can be drawn.
fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - d, hi + d)
    }
}

/// Renders curves as a line plot.
pub fn render_lines(series: &[Series], opts: &LinePlotOptions) -> RgbImage {
    render(series, opts).0
}

/// [`render_lines`], also returning the frame (for tests).
pub(crate) fn render(series: &[Series], opts: &LinePlotOptions) -> (RgbImage, Frame) {
    let style = Style::new(opts.font_size);
    let (frame, [width, height]) = layout(series, opts, &style);
    let mut canvas = Canvas::new(width as u32, height as u32, WHITE);
    if opts.grid {
        frame.draw_grid(&mut canvas, [225, 225, 225]);
    }
    let points = draw_series(&mut canvas, &frame, series);
    frame.draw_axes(&mut canvas, &style);
    let (cx, y) = (
        frame.x0 as f32 + frame.w as f32 / 2.0,
        style.pad() + style.gap(),
    );
    style.draw_title(&mut canvas, &opts.title, cx, y as f32);
    let entries: Vec<(&Series, Color)> = series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.name.is_empty())
        .map(|(k, s)| (s, s.color.unwrap_or_else(|| palette(k))))
        .collect();
    if opts.legend != LegendPosition::Hidden && !entries.is_empty() {
        draw_legend(&mut canvas, &frame, &style, &entries, opts.legend, &points);
    }
    (canvas.img, frame)
}

/// The x and y ranges shown: as given, or the data's (x where y is finite; y over the x shown,
/// with 5 % margins).
fn data_ranges(series: &[Series], opts: &LinePlotOptions) -> [(f64, f64); 2] {
    let (x_lo, x_hi) = opts
        .x_range
        .or_else(|| {
            range(series.iter().flat_map(|s| {
                s.x.iter()
                    .zip(&s.y)
                    .filter(|(_, y)| y.is_finite())
                    .map(|(x, _)| *x)
            }))
        })
        .unwrap_or((0.0, 1.0));
    let (x_lo, x_hi) = widen(x_lo, x_hi);
    let y = match opts.y_range {
        Some(r) => widen(r.0, r.1),
        None => {
            let in_x = |x: f64| x >= x_lo.min(x_hi) && x <= x_hi.max(x_lo);
            let (a, b) = range(series.iter().flat_map(|s| {
                s.x.iter()
                    .zip(&s.y)
                    .filter(move |(x, _)| in_x(**x))
                    .map(|(_, y)| *y)
            }))
            .unwrap_or((0.0, 1.0));
            let (a, b) = widen(a, b);
            (a - 0.05 * (b - a), b + 0.05 * (b - a))
        }
    };
    [(x_lo, x_hi), y]
}

/// The plot's frame with its axes, and the picture's size [width, height] around it.
fn layout(series: &[Series], opts: &LinePlotOptions, style: &Style) -> (Frame, [i32; 2]) {
    let [pw, ph] = opts.plot_size.map(|s| s.max(10) as i32);
    let [(x_lo, x_hi), (y_lo, y_hi)] = data_ranges(series, opts);
    let x_ticks = style.tick_count(pw, 4.5, 10);
    let x_axis = Axis::linear(&opts.x_label, x_lo, x_hi, x_ticks, opts.x_degrees);
    let y_ticks = style.tick_count(ph, 3.0, 10);
    let y_axis = Axis::linear(&opts.y_label, y_lo, y_hi, y_ticks, false);
    let (pad, gap) = (style.pad(), style.gap());
    let top = pad + style.title_height(&opts.title) + Frame::top_margin(style, &y_axis).max(gap);
    let left = pad + Frame::left_margin(style, &y_axis);
    let right = Frame::right_overhang(style, &x_axis).max(style.stroke() + gap) + pad;
    let (width, shift) = style.widen_for_title(&opts.title, left + pw + right);
    let height = top + ph + Frame::bottom_margin(style, &x_axis) + pad;
    let frame = Frame::new(left + shift, top, [pw, ph], x_axis, y_axis);
    (frame, [width, height])
}

/// The (on, off) lengths of a dashed line `width` px wide, or `None` for a solid one.
fn dash(dashed: bool, width: f32) -> Option<(f32, f32)> {
    dashed.then_some((3.0 * width + 4.0, 2.0 * width + 3.0))
}

/// The curves, clipped to the plot; returns points along them (eight a segment) for placing
/// the legend.
fn draw_series(canvas: &mut Canvas, frame: &Frame, series: &[Series]) -> Vec<(f32, f32)> {
    canvas.clip = Some(frame.pixels());
    let mut pixel_points = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let color = s.color.unwrap_or_else(|| palette(k));
        let pts: Vec<(f32, f32)> =
            s.x.iter()
                .zip(&s.y)
                .map(|(&x, &y)| {
                    if x.is_finite() && y.is_finite() {
                        (frame.px(x) as f32, frame.py(y) as f32)
                    } else {
                        (f32::NAN, f32::NAN)
                    }
                })
                .collect();
        canvas.polyline(&pts, s.width, color, dash(s.dashed, s.width));
        for w in pts.windows(2) {
            for u in 0..8 {
                let f = u as f32 / 8.0;
                pixel_points.push((
                    w[0].0 + f * (w[1].0 - w[0].0),
                    w[0].1 + f * (w[1].1 - w[0].1),
                ));
            }
        }
        pixel_points.extend(pts.last().copied());
    }
    canvas.clip = None;
    pixel_points
}

/// The legend box inside a corner of the plot.
fn draw_legend(
    canvas: &mut Canvas,
    frame: &Frame,
    style: &Style,
    entries: &[(&Series, Color)],
    position: LegendPosition,
    points: &[(f32, f32)],
) {
    let size = style.font;
    let gap = style.gap() as f32;
    let sample = 2.2 * size;
    let row = (size * 1.35).round();
    let text_w = entries
        .iter()
        .map(|(s, _)| font::text_width(&s.name, size))
        .fold(0.0, f32::max);
    let (bw, bh) = (
        gap * 3.0 + sample + text_w + gap,
        2.0 * gap + row * entries.len() as f32,
    );
    let inset = 1.5 * gap;
    let (x0, y0) = (frame.x0 as f32, frame.y0 as f32);
    let (x1, y1) = (x0 + frame.w as f32, y0 + frame.h as f32);
    let corner = |p: LegendPosition| match p {
        LegendPosition::UpperLeft => (x0 + inset, y0 + inset),
        LegendPosition::LowerLeft => (x0 + inset, y1 - inset - bh),
        LegendPosition::LowerRight => (x1 - inset - bw, y1 - inset - bh),
        _ => (x1 - inset - bw, y0 + inset),
    };
    let chosen = if position == LegendPosition::Best {
        let candidates = [
            LegendPosition::UpperRight,
            LegendPosition::UpperLeft,
            LegendPosition::LowerRight,
            LegendPosition::LowerLeft,
        ];
        let covered = |p: LegendPosition| {
            let (bx, by) = corner(p);
            points
                .iter()
                .filter(|q| {
                    q.0 >= bx - 3.0
                        && q.0 <= bx + bw + 3.0
                        && q.1 >= by - 3.0
                        && q.1 <= by + bh + 3.0
                })
                .count()
        };
        *candidates
            .iter()
            .min_by_key(|p| covered(**p))
            .expect("four corners")
    } else {
        position
    };
    let (bx, by) = corner(chosen);
    let (ix0, iy0, ix1, iy1) = (
        bx.round() as i32,
        by.round() as i32,
        (bx + bw).round() as i32,
        (by + bh).round() as i32,
    );
    canvas.fill_rect_alpha(ix0, iy0, ix1, iy1, WHITE, 0.9);
    canvas.frame_rect(ix0, iy0, ix1, iy1, 1, [150, 150, 150]);
    for (k, (s, color)) in entries.iter().enumerate() {
        let cy = by + gap + row * (k as f32 + 0.5);
        let sample_line = [(bx + 1.5 * gap, cy), (bx + 1.5 * gap + sample, cy)];
        canvas.polyline(&sample_line, s.width, *color, dash(s.dashed, s.width));
        let beside = TextStyle::new(size, HAlign::Left, VAlign::Center);
        canvas.text(&s.name, bx + 2.5 * gap + sample, cy, beside);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::plot::canvas::BLACK;

    #[test]
    fn curves_land_where_their_values_are_and_the_legend_avoids_them() {
        // a rising line from (0, 0) to (10, 1): the legend must not take the upper right
        let x: Vec<f64> = (0..=100).map(|i| i as f64 / 10.0).collect();
        let y: Vec<f64> = x.iter().map(|v| v / 10.0).collect();
        let red = [220, 20, 20];
        let s = Series::new("rising", x, y).with_color(red);
        let opts = LinePlotOptions {
            x_range: Some((0.0, 10.0)),
            y_range: Some((0.0, 1.0)),
            plot_size: [300, 200],
            ..LinePlotOptions::default()
        };
        let (img, frame) = render(&[s], &opts);
        // at x = 5 the curve is at y = 0.5: the middle of the plot
        let (px, py) = (frame.px(5.0) as u32, frame.py(0.5) as u32);
        assert_eq!((px, py), ((frame.x0 + 150) as u32, (frame.y0 + 100) as u32));
        assert_eq!(img.get_pixel(px, py).0, red);
        // the upper left corner is empty of the curve, so the legend goes there (its text is black)
        let dark_in = |x0: i32, y0: i32| {
            (x0..x0 + 120)
                .flat_map(|x| (y0..y0 + 25).map(move |y| (x, y)))
                .filter(|&(x, y)| img.get_pixel(x as u32, y as u32).0 == BLACK)
                .count()
        };
        assert!(
            dark_in(frame.x0 + 5, frame.y0 + 5) > 0,
            "no legend upper left"
        );
        assert_eq!(dark_in(frame.x0 + frame.w - 125, frame.y0 + 5), 0);
        // the frame and tick labels exist outside the plot area
        assert_eq!(img.get_pixel((frame.x0 - 1) as u32, py).0, BLACK);
    }
}
