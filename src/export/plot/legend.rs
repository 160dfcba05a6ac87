//! The legend under drawings of the arm ([`super::render_arms`], [`super::render_views`]): one
//! row, centred, of the ellipse kinds, each a small tinted ellipse in its colour and its label.

use super::axes::Style;
use super::canvas::{Canvas, Color, TextStyle};
use super::font::{self, HAlign, VAlign};

/// The entries of the legend and their widths.
#[derive(Debug, Clone)]
pub(crate) struct EllipseLegend<'a> {
    /// Unique (label, colour), first seen first.
    entries: Vec<(&'a str, Color)>,
    /// Width of each entry (swatch, gap, label), px.
    widths: Vec<f32>,
    /// Width of the swatch, px.
    swatch: f32,
    /// Font size and gaps.
    style: Style,
}

impl<'a> EllipseLegend<'a> {
    /// The legend of `kinds` (label, colour): an entry for each labelled pair, once.
    pub fn new(kinds: impl IntoIterator<Item = (&'a str, Color)>, style: &Style) -> Self {
        let mut entries: Vec<(&str, Color)> = Vec::new();
        for (label, color) in kinds {
            if !label.is_empty() && !entries.iter().any(|(l, c)| *l == label && *c == color) {
                entries.push((label, color));
            }
        }
        let swatch = 1.6 * style.font;
        let gap = style.gap() as f32;
        let widths = entries
            .iter()
            .map(|(l, _)| swatch + gap + font::text_width(l, style.font))
            .collect();
        EllipseLegend {
            entries,
            widths,
            swatch,
            style: *style,
        }
    }

    /// The row's width, px.
    pub fn width(&self) -> f32 {
        let gap = self.style.gap() as f32;
        self.widths.iter().sum::<f32>() + 3.0 * gap * self.entries.len().saturating_sub(1) as f32
    }

    /// The row's height with its gaps, px (0 without entries).
    pub fn height(&self) -> i32 {
        if self.entries.is_empty() {
            0
        } else {
            self.style.text_height(self.style.font) + 3 * self.style.gap()
        }
    }

    /// Draws the row centred in a picture `width` px wide, its middle at row `cy`.
    pub fn draw(&self, canvas: &mut Canvas, width: f32, cy: f32) {
        let (swatch, gap) = (self.swatch, self.style.gap() as f32);
        let beside = TextStyle::new(self.style.font, HAlign::Left, VAlign::Center);
        let mut x = (width - self.width()) / 2.0;
        for ((label, color), w) in self.entries.iter().zip(&self.widths) {
            let (ex, ey) = (x + swatch / 2.0, cy);
            let (a, b) = (swatch / 2.0, swatch * 0.28);
            let pts: Vec<(f32, f32)> = (0..48)
                .map(|i| {
                    let t = i as f32 / 48.0 * std::f32::consts::TAU;
                    (ex + a * t.cos(), ey + b * t.sin())
                })
                .collect();
            canvas.fill_polygon(&pts, *color, 0.2);
            let mut closed = pts.clone();
            closed.push(pts[0]);
            canvas.polyline(&closed, 2.5, *color, None);
            canvas.text(label, x + swatch + gap, cy, beside);
            x += w + 3.0 * gap;
        }
    }
}
