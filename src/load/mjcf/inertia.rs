//! A body's inertia: its `<inertial>` (`diaginertia` in the frame it gives, or `fullinertia`), or
//! by MuJoCo's rules from its primitive geoms (sphere, capsule, cylinder, ellipsoid, box; the
//! geom's `mass`, else `density` × volume, default 1000 kg/m³), each placed by `pos`, its
//! orientation or `fromto`. Mesh geoms are refused: drmap does not open meshes.

use super::defaults::Attrs;
use super::pose::{Compiler, choice, number, numbers, pose, refuse, z_to};
use crate::error::Result;
use crate::load::tree::check_inertia_tensor;
use crate::model::Inertia;
use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};
use std::f64::consts::PI;

/// The inertia an `<inertial>` gives, in its body's frame.
pub fn inertial(attrs: &Attrs, c: &Compiler) -> Result<Inertia> {
    let mass = numbers(attrs, "mass", 1)?.ok_or_else(|| refuse(attrs, "has no mass attribute"))?[0];
    if mass < 0.0 {
        return Err(refuse(attrs, format!("mass {mass} is negative")));
    }
    let diag = numbers(attrs, "diaginertia", 3)?;
    let full = numbers(attrs, "fullinertia", 6)?;
    let rot = match (diag, full) {
        (Some(d), None) => Matrix3::from_diagonal(&Vector3::new(d[0], d[1], d[2])),
        (None, Some(f)) => {
            if !attrs
                .group(&["quat", "axisangle", "euler", "xyaxes", "zaxis"])
                .is_empty()
            {
                return Err(refuse(
                    attrs,
                    "fullinertia is written in the body's axes: it takes no orientation",
                ));
            }
            Matrix3::new(f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2])
        }
        (Some(_), Some(_)) => {
            return Err(refuse(
                attrs,
                "gives both diaginertia and fullinertia: give one",
            ));
        }
        (None, None) => return Err(refuse(attrs, "gives neither diaginertia nor fullinertia")),
    };
    check_inertia_tensor(mass, &rot).map_err(|m| refuse(attrs, m))?;
    Ok(Inertia {
        mass,
        com: Vector3::zeros(),
        rot,
    }
    .transformed(&pose(attrs, c)?))
}

/// The inertia a geom gives its body (in the body's frame), `None` where it gives none (a geom
/// of zero mass, or outside `inertiagrouprange`). `body` names the body in the refusal of a
/// mesh.
pub fn geom(attrs: &Attrs, c: &Compiler, body: &str) -> Result<Option<Inertia>> {
    let group = number(attrs, "group", 0.0)? as i64;
    if group < c.group_range[0] || group > c.group_range[1] {
        return Ok(None);
    }
    let kind = choice(
        attrs,
        "type",
        "sphere",
        &[
            "sphere",
            "capsule",
            "cylinder",
            "ellipsoid",
            "box",
            "mesh",
            "plane",
            "hfield",
            "sdf",
        ],
    )?;
    if matches!(kind, "mesh" | "plane" | "hfield" | "sdf") {
        return Err(refuse(
            attrs,
            format!(
                "body '{body}' has no <inertial>, so MuJoCo would take its inertia from this \
                 {kind} geom, which drmap does not read: give the body an <inertial>"
            ),
        ));
    }
    let fromto = numbers(attrs, "fromto", 6)?;
    let (size, placed) = shape(attrs, c, kind, fromto)?;
    let volume = match kind {
        "sphere" => 4.0 / 3.0 * PI * size[0].powi(3),
        "capsule" => PI * size[0] * size[0] * (2.0 * size[1] + 4.0 / 3.0 * size[0]),
        "cylinder" => PI * size[0] * size[0] * 2.0 * size[1],
        "ellipsoid" => 4.0 / 3.0 * PI * size[0] * size[1] * size[2],
        _ => 8.0 * size[0] * size[1] * size[2],
    };
    let density = match numbers(attrs, "mass", 1)? {
        Some(m) if m[0] < 0.0 => return Err(refuse(attrs, format!("mass {} is negative", m[0]))),
        Some(m) if m[0] == 0.0 => return Ok(None),
        Some(m) if volume > 0.0 => m[0] / volume,
        Some(_) => return Err(refuse(attrs, "a geom of zero volume cannot have a mass")),
        None => number(attrs, "density", 1000.0)?,
    };
    if density < 0.0 {
        return Err(refuse(attrs, format!("density {density} is negative")));
    }
    let mass = density * volume;
    if mass == 0.0 {
        return Ok(None);
    }
    let moments = moments(kind, &size, density, mass);
    if !(mass.is_finite() && moments.iter().all(|m| m.is_finite())) {
        return Err(refuse(
            attrs,
            "its mass or inertia is not finite (sizes too large)",
        ));
    }
    Ok(Some(
        Inertia {
            mass,
            com: Vector3::zeros(),
            rot: Matrix3::from_diagonal(&moments),
        }
        .transformed(&placed),
    ))
}

/// The geom's sizes (three, the unused ones 0) and its frame in the body's: from `fromto` (the
/// segment's middle, z along it, the half-length as the length size, the radius the only size
/// read), else `pos` and its orientation.
fn shape(
    attrs: &Attrs,
    c: &Compiler,
    kind: &str,
    fromto: Option<Vec<f64>>,
) -> Result<([f64; 3], Isometry3<f64>)> {
    let needed = match (kind, fromto.is_some()) {
        ("sphere", _) | (_, true) => 1,
        ("capsule" | "cylinder", false) => 2,
        _ => 3,
    };
    let given: Vec<f64> = match attrs.get("size") {
        Some(text) => text
            .split_whitespace()
            .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| refuse(attrs, format!("size=\"{text}\": expected numbers")))?,
        None => Vec::new(),
    };
    if given.len() < needed || given.iter().any(|&s| s < 0.0) {
        return Err(refuse(
            attrs,
            format!(
                "a {kind} geom{} needs {needed} non-negative size(s), given {:?}",
                if fromto.is_some() { " with fromto" } else { "" },
                given
            ),
        ));
    }
    let mut size = [0.0; 3];
    size[..needed].copy_from_slice(&given[..needed]);
    let Some(ft) = fromto else {
        return Ok((size, pose(attrs, c)?));
    };
    if !matches!(kind, "capsule" | "cylinder" | "box" | "ellipsoid") {
        return Err(refuse(
            attrs,
            format!("fromto is not defined for a {kind} geom"),
        ));
    }
    let (from, to) = (
        Vector3::new(ft[0], ft[1], ft[2]),
        Vector3::new(ft[3], ft[4], ft[5]),
    );
    let along = to - from;
    if !(along.norm() >= 1e-14 && along.norm().is_finite()) {
        return Err(refuse(attrs, "fromto's two points are the same"));
    }
    // The half-length is the length size; a box's or an ellipsoid's cross-section is round
    // (MuJoCo gives both its other sizes the radius).
    if matches!(kind, "box" | "ellipsoid") {
        size = [size[0], size[0], along.norm() / 2.0];
    } else {
        size[1] = along.norm() / 2.0;
    }
    let placed = Isometry3::from_parts(
        Translation3::from((from + to) / 2.0),
        z_to(&along.normalize()),
    );
    Ok((size, placed))
}

/// The principal moments of a solid of `mass` (and `density`) about its centre, in its frame,
/// by the formulas of MuJoCo's compiler.
fn moments(kind: &str, size: &[f64; 3], density: f64, mass: f64) -> Vector3<f64> {
    let [a, b, c] = *size;
    match kind {
        "sphere" => Vector3::repeat(2.0 / 5.0 * mass * a * a),
        "capsule" => {
            // The cylinder and the two half-spheres (as one sphere) moved out to its ends.
            let (r, h) = (a, 2.0 * b);
            let cylinder = density * PI * r * r * h;
            let sphere = density * 4.0 / 3.0 * PI * r * r * r;
            let across = cylinder * (3.0 * r * r + h * h) / 12.0
                + sphere * (2.0 * r * r / 5.0 + h * h / 4.0 + 3.0 * h * r / 8.0);
            Vector3::new(
                across,
                across,
                cylinder * r * r / 2.0 + sphere * 2.0 * r * r / 5.0,
            )
        }
        "cylinder" => {
            let (r, h) = (a, 2.0 * b);
            let across = mass * (3.0 * r * r + h * h) / 12.0;
            Vector3::new(across, across, mass * r * r / 2.0)
        }
        "ellipsoid" => Vector3::new(
            mass * (b * b + c * c) / 5.0,
            mass * (a * a + c * c) / 5.0,
            mass * (a * a + b * b) / 5.0,
        ),
        _ => Vector3::new(
            mass * (b * b + c * c) / 3.0,
            mass * (a * a + c * c) / 3.0,
            mass * (a * a + b * b) / 3.0,
        ),
    }
}
