//! The planar arm's TOML description (docs/conventions.md#planar-toml-format): read, checked
//! field by field, written back.

use crate::error::{Error, Result};
use crate::model::Model;
use crate::model::planar::{Link, MAX_LINKS, MIN_LINKS, Robot};
use std::path::Path;

impl Robot {
    /// Reads and validates a robot description file.
    pub fn load(path: &Path) -> Result<Robot> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Robot::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates a robot description; `source_name` names it in errors.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Robot> {
        let err = |location: String, message: String| Error::Robot {
            source_name: source_name.to_string(),
            location,
            message,
        };
        let raw: RawRobot = toml::from_str(text).map_err(|e| {
            // Name the link a fault lies in by counting the [[link]] headers before it.
            let span = e.span();
            // (a span at a [[link]] header counts that header)
            let links_before = span.as_ref().and_then(|s| {
                let (before, after) = (text.get(..s.start)?, text.get(s.start..)?);
                Some(
                    before.matches("[[link]]").count() + usize::from(after.starts_with("[[link]]")),
                )
            });
            let location = match links_before {
                Some(k) if k > 0 => format!("link {k}"),
                _ => "document".to_string(),
            };
            let message = e.message().replace('`', "'");
            // serde names the key in some messages; otherwise it is the key on the fault's line.
            let key = ["missing field '", "unknown field '"]
                .iter()
                .find_map(|p| {
                    message
                        .strip_prefix(p)?
                        .split('\'')
                        .next()
                        .map(str::to_string)
                })
                .or_else(|| {
                    let start = span.as_ref()?.start;
                    let line_start = text.get(..start)?.rfind('\n').map_or(0, |i| i + 1);
                    let line = text[line_start..].lines().next()?;
                    let (key, _) = line.split_once('=')?;
                    Some(key.trim().to_string())
                });
            let location = match key {
                Some(k) if location.starts_with("link") => format!("{location} field '{k}'"),
                Some(k) => format!("key '{k}'"),
                None => location,
            };
            err(location, message + &line_of(text, span))
        })?;
        let name = raw.name.unwrap_or_else(|| {
            Path::new(source_name)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "robot".into())
        });
        let robot = Robot {
            name,
            gravity: raw.gravity.unwrap_or(9.81),
            links: raw
                .link
                .into_iter()
                .map(|l| Link {
                    length: l.length,
                    mass: l.mass,
                    com: l.com,
                    inertia: l.inertia,
                    friction: l.friction.unwrap_or(0.0),
                })
                .collect(),
        };
        robot
            .validate()
            .map_err(|(location, message)| err(location, message))?;
        Ok(robot)
    }

    /// Checks every number: the location (`link 2 field 'mass'`) and what was expected.
    pub fn validate(&self) -> std::result::Result<(), (String, String)> {
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return Err((
                "field 'gravity'".into(),
                format!(
                    "expected a finite number ≥ 0 (m/s², it pulls along −z), got {}",
                    self.gravity
                ),
            ));
        }
        if !(MIN_LINKS..=MAX_LINKS).contains(&self.n()) {
            return Err((
                "document".into(),
                format!(
                    "{} links; drmap handles {MIN_LINKS} to {MAX_LINKS} [[link]] tables",
                    self.n()
                ),
            ));
        }
        for (i, l) in self.links.iter().enumerate() {
            let at = |field: &str| format!("link {} field '{field}'", i + 1);
            for (field, v) in [
                ("length", l.length),
                ("mass", l.mass),
                ("com", l.com),
                ("inertia", l.inertia),
                ("friction", l.friction),
            ] {
                if !v.is_finite() {
                    return Err((at(field), format!("expected a finite number, got {v}")));
                }
                if v < 0.0 {
                    return Err((at(field), format!("expected ≥ 0, got {v}")));
                }
            }
            if l.length <= 0.0 {
                return Err((at("length"), format!("expected > 0, got {}", l.length)));
            }
            if l.mass <= 0.0 {
                return Err((at("mass"), format!("expected > 0, got {}", l.mass)));
            }
            if l.com > l.length {
                return Err((
                    at("com"),
                    format!("expected 0 ≤ com ≤ length = {}, got {}", l.length, l.com),
                ));
            }
            if l.com == 0.0 && l.inertia == 0.0 {
                return Err((
                    at("inertia"),
                    "the link has no inertia about its joint (com = 0 and inertia = 0): M would \
                     be singular"
                        .into(),
                ));
            }
        }
        Ok(())
    }

    /// The arm as the one chain model ([`Model::planar`]).
    pub fn model(&self) -> Result<Model> {
        super::check(Model::planar(self)?)
    }

    /// The description as TOML, which [`Robot::from_toml`] reads back.
    pub fn to_toml(&self) -> String {
        let mut s = format!("name = {:?}\ngravity = {}\n", self.name, self.gravity);
        for l in &self.links {
            s += &format!(
                "\n[[link]]\nlength = {}\nmass = {}\ncom = {}\ninertia = {}\nfriction = {}\n",
                l.length, l.mass, l.com, l.inertia, l.friction
            );
        }
        s
    }
}

/// The file as written: serde refuses unknown keys and wrong types, [`Robot::validate`] the rest.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: Option<String>,
    gravity: Option<f64>,
    #[serde(default)]
    link: Vec<RawLink>,
}

/// One `[[link]]` table as written.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLink {
    length: f64,
    mass: f64,
    com: f64,
    inertia: f64,
    friction: Option<f64>,
}

/// " (line N)" for a byte span of `text`, or "" if unknown.
fn line_of(text: &str, span: Option<std::ops::Range<usize>>) -> String {
    span.map(|s| {
        let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
        format!(" (line {line})")
    })
    .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "[[link]]\nlength = 0.3\nmass = 1\ncom = 0.15\ninertia = 0.03\n\
                        [[link]]\nlength = 0.2\nmass = 0.5\ncom = 0.1\ninertia = 0.01\nfriction = 1\n";

    #[test]
    fn round_trip_through_toml() {
        let r = Robot::from_toml(GOOD, "arm.toml").unwrap();
        assert_eq!(r.n(), 2);
        assert_eq!(r.name, "arm");
        assert_eq!(r.links[1].friction, 1.0);
        assert_eq!(r.links[0].friction, 0.0);
        assert_eq!(Robot::from_toml(&r.to_toml(), "x").unwrap(), r);
        let p = Robot::preset("paper").unwrap();
        assert_eq!(Robot::from_toml(&p.to_toml(), "x").unwrap(), p);
    }

    #[test]
    fn every_invalid_field_is_named() {
        let cases = [
            ("length = 0.3", "length = -0.3", "link 1 field 'length'"),
            ("length = 0.3", "length = 0.0", "link 1 field 'length'"),
            ("mass = 1", "mass = 0", "link 1 field 'mass'"),
            ("mass = 1", "mass = nan", "link 1 field 'mass'"),
            ("mass = 1", "mass = \"heavy\"", "link 1 field 'mass'"),
            ("com = 0.15", "com = 0.5", "link 1 field 'com'"),
            ("com = 0.15", "com = -0.1", "link 1 field 'com'"),
            ("inertia = 0.03", "inertia = -1", "link 1 field 'inertia'"),
            ("inertia = 0.03", "inertia = inf", "link 1 field 'inertia'"),
            ("inertia = 0.03", "", "link 1 field 'inertia': missing"),
            (
                "inertia = 0.03",
                "inertia = 0.03\ncolour = 1",
                "link 1 field 'colour'",
            ),
            ("friction = 1", "friction = -2", "link 2 field 'friction'"),
            (
                "com = 0.15\ninertia = 0.03",
                "com = 0\ninertia = 0",
                "no inertia about its joint",
            ),
        ];
        for (from, to, expected) in cases {
            let text = GOOD.replacen(from, to, 1);
            let e = Robot::from_toml(&text, "arm.toml").unwrap_err().to_string();
            assert!(e.starts_with("arm.toml: "), "{e}");
            assert!(e.contains(expected), "{to:?}: {e}");
        }
        let one = "[[link]]\nlength = 0.3\nmass = 1\ncom = 0.15\ninertia = 0.03\n";
        let e = Robot::from_toml(one, "a.toml").unwrap_err().to_string();
        assert!(e.contains("1 links"), "{e}");
        let nine = one.repeat(9);
        assert!(Robot::from_toml(&nine, "a.toml").is_err());
        assert!(Robot::from_toml(&one.repeat(8), "a.toml").is_ok());
        let e = Robot::from_toml(&format!("speed = 3\n{GOOD}"), "a.toml").unwrap_err();
        assert!(e.to_string().contains("key 'speed'"));
        let e = Robot::from_toml("gravity = -1\n", "a.toml").unwrap_err();
        assert!(e.to_string().contains("gravity"));
        let e = Robot::from_toml("[[link]\n", "a.toml").unwrap_err();
        assert!(e.to_string().contains("line 1"), "{e}");
        assert!(Robot::preset("nope").is_err());
    }
}
