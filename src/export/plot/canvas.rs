//! A raster canvas: crisp rectangles and text of our own, and anti-aliased shapes (thick
//! polylines, optionally dashed, with round joins and caps; discs, rings, filled polygons)
//! rasterised by tiny-skia. Each shape becomes one path whose coverage mask is blended once onto
//! the picture, so the joints of a polyline are not blended twice.
//!
//! Pixel convention: pixel (i, j) covers [i, i+1) × [j, j+1); its centre is (i + ½, j + ½).

use super::font::{self, HAlign, VAlign};
use image::{Rgb, RgbImage};
use tiny_skia::{FillRule, LineCap, LineJoin, Path, PathBuilder, Stroke, StrokeDash, Transform};

/// An RGB colour.
pub type Color = [u8; 3];

/// White.
pub const WHITE: Color = [255, 255, 255];
/// Black.
pub const BLACK: Color = [0, 0, 0];

/// `path` stroked `width` px wide with round joins and caps, dashed by (on, off) px if asked.
fn stroked(path: &Path, width: f32, dash: Option<(f32, f32)>) -> Option<Path> {
    let dashed;
    let path = match dash.and_then(|(on, off)| StrokeDash::new(vec![on, off], 0.0)) {
        Some(d) => {
            dashed = path.dash(&d, 1.0)?;
            &dashed
        }
        None => path,
    };
    let stroke = Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    };
    path.stroke(&stroke, 1.0)
}

/// The picture being drawn.
pub struct Canvas {
    /// The pixels.
    pub img: RgbImage,
    /// While set, drawing touches only the pixels [x0, x1) × [y0, y1).
    pub clip: Option<[i32; 4]>,
}

impl Canvas {
    /// A `width` × `height` canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: Color) -> Canvas {
        Canvas {
            img: RgbImage::from_pixel(width.max(1), height.max(1), Rgb(background)),
            clip: None,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.img.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.img.height()
    }

    /// Blends `color` with opacity `alpha` (0…1) over pixel (x, y); outside pixels are ignored.
    pub fn blend(&mut self, x: i32, y: i32, color: Color, alpha: f32) {
        if x < 0 || y < 0 || x >= self.width() as i32 || y >= self.height() as i32 || alpha <= 0.0 {
            return;
        }
        if let Some([x0, y0, x1, y1]) = self.clip {
            if x < x0 || y < y0 || x >= x1 || y >= y1 {
                return;
            }
        }
        let p = self.img.get_pixel_mut(x as u32, y as u32);
        if alpha >= 1.0 {
            p.0 = color;
            return;
        }
        for k in 0..3 {
            let v = p.0[k] as f32 * (1.0 - alpha) + color[k] as f32 * alpha;
            p.0[k] = v.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Sets pixel (x, y) if it lies on the canvas.
    pub fn put(&mut self, x: i32, y: i32, color: Color) {
        self.blend(x, y, color, 1.0);
    }

    /// Fills the pixels [x0, x1) × [y0, y1) (crisp, no anti-aliasing).
    pub fn fill_rect(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, color: Color) {
        self.fill_rect_alpha(x0, y0, x1, y1, color, 1.0);
    }

    /// Blends `color` with opacity `alpha` over the pixels [x0, x1) × [y0, y1).
    pub fn fill_rect_alpha(
        &mut self,
        x0: i32,
        y0: i32,
        x1: i32,
        y1: i32,
        color: Color,
        alpha: f32,
    ) {
        let (x0, x1) = (x0.max(0), x1.min(self.width() as i32));
        let (y0, y1) = (y0.max(0), y1.min(self.height() as i32));
        for y in y0..y1 {
            for x in x0..x1 {
                self.blend(x, y, color, alpha);
            }
        }
    }

    /// A crisp rectangle outline `width` pixels thick drawn just outside [x0, x1) × [y0, y1).
    pub fn frame_rect(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, width: i32, color: Color) {
        self.fill_rect(x0 - width, y0 - width, x1 + width, y0, color);
        self.fill_rect(x0 - width, y1, x1 + width, y1 + width, color);
        self.fill_rect(x0 - width, y0, x0, y1, color);
        self.fill_rect(x1, y0, x1 + width, y1, color);
    }

    /// Blends `color` with opacity `alpha` times the coverage of `path` filled by `rule`
    /// (tiny-skia's anti-aliased rasteriser, over the pixels the path's bounds touch).
    fn fill(&mut self, path: &Path, rule: FillRule, color: Color, alpha: f32) {
        let b = path.bounds();
        let x0 = (b.left().floor() as i32 - 1).max(0);
        let y0 = (b.top().floor() as i32 - 1).max(0);
        let x1 = (b.right().ceil() as i32 + 1).min(self.width() as i32);
        let y1 = (b.bottom().ceil() as i32 + 1).min(self.height() as i32);
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let Some(mut mask) = tiny_skia::Mask::new((x1 - x0) as u32, (y1 - y0) as u32) else {
            return;
        };
        let shift = Transform::from_translate(-x0 as f32, -y0 as f32);
        mask.fill_path(path, rule, true, shift);
        let w = mask.width() as usize;
        for (k, &c) in mask.data().iter().enumerate() {
            if c > 0 {
                let (x, y) = (x0 + (k % w) as i32, y0 + (k / w) as i32);
                self.blend(x, y, color, c as f32 / 255.0 * alpha);
            }
        }
    }

    /// An anti-aliased polyline of `width` px with round joins and caps. Points with a
    /// non-finite coordinate break the line (a lone point between breaks is a dot).
    /// `dash`: (on, off) lengths in px, or `None`.
    pub fn polyline(
        &mut self,
        points: &[(f32, f32)],
        width: f32,
        color: Color,
        dash: Option<(f32, f32)>,
    ) {
        let mut line = PathBuilder::new();
        let mut dots = PathBuilder::new();
        for run in points.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
            match run {
                [] => {}
                [(x, y)] => dots.push_circle(*x, *y, 0.5 * width),
                [first, rest @ ..] => {
                    line.move_to(first.0, first.1);
                    for p in rest {
                        line.line_to(p.0, p.1);
                    }
                }
            }
        }
        // one path for the whole line, so that overlaps are covered once
        let mut all = PathBuilder::new();
        if let Some(outline) = line.finish().and_then(|p| stroked(&p, width, dash)) {
            all.push_path(&outline);
        }
        if let Some(d) = dots.finish() {
            all.push_path(&d);
        }
        if let Some(path) = all.finish() {
            self.fill(&path, FillRule::Winding, color, 1.0);
        }
    }

    /// An anti-aliased straight line.
    pub fn line(&mut self, a: (f32, f32), b: (f32, f32), width: f32, color: Color) {
        self.polyline(&[a, b], width, color, None);
    }

    /// An anti-aliased filled disc of radius `r` centred at (cx, cy).
    pub fn disc(&mut self, cx: f32, cy: f32, r: f32, color: Color) {
        if let Some(path) = PathBuilder::from_circle(cx, cy, r) {
            self.fill(&path, FillRule::Winding, color, 1.0);
        }
    }

    /// An anti-aliased circle of radius `r`, stroke `width` px.
    pub fn ring(&mut self, cx: f32, cy: f32, r: f32, width: f32, color: Color) {
        if let Some(path) =
            PathBuilder::from_circle(cx, cy, r).and_then(|c| stroked(&c, width, None))
        {
            self.fill(&path, FillRule::Winding, color, 1.0);
        }
    }

    /// An anti-aliased filled polygon (even–odd rule) blended with opacity `alpha`.
    pub fn fill_polygon(&mut self, points: &[(f32, f32)], color: Color, alpha: f32) {
        if points.len() < 3 || points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
            return;
        }
        let mut pb = PathBuilder::new();
        pb.move_to(points[0].0, points[0].1);
        for p in &points[1..] {
            pb.line_to(p.0, p.1);
        }
        pb.close();
        if let Some(path) = pb.finish() {
            self.fill(&path, FillRule::EvenOdd, color, alpha);
        }
    }

    /// Draws `text` anchored at (x, y), set as `how` says.
    pub fn text(&mut self, text: &str, x: f32, y: f32, how: TextStyle) {
        self.blend_text(text, x, y, how, |mx, my| (mx, my));
    }

    /// Draws `text` turned 90° counter-clockwise (reading bottom to top), aligned as if unturned
    /// about the anchor (x, y): `HAlign::Center` centres it vertically on y, `VAlign::Top` puts
    /// the tops of its capitals at x.
    pub fn text_vertical(&mut self, text: &str, x: f32, y: f32, how: TextStyle) {
        // the unturned pixel square at (mx, my) turns to (my, −mx − 1)
        self.blend_text(text, x, y, how, |mx, my| (my, -mx - 1));
    }

    /// Blends the rasterized `text` anchored at (x, y), each glyph pixel at offset (mx, my) from
    /// the anchor drawn at `place(mx, my)`.
    fn blend_text(
        &mut self,
        text: &str,
        x: f32,
        y: f32,
        how: TextStyle,
        place: impl Fn(i32, i32) -> (i32, i32),
    ) {
        let m = font::rasterize(text, how.size, how.h, how.v);
        let (ax, ay) = (x.round() as i32, y.round() as i32);
        for j in 0..m.height {
            for i in 0..m.width {
                let c = m.coverage[j * m.width + i];
                if c > 0.0 {
                    let (dx, dy) = place(m.origin.0 + i as i32, m.origin.1 + j as i32);
                    self.blend(ax + dx, ay + dy, how.color, c);
                }
            }
        }
    }
}

/// How a text is set: its size (px per em), its colour, and which of its points lies on the
/// anchor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TextStyle {
    /// Pixels per em.
    pub size: f32,
    /// The ink's colour.
    pub color: Color,
    /// Where the anchor is along the text.
    pub h: HAlign,
    /// Where the anchor is across the text.
    pub v: VAlign,
}

impl TextStyle {
    /// Black text of `size` px, its (h, v) point on the anchor.
    pub fn new(size: f32, h: HAlign, v: VAlign) -> TextStyle {
        TextStyle {
            size,
            color: BLACK,
            h,
            v,
        }
    }

    /// The same, in `color`.
    pub fn in_color(self, color: Color) -> TextStyle {
        TextStyle { color, ..self }
    }
}

/// The smallest and largest coordinates of `points`: ((x_min, x_max), (y_min, y_max)). Panics
/// if there are none.
#[cfg(test)]
pub(crate) fn bounds<T: Ord + Copy>(points: &[(T, T)]) -> ((T, T), (T, T)) {
    let xs = || points.iter().map(|p| p.0);
    let ys = || points.iter().map(|p| p.1);
    (
        (xs().min().unwrap(), xs().max().unwrap()),
        (ys().min().unwrap(), ys().max().unwrap()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage_sum(c: &Canvas, color_channel: usize) -> f32 {
        c.img
            .pixels()
            .map(|p| (255 - p.0[color_channel]) as f32 / 255.0)
            .sum()
    }

    #[test]
    fn antialiased_shapes_have_the_right_area() {
        // a 100 px long, 4 px wide horizontal line: area 400 + two half-discs of radius 2
        let mut c = Canvas::new(200, 50, WHITE);
        c.line((50.0, 25.3), (150.0, 25.3), 4.0, BLACK);
        let area = coverage_sum(&c, 0);
        let expected = 400.0 + std::f32::consts::PI * 4.0;
        assert!((area - expected).abs() < 3.0, "{area} vs {expected}");
        // disc of radius 10: tiny-skia flattens the circle into chords, whose edge lies about
        // 0.1 px inside it (measured: 307.4 px² of 314.2)
        let mut c = Canvas::new(50, 50, WHITE);
        c.disc(25.2, 24.7, 10.0, BLACK);
        let area = coverage_sum(&c, 0);
        assert!((area - 314.16).abs() < 10.0, "{area}");
        // a ring of radius 10, 2 px wide: the annulus 2π r w (measured: 130.5 px² of 125.7,
        // the stroker's offset curves are a few hundredths of a pixel wide of the circle)
        let mut c = Canvas::new(50, 50, WHITE);
        c.ring(25.2, 24.7, 10.0, 2.0, BLACK);
        let area = coverage_sum(&c, 0);
        assert!((area - 125.66).abs() < 0.05 * 125.66, "{area}");
        assert_eq!(c.img.get_pixel(25, 24).0, WHITE, "the ring is hollow");
        // a lone point between breaks is a dot of the line's width
        let mut c = Canvas::new(50, 50, WHITE);
        c.polyline(
            &[(f32::NAN, 0.0), (25.0, 25.0), (f32::NAN, 0.0)],
            6.0,
            BLACK,
            None,
        );
        let area = coverage_sum(&c, 0);
        assert!((area - 28.27).abs() < 2.0, "{area}");
        // a closed polyline's overlapping start and end are covered once, not twice
        let mut c = Canvas::new(50, 50, WHITE);
        let square = [
            (10.0, 10.0),
            (40.0, 10.0),
            (40.0, 40.0),
            (10.0, 40.0),
            (10.0, 10.0),
        ];
        c.polyline(&square, 2.0, [0, 0, 0], None);
        let area = coverage_sum(&c, 0);
        assert!((area - 4.0 * 30.0 * 2.0).abs() < 6.0, "{area}");
        // polygon: a 20 × 10 rectangle at fractional position
        let mut c = Canvas::new(50, 50, WHITE);
        c.fill_polygon(
            &[(10.25, 10.5), (30.25, 10.5), (30.25, 20.5), (10.25, 20.5)],
            BLACK,
            1.0,
        );
        let area = coverage_sum(&c, 0);
        assert!((area - 200.0).abs() < 2.0, "{area}");
        // edges are anti-aliased: partial values exist
        assert!(c.img.pixels().any(|p| p.0[0] > 20 && p.0[0] < 235));
    }

    #[test]
    fn dashes_and_breaks_leave_gaps() {
        let mut solid = Canvas::new(220, 20, WHITE);
        solid.polyline(&[(10.0, 10.0), (210.0, 10.0)], 2.0, BLACK, None);
        let mut dashed = Canvas::new(220, 20, WHITE);
        dashed.polyline(
            &[(10.0, 10.0), (210.0, 10.0)],
            2.0,
            BLACK,
            Some((10.0, 10.0)),
        );
        let (s, d) = (coverage_sum(&solid, 0), coverage_sum(&dashed, 0));
        assert!(d > 0.4 * s && d < 0.65 * s, "{d} vs {s}");
        let mut broken = Canvas::new(220, 20, WHITE);
        broken.polyline(
            &[
                (10.0, 10.0),
                (100.0, 10.0),
                (f32::NAN, 0.0),
                (120.0, 10.0),
                (210.0, 10.0),
            ],
            2.0,
            BLACK,
            None,
        );
        assert_eq!(broken.img.get_pixel(110, 10).0, WHITE);
        assert_ne!(broken.img.get_pixel(90, 10).0, WHITE);
    }

    #[test]
    fn vertical_text_reads_bottom_to_top() {
        // "L": its foot runs to the right when upright; turned counter-clockwise it runs upward,
        // so the ink's column extent is much narrower than its row extent for a long word.
        let mut c = Canvas::new(100, 200, WHITE);
        c.text_vertical(
            "LLLLLL",
            50.0,
            100.0,
            TextStyle::new(20.0, HAlign::Center, VAlign::Center),
        );
        let ink: Vec<(u32, u32)> = c
            .img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[0] < 128)
            .map(|(x, y, _)| (x, y))
            .collect();
        let ((xmin, xmax), (ymin, ymax)) = bounds(&ink);
        assert!(
            ymax - ymin > 3 * (xmax - xmin),
            "{xmin}..{xmax} × {ymin}..{ymax}"
        );
        // centred on the anchor
        assert!(((ymin + ymax) as f32 / 2.0 - 100.0).abs() < 3.0);
        assert!(((xmin + xmax) as f32 / 2.0 - 50.0).abs() < 3.0);
        // the stem of the first "L" is at the bottom, its foot points up (towards smaller y):
        // the lowest ink row is a full stroke, the right column has ink only near the foot.
        let bottom_row = ink.iter().filter(|p| p.1 == ymax).count();
        assert!(bottom_row as u32 >= (xmax - xmin) / 2, "{bottom_row}");
    }
}
