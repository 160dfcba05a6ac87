//! Heatmaps of 2-D maps: cells coloured by a perceptual colour map, axes in degrees with round
//! ticks, a colour bar, NaN cells in a distinct colour and the peak marked.
//!
//! Orientation: `values` is C order with dims [n0, n1]; axis 0 runs along the picture's x
//! (left → right increasing), axis 1 along its y (bottom → top increasing), like `imshow(values.T,
//! origin="lower")`. Sample i of an axis sits at `from + i·(to − from)/(n − 1)` (numpy's
//! linspace) and its cell spans half a step to either side, so ticks mark cell centres.

use super::axes::{Axis, Frame, Style};
use super::canvas::{BLACK, Canvas, Color, TextStyle, WHITE};
use super::colormap::{Colormap, NAN_COLOR};
use super::font::{self, HAlign, VAlign};
use super::ticks;
use image::RgbImage;

/// One axis of a map: its label and the coordinates of its first and last sample.
#[derive(Debug, Clone, PartialEq)]
pub struct MapAxis {
    /// Axis label, e.g. `"q2 [deg]"`.
    pub label: String,
    /// Coordinate of the first sample.
    pub from: f64,
    /// Coordinate of the last sample.
    pub to: f64,
    /// Whether the coordinates are angles in degrees (ticks at multiples of 15, 30, 45, 90°
    /// where they fit, "°" in the peak label).
    pub degrees: bool,
}

impl MapAxis {
    /// An axis in degrees.
    pub fn degrees(label: impl Into<String>, from: f64, to: f64) -> MapAxis {
        MapAxis {
            label: label.into(),
            from,
            to,
            degrees: true,
        }
    }

    /// An axis in other units.
    pub fn new(label: impl Into<String>, from: f64, to: f64) -> MapAxis {
        MapAxis {
            label: label.into(),
            from,
            to,
            degrees: false,
        }
    }

    /// The coordinate of sample `i` of `n`.
    pub fn coordinate(&self, i: usize, n: usize) -> f64 {
        if n <= 1 {
            self.from
        } else {
            self.from + (self.to - self.from) * i as f64 / (n - 1) as f64
        }
    }

    /// The coordinates of the outer edges of the first and last cells (half a step beyond the
    /// samples; ±½ around a single sample).
    pub fn extent(&self, n: usize) -> (f64, f64) {
        let half = if n <= 1 {
            0.5
        } else {
            0.5 * (self.to - self.from) / (n - 1) as f64
        };
        (self.from - half, self.to + half)
    }

    fn format(&self, v: f64) -> String {
        let s = ticks::format_significant(v, 4);
        if self.degrees { format!("{s}°") } else { s }
    }
}

impl Default for MapAxis {
    fn default() -> MapAxis {
        MapAxis::degrees("", 0.0, 1.0)
    }
}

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

/// How to draw a heatmap.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapOptions {
    /// Axis 0 of the map, along the picture's x.
    pub x: MapAxis,
    /// Axis 1 of the map, along the picture's y.
    pub y: MapAxis,
    /// Title above the plot; empty for none.
    pub title: String,
    /// Label of the colour bar (e.g. "DRMM link 2"); empty for none.
    pub colorbar_label: String,
    /// The colour map (viridis by default; [`Colormap::from_name`] parses names).
    pub colormap: Colormap,
    /// Colour by log10 of the values. Values ≤ 0 are then drawn in the lowest colour (they lie
    /// below the scale, which spans the positive values); NaN stays NaN.
    pub log: bool,
    /// Clip the colour range to these percentiles (0…100) of the finite values, e.g.
    /// `Some((1.0, 99.0))`; values beyond are drawn in the end colours.
    pub clip_percentiles: Option<(f64, f64)>,
    /// An explicit colour range (lo, hi), overriding the data range and the percentiles
    /// (to give several maps one scale).
    pub range: Option<(f64, f64)>,
    /// A point to mark (usually [`Peak::of_map`]).
    pub peak: Option<Peak>,
    /// Colour of NaN cells ([`NAN_COLOR`], light grey, by default). When the map has NaN cells a
    /// swatch labelled "NaN" is drawn under the colour bar.
    pub nan_color: Color,
    /// Size of the plot area in pixels [width, height]. `None`: per axis, the integer multiple
    /// of the map size nearest to 540 px (a map of 179 gives 537), or 540 px for maps of more
    /// than 810 samples. Maps larger than the plot are reduced by area averaging (the mean of the
    /// non-NaN source cells under each pixel, weighted by overlap; NaN only if all are NaN),
    /// smaller ones are enlarged by repeating cells (nearest cell).
    pub plot_size: Option<[u32; 2]>,
    /// Font size of tick labels in px (axis labels and title are a little larger).
    pub font_size: f32,
}

impl Default for HeatmapOptions {
    fn default() -> HeatmapOptions {
        HeatmapOptions {
            x: MapAxis::degrees("", 0.0, 1.0),
            y: MapAxis::degrees("", 0.0, 1.0),
            title: String::new(),
            colorbar_label: String::new(),
            colormap: Colormap::Viridis,
            log: false,
            clip_percentiles: None,
            range: None,
            peak: None,
            nan_color: NAN_COLOR,
            plot_size: None,
            font_size: 20.0,
        }
    }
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

/// For each of `m` output pixels along an axis of `n` cells: the source cells and their weights.
/// Reducing (m < n): every cell overlapping the pixel, weighted by the overlap; enlarging or
/// equal: the one cell under the pixel's centre.
fn axis_weights(n: usize, m: usize) -> Vec<Vec<(usize, f64)>> {
    (0..m)
        .map(|p| {
            if m >= n {
                let c = (((p as f64 + 0.5) * n as f64 / m as f64).floor() as usize).min(n - 1);
                vec![(c, 1.0)]
            } else {
                let (a, b) = (
                    p as f64 * n as f64 / m as f64,
                    (p + 1) as f64 * n as f64 / m as f64,
                );
                let mut w = Vec::new();
                let mut c = a.floor() as usize;
                while (c as f64) < b && c < n {
                    let overlap = (b.min(c as f64 + 1.0) - a.max(c as f64)).max(0.0);
                    if overlap > 1e-12 {
                        w.push((c, overlap));
                    }
                    c += 1;
                }
                w
            }
        })
        .collect()
}

/// Resamples a C-order map of dims [n0, n1] to `size` = [m0, m1] pixels (same order), by area
/// averaging where it shrinks and nearest cell where it grows. NaN cells are left out of the
/// means; a pixel is NaN only if every cell under it is.
pub fn resample(values: &[f64], dims: [usize; 2], size: [usize; 2]) -> Vec<f64> {
    assert_eq!(values.len(), dims[0] * dims[1], "values do not match dims");
    let wx = axis_weights(dims[0], size[0]);
    let wy = axis_weights(dims[1], size[1]);
    let mut out = vec![f64::NAN; size[0] * size[1]];
    for (p, xs) in wx.iter().enumerate() {
        for (q, ys) in wy.iter().enumerate() {
            let (mut sum, mut weight) = (0.0, 0.0);
            for &(i, a) in xs {
                for &(j, b) in ys {
                    let v = values[i * dims[1] + j];
                    if !v.is_nan() {
                        sum += a * b * v;
                        weight += a * b;
                    }
                }
            }
            if weight > 0.0 {
                out[p * size[1] + q] = sum / weight;
            }
        }
    }
    out
}

/// The `p`-th percentile (0…100) of sorted values, interpolated linearly (numpy's default).
fn percentile(sorted: &[f64], p: f64) -> f64 {
    let pos = (p.clamp(0.0, 100.0) / 100.0) * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// The colour scale of a map: the range and whether it is logarithmic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scale {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl Scale {
    fn of(values: &[f64], opts: &HeatmapOptions) -> Scale {
        let mut finite: Vec<f64> = values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (!opts.log || *v > 0.0))
            .collect();
        // a log scale needs positive values; without any, fall back to linear
        let log = opts.log && !finite.is_empty();
        if opts.log && !log {
            finite = values.iter().copied().filter(|v| v.is_finite()).collect();
        }
        finite.sort_by(f64::total_cmp);
        let (mut lo, mut hi) = match (opts.range, opts.clip_percentiles, finite.is_empty()) {
            (Some((lo, hi)), _, _) => (lo.min(hi), lo.max(hi)),
            (None, _, true) => (0.0, 1.0),
            (None, Some((a, b)), false) => {
                (percentile(&finite, a.min(b)), percentile(&finite, a.max(b)))
            }
            (None, None, false) => (finite[0], finite[finite.len() - 1]),
        };
        if log && lo <= 0.0 {
            lo = finite[0];
            hi = hi.max(lo);
        }
        if hi <= lo {
            // a constant map: centre it on a small range so it gets the middle colour
            let d = if log {
                0.0
            } else if lo == 0.0 {
                0.5
            } else {
                0.5 * lo.abs()
            };
            if log {
                (lo, hi) = (lo / 2.0, lo * 2.0);
            } else {
                (lo, hi) = (lo - d, lo + d);
            }
        }
        Scale { lo, hi, log }
    }

    /// Position of `v` in the colour range, clamped to 0…1; NaN for NaN.
    pub fn t(&self, v: f64) -> f64 {
        if v.is_nan() {
            return f64::NAN;
        }
        let t = if self.log {
            if v <= 0.0 {
                0.0
            } else {
                (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
            }
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        t.clamp(0.0, 1.0)
    }
}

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

/// Renders a 2-D map as a heatmap picture. `values` is C order with dims [n0, n1]: axis 0 along
/// x (left → right), axis 1 along y (bottom → top). Panics if `values.len() != n0·n1` or a
/// dimension is 0.
pub fn render_heatmap(values: &[f64], dims: [usize; 2], opts: &HeatmapOptions) -> RgbImage {
    render(values, dims, opts).0
}

/// [`render_heatmap`], also returning the layout.
pub(crate) fn render(
    values: &[f64],
    dims: [usize; 2],
    opts: &HeatmapOptions,
) -> (RgbImage, HeatmapLayout) {
    assert!(dims[0] > 0 && dims[1] > 0, "an empty map");
    assert_eq!(values.len(), dims[0] * dims[1], "values do not match dims");
    let style = Style::new(opts.font_size);
    let [pw, ph] = opts
        .plot_size
        .unwrap_or([auto_size(dims[0]), auto_size(dims[1])])
        .map(|s| s.max(2) as i32);
    let scale = Scale::of(values, opts);
    let has_nan = values.iter().any(|v| v.is_nan());

    // axes: the plot edges are the outer cell edges
    let per_tick = style.font * 4.5;
    let (x_lo, x_hi) = opts.x.extent(dims[0]);
    let (y_lo, y_hi) = opts.y.extent(dims[1]);
    let x_axis = Axis::linear(
        &opts.x.label,
        x_lo,
        x_hi,
        (pw as f32 / per_tick).round().clamp(3.0, 10.0) as usize,
        opts.x.degrees,
    );
    let y_axis = Axis::linear(
        &opts.y.label,
        y_lo,
        y_hi,
        (ph as f32 / per_tick).round().clamp(3.0, 10.0) as usize,
        opts.y.degrees,
    );
    let cb_target = (ph as f32 / (style.font * 4.0)).round().clamp(3.0, 8.0) as usize;
    let cb_axis = if scale.log {
        Axis::log(&opts.colorbar_label, scale.lo, scale.hi, cb_target)
    } else {
        Axis::linear(&opts.colorbar_label, scale.lo, scale.hi, cb_target, false)
    };

    // layout
    let (pad, gap, sw, tick) = (style.pad(), style.gap(), style.stroke(), style.tick());
    let title_h = if opts.title.is_empty() {
        0
    } else {
        style.text_height(style.title_font()) + 2 * gap
    };
    let top =
        pad + title_h + Frame::top_margin(&style, &y_axis).max(Frame::top_margin(&style, &cb_axis));
    let left = pad + Frame::left_margin(&style, &y_axis);
    let cb_w = style.font.round() as i32;
    let cb_x = left + pw + sw + 3 * gap;
    let cb_label_w = cb_axis
        .labels
        .iter()
        .map(|l| font::text_width(l, style.font))
        .fold(0.0, f32::max)
        .ceil() as i32;
    let mut right = cb_x + cb_w + sw + tick + gap + cb_label_w;
    if !opts.colorbar_label.is_empty() {
        right += 2 * gap + style.text_height(style.label_font());
    }
    let swatch_h = if has_nan { 2 * gap + cb_w } else { 0 };
    if has_nan {
        right = right.max(cb_x + cb_w + gap + font::text_width("NaN", style.font).ceil() as i32);
    }
    right = right.max(left + pw + Frame::right_overhang(&style, &x_axis));
    let mut width = right + pad;
    let bottom = (Frame::bottom_margin(&style, &x_axis)).max(swatch_h + sw) + pad;
    let height = top + ph + bottom;
    // a title wider than the picture widens it
    let title_w = font::text_width(&opts.title, style.title_font()).ceil() as i32;
    let mut shift = 0;
    if title_w + 2 * pad > width {
        shift = (title_w + 2 * pad - width) / 2;
        width = title_w + 2 * pad;
    }
    let (left, cb_x) = (left + shift, cb_x + shift);

    let mut canvas = Canvas::new(width as u32, height as u32, WHITE);
    let frame = Frame {
        x0: left,
        y0: top,
        w: pw,
        h: ph,
        x: x_axis,
        y: y_axis,
    };

    // the map: pixel column p is output index p along axis 0, row r is index ph−1−r along axis 1
    let pixels = resample(values, dims, [pw as usize, ph as usize]);
    for p in 0..pw {
        for q in 0..ph {
            let v = pixels[p as usize * ph as usize + q as usize];
            let c = if v.is_nan() {
                opts.nan_color
            } else {
                opts.colormap.color(scale.t(v))
            };
            canvas.put(left + p, top + ph - 1 - q, c);
        }
    }
    frame.draw_axes(&mut canvas, &style);

    // colour bar: the top row is t = 1, the bottom row t = 0, exactly
    for r in 0..ph {
        let t = 1.0 - r as f64 / (ph - 1) as f64;
        let c = opts.colormap.color(t);
        canvas.fill_rect(cb_x, top + r, cb_x + cb_w, top + r + 1, c);
    }
    canvas.frame_rect(cb_x, top, cb_x + cb_w, top + ph, sw, BLACK);
    let cb_row = |v: f64| -> f64 {
        let t = scale.t(v);
        top as f64 + (1.0 - t) * (ph - 1) as f64 + 0.5
    };
    for (v, label) in cb_axis.ticks.iter().zip(&cb_axis.labels) {
        let y = cb_row(*v);
        let ys = (y - sw as f64 / 2.0).round() as i32;
        let x = cb_x + cb_w + sw;
        canvas.fill_rect(x, ys, x + tick, ys + sw, BLACK);
        canvas.text(
            label,
            (x + tick + gap) as f32,
            y as f32,
            TextStyle::new(style.font, HAlign::Left, VAlign::Center),
        );
    }
    if let Some(f) = &cb_axis.factor {
        canvas.text(
            f,
            cb_x as f32,
            (top - gap) as f32,
            TextStyle::new(style.font, HAlign::Left, VAlign::Bottom),
        );
    }
    if !opts.colorbar_label.is_empty() {
        let x = cb_x + cb_w + sw + tick + gap + cb_label_w + 2 * gap;
        canvas.text_vertical(
            &opts.colorbar_label,
            x as f32,
            top as f32 + ph as f32 / 2.0,
            TextStyle::new(style.label_font(), HAlign::Center, VAlign::Top),
        );
    }
    if has_nan {
        let y = top + ph + sw + 2 * gap;
        canvas.fill_rect(cb_x, y, cb_x + cb_w, y + cb_w, opts.nan_color);
        canvas.frame_rect(cb_x, y, cb_x + cb_w, y + cb_w, 1, BLACK);
        canvas.text(
            "NaN",
            (cb_x + cb_w + gap) as f32,
            y as f32 + cb_w as f32 / 2.0,
            TextStyle::new(style.font, HAlign::Left, VAlign::Center),
        );
    }

    // title, centred over the plot
    if !opts.title.is_empty() {
        let cx = (left as f32 + pw as f32 / 2.0)
            .max(pad as f32 + title_w as f32 / 2.0)
            .min(width as f32 - pad as f32 - title_w as f32 / 2.0);
        canvas.text(
            &opts.title,
            cx,
            (pad + gap) as f32,
            TextStyle::new(style.title_font(), HAlign::Center, VAlign::Top),
        );
    }

    if let Some(peak) = &opts.peak {
        draw_peak(&mut canvas, &frame, &style, peak);
    }
    let layout = HeatmapLayout {
        plot: [left, top, pw, ph],
        colorbar: [cb_x, top, cb_w, ph],
        scale,
    };
    (canvas.img, layout)
}

/// Colour of the peak marker's ring (its outline is black).
pub(crate) const MARKER_COLOR: Color = WHITE;

/// The marker: a white ring with a black outline around the point, and the label in a box beside
/// it, on whichever side keeps it inside the plot.
fn draw_peak(canvas: &mut Canvas, frame: &Frame, style: &Style, peak: &Peak) {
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
    use super::*;

    fn opts(plot: [u32; 2]) -> HeatmapOptions {
        HeatmapOptions {
            x: MapAxis::degrees("q2 [deg]", 1.0, 20.0),
            y: MapAxis::degrees("q4 [deg]", 1.0, 10.0),
            title: "test".into(),
            colorbar_label: "value".into(),
            plot_size: Some(plot),
            ..HeatmapOptions::default()
        }
    }

    #[test]
    fn area_averaging_of_4x4_to_2x2_gives_the_block_means() {
        let values: Vec<f64> = (0..16).map(|k| (k * k) as f64).collect();
        let out = resample(&values, [4, 4], [2, 2]);
        let block = |i0: usize, j0: usize| {
            let mut s = 0.0;
            for i in i0..i0 + 2 {
                for j in j0..j0 + 2 {
                    s += values[i * 4 + j];
                }
            }
            s / 4.0
        };
        assert_eq!(
            out,
            vec![block(0, 0), block(0, 2), block(2, 0), block(2, 2)]
        );
        // NaN cells are left out of the mean; all-NaN blocks stay NaN
        let mut v = values.clone();
        v[0] = f64::NAN;
        v[2] = f64::NAN;
        v[3] = f64::NAN;
        v[6] = f64::NAN;
        v[7] = f64::NAN;
        let out = resample(&v, [4, 4], [2, 2]);
        assert_eq!(out[0], (v[1] + v[4] + v[5]) / 3.0);
        assert!(out[1].is_nan());
        // non-integer reduction keeps the mean of a constant map and weights by overlap
        let ones = vec![2.5; 7 * 5];
        assert!(
            resample(&ones, [7, 5], [3, 2])
                .iter()
                .all(|&x| (x - 2.5).abs() < 1e-12)
        );
        let ramp: Vec<f64> = (0..3).flat_map(|i| [i as f64]).collect();
        let out = resample(&ramp, [3, 1], [2, 1]);
        // pixel 0 covers cells 0 (weight 1) and 1 (weight ½): (0 + ½·1)/1.5
        assert!((out[0] - 1.0 / 3.0).abs() < 1e-12 && (out[1] - 5.0 / 3.0).abs() < 1e-12);
        // enlargement repeats cells
        let up = resample(&[1.0, 2.0], [2, 1], [4, 1]);
        assert_eq!(up, vec![1.0, 1.0, 2.0, 2.0]);
    }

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
        let (cx0, cx1) = (
            cells.iter().map(|c| c.0).min().unwrap(),
            cells.iter().map(|c| c.0).max().unwrap(),
        );
        let (cy0, cy1) = (
            cells.iter().map(|c| c.1).min().unwrap(),
            cells.iter().map(|c| c.1).max().unwrap(),
        );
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

    #[test]
    fn nan_cells_get_the_nan_colour_and_only_they_do() {
        let dims = [20, 10];
        let mut values: Vec<f64> = (0..200).map(|k| k as f64).collect();
        for j in 0..10 {
            values[7 * 10 + j] = f64::NAN; // a stripe at i = 7
        }
        let (img, layout) = render(&values, dims, &opts([200, 100]));
        let [x0, y0, w, h] = layout.plot;
        for x in x0..x0 + w {
            for y in y0..y0 + h {
                let i = (x - x0) / 10;
                let is_nan = img.get_pixel(x as u32, y as u32).0 == NAN_COLOR;
                assert_eq!(is_nan, i == 7, "pixel ({x}, {y})");
            }
        }
        // a custom NaN colour is honoured
        let mut o = opts([200, 100]);
        o.nan_color = [255, 0, 255];
        let (img, layout) = render(&values, dims, &o);
        let [x0, y0, _, _] = layout.plot;
        assert_eq!(
            img.get_pixel((x0 + 75) as u32, (y0 + 50) as u32).0,
            [255, 0, 255]
        );
    }

    #[test]
    fn degenerate_maps_render_in_the_documented_colours() {
        let plot_pixels = |values: &[f64], dims: [usize; 2], o: &HeatmapOptions| {
            let (img, l) = render(values, dims, o);
            let [x0, y0, w, h] = l.plot;
            (x0..x0 + w)
                .flat_map(|x| (y0..y0 + h).map(move |y| (x, y)))
                .map(|(x, y)| img.get_pixel(x as u32, y as u32).0)
                .collect::<Vec<_>>()
        };
        let o = opts([40, 30]);
        // all NaN: every pixel is the NaN colour
        let px = plot_pixels(&[f64::NAN; 6], [3, 2], &o);
        assert!(px.iter().all(|&p| p == NAN_COLOR));
        // a constant map is drawn in the middle colour
        let px = plot_pixels(&[0.25; 6], [3, 2], &o);
        assert!(px.iter().all(|&p| p == Colormap::Viridis.color(0.5)));
        // a single sample fills the plot; log scale without positive values falls back to linear
        let px = plot_pixels(
            &[-1.0],
            [1, 1],
            &HeatmapOptions {
                log: true,
                ..o.clone()
            },
        );
        assert!(px.iter().all(|&p| p == Colormap::Viridis.color(0.5)));
        // an explicit range wins over the data's
        let (_, l) = render(
            &[0.0, 1.0],
            [2, 1],
            &HeatmapOptions {
                range: Some((-1.0, 3.0)),
                ..o
            },
        );
        assert_eq!((l.scale.lo, l.scale.hi), (-1.0, 3.0));
    }

    #[test]
    fn log_scale_and_percentile_clipping_set_the_range() {
        let dims = [10, 10];
        let values: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let mut o = opts([100, 100]);
        o.clip_percentiles = Some((10.0, 90.0));
        let (_, l) = render(&values, dims, &o);
        assert!(
            (l.scale.lo - 9.9).abs() < 1e-9 && (l.scale.hi - 89.1).abs() < 1e-9,
            "{:?}",
            l.scale
        );
        o.clip_percentiles = None;
        o.log = true;
        let (_, l) = render(&values, dims, &o);
        assert_eq!((l.scale.lo, l.scale.hi, l.scale.log), (1.0, 99.0, true));
        assert_eq!(l.scale.t(0.0), 0.0);
        assert!((l.scale.t(99f64.sqrt()) - 0.5).abs() < 1e-12);
        assert_eq!(auto_size(179), 537);
        assert_eq!(auto_size(1000), 540);
        assert_eq!(auto_size(600), 600);
    }
}
