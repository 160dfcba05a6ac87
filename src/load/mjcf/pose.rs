//! The `<compiler>` settings drmap reads, numbers from attributes, and MJCF's frames: `pos` and
//! one of the five orientation forms (`quat`, `axisangle`, `euler`, `xyaxes`, `zaxis`), as
//! MuJoCo's compiler turns them into a pose.

use super::defaults::Attrs;
use super::xml::Elem;
use crate::error::{Error, Result};
use nalgebra::{Isometry3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};

/// Whether bodies take their inertia from their geoms (`<compiler inertiafromgeom>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FromGeom {
    /// Only bodies without an `<inertial>` (the default, `auto`).
    Auto,
    /// Every body, its `<inertial>` ignored.
    Always,
    /// None: a body without `<inertial>` has no mass.
    Never,
}

/// The settings of `<compiler>` that change what drmap computes.
#[derive(Debug, Clone)]
pub struct Compiler {
    /// Angles (`euler`, `axisangle`, hinge `range` and `ref`) in degrees (the default) or radians.
    pub degree: bool,
    /// The axes of `euler`, lowercase turning with the frame (intrinsic), uppercase fixed.
    pub eulerseq: [u8; 3],
    /// A joint with a `range` is limited unless it says `limited="false"` (default true).
    pub autolimits: bool,
    /// Where bodies' inertias come from.
    pub inertiafromgeom: FromGeom,
    /// The geom groups that count in a body's inertia (default 0…5).
    pub group_range: [i64; 2],
}

impl Default for Compiler {
    fn default() -> Self {
        Compiler {
            degree: true,
            eulerseq: *b"xyz",
            autolimits: true,
            inertiafromgeom: FromGeom::Auto,
            group_range: [0, 5],
        }
    }
}

/// A boolean attribute.
fn boolean(elem: &Elem, name: &str, value: &str) -> Result<bool> {
    match value {
        "true" => Ok(true),
        "false" => Ok(false),
        other => Err(elem.error(
            "<compiler>",
            format!("{name}=\"{other}\": expected true or false"),
        )),
    }
}

impl Compiler {
    /// The settings of every `<compiler>` under the root, later ones overriding earlier ones.
    /// Settings that change the inertias in ways drmap does not reproduce are refused.
    pub fn read(root: &Elem) -> Result<Compiler> {
        let mut c = Compiler::default();
        for elem in root.all("compiler") {
            let refuse = |m: String| elem.error("<compiler>", m);
            for (name, value) in &elem.attrs {
                let value = value.as_str();
                match name.as_str() {
                    "angle" => {
                        c.degree = match value {
                            "degree" => true,
                            "radian" => false,
                            other => {
                                return Err(refuse(format!(
                                    "angle=\"{other}\": expected degree or radian"
                                )));
                            }
                        }
                    }
                    "eulerseq" => {
                        let seq = value.as_bytes();
                        if seq.len() != 3 || !seq.iter().all(|b| b"xyzXYZ".contains(b)) {
                            return Err(refuse(format!(
                                "eulerseq=\"{value}\": expected three of x, y, z, X, Y, Z"
                            )));
                        }
                        c.eulerseq = [seq[0], seq[1], seq[2]];
                    }
                    "autolimits" => c.autolimits = boolean(elem, name, value)?,
                    "inertiafromgeom" => {
                        c.inertiafromgeom = match value {
                            "auto" => FromGeom::Auto,
                            "true" => FromGeom::Always,
                            "false" => FromGeom::Never,
                            other => {
                                return Err(refuse(format!(
                                    "inertiafromgeom=\"{other}\": expected auto, true or false"
                                )));
                            }
                        }
                    }
                    "inertiagrouprange" => {
                        let v = parse_numbers(elem, "<compiler>", name, value, 2)?;
                        c.group_range = [v[0] as i64, v[1] as i64];
                    }
                    "coordinate" if value != "local" => {
                        return Err(refuse(format!(
                            "coordinate=\"{value}\": only local coordinates are read (MuJoCo \
                             itself no longer reads global ones)"
                        )));
                    }
                    "boundmass" | "boundinertia" | "settotalmass"
                        if parse_numbers(elem, "<compiler>", name, value, 1)?[0] > 0.0 =>
                    {
                        return Err(refuse(format!(
                            "{name}=\"{value}\" changes the bodies' inertias, which drmap does \
                             not reproduce; remove it or write the inertias out"
                        )));
                    }
                    "balanceinertia" | "discardvisual" if boolean(elem, name, value)? => {
                        return Err(refuse(format!(
                            "{name}=\"true\" changes the bodies' inertias, which drmap does not \
                             reproduce; remove it or write the inertias out"
                        )));
                    }
                    // meshdir, texturedir, assetdir, fusestatic, …: no part in the dynamics of
                    // the chain (meshes are never opened).
                    _ => {}
                }
            }
        }
        Ok(c)
    }

    /// An angle as written, in radians.
    pub fn angle(&self, value: f64) -> f64 {
        if self.degree {
            value.to_radians()
        } else {
            value
        }
    }
}

/// `value` (attribute `name` of `elem`, which errors call `what`) as `count` finite numbers.
pub fn parse_numbers(
    elem: &Elem,
    what: &str,
    name: &str,
    value: &str,
    count: usize,
) -> Result<Vec<f64>> {
    let values: Option<Vec<f64>> = value
        .split_whitespace()
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect();
    match values {
        Some(v) if v.len() == count => Ok(v),
        _ => Err(elem.error(
            what,
            format!("{name}=\"{value}\": expected {count} finite number(s)"),
        )),
    }
}

/// Attribute `name` (the element's own or its class's) as `count` numbers, if given.
pub fn numbers(attrs: &Attrs, name: &str, count: usize) -> Result<Option<Vec<f64>>> {
    attrs
        .get(name)
        .map(|v| parse_numbers(attrs.elem, &attrs.elem.what(), name, v, count))
        .transpose()
}

/// Attribute `name` as one number, or `default`.
pub fn number(attrs: &Attrs, name: &str, default: f64) -> Result<f64> {
    Ok(numbers(attrs, name, 1)?.map_or(default, |v| v[0]))
}

/// Attribute `name` as a 3-vector, or `default`.
pub fn vector(attrs: &Attrs, name: &str, default: Vector3<f64>) -> Result<Vector3<f64>> {
    Ok(numbers(attrs, name, 3)?.map_or(default, |v| Vector3::new(v[0], v[1], v[2])))
}

/// The orientation attributes, in MuJoCo's words.
const ORIENTATIONS: [&str; 5] = ["quat", "axisangle", "euler", "xyaxes", "zaxis"];

/// The rotation taking +z to `v` by the shortest arc (MuJoCo's `mju_quatZ2Vec`: half a turn
/// about x where `v` is −z).
pub fn z_to(v: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), v).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// The element's orientation: the one form it (or else its class) gives, identity if none.
pub fn orientation(attrs: &Attrs, c: &Compiler) -> Result<UnitQuaternion<f64>> {
    let elem = attrs.elem;
    let what = elem.what();
    let given = attrs.group(&ORIENTATIONS);
    let (name, value) = match given[..] {
        [] => return Ok(UnitQuaternion::identity()),
        [one] => one,
        _ => {
            return Err(elem.error(
                &what,
                format!(
                    "gives its orientation {} ways ({}): give one",
                    given.len(),
                    given.iter().map(|g| g.0).collect::<Vec<_>>().join(", ")
                ),
            ));
        }
    };
    let bad = |why: &str| elem.error(&what, format!("{name}=\"{value}\": {why}"));
    let small = |v: &Vector3<f64>| !(v.norm() >= 1e-14 && v.norm().is_finite());
    match name {
        "quat" => {
            let q = parse_numbers(elem, &what, name, value, 4)?;
            let q = Quaternion::new(q[0], q[1], q[2], q[3]);
            if !(q.norm() >= 1e-14 && q.norm().is_finite()) {
                return Err(bad("a zero (or unbounded) quaternion"));
            }
            Ok(UnitQuaternion::from_quaternion(q))
        }
        "axisangle" => {
            let v = parse_numbers(elem, &what, name, value, 4)?;
            let axis = Vector3::new(v[0], v[1], v[2]);
            if small(&axis) {
                return Err(bad("a zero axis"));
            }
            Ok(UnitQuaternion::from_axis_angle(
                &Unit::new_normalize(axis),
                c.angle(v[3]),
            ))
        }
        "euler" => {
            let v = parse_numbers(elem, &what, name, value, 3)?;
            let mut q = UnitQuaternion::identity();
            for (&axis, &a) in c.eulerseq.iter().zip(&v) {
                let unit = match axis.to_ascii_lowercase() {
                    b'x' => Vector3::x_axis(),
                    b'y' => Vector3::y_axis(),
                    _ => Vector3::z_axis(),
                };
                let turn = UnitQuaternion::from_axis_angle(&unit, c.angle(a));
                // Lowercase: about the turned frame's axis; uppercase: about the fixed one.
                q = if axis.is_ascii_lowercase() {
                    q * turn
                } else {
                    turn * q
                };
            }
            Ok(q)
        }
        "xyaxes" => {
            let v = parse_numbers(elem, &what, name, value, 6)?;
            let x = Vector3::new(v[0], v[1], v[2]);
            let y = Vector3::new(v[3], v[4], v[5]);
            if small(&x) {
                return Err(bad("a zero x axis"));
            }
            let x = x.normalize();
            let y = y - x * x.dot(&y);
            if small(&y) {
                return Err(bad("the y axis is parallel to the x axis"));
            }
            let y = y.normalize();
            let m = nalgebra::Matrix3::from_columns(&[x, y, x.cross(&y)]);
            Ok(UnitQuaternion::from_rotation_matrix(
                &nalgebra::Rotation3::from_matrix_unchecked(m),
            ))
        }
        _ => {
            let z = vector(attrs, name, Vector3::z())?;
            if small(&z) {
                return Err(bad("a zero axis"));
            }
            Ok(z_to(&z.normalize()))
        }
    }
}

/// The element's frame in its parent's: `pos` and its orientation.
pub fn pose(attrs: &Attrs, c: &Compiler) -> Result<Isometry3<f64>> {
    let pos = vector(attrs, "pos", Vector3::zeros())?;
    Ok(Isometry3::from_parts(
        Translation3::from(pos),
        orientation(attrs, c)?,
    ))
}

/// Refuses `elem` where its text gives no value `name` may take.
pub fn choice<'a>(
    attrs: &Attrs<'a>,
    name: &str,
    default: &'a str,
    known: &[&str],
) -> Result<&'a str> {
    let value = attrs.get(name).unwrap_or(default);
    if known.contains(&value) {
        Ok(value)
    } else {
        Err(attrs.elem.error(
            &attrs.elem.what(),
            format!("{name}=\"{value}\": expected one of {}", known.join(", ")),
        ))
    }
}

/// An error naming the element of `attrs`.
pub fn refuse(attrs: &Attrs, message: impl std::fmt::Display) -> Error {
    attrs.elem.error(&attrs.elem.what(), message)
}
