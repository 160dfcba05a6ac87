//! The frame shared by every plot: a rectangle of data, axes with outward ticks, tick labels,
//! axis labels (the y label turned to read bottom to top) and an optional "×10ⁿ" factor.

use super::canvas::{BLACK, Canvas, Color, TextStyle};
use super::font::{self, HAlign, VAlign};
use super::ticks;

/// Text sizes and stroke widths derived from one font size.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Style {
    /// Tick labels, legends, axis labels (px per em).
    pub font: f32,
}

impl Style {
    pub fn new(font: f32) -> Style {
        Style {
            font: font.max(6.0),
        }
    }
    /// Axis labels.
    pub fn label_font(&self) -> f32 {
        self.font * 1.05
    }
    /// Titles.
    pub fn title_font(&self) -> f32 {
        self.font * 1.15
    }
    /// Frame and tick stroke, px.
    pub fn stroke(&self) -> i32 {
        (self.font / 11.0).round().max(1.0) as i32
    }
    /// Tick length, px.
    pub fn tick(&self) -> i32 {
        (self.font * 0.35).round().max(3.0) as i32
    }
    /// Gap between a tick and its label, or between stacked texts, px.
    pub fn gap(&self) -> i32 {
        (self.font * 0.3).round().max(2.0) as i32
    }
    /// Outer padding of the picture, px.
    pub fn pad(&self) -> i32 {
        (self.font * 0.6).round() as i32
    }
    /// Height of one line of text (ascender and descent), px.
    pub fn text_height(&self, size: f32) -> i32 {
        let m = font::metrics(size);
        (m.ascender + m.descent).ceil() as i32
    }
    /// The room a title line takes above a plot, px (0 without a title).
    pub fn title_height(&self, title: &str) -> i32 {
        if title.is_empty() {
            0
        } else {
            self.text_height(self.title_font()) + 2 * self.gap()
        }
    }
    /// About how many ticks fit along `length` px, one every `ems` font sizes: 3 to `most`.
    pub fn tick_count(&self, length: i32, ems: f32, most: usize) -> usize {
        (length as f32 / (self.font * ems))
            .round()
            .clamp(3.0, most as f32) as usize
    }
    /// A picture `width` px wide, widened to hold `title` with the padding on both sides:
    /// the new width and how far its content moves right to stay centred.
    pub fn widen_for_title(&self, title: &str, width: i32) -> (i32, i32) {
        let need = font::text_width(title, self.title_font()).ceil() as i32 + 2 * self.pad();
        (width.max(need), ((need - width) / 2).max(0))
    }
    /// Draws `title` (if any) with the top of its capitals at y, centred on cx.
    pub fn draw_title(&self, canvas: &mut Canvas, title: &str, cx: f32, y: f32) {
        if !title.is_empty() {
            let how = TextStyle::new(self.title_font(), HAlign::Center, VAlign::Top);
            canvas.text(title, cx, y, how);
        }
    }
}

/// One axis: the values at the two edges of the plot, its ticks and labels.
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    /// Axis label (`"q2 [deg]"`); empty for none.
    pub label: String,
    /// The value at the left (x) or bottom (y) edge.
    pub lo: f64,
    /// The value at the right (x) or top (y) edge.
    pub hi: f64,
    /// Map log10 of the values linearly instead of the values.
    pub log: bool,
    /// Tick values.
    pub ticks: Vec<f64>,
    /// Tick labels, one per tick.
    pub labels: Vec<String>,
    /// "×10ⁿ" by which labels are to be multiplied, if any.
    pub factor: Option<String>,
}

impl Axis {
    /// A linear axis over [lo, hi] with about `target` round ticks.
    pub fn linear(label: &str, lo: f64, hi: f64, target: usize, degrees: bool) -> Axis {
        let ticks = ticks::nice_ticks(lo, hi, target, degrees);
        let e = if degrees {
            0
        } else {
            ticks::offset_exponent(lo, hi)
        };
        let labels = ticks::labels(&ticks, e);
        Axis {
            label: label.to_string(),
            lo,
            hi,
            log: false,
            ticks,
            labels,
            factor: (e != 0).then(|| ticks::times_ten_to(e)),
        }
    }

    /// A log10 axis over [lo, hi], lo > 0.
    pub fn log(label: &str, lo: f64, hi: f64, target: usize) -> Axis {
        let ticks = ticks::log_ticks(lo, hi, target);
        let labels = ticks::log_labels(&ticks);
        Axis {
            label: label.to_string(),
            lo,
            hi,
            log: true,
            ticks,
            labels,
            factor: None,
        }
    }

    /// Where `v` lies between the edges, 0 at `lo`, 1 at `hi` (not clamped).
    pub fn frac(&self, v: f64) -> f64 {
        if self.log {
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// The width of the widest tick label at `size`, px.
    pub fn max_label_width(&self, size: f32) -> f32 {
        self.labels
            .iter()
            .map(|l| font::text_width(l, size))
            .fold(0.0, f32::max)
    }
}

/// A rectangle of data with its two axes. The plot occupies pixels [x0, x0+w) × [y0, y0+h);
/// the frame is drawn outside it, so no data pixel is hidden.
#[derive(Debug, Clone)]
pub(crate) struct Frame {
    pub x0: i32,
    pub y0: i32,
    pub w: i32,
    pub h: i32,
    pub x: Axis,
    pub y: Axis,
}

impl Frame {
    /// The plot of `size` = [w, h] px with its top left pixel at (x0, y0).
    pub fn new(x0: i32, y0: i32, [w, h]: [i32; 2], x: Axis, y: Axis) -> Frame {
        Frame { x0, y0, w, h, x, y }
    }

    /// The plot's pixels [x0, x1) × [y0, y1) as [x0, y0, x1, y1] (a canvas clip).
    pub fn pixels(&self) -> [i32; 4] {
        [self.x0, self.y0, self.x0 + self.w, self.y0 + self.h]
    }

    /// Pixel x (continuous; pixel i spans [i, i+1)) of the value `v` on the x axis.
    pub fn px(&self, v: f64) -> f64 {
        self.x0 as f64 + self.x.frac(v) * self.w as f64
    }

    /// Pixel y (continuous, growing downwards) of the value `v` on the y axis.
    pub fn py(&self, v: f64) -> f64 {
        self.y0 as f64 + self.h as f64 - self.y.frac(v) * self.h as f64
    }

    /// The space the y axis needs left of the plot, px.
    pub fn left_margin(style: &Style, y: &Axis) -> i32 {
        let mut m = style.stroke() + style.tick() + style.gap();
        m += y.max_label_width(style.font).ceil() as i32;
        if !y.label.is_empty() {
            m += style.gap() + style.text_height(style.label_font()) + style.gap();
        }
        m
    }

    /// The space the x axis needs below the plot, px.
    pub fn bottom_margin(style: &Style, x: &Axis) -> i32 {
        let mut m = style.stroke() + style.tick() + style.gap() + style.text_height(style.font);
        if !x.label.is_empty() {
            m += style.gap() * 2 + style.text_height(style.label_font());
        }
        m
    }

    /// The space the "×10ⁿ" of the y axis needs above the plot, px (0 without one).
    pub fn top_margin(style: &Style, y: &Axis) -> i32 {
        if y.factor.is_some() {
            style.text_height(style.font) + style.gap()
        } else {
            0
        }
    }

    /// The space the x labels stick out right of the plot (half the last label), px.
    pub fn right_overhang(style: &Style, x: &Axis) -> i32 {
        let last = x
            .labels
            .last()
            .map(|l| font::text_width(l, style.font))
            .unwrap_or(0.0);
        let extra = x
            .factor
            .as_ref()
            .map(|f| font::text_width(f, style.font) + style.gap() as f32)
            .unwrap_or(0.0);
        (0.5 * last + extra).ceil() as i32
    }

    /// Light lines at the ticks, under the data.
    pub fn draw_grid(&self, canvas: &mut Canvas, color: Color) {
        for &t in &self.x.ticks {
            let x = self.px(t).floor() as i32;
            if x > self.x0 && x < self.x0 + self.w - 1 {
                canvas.fill_rect(x, self.y0, x + 1, self.y0 + self.h, color);
            }
        }
        for &t in &self.y.ticks {
            let y = self.py(t).floor() as i32;
            if y > self.y0 && y < self.y0 + self.h - 1 {
                canvas.fill_rect(self.x0, y, self.x0 + self.w, y + 1, color);
            }
        }
    }

    /// The frame, ticks, tick labels, axis labels and factors.
    pub fn draw_axes(&self, canvas: &mut Canvas, style: &Style) {
        let sw = style.stroke();
        let tick = style.tick();
        let gap = style.gap();
        let (x1, y1) = (self.x0 + self.w, self.y0 + self.h);
        canvas.frame_rect(self.x0, self.y0, x1, y1, sw, BLACK);
        // x ticks below the frame
        for (t, label) in self.x.ticks.iter().zip(&self.x.labels) {
            let x = self.px(*t);
            if x < self.x0 as f64 - 0.5 || x > x1 as f64 + 0.5 {
                continue;
            }
            let xs = (x - sw as f64 / 2.0).round() as i32;
            canvas.fill_rect(xs, y1 + sw, xs + sw, y1 + sw + tick, BLACK);
            canvas.text(
                label,
                x as f32,
                (y1 + sw + tick + gap) as f32,
                TextStyle::new(style.font, HAlign::Center, VAlign::Top),
            );
        }
        let below_labels = y1 + sw + tick + gap + style.text_height(style.font);
        if let Some(f) = &self.x.factor {
            canvas.text(
                f,
                (x1 + gap) as f32,
                (y1 + sw + tick + gap) as f32,
                TextStyle::new(style.font, HAlign::Left, VAlign::Top),
            );
        }
        if !self.x.label.is_empty() {
            canvas.text(
                &self.x.label,
                (self.x0 as f32) + self.w as f32 / 2.0,
                (below_labels + 2 * gap) as f32,
                TextStyle::new(style.label_font(), HAlign::Center, VAlign::Top),
            );
        }
        // y ticks left of the frame
        let mut widest = 0.0f32;
        for (t, label) in self.y.ticks.iter().zip(&self.y.labels) {
            let y = self.py(*t);
            if y < self.y0 as f64 - 0.5 || y > y1 as f64 + 0.5 {
                continue;
            }
            let ys = (y - sw as f64 / 2.0).round() as i32;
            canvas.fill_rect(self.x0 - sw - tick, ys, self.x0 - sw, ys + sw, BLACK);
            canvas.text(
                label,
                (self.x0 - sw - tick - gap) as f32,
                y as f32,
                TextStyle::new(style.font, HAlign::Right, VAlign::Center),
            );
            widest = widest.max(font::text_width(label, style.font));
        }
        if let Some(f) = &self.y.factor {
            canvas.text(
                f,
                self.x0 as f32,
                (self.y0 - gap) as f32,
                TextStyle::new(style.font, HAlign::Left, VAlign::Bottom),
            );
        }
        if !self.y.label.is_empty() {
            let x = self.x0 - sw - tick - gap - widest.ceil() as i32 - gap;
            // turned text: its "bottom" (descenders) faces the plot
            canvas.text_vertical(
                &self.y.label,
                x as f32,
                self.y0 as f32 + self.h as f32 / 2.0,
                TextStyle::new(style.label_font(), HAlign::Center, VAlign::Bottom),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_map_to_the_plot_edges_and_y_grows_upwards() {
        let f = Frame {
            x0: 100,
            y0: 50,
            w: 200,
            h: 100,
            x: Axis::linear("x", 0.0, 10.0, 5, false),
            y: Axis::linear("y", -1.0, 1.0, 5, false),
        };
        assert_eq!(f.px(0.0), 100.0);
        assert_eq!(f.px(10.0), 300.0);
        assert_eq!(f.px(5.0), 200.0);
        assert_eq!(f.py(-1.0), 150.0);
        assert_eq!(f.py(1.0), 50.0);
        let l = Axis::log("", 1e-3, 1.0, 5);
        assert!((l.frac(1e-3)).abs() < 1e-12 && (l.frac(0.1) - 2.0 / 3.0).abs() < 1e-12);
    }
}
