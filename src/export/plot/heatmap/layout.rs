//! Where the parts of a heatmap go: the plot's size and axes, the colour bar right of it, the
//! title above, and the picture's size around them.

use super::HeatmapOptions;
use super::colorbar::ColorBar;
use super::scale::Scale;
use crate::export::plot::axes::{Axis, Frame, Style};

/// Where things landed in a rendered heatmap (pixel rectangles as x0, y0, width, height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HeatmapLayout {
    /// The plot area: the map's pixels.
    pub plot: [i32; 4],
    /// The colour bar's pixels (top row: the scale's top; bottom row: its bottom).
    pub colorbar: [i32; 4],
    /// The colour scale.
    pub scale: Scale,
}

/// The default plot size along an axis of `n` samples (see [`HeatmapOptions::plot_size`]).
fn auto_size(n: usize) -> u32 {
    const TARGET: usize = 540;
    if n == 0 || n > TARGET * 3 / 2 {
        TARGET as u32
    } else {
        let k = ((TARGET as f64 / n as f64).round() as usize).max(1);
        (n * k) as u32
    }
}

/// The plot's size [width, height] in px for a map of `dims`.
fn plot_size(dims: [usize; 2], opts: &HeatmapOptions) -> [i32; 2] {
    opts.plot_size
        .unwrap_or([auto_size(dims[0]), auto_size(dims[1])])
        .map(|s| s.max(2) as i32)
}

/// The plot's axes: its edges are the outer edges of the map's first and last cells.
fn plot_axes(
    dims: [usize; 2],
    [pw, ph]: [i32; 2],
    opts: &HeatmapOptions,
    style: &Style,
) -> [Axis; 2] {
    let (x_lo, x_hi) = opts.x.extent(dims[0]);
    let (y_lo, y_hi) = opts.y.extent(dims[1]);
    let (x, y) = (&opts.x, &opts.y);
    [
        Axis::linear(
            &x.label,
            x_lo,
            x_hi,
            style.tick_count(pw, 4.5, 10),
            x.degrees,
        ),
        Axis::linear(
            &y.label,
            y_lo,
            y_hi,
            style.tick_count(ph, 4.5, 10),
            y.degrees,
        ),
    ]
}

/// The placed parts of a heatmap.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    /// The picture's size, px.
    pub width: i32,
    pub height: i32,
    /// The plot with its axes.
    pub frame: Frame,
    /// The colour bar.
    pub bar: ColorBar,
}

impl Layout {
    /// The layout of a map of `dims` coloured by `scale` (`has_nan`: it has NaN cells, which
    /// get a swatch under the colour bar).
    pub fn of(
        dims: [usize; 2],
        opts: &HeatmapOptions,
        style: &Style,
        scale: &Scale,
        has_nan: bool,
    ) -> Layout {
        let [pw, ph] = plot_size(dims, opts);
        let [x_axis, y_axis] = plot_axes(dims, [pw, ph], opts, style);
        let bar_axis = ColorBar::axis(&opts.colorbar_label, scale, ph, style);
        let (pad, gap, sw) = (style.pad(), style.gap(), style.stroke());
        let top_margin = Frame::top_margin(style, &y_axis).max(Frame::top_margin(style, &bar_axis));
        let top = pad + style.title_height(&opts.title) + top_margin;
        let left = pad + Frame::left_margin(style, &y_axis);
        let mut bar = ColorBar::new(bar_axis, left + pw + sw + 3 * gap, top, ph, style);
        let right = bar
            .right(style, has_nan)
            .max(left + pw + Frame::right_overhang(style, &x_axis));
        let bottom =
            Frame::bottom_margin(style, &x_axis).max(bar.swatch_height(style, has_nan) + sw) + pad;
        // a title wider than the picture widens it
        let (width, shift) = style.widen_for_title(&opts.title, right + pad);
        bar.x += shift;
        Layout {
            width,
            height: top + ph + bottom,
            frame: Frame::new(left + shift, top, [pw, ph], x_axis, y_axis),
            bar,
        }
    }

    /// Where the plot and the colour bar are, and the scale.
    pub fn report(&self, scale: Scale) -> HeatmapLayout {
        let (f, b) = (&self.frame, &self.bar);
        HeatmapLayout {
            plot: [f.x0, f.y0, f.w, f.h],
            colorbar: [b.x, b.top, b.w, b.h],
            scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_plot_is_the_multiple_of_the_map_nearest_540_px() {
        assert_eq!(auto_size(179), 537);
        assert_eq!(auto_size(1000), 540);
        assert_eq!(auto_size(600), 600);
    }
}
