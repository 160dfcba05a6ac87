//! Heatmaps of 2-D maps: cells coloured by a perceptual colour map, axes in degrees with round
//! ticks, a colour bar, NaN cells in a distinct colour and the peak marked.
//!
//! Orientation: `values` is C order with dims [n0, n1]; axis 0 runs along the picture's x
//! (left → right increasing), axis 1 along its y (bottom → top increasing), like `imshow(values.T,
//! origin="lower")`. Sample i of an axis sits at `from + i·(to − from)/(n − 1)` (numpy's
//! linspace) and its cell spans half a step to either side, so ticks mark cell centres.

mod colorbar;
mod layout;
mod peak;
mod resample;
mod scale;

pub(crate) use layout::HeatmapLayout;
pub use peak::Peak;
pub use resample::resample;

use super::axes::{Frame, Style};
use super::canvas::{Canvas, Color, WHITE};
use super::colormap::{Colormap, NAN_COLOR};
use super::font;
use super::ticks;
use image::RgbImage;
use layout::Layout;
use scale::Scale;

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
    let scale = Scale::of(values, opts);
    let has_nan = values.iter().any(|v| v.is_nan());
    let layout = Layout::of(dims, opts, &style, &scale, has_nan);
    let mut canvas = Canvas::new(layout.width as u32, layout.height as u32, WHITE);
    draw_cells(&mut canvas, &layout.frame, values, dims, &scale, opts);
    layout.frame.draw_axes(&mut canvas, &style);
    layout.bar.draw(&mut canvas, &style, &scale, opts.colormap);
    if has_nan {
        layout
            .bar
            .draw_nan_swatch(&mut canvas, &style, opts.nan_color);
    }
    draw_title(&mut canvas, &style, &layout, &opts.title);
    if let Some(peak) = &opts.peak {
        peak::draw(&mut canvas, &layout.frame, &style, peak);
    }
    (canvas.img, layout.report(scale))
}

/// The map's cells, resampled to the plot: pixel column p is output index p along axis 0, row
/// r is index h−1−r along axis 1.
fn draw_cells(
    canvas: &mut Canvas,
    frame: &Frame,
    values: &[f64],
    dims: [usize; 2],
    scale: &Scale,
    opts: &HeatmapOptions,
) {
    let (left, top, pw, ph) = (frame.x0, frame.y0, frame.w, frame.h);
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
}

/// The title, centred over the plot as far as the picture's padding allows.
fn draw_title(canvas: &mut Canvas, style: &Style, layout: &Layout, title: &str) {
    let (pad, f) = (style.pad() as f32, &layout.frame);
    let half = (font::text_width(title, style.title_font()).ceil() as i32) as f32 / 2.0;
    let cx = (f.x0 as f32 + f.w as f32 / 2.0)
        .max(pad + half)
        .min(layout.width as f32 - pad - half);
    style.draw_title(canvas, title, cx, (style.pad() + style.gap()) as f32);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1…20° × 1…10° map with a title and a colour bar label, drawn `plot` px large.
    pub(in crate::export::plot::heatmap) fn opts(plot: [u32; 2]) -> HeatmapOptions {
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
}
