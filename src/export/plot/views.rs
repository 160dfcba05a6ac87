//! A spatial arm in three orthographic views side by side — y–z seen from +x, x–z seen from −y,
//! x–y seen from +z (above) — at one scale (a metre is as long in every view and along every
//! axis), with ellipsoids (DRMEs) drawn as their shadows on each plane
//! ([`crate::geometry::Ellipsoid::project`]) at the points they belong to. Each view is an arm
//! panel of [`super::render_arms`]; the title and one legend for all three are drawn here.

use super::arm::{ArmOptions, ArmPanel, PlacedEllipse, render_arms};
use super::axes::Style;
use super::canvas::{Canvas, Color, TextStyle, WHITE};
use super::font::{self, HAlign, VAlign};
use super::legend::EllipseLegend;
use crate::geometry::{Ellipsoid, Plane};
use image::RgbImage;
use nalgebra::Vector3;

/// The three views: the plane, the view's title and its axis labels (horizontal, vertical).
pub const VIEWS: [(Plane, &str, [&str; 2]); 3] = [
    (Plane::YZ, "y–z, seen from +x", ["y [m]", "z [m]"]),
    (Plane::XZ, "x–z, seen from −y", ["x [m]", "z [m]"]),
    (Plane::XY, "x–y, seen from +z (above)", ["x [m]", "y [m]"]),
];

/// An ellipsoid drawn at a point of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedEllipsoid {
    /// The ellipsoid, in m/s² (its centre is an acceleration offset from the point).
    pub ellipsoid: Ellipsoid,
    /// Where it is drawn (x, y, z) in m, usually link j's point.
    pub at: Vector3<f64>,
    /// Outline colour (the fill is a light tint of it).
    pub color: Color,
    /// Metres of drawing per m/s² of acceleration.
    pub scale: f64,
    /// Its entry in the legend, e.g. "DRME link 3"; empty to leave it out.
    pub label: String,
}

impl PlacedEllipsoid {
    /// The drawing's extent along world axis `i`: (lowest, highest) coordinate, m.
    fn extent(&self, i: usize) -> (f64, f64) {
        let c = self.at[i] + self.scale * self.ellipsoid.centre[i];
        // the support function of the ellipsoid along the axis: √(eᵢᵀ A Aᵀ eᵢ)
        let h = self.scale.abs() * self.ellipsoid.shape[(i, i)].max(0.0).sqrt();
        (c - h, c + h)
    }
}

/// How to draw the three views.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewOptions {
    /// The first title line, over all three views; empty for none.
    pub title: String,
    /// A second, smaller line under it (the drawing's scale, what is undefined); empty for none.
    pub subtitle: String,
    /// Side of each view's square plot area, px.
    pub panel_size: u32,
    /// Font size of tick labels and legend, px.
    pub font_size: f32,
}

impl Default for ViewOptions {
    fn default() -> ViewOptions {
        ViewOptions {
            title: String::new(),
            subtitle: String::new(),
            panel_size: 380,
            font_size: 18.0,
        }
    }
}

/// The (horizontal, vertical) ranges of every view, in m: one metre-per-pixel for all, wide
/// enough for the arm and every ellipse, with room under the lowest point for the base symbol.
fn view_ranges(
    skeleton: &[Vector3<f64>],
    ellipsoids: &[PlacedEllipsoid],
    panel_px: f64,
    font: f64,
) -> [((f64, f64), (f64, f64)); 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut grow = |i: usize, a: f64, b: f64| {
        if a.is_finite() && b.is_finite() {
            lo[i] = lo[i].min(a);
            hi[i] = hi[i].max(b);
        }
    };
    for p in skeleton {
        for i in 0..3 {
            grow(i, p[i], p[i]);
        }
    }
    for e in ellipsoids {
        for i in 0..3 {
            let (a, b) = e.extent(i);
            grow(i, a, b);
        }
    }
    for i in 0..3 {
        if !lo[i].is_finite() {
            (lo[i], hi[i]) = (-0.5, 0.5);
        }
    }
    let span = (0..3).map(|i| hi[i] - lo[i]).fold(1e-3, f64::max);
    // pixels kept free: a margin on every side, and the base's ground symbol below
    let (margin_px, ground_px) = (0.06 * panel_px, 2.2 * font);
    let mpp = span / (panel_px - 2.0 * margin_px - ground_px).max(0.3 * panel_px);
    let side = panel_px * mpp;
    VIEWS.map(|(plane, _, _)| {
        let (h, v) = (plane.0, plane.1);
        let centre = 0.5 * (lo[h] + hi[h]);
        let bottom = lo[v] - (margin_px + ground_px) * mpp;
        (
            (centre - 0.5 * side, centre + 0.5 * side),
            (bottom, bottom + side),
        )
    })
}

/// Renders the arm (its drawn points `skeleton`, base first, hand last, in m) in the three
/// views of [`VIEWS`] with `ellipsoids`, a title over them and one legend under them.
pub fn render_views(
    skeleton: &[Vector3<f64>],
    ellipsoids: &[PlacedEllipsoid],
    opts: &ViewOptions,
) -> RgbImage {
    let style = Style::new(opts.font_size);
    let views = draw_views(skeleton, ellipsoids, opts, &style);
    let (pad, gap) = (style.pad(), style.gap());
    let line = |size: f32| style.text_height(size) + gap;
    let sub_font = style.font;
    let title_h = if opts.title.is_empty() {
        0
    } else {
        line(style.title_font())
    } + if opts.subtitle.is_empty() {
        0
    } else {
        line(sub_font)
    };
    let kinds = ellipsoids.iter().map(|e| (e.label.as_str(), e.color));
    let legend = EllipseLegend::new(kinds, &style);
    let views_w: u32 = views.iter().map(|v| v.width()).sum();
    let views_h = views.iter().map(|v| v.height()).max().unwrap_or(1);
    let text_w = font::text_width(&opts.title, style.title_font())
        .max(font::text_width(&opts.subtitle, sub_font))
        .max(legend.width());
    let width = views_w.max(text_w.ceil() as u32 + 2 * pad as u32);
    let height = (pad + title_h) as u32 + views_h + legend.height() as u32 + pad as u32;
    let mut canvas = Canvas::new(width, height, WHITE);
    let mut y = pad as f32;
    if !opts.title.is_empty() {
        style.draw_title(&mut canvas, &opts.title, width as f32 / 2.0, y);
        y += line(style.title_font()) as f32;
    }
    if !opts.subtitle.is_empty() {
        let grey = TextStyle::new(sub_font, HAlign::Center, VAlign::Top).in_color([70, 70, 70]);
        canvas.text(&opts.subtitle, width as f32 / 2.0, y, grey);
    }
    let mut x = ((width - views_w) / 2) as i64;
    for v in &views {
        image::imageops::replace(&mut canvas.img, v, x, (pad + title_h) as i64);
        x += v.width() as i64;
    }
    let cy = (pad + title_h) as f32 + views_h as f32 + legend.height() as f32 / 2.0;
    legend.draw(&mut canvas, width as f32, cy);
    canvas.img
}

/// Each view as a picture of its own: an arm panel of [`render_arms`] with the ellipsoids'
/// shadows, at the shared scale of [`view_ranges`].
fn draw_views(
    skeleton: &[Vector3<f64>],
    ellipsoids: &[PlacedEllipsoid],
    opts: &ViewOptions,
    style: &Style,
) -> Vec<RgbImage> {
    let panel = opts.panel_size.max(40);
    let ranges = view_ranges(skeleton, ellipsoids, panel as f64, style.font as f64);
    VIEWS
        .iter()
        .zip(ranges)
        .map(|((plane, title, [h, v]), (h_range, v_range))| {
            let panel_of = ArmPanel {
                title: title.to_string(),
                joints: skeleton.iter().map(|p| plane.of(p)).collect(),
                ellipses: ellipsoids
                    .iter()
                    .map(|e| PlacedEllipse {
                        ellipse: e.ellipsoid.project(*plane),
                        at: plane.of(&e.at),
                        color: e.color,
                        scale: e.scale,
                        // one legend for the three views, drawn below
                        label: String::new(),
                    })
                    .collect(),
            };
            render_arms(
                &[panel_of],
                &ArmOptions {
                    panel_size: [panel, panel],
                    y_range: Some(h_range),
                    z_range: Some(v_range),
                    y_label: h.to_string(),
                    z_label: v.to_string(),
                    font_size: opts.font_size,
                    link_width: 6.0,
                    ..ArmOptions::default()
                },
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::Frames;

    #[test]
    fn one_scale_in_every_view_and_the_content_inside() {
        let model = crate::testing::preset("panda");
        let q = [0.0, -30.0, 0.0, -120.0, 0.0, 100.0, 45.0].map(f64::to_radians);
        let skeleton = Frames::new(&model, &q).skeleton(&model);
        let ranges = view_ranges(&skeleton, &[], 380.0, 18.0);
        let spans: Vec<f64> = ranges
            .iter()
            .flat_map(|(h, v)| [h.1 - h.0, v.1 - v.0])
            .collect();
        assert!(
            spans.iter().all(|s| (s - spans[0]).abs() < 1e-12),
            "{spans:?}"
        );
        for ((plane, _, _), (h, v)) in VIEWS.iter().zip(ranges) {
            for p in &skeleton {
                let c = plane.of(p);
                assert!(
                    c.x > h.0 && c.x < h.1 && c.y > v.0 && c.y < v.1,
                    "{c} {h:?} {v:?}"
                );
            }
        }
        let img = render_views(
            &skeleton,
            &[],
            &ViewOptions {
                title: "Panda".into(),
                ..ViewOptions::default()
            },
        );
        assert!(
            img.width() > 3 * 380 && img.height() > 380,
            "{:?}",
            img.dimensions()
        );
    }
}
