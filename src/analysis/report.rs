//! What the analyses that write a report folder ([`super::paper`], [`super::atlas`]) share: its
//! pictures, written in order with their captions ([`Pictures`]), the round scale at which
//! ellipses are drawn in them ([`nice_scale`]), and its summaries ([`write_figures`],
//! [`write_summary`]).

use crate::error::Result;
use crate::export::atomic::write_bytes;
use crate::export::pictures::Figure;
use crate::export::plot::save_png;
use image::RgbImage;
use std::fmt::Write as _;
use std::path::Path;

/// Pictures written into one folder, in order, each checked for an interrupt first.
pub struct Pictures<'a> {
    /// The folder.
    pub out: &'a Path,
    /// What was written, in order.
    pub figures: Vec<Figure>,
}

impl<'a> Pictures<'a> {
    /// None written yet into `out`.
    pub fn new(out: &'a Path) -> Pictures<'a> {
        Pictures {
            out,
            figures: Vec::new(),
        }
    }

    /// Writes `img` as `out/file` and records it with its caption.
    pub fn save(&mut self, img: RgbImage, file: &str, caption: String) -> Result<()> {
        crate::interrupt::check()?;
        save_png(&img, &self.out.join(file))?;
        self.figures.push(Figure {
            file: file.to_string(),
            width: img.width(),
            height: img.height(),
            caption,
        });
        Ok(())
    }
}

/// A round drawing scale (1, 2 or 5 × 10ᵏ m per unit) that draws `largest` at most `target` m.
pub fn nice_scale(largest: f64, target: f64) -> f64 {
    if !(largest > 0.0 && largest.is_finite()) {
        return 1.0;
    }
    let raw = target / largest;
    let base = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * base)
        .find(|&s| s <= raw)
        .unwrap_or(base)
}

/// The summary's list of pictures in Markdown, one line each: the file, its size, its caption.
pub fn write_figures(s: &mut String, figures: &[Figure]) {
    for f in figures {
        let _ = writeln!(
            s,
            "- `{}` ({} × {} px): {}",
            f.file, f.width, f.height, f.caption
        );
    }
}

/// Writes `summary.md` (`markdown`) and `summary.json` (`summary`) into `out`, after a last
/// check for an interrupt.
pub fn write_summary(out: &Path, markdown: &str, summary: &impl serde::Serialize) -> Result<()> {
    crate::interrupt::check()?;
    write_bytes(&out.join("summary.md"), markdown.as_bytes())?;
    let json = serde_json::to_string_pretty(summary).expect("the summary serialises");
    write_bytes(&out.join("summary.json"), json.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_scales_are_round_and_fit() {
        for largest in [0.003, 0.7, 1.0, 42.0] {
            let s = nice_scale(largest, 0.2);
            assert!(
                s * largest <= 0.2 + 1e-12 && s * largest > 0.2 / 2.6,
                "{largest} {s}"
            );
            let m = s / 10f64.powf(s.log10().floor());
            assert!([1.0, 2.0, 5.0].iter().any(|r| (m - r).abs() < 1e-9), "{s}");
        }
        assert_eq!(nice_scale(2.0, 0.3), 0.1);
        assert_eq!(nice_scale(0.01, 0.3), 20.0);
        assert_eq!(nice_scale(f64::NAN, 0.3), 1.0);
    }
}
