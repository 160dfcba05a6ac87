//! The peak of a heatmap: found in the map (its largest finite value) and marked on the picture
//! by a ring with its label in a box beside it.

use super::MapAxis;
use crate::export::plot::axes::{Frame, Style};
use crate::export::plot::canvas::{BLACK, Canvas, Color, TextStyle, WHITE};
use crate::export::plot::font::{self, HAlign, VAlign};
use crate::export::plot::ticks;

/// A marked point of a heatmap (usually its maximum), in axis coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Peak {
    /// Coordinate along the x axis (axis 0).
    pub x: f64,
    /// Coordinate along the y axis (axis 1).
    pub y: f64,
    /// Text written beside the marker, e.g. "peak 0.512 at (118°, 141°)"; `None` for no text.
    pub label: Option<String>,
}

impl Peak {
    /// The largest finite value of a map, marked and labelled "peak V at (X°, Y°)";
    /// `None` if no value is finite. Ties go to the first in C order.
    pub fn of_map(values: &[f64], dims: [usize; 2], x: &MapAxis, y: &MapAxis) -> Option<Peak> {
        let (k, v) = values
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .fold(None, |best: Option<(usize, f64)>, (k, v)| match best {
                Some((_, b)) if b >= v => best,
                _ => Some((k, v)),
            })?;
        let (i, j) = (k / dims[1], k % dims[1]);
        let (cx, cy) = (x.coordinate(i, dims[0]), y.coordinate(j, dims[1]));
        Some(Peak {
            x: cx,
            y: cy,
            label: Some(format!(
                "peak {} at ({}, {})",
                ticks::format_significant(v, 3),
                x.format(cx),
                y.format(cy)
            )),
        })
    }
}

/// Colour of the peak marker's ring (its outline is black).
pub(crate) const MARKER_COLOR: Color = WHITE;

/// The marker: a white ring with a black outline around the point, and the label in a box beside
/// it, on whichever side keeps it inside the plot.
pub(super) fn draw(canvas: &mut Canvas, frame: &Frame, style: &Style, peak: &Peak) {
    let (cx, cy) = (frame.px(peak.x) as f32, frame.py(peak.y) as f32);
    let r = (style.font * 0.45).max(5.0);
    let w = (style.font * 0.12).max(2.0);
    canvas.ring(cx, cy, r, w + 2.0 * style.stroke() as f32 + 1.0, BLACK);
    canvas.ring(cx, cy, r, w, MARKER_COLOR);
    let Some(label) = &peak.label else { return };
    let size = style.font;
    let gap = style.gap() as f32;
    let m = font::metrics(size);
    let (tw, th) = (font::text_width(label, size), m.ascender + m.descent);
    let (bw, bh) = (tw + 2.0 * gap, th + 2.0 * gap);
    let off = r + w + gap;
    let (x0, y0) = (frame.x0 as f32, frame.y0 as f32);
    let (x1, y1) = (x0 + frame.w as f32, y0 + frame.h as f32);
    // prefer upper right; flip horizontally or vertically to stay inside
    let mut bx = cx + off;
    if bx + bw > x1 - 2.0 {
        bx = cx - off - bw;
    }
    bx = bx.clamp(x0 + 2.0, (x1 - 2.0 - bw).max(x0 + 2.0));
    let mut by = cy - off - bh;
    if by < y0 + 2.0 {
        by = cy + off;
    }
    by = by.clamp(y0 + 2.0, (y1 - 2.0 - bh).max(y0 + 2.0));
    let (ix0, iy0) = (bx.round() as i32, by.round() as i32);
    let (ix1, iy1) = ((bx + bw).round() as i32, (by + bh).round() as i32);
    canvas.fill_rect_alpha(ix0, iy0, ix1, iy1, WHITE, 0.85);
    canvas.frame_rect(ix0, iy0, ix1, iy1, 1, BLACK);
    canvas.text(
        label,
        bx + gap,
        by + gap + m.ascender,
        TextStyle::new(size, HAlign::Left, VAlign::Baseline),
    );
}

#[cfg(test)]
mod tests {
    use super::super::render;
    use super::super::tests::opts;
    use super::*;
    use crate::export::plot::canvas::bounds;
    use crate::export::plot::colormap::Colormap;

    #[test]
    fn the_peak_marker_sits_on_the_peak_cell_and_axis_1_points_up() {
        // a 20 × 10 map, 24 px per cell, with its maximum at (i, j) = (15, 3)
        let dims = [20, 10];
        let (pi, pj) = (15usize, 3usize);
        let mut values = vec![0.0; 200];
        for i in 0..20 {
            for j in 0..10 {
                values[i * 10 + j] = -((i as f64 - 5.0).powi(2) + (j as f64 - 7.0).powi(2)) / 100.0;
            }
        }
        values[pi * 10 + pj] = 10.0;
        let mut o = opts([480, 240]);
        let peak = Peak::of_map(&values, dims, &o.x, &o.y).unwrap();
        assert_eq!((peak.x, peak.y), (16.0, 4.0));
        assert_eq!(peak.label.as_deref(), Some("peak 10 at (16°, 4°)"));
        o.peak = Some(Peak {
            label: None,
            ..peak
        });
        let (img, layout) = render(&values, dims, &o);
        let [x0, y0, w, h] = layout.plot;
        assert_eq!((w, h), (480, 240));
        // where the data cell is: found by its colour (the top of the map), not by the layout
        let top_colour = Colormap::Viridis.color(1.0);
        let cells: Vec<(i32, i32)> = (x0..x0 + w)
            .flat_map(|x| (y0..y0 + h).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x as u32, y as u32).0 == top_colour)
            .collect();
        let ((cx0, cx1), (cy0, cy1)) = bounds(&cells);
        // it is the 24 × 24 block of cell (15, 3), counted from the left and from the bottom
        assert_eq!((cx0, cx1), (x0 + 15 * 24, x0 + 16 * 24 - 1));
        assert_eq!((cy0, cy1), (y0 + h - 4 * 24, y0 + h - 3 * 24 - 1));
        // the marker's white pixels surround the cell's centre
        let (ex, ey) = (
            (cx0 + cx1) as f64 / 2.0 + 0.5,
            (cy0 + cy1) as f64 / 2.0 + 0.5,
        );
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for x in (ex as i32 - 20)..(ex as i32 + 20) {
            for y in (ey as i32 - 20)..(ey as i32 + 20) {
                if img.get_pixel(x as u32, y as u32).0 == MARKER_COLOR {
                    sx += x as f64 + 0.5;
                    sy += y as f64 + 0.5;
                    n += 1.0;
                }
            }
        }
        assert!(n > 20.0, "no marker pixels near the peak cell");
        assert!(
            (sx / n - ex).abs() < 1.0 && (sy / n - ey).abs() < 1.0,
            "marker at ({}, {}), cell at ({ex}, {ey})",
            sx / n,
            sy / n
        );
    }
}
