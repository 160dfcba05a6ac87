//! The colour bar beside a heatmap: the colour map from its bottom (t = 0) to its top (t = 1),
//! the scale's ticks and labels right of it, its label turned beside them, and a swatch for NaN
//! cells under it.

use super::scale::Scale;
use crate::export::plot::axes::{Axis, Style};
use crate::export::plot::canvas::{BLACK, Canvas, Color, TextStyle};
use crate::export::plot::colormap::Colormap;
use crate::export::plot::font::{self, HAlign, VAlign};

/// Where the colour bar is and what its axis says.
#[derive(Debug, Clone)]
pub(super) struct ColorBar {
    /// The scale's ticks and labels; its label is the bar's.
    pub axis: Axis,
    /// The bar's pixels [x, x + w) × [top, top + h): as tall as the plot, one font size wide.
    pub x: i32,
    pub top: i32,
    pub w: i32,
    pub h: i32,
    /// Width of the widest tick label, px.
    label_w: i32,
}

impl ColorBar {
    /// The bar's axis over `scale`, `h` px long: log ticks on a log scale.
    pub fn axis(label: &str, scale: &Scale, h: i32, style: &Style) -> Axis {
        let target = style.tick_count(h, 4.0, 8);
        if scale.log {
            Axis::log(label, scale.lo, scale.hi, target)
        } else {
            Axis::linear(label, scale.lo, scale.hi, target, false)
        }
    }

    /// The bar of `axis`, `h` px tall, its top left pixel at (x, top).
    pub fn new(axis: Axis, x: i32, top: i32, h: i32, style: &Style) -> ColorBar {
        let label_w = axis.max_label_width(style.font).ceil() as i32;
        ColorBar {
            axis,
            x,
            top,
            w: style.font.round() as i32,
            h,
            label_w,
        }
    }

    /// The column right of the last the bar's labels and NaN swatch take, px.
    pub fn right(&self, style: &Style, has_nan: bool) -> i32 {
        let (gap, sw, tick) = (style.gap(), style.stroke(), style.tick());
        let mut right = self.x + self.w + sw + tick + gap + self.label_w;
        if !self.axis.label.is_empty() {
            right += 2 * gap + style.text_height(style.label_font());
        }
        if has_nan {
            let nan_w = font::text_width("NaN", style.font).ceil() as i32;
            right = right.max(self.x + self.w + gap + nan_w);
        }
        right
    }

    /// The rows the NaN swatch takes under the bar, px (0 without NaN cells).
    pub fn swatch_height(&self, style: &Style, has_nan: bool) -> i32 {
        if has_nan { 2 * style.gap() + self.w } else { 0 }
    }

    /// The bar in `colormap` with its frame, ticks, labels, "×10ⁿ" and label.
    pub fn draw(&self, canvas: &mut Canvas, style: &Style, scale: &Scale, colormap: Colormap) {
        let (gap, sw, tick) = (style.gap(), style.stroke(), style.tick());
        let (x, top, w, h) = (self.x, self.top, self.w, self.h);
        // the top row is t = 1, the bottom row t = 0, exactly
        for r in 0..h {
            let t = 1.0 - r as f64 / (h - 1) as f64;
            canvas.fill_rect(x, top + r, x + w, top + r + 1, colormap.color(t));
        }
        canvas.frame_rect(x, top, x + w, top + h, sw, BLACK);
        let row = |v: f64| -> f64 { top as f64 + (1.0 - scale.t(v)) * (h - 1) as f64 + 0.5 };
        let ticks_x = x + w + sw;
        let beside = TextStyle::new(style.font, HAlign::Left, VAlign::Center);
        for (v, label) in self.axis.ticks.iter().zip(&self.axis.labels) {
            let y = row(*v);
            let ys = (y - sw as f64 / 2.0).round() as i32;
            canvas.fill_rect(ticks_x, ys, ticks_x + tick, ys + sw, BLACK);
            canvas.text(label, (ticks_x + tick + gap) as f32, y as f32, beside);
        }
        if let Some(f) = &self.axis.factor {
            let above = TextStyle::new(style.font, HAlign::Left, VAlign::Bottom);
            canvas.text(f, x as f32, (top - gap) as f32, above);
        }
        if !self.axis.label.is_empty() {
            let lx = ticks_x + tick + gap + self.label_w + 2 * gap;
            let turned = TextStyle::new(style.label_font(), HAlign::Center, VAlign::Top);
            let cy = top as f32 + h as f32 / 2.0;
            canvas.text_vertical(&self.axis.label, lx as f32, cy, turned);
        }
    }

    /// A square of `color` under the bar, labelled "NaN".
    pub fn draw_nan_swatch(&self, canvas: &mut Canvas, style: &Style, color: Color) {
        let (gap, sw) = (style.gap(), style.stroke());
        let (x, w) = (self.x, self.w);
        let y = self.top + self.h + sw + 2 * gap;
        canvas.fill_rect(x, y, x + w, y + w, color);
        canvas.frame_rect(x, y, x + w, y + w, 1, BLACK);
        let beside = TextStyle::new(style.font, HAlign::Left, VAlign::Center);
        canvas.text(
            "NaN",
            (x + w + gap) as f32,
            y as f32 + w as f32 / 2.0,
            beside,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::super::render;
    use super::super::tests::opts;
    use super::*;

    #[test]
    fn the_colour_bar_runs_from_the_min_colour_to_the_max_colour() {
        let dims = [20, 10];
        let values: Vec<f64> = (0..200)
            .map(|k| ((k as f64) * 0.37).sin() * 3.0 + 1.0)
            .collect();
        let (min, max) = values
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        for map in [Colormap::Viridis, Colormap::Magma] {
            let mut o = opts([200, 100]);
            o.colormap = map;
            let (img, layout) = render(&values, dims, &o);
            assert_eq!((layout.scale.lo, layout.scale.hi), (min, max));
            let [bx, by, bw, bh] = layout.colorbar;
            let mid = (bx + bw / 2) as u32;
            assert_eq!(img.get_pixel(mid, (by + bh - 1) as u32).0, map.color(0.0));
            assert_eq!(img.get_pixel(mid, by as u32).0, map.color(1.0));
            // and these are the colours of the map's min and max cells
            let k_min = values.iter().position(|&v| v == min).unwrap();
            let k_max = values.iter().position(|&v| v == max).unwrap();
            let [x0, y0, _, h] = layout.plot;
            let at = |k: usize| {
                let (i, j) = ((k / 10) as i32, (k % 10) as i32);
                img.get_pixel((x0 + i * 10 + 5) as u32, (y0 + h - j * 10 - 5) as u32)
                    .0
            };
            assert_eq!(at(k_min), img.get_pixel(mid, (by + bh - 1) as u32).0);
            assert_eq!(at(k_max), img.get_pixel(mid, by as u32).0);
        }
    }
}
