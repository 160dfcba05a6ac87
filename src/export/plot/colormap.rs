//! Perceptual colour maps by name (from `colorous`) and the colour of undefined cells.

use super::canvas::Color;
use crate::error::{Error, Result};

/// The colour of NaN (undefined) cells in heatmaps unless set otherwise: a neutral light grey,
/// RGB (200, 200, 200), which none of the colour maps below contains (each passes ≥ 30 RGB
/// units away from it) and which stands out from the white page.
pub const NAN_COLOR: Color = [200, 200, 200];

/// A perceptual sequential colour map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Colormap {
    /// Matplotlib's default: dark blue → green → yellow.
    #[default]
    Viridis,
    /// Black → purple → orange → pale yellow.
    Magma,
    /// Black → purple → orange → yellow.
    Inferno,
    /// Blue → magenta → yellow.
    Plasma,
    /// Blue → grey → yellow, designed for colour-vision deficiencies.
    Cividis,
    /// Google's improved rainbow.
    Turbo,
}

/// The names [`Colormap::from_name`] knows.
pub const COLORMAPS: [&str; 6] = ["viridis", "magma", "inferno", "plasma", "cividis", "turbo"];

impl Colormap {
    /// The map called `name` (case-insensitive), or `None`.
    pub fn from_name(name: &str) -> Option<Colormap> {
        Some(match name.to_ascii_lowercase().as_str() {
            "viridis" => Colormap::Viridis,
            "magma" => Colormap::Magma,
            "inferno" => Colormap::Inferno,
            "plasma" => Colormap::Plasma,
            "cividis" => Colormap::Cividis,
            "turbo" => Colormap::Turbo,
            _ => return None,
        })
    }

    /// The map `--colormap NAME` names (viridis where none is given).
    pub fn from_flag(name: Option<&str>) -> Result<Colormap> {
        match name {
            None => Ok(Colormap::default()),
            Some(name) => Colormap::from_name(name).ok_or_else(|| {
                Error::Argument(format!(
                    "--colormap {name}: unknown colour map (known: {})",
                    COLORMAPS.join(", ")
                ))
            }),
        }
    }

    /// Its lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Colormap::Viridis => "viridis",
            Colormap::Magma => "magma",
            Colormap::Inferno => "inferno",
            Colormap::Plasma => "plasma",
            Colormap::Cividis => "cividis",
            Colormap::Turbo => "turbo",
        }
    }

    fn gradient(self) -> colorous::Gradient {
        match self {
            Colormap::Viridis => colorous::VIRIDIS,
            Colormap::Magma => colorous::MAGMA,
            Colormap::Inferno => colorous::INFERNO,
            Colormap::Plasma => colorous::PLASMA,
            Colormap::Cividis => colorous::CIVIDIS,
            Colormap::Turbo => colorous::TURBO,
        }
    }

    /// The colour at `t` in 0…1 (clamped; NaN gives the colour at 0).
    pub fn color(self, t: f64) -> Color {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        self.gradient().eval_continuous(t).as_array()
    }
}

impl std::str::FromStr for Colormap {
    type Err = Error;
    fn from_str(s: &str) -> Result<Colormap> {
        Colormap::from_name(s).ok_or_else(|| {
            Error::Argument(format!(
                "unknown colour map '{s}' (known: {})",
                COLORMAPS.join(", ")
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for name in COLORMAPS {
            let map: Colormap = name.parse().unwrap();
            assert_eq!(map.name(), name);
        }
        assert_eq!(Colormap::from_name("Viridis"), Some(Colormap::Viridis));
        let e = "jet".parse::<Colormap>().unwrap_err().to_string();
        assert!(e.contains("jet") && e.contains("viridis"), "{e}");
        assert_eq!(Colormap::from_flag(None).unwrap(), Colormap::Viridis);
        assert_eq!(Colormap::from_flag(Some("Magma")).unwrap(), Colormap::Magma);
        let e = Colormap::from_flag(Some("jet")).unwrap_err().to_string();
        assert!(
            e.starts_with("--colormap jet: unknown colour map (known: viridis,"),
            "{e}"
        );
    }

    #[test]
    fn the_nan_colour_is_far_from_every_colour_map() {
        for name in COLORMAPS {
            let map = Colormap::from_name(name).unwrap();
            let closest = (0..=1000)
                .map(|i| {
                    let c = map.color(i as f64 / 1000.0);
                    (0..3)
                        .map(|k| (c[k] as f64 - NAN_COLOR[k] as f64).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(closest >= 30.0, "{name}: {closest}");
        }
        // the ends are the documented ones (viridis: dark purple → yellow)
        let lo = Colormap::Viridis.color(0.0);
        let hi = Colormap::Viridis.color(1.0);
        assert!(lo[2] > lo[1] && hi[0] > 200 && hi[2] < 80, "{lo:?} {hi:?}");
    }
}
