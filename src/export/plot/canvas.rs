//! A raster canvas with anti-aliased drawing: thick polylines (optionally dashed), discs, rings,
//! filled polygons and text. Shapes are first rasterised into a coverage mask (the maximum of the
//! coverages of its pieces, so the joints of a polyline are not blended twice), then the mask is
//! blended once onto the picture.
//!
//! Pixel convention: pixel (i, j) covers [i, i+1) × [j, j+1); its centre is (i + ½, j + ½).

use super::font::{self, HAlign, VAlign};
use image::{Rgb, RgbImage};

/// An RGB colour.
pub type Color = [u8; 3];

/// White.
pub const WHITE: Color = [255, 255, 255];
/// Black.
pub const BLACK: Color = [0, 0, 0];

/// A coverage mask over a rectangle of the canvas.
struct Mask {
    x0: i32,
    y0: i32,
    w: usize,
    h: usize,
    data: Vec<f32>,
}

impl Mask {
    /// A mask over the pixels touched by the box [x_lo, x_hi] × [y_lo, y_hi], clipped to w × h.
    fn over(x_lo: f32, y_lo: f32, x_hi: f32, y_hi: f32, width: u32, height: u32) -> Mask {
        let x0 = (x_lo.floor() as i32 - 1).max(0);
        let y0 = (y_lo.floor() as i32 - 1).max(0);
        let x1 = (x_hi.ceil() as i32 + 1).min(width as i32);
        let y1 = (y_hi.ceil() as i32 + 1).min(height as i32);
        let w = (x1 - x0).max(0) as usize;
        let h = (y1 - y0).max(0) as usize;
        Mask {
            x0,
            y0,
            w,
            h,
            data: vec![0.0; w * h],
        }
    }

    /// Coverage of a round-capped segment of half width `hw`, combined by maximum.
    fn segment(&mut self, a: (f32, f32), b: (f32, f32), hw: f32) {
        let (bx0, bx1) = (a.0.min(b.0) - hw - 1.0, a.0.max(b.0) + hw + 1.0);
        let (by0, by1) = (a.1.min(b.1) - hw - 1.0, a.1.max(b.1) + hw + 1.0);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        let i0 = (bx0.floor() as i32 - self.x0).max(0);
        let i1 = (bx1.ceil() as i32 - self.x0).min(self.w as i32);
        let j0 = (by0.floor() as i32 - self.y0).max(0);
        let j1 = (by1.ceil() as i32 - self.y0).min(self.h as i32);
        for j in j0..j1 {
            let py = (self.y0 + j) as f32 + 0.5;
            for i in i0..i1 {
                let px = (self.x0 + i) as f32 + 0.5;
                let t = if len2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (cx, cy) = (a.0 + t * dx - px, a.1 + t * dy - py);
                let d = (cx * cx + cy * cy).sqrt();
                let c = (hw + 0.5 - d).clamp(0.0, 1.0);
                let cell = &mut self.data[j as usize * self.w + i as usize];
                if c > *cell {
                    *cell = c;
                }
            }
        }
    }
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

    fn composite(&mut self, mask: &Mask, color: Color, alpha: f32) {
        for j in 0..mask.h {
            for i in 0..mask.w {
                let c = mask.data[j * mask.w + i];
                if c > 0.0 {
                    self.blend(mask.x0 + i as i32, mask.y0 + j as i32, color, c * alpha);
                }
            }
        }
    }

    fn mask_for(&self, points: &[(f32, f32)], pad: f32) -> Mask {
        let (mut x_lo, mut y_lo, mut x_hi, mut y_hi) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for &(x, y) in points {
            x_lo = x_lo.min(x);
            y_lo = y_lo.min(y);
            x_hi = x_hi.max(x);
            y_hi = y_hi.max(y);
        }
        Mask::over(
            x_lo - pad,
            y_lo - pad,
            x_hi + pad,
            y_hi + pad,
            self.width(),
            self.height(),
        )
    }

    /// An anti-aliased polyline of `width` px with round joins and caps. Points with a
    /// non-finite coordinate break the line. `dash`: (on, off) lengths in px, or `None`.
    pub fn polyline(
        &mut self,
        points: &[(f32, f32)],
        width: f32,
        color: Color,
        dash: Option<(f32, f32)>,
    ) {
        let finite: Vec<(f32, f32)> = points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if finite.is_empty() {
            return;
        }
        let hw = 0.5 * width;
        let mut mask = self.mask_for(&finite, hw + 2.0);
        let mut runs: Vec<Vec<(f32, f32)>> = vec![Vec::new()];
        for &p in points {
            if p.0.is_finite() && p.1.is_finite() {
                runs.last_mut().expect("one run").push(p);
            } else if !runs.last().expect("one run").is_empty() {
                runs.push(Vec::new());
            }
        }
        for run in &runs {
            match dash {
                None => {
                    if run.len() == 1 {
                        mask.segment(run[0], run[0], hw);
                    }
                    for w in run.windows(2) {
                        mask.segment(w[0], w[1], hw);
                    }
                }
                Some((on, off)) => {
                    // walk the run by arc length, drawing only the "on" parts
                    let period = on + off;
                    let mut s = 0.0f32;
                    for w in run.windows(2) {
                        let (a, b) = (w[0], w[1]);
                        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                        let mut t = 0.0;
                        while t < len {
                            let phase = s.rem_euclid(period);
                            let (is_on, left) = if phase < on {
                                (true, on - phase)
                            } else {
                                (false, period - phase)
                            };
                            let step = left.min(len - t).max(1e-3);
                            if is_on {
                                let p = |u: f32| (a.0 + (b.0 - a.0) * u, a.1 + (b.1 - a.1) * u);
                                mask.segment(p(t / len), p((t + step) / len), hw);
                            }
                            t += step;
                            s += step;
                        }
                    }
                }
            }
        }
        self.composite(&mask, color, 1.0);
    }

    /// An anti-aliased straight line.
    pub fn line(&mut self, a: (f32, f32), b: (f32, f32), width: f32, color: Color) {
        self.polyline(&[a, b], width, color, None);
    }

    /// An anti-aliased filled disc of radius `r` centred at (cx, cy).
    pub fn disc(&mut self, cx: f32, cy: f32, r: f32, color: Color) {
        let mut mask = self.mask_for(&[(cx, cy)], r + 2.0);
        mask.segment((cx, cy), (cx, cy), r);
        self.composite(&mask, color, 1.0);
    }

    /// An anti-aliased circle of radius `r`, stroke `width` px.
    pub fn ring(&mut self, cx: f32, cy: f32, r: f32, width: f32, color: Color) {
        let mut mask = self.mask_for(&[(cx, cy)], r + width + 2.0);
        let hw = 0.5 * width;
        for j in 0..mask.h {
            let py = (mask.y0 + j as i32) as f32 + 0.5;
            for i in 0..mask.w {
                let px = (mask.x0 + i as i32) as f32 + 0.5;
                let d = ((px - cx).powi(2) + (py - cy).powi(2)).sqrt();
                mask.data[j * mask.w + i] = (hw + 0.5 - (d - r).abs()).clamp(0.0, 1.0);
            }
        }
        self.composite(&mask, color, 1.0);
    }

    /// An anti-aliased filled polygon (even–odd rule) blended with opacity `alpha`:
    /// 4 sub-scanlines per pixel row with exact horizontal coverage.
    pub fn fill_polygon(&mut self, points: &[(f32, f32)], color: Color, alpha: f32) {
        if points.len() < 3 || points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
            return;
        }
        const SUB: usize = 4;
        let mut mask = self.mask_for(points, 1.0);
        let mut xs = Vec::new();
        for j in 0..mask.h {
            for s in 0..SUB {
                let y = (mask.y0 + j as i32) as f32 + (s as f32 + 0.5) / SUB as f32;
                xs.clear();
                for k in 0..points.len() {
                    let a = points[k];
                    let b = points[(k + 1) % points.len()];
                    if (a.1 <= y) != (b.1 <= y) {
                        xs.push(a.0 + (y - a.1) / (b.1 - a.1) * (b.0 - a.0));
                    }
                }
                xs.sort_by(f32::total_cmp);
                for pair in xs.chunks_exact(2) {
                    let (xa, xb) = (pair[0] - mask.x0 as f32, pair[1] - mask.x0 as f32);
                    let i0 = xa.floor().max(0.0) as usize;
                    let i1 = (xb.ceil().max(0.0) as usize).min(mask.w);
                    for i in i0..i1 {
                        let overlap = (xb.min(i as f32 + 1.0) - xa.max(i as f32)).max(0.0);
                        let cell = &mut mask.data[j * mask.w + i];
                        *cell = (*cell + overlap / SUB as f32).min(1.0);
                    }
                }
            }
        }
        self.composite(&mask, color, alpha);
    }

    /// Draws `text` at `size` px anchored at (x, y) with the given alignment.
    #[allow(clippy::too_many_arguments)]
    pub fn text(
        &mut self,
        text: &str,
        x: f32,
        y: f32,
        size: f32,
        color: Color,
        h: HAlign,
        v: VAlign,
    ) {
        self.blend_text(text, x, y, size, color, h, v, |mx, my| (mx, my));
    }

    /// Draws `text` turned 90° counter-clockwise (reading bottom to top), aligned as if unturned
    /// about the anchor (x, y): `HAlign::Center` centres it vertically on y, `VAlign::Top` puts
    /// the tops of its capitals at x.
    #[allow(clippy::too_many_arguments)]
    pub fn text_vertical(
        &mut self,
        text: &str,
        x: f32,
        y: f32,
        size: f32,
        color: Color,
        h: HAlign,
        v: VAlign,
    ) {
        // the unturned pixel square at (mx, my) turns to (my, −mx − 1)
        self.blend_text(text, x, y, size, color, h, v, |mx, my| (my, -mx - 1));
    }

    /// Blends the rasterized `text` anchored at (x, y), each glyph pixel at offset (mx, my) from
    /// the anchor drawn at `place(mx, my)`.
    #[allow(clippy::too_many_arguments)]
    fn blend_text(
        &mut self,
        text: &str,
        x: f32,
        y: f32,
        size: f32,
        color: Color,
        h: HAlign,
        v: VAlign,
        place: impl Fn(i32, i32) -> (i32, i32),
    ) {
        let m = font::rasterize(text, size, h, v);
        let (ax, ay) = (x.round() as i32, y.round() as i32);
        for j in 0..m.height {
            for i in 0..m.width {
                let c = m.coverage[j * m.width + i];
                if c > 0.0 {
                    let (dx, dy) = place(m.origin.0 + i as i32, m.origin.1 + j as i32);
                    self.blend(ax + dx, ay + dy, color, c);
                }
            }
        }
    }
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
        // disc of radius 10
        let mut c = Canvas::new(50, 50, WHITE);
        c.disc(25.2, 24.7, 10.0, BLACK);
        let area = coverage_sum(&c, 0);
        assert!((area - 314.16).abs() < 3.0, "{area}");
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
            20.0,
            BLACK,
            HAlign::Center,
            VAlign::Center,
        );
        let ink: Vec<(u32, u32)> = c
            .img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[0] < 128)
            .map(|(x, y, _)| (x, y))
            .collect();
        let (xmin, xmax) = (
            ink.iter().map(|p| p.0).min().unwrap(),
            ink.iter().map(|p| p.0).max().unwrap(),
        );
        let (ymin, ymax) = (
            ink.iter().map(|p| p.1).min().unwrap(),
            ink.iter().map(|p| p.1).max().unwrap(),
        );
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
