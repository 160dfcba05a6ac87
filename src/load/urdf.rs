//! Reading a URDF file into the chain [`Model`]: its links and joints become a [`Tree`], which
//! cuts the chain (the joints on the path from the base link to the tip link become q₁…qₙ, fixed
//! joints are merged into their parent body, the bodies off the chain (fingers, tools) are locked
//! at `--lock` values and counted in the body they hang from).
//!
//! The reader is written on `roxmltree` rather than taken from `urdf-rs`: that crate refuses a
//! `<limit>` without `velocity` (common in real files), brings three XML crates, and reports
//! serde's messages without lines; here every error names the file, the line and the joint or
//! link. Meshes, `package://` paths, `<transmission>`, `<gazebo>` and `<ros2_control>` are never
//! opened or interpreted.

pub use super::tree::ChainOptions;
use super::tree::{Format, Motion, Tree, TreeJoint, TreeLink, check_inertia_tensor};
use crate::error::{Error, Result};
use crate::model::{Inertia, Model, Source};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// What a URDF joint is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum UrdfType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
}

/// Reads a URDF file and cuts the chain out of it.
pub fn load(path: &Path, opts: &ChainOptions) -> Result<Model> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, &path.display().to_string(), opts)
}

/// Parses URDF text; `file` names it in errors.
pub fn parse(text: &str, file: &str, opts: &ChainOptions) -> Result<Model> {
    let tree = read(text, file)?;
    let base = tree.base_link(opts.base.as_deref())?;
    let tip = tree.tip_link(&base, opts.tip.as_deref())?;
    let source = Source::Urdf {
        file: file.to_string(),
        base: base.clone(),
        tip: tip.clone(),
    };
    tree.chain(
        robot_name(file),
        &base,
        &tip,
        &Isometry3::identity(),
        opts,
        source,
    )
}

/// The name of the arm read from `file`: the file's stem.
pub fn robot_name(file: &str) -> String {
    Path::new(file)
        .file_stem()
        .map_or("urdf".into(), |s| s.to_string_lossy().into_owned())
}

fn err(file: &str, line: Option<u32>, what: &str, message: impl std::fmt::Display) -> Error {
    super::tree::error(Format::Urdf, file, line, what, message)
}

/// Attribute `name` of `node` as numbers (`count` of them).
fn numbers(
    node: roxmltree::Node,
    name: &str,
    count: usize,
    fail: &dyn Fn(String) -> Error,
) -> Result<Option<Vec<f64>>> {
    let Some(text) = node.attribute(name) else {
        return Ok(None);
    };
    let values: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            fail(format!(
                "<{}> attribute {name}=\"{text}\": expected {count} number(s)",
                node.tag_name().name()
            ))
        })?;
    if values.len() != count || !values.iter().all(|v| v.is_finite()) {
        return Err(fail(format!(
            "<{}> attribute {name}=\"{text}\": expected {count} finite number(s)",
            node.tag_name().name()
        )));
    }
    Ok(Some(values))
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

/// `<origin xyz rpy>` as a pose (identity where absent; rpy is fixed-axis roll, pitch, yaw).
fn origin(node: roxmltree::Node, fail: &dyn Fn(String) -> Error) -> Result<Isometry3<f64>> {
    let Some(o) = child(node, "origin") else {
        return Ok(Isometry3::identity());
    };
    let xyz = numbers(o, "xyz", 3, fail)?.unwrap_or(vec![0.0; 3]);
    let rpy = numbers(o, "rpy", 3, fail)?.unwrap_or(vec![0.0; 3]);
    let rotation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

/// The tree of a URDF document.
fn read(text: &str, file: &str) -> Result<Tree> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let hint = if text.contains("xmlns:xacro") || text.contains("<xacro:") {
            " (this looks like a xacro file: expand it with xacro first)"
        } else {
            ""
        };
        err(file, None, "XML", format!("{e}{hint}"))
    })?;
    let root = doc.root_element();
    let line = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row;
    if root.tag_name().name() != "robot" {
        return Err(err(
            file,
            Some(line(root)),
            "document",
            format!(
                "the root element is <{}>, expected <robot>",
                root.tag_name().name()
            ),
        ));
    }
    let mut links = BTreeMap::new();
    let mut link_lines = HashMap::new();
    let mut joints: Vec<TreeJoint> = Vec::new();
    for node in root.children().filter(|n| n.is_element()) {
        let at = line(node);
        match node.tag_name().name() {
            "link" => {
                let name = node
                    .attribute("name")
                    .ok_or_else(|| err(file, Some(at), "<link>", "has no name attribute"))?;
                let what = format!("link '{name}'");
                let fail = |m: String| err(file, Some(at), &what, m);
                if let Some(first) = link_lines.insert(name.to_string(), at) {
                    return Err(fail(format!("defined twice (first on line {first})")));
                }
                let inertia = match child(node, "inertial") {
                    None => Inertia::zero(),
                    Some(i) => inertial(i, &fail)?,
                };
                let frame = Isometry3::identity();
                links.insert(name.to_string(), TreeLink { inertia, frame });
            }
            "joint" => {
                let joint = joint(node, at, file)?;
                if let Some(first) = joints.iter().find(|j| j.name == joint.name) {
                    return Err(err(
                        file,
                        Some(at),
                        &format!("joint '{}'", joint.name),
                        format!("defined twice (first on line {})", first.line),
                    ));
                }
                joints.push(joint);
            }
            _ => {} // materials, transmissions, gazebo, ros2_control: not ours to read
        }
    }
    Tree::new(Format::Urdf, file, links, joints)
}

fn inertial(node: roxmltree::Node, fail: &dyn Fn(String) -> Error) -> Result<Inertia> {
    let pose = origin(node, fail)?;
    let mass = match child(node, "mass") {
        Some(m) => numbers(m, "value", 1, fail)?
            .ok_or_else(|| fail("<mass> has no value attribute".into()))?[0],
        None => 0.0,
    };
    if mass < 0.0 {
        return Err(fail(format!("mass {mass} is negative")));
    }
    let rot = match child(node, "inertia") {
        None => Matrix3::zeros(),
        Some(i) => {
            let get =
                |a: &str| -> Result<f64> { Ok(numbers(i, a, 1, fail)?.map_or(0.0, |v| v[0])) };
            let (xx, xy, xz) = (get("ixx")?, get("ixy")?, get("ixz")?);
            let (yy, yz, zz) = (get("iyy")?, get("iyz")?, get("izz")?);
            Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
        }
    };
    check_inertia_tensor(mass, &rot).map_err(fail)?;
    Ok(Inertia {
        mass,
        com: Vector3::zeros(),
        rot,
    }
    .transformed(&pose))
}

fn joint(node: roxmltree::Node, at: u32, file: &str) -> Result<TreeJoint> {
    let name = node
        .attribute("name")
        .ok_or_else(|| err(file, Some(at), "<joint>", "has no name attribute"))?;
    let what = format!("joint '{name}'");
    let fail = |m: String| err(file, Some(at), &what, m);
    let kind = match node.attribute("type") {
        Some("revolute") => UrdfType::Revolute,
        Some("continuous") => UrdfType::Continuous,
        Some("prismatic") => UrdfType::Prismatic,
        Some("fixed") => UrdfType::Fixed,
        Some("floating") => UrdfType::Floating,
        Some("planar") => UrdfType::Planar,
        Some(other) => {
            return Err(fail(format!(
                "type '{other}' (expected revolute, continuous, prismatic, fixed, floating or planar)"
            )));
        }
        None => return Err(fail("has no type attribute".into())),
    };
    let link_of = |tag: &str| -> Result<String> {
        child(node, tag)
            .and_then(|c| c.attribute("link"))
            .map(str::to_string)
            .ok_or_else(|| fail(format!("has no <{tag} link=\"…\"/>")))
    };
    let (parent, child_link) = (link_of("parent")?, link_of("child")?);
    let origin = origin(node, &fail)?;
    let axis = match child(node, "axis") {
        Some(a) => numbers(a, "xyz", 3, &fail)?.unwrap_or(vec![1.0, 0.0, 0.0]),
        None => vec![1.0, 0.0, 0.0],
    };
    let axis = Vector3::new(axis[0], axis[1], axis[2]);
    let limits = match (kind, child(node, "limit")) {
        (UrdfType::Revolute | UrdfType::Prismatic, Some(l)) => {
            let lo = numbers(l, "lower", 1, &fail)?.map(|v| v[0]);
            let hi = numbers(l, "upper", 1, &fail)?.map(|v| v[0]);
            match (lo, hi) {
                // A limit with neither bound (effort and velocity only): no position limits.
                (None, None) => None,
                (lo, hi) => {
                    let (lo, hi) = (lo.unwrap_or(0.0), hi.unwrap_or(0.0));
                    if lo > hi {
                        return Err(fail(format!("<limit> lower {lo} is above upper {hi}")));
                    }
                    Some([lo, hi])
                }
            }
        }
        _ => None,
    };
    let damping = match child(node, "dynamics") {
        Some(d) => numbers(d, "damping", 1, &fail)?.map_or(0.0, |v| v[0]),
        None => 0.0,
    };
    if damping < 0.0 {
        return Err(fail(format!("<dynamics> damping {damping} is negative")));
    }
    let (motion, refusal) = match kind {
        UrdfType::Revolute | UrdfType::Continuous => (Motion::Revolute, None),
        UrdfType::Prismatic => (Motion::Prismatic, None),
        UrdfType::Fixed => (Motion::Fixed, None),
        UrdfType::Floating | UrdfType::Planar => (
            Motion::Other,
            Some(format!(
                "a {} joint on the chain: drmap handles serial chains of revolute and prismatic \
                 joints",
                if kind == UrdfType::Floating {
                    "floating"
                } else {
                    "planar"
                }
            )),
        ),
    };
    let refusal = refusal.or_else(|| {
        (child(node, "mimic").is_some() && motion != Motion::Fixed).then(|| {
            "a mimic joint on the chain is not an independent coordinate; choose a chain \
             without it"
                .to_string()
        })
    });
    Ok(TreeJoint {
        name: name.to_string(),
        file: file.to_string(),
        line: at,
        motion,
        refusal,
        parent,
        child: child_link,
        origin,
        axis,
        limits,
        damping,
        armature: 0.0,
    })
}
