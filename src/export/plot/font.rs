//! The font the pictures carry (DejaVu Sans, embedded, so a bare machine renders text) and
//! text layout: advance widths with kerning, anti-aliased coverage from ab_glyph's rasteriser.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use std::sync::LazyLock;

/// DejaVu Sans 2.37, `assets/DejaVuSans.ttf` (licence: `assets/LICENSE-DejaVu.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

static FONT: LazyLock<FontRef<'static>> = LazyLock::new(|| {
    FontRef::try_from_slice(FONT_BYTES).expect("the embedded DejaVu Sans is a valid TrueType font")
});

/// The embedded font.
pub(crate) fn font() -> &'static FontRef<'static> {
    &FONT
}

/// Where a text is placed horizontally relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HAlign {
    /// The anchor is the left end of the text.
    Left,
    /// The anchor is the middle of the text.
    Center,
    /// The anchor is the right end of the text.
    Right,
}

/// Where a text is placed vertically relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VAlign {
    /// The anchor is at the top of capitals and digits.
    Top,
    /// The anchor is half a cap height above the baseline (digits look centred on it).
    Center,
    /// The anchor is on the baseline.
    Baseline,
    /// The anchor is at the bottom of descenders.
    Bottom,
}

/// Metrics of the font at one pixel size.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Metrics {
    /// Height of capitals ("H") above the baseline, px.
    pub cap: f32,
    /// Height of the tallest ordinary ink (parentheses, "d") above the baseline, px.
    pub ascender: f32,
    /// Depth of descenders below the baseline, px (positive).
    pub descent: f32,
}

/// The metrics of the font at `size` pixels per em.
pub(crate) fn metrics(size: f32) -> Metrics {
    let scaled = font().as_scaled(PxScale::from(size));
    let h = scaled.scaled_glyph('H');
    let cap = font()
        .outline_glyph(h)
        .map(|g| -g.px_bounds().min.y)
        .unwrap_or(0.73 * size);
    let paren = scaled.scaled_glyph('(');
    let ascender = font()
        .outline_glyph(paren)
        .map(|g| -g.px_bounds().min.y)
        .unwrap_or(0.76 * size)
        .max(cap);
    Metrics {
        cap,
        ascender,
        descent: -scaled.descent(),
    }
}

/// Advance width of `text` at `size`, kerning included, px.
pub(crate) fn text_width(text: &str, size: f32) -> f32 {
    let scaled = font().as_scaled(PxScale::from(size));
    let mut width = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            width += scaled.kern(p, id);
        }
        width += scaled.h_advance(id);
        prev = Some(id);
    }
    width
}

/// An anti-aliased coverage mask of a text, its pixel (0, 0) at `origin` relative to the anchor.
#[derive(Debug, Clone)]
pub(crate) struct TextMask {
    /// Offset of the mask's first pixel from the anchor point, px.
    pub origin: (i32, i32),
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Coverage 0…1, row-major.
    pub coverage: Vec<f32>,
}

/// Rasterises `text` at `size` with the anchor at (0, 0) and the given alignment.
pub(crate) fn rasterize(text: &str, size: f32, h: HAlign, v: VAlign) -> TextMask {
    let scale = PxScale::from(size);
    let scaled = font().as_scaled(scale);
    let m = metrics(size);
    let width = text_width(text, size);
    let x0 = match h {
        HAlign::Left => 0.0,
        HAlign::Center => -0.5 * width,
        HAlign::Right => -width,
    };
    let baseline = match v {
        VAlign::Top => m.cap,
        VAlign::Center => 0.5 * m.cap,
        VAlign::Baseline => 0.0,
        VAlign::Bottom => -m.descent,
    };
    let mut glyphs = Vec::new();
    let mut pen = x0;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(scale, point(pen, baseline));
        pen += scaled.h_advance(id);
        prev = Some(id);
        if let Some(outlined) = font().outline_glyph(glyph) {
            glyphs.push(outlined);
        }
    }
    if glyphs.is_empty() {
        return TextMask {
            origin: (0, 0),
            width: 0,
            height: 0,
            coverage: Vec::new(),
        };
    }
    let (mut min_x, mut min_y, mut max_x, mut max_y) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
    for g in &glyphs {
        let b = g.px_bounds();
        min_x = min_x.min(b.min.x.floor() as i32);
        min_y = min_y.min(b.min.y.floor() as i32);
        max_x = max_x.max(b.max.x.ceil() as i32);
        max_y = max_y.max(b.max.y.ceil() as i32);
    }
    let w = (max_x - min_x) as usize;
    let hgt = (max_y - min_y) as usize;
    let mut coverage = vec![0f32; w * hgt];
    for g in &glyphs {
        let b = g.px_bounds();
        let gx = b.min.x.floor() as i32 - min_x;
        let gy = b.min.y.floor() as i32 - min_y;
        g.draw(|x, y, c| {
            let px = gx + x as i32;
            let py = gy + y as i32;
            if px >= 0 && py >= 0 && (px as usize) < w && (py as usize) < hgt {
                let cell = &mut coverage[py as usize * w + px as usize];
                *cell = (*cell + c).min(1.0);
            }
        });
    }
    TextMask {
        origin: (min_x, min_y),
        width: w,
        height: hgt,
        coverage,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_has_the_glyphs_the_pictures_use() {
        for c in "q2 [deg] 0123456789 ×⁻¹²³ σΛ° m/s² (DRME) αβθ".chars() {
            if c != ' ' {
                assert_ne!(font().glyph_id(c).0, 0, "no glyph for {c:?}");
            }
        }
        let m = metrics(20.0);
        assert!(m.cap > 12.0 && m.cap < 16.0, "{m:?}");
        assert!(text_width("WWW", 20.0) > text_width("iii", 20.0));
    }

    #[test]
    fn text_is_anchored_where_asked() {
        let size = 20.0;
        let m = metrics(size);
        // "H" top-left: the ink starts at the anchor (within the side bearing) and goes down.
        let t = rasterize("H", size, HAlign::Left, VAlign::Top);
        assert!(t.origin.1.abs() <= 1, "{:?}", t.origin);
        assert!((t.height as f32 - m.cap).abs() <= 2.0);
        // right-aligned: the ink ends left of the anchor.
        let r = rasterize("H", size, HAlign::Right, VAlign::Baseline);
        assert!(r.origin.0 + r.width as i32 <= 1);
        assert!(r.origin.1 + r.height as i32 <= 1 && r.origin.1 < -10);
        // ink exists and is anti-aliased (some partial coverage).
        let t = rasterize("Ω/2", size, HAlign::Center, VAlign::Center);
        assert!(t.coverage.iter().any(|&c| c > 0.99));
        assert!(t.coverage.iter().any(|&c| c > 0.1 && c < 0.9));
    }
}
