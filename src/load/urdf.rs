//! Reading a URDF file into the chain [`Model`]: the joints on the path from the base link to the
//! tip link become q₁…qₙ, fixed joints are merged into their parent body, and the bodies off the
//! chain (fingers, tools) are locked at `--lock` values (default 0) and counted in the body they
//! hang from.
//!
//! The reader is written on `roxmltree` rather than taken from `urdf-rs`: that crate refuses a
//! `<limit>` without `velocity` (common in real files), brings three XML crates, and reports
//! serde's messages without lines; here every error names the file, the line and the joint or
//! link. Meshes, `package://` paths, `<transmission>`, `<gazebo>` and `<ros2_control>` are never
//! opened or interpreted.

use crate::error::{Error, Result};
use crate::model::{Inertia, Joint, JointKind, Model, Source, Task};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

/// How the chain is cut out of the URDF tree.
#[derive(Debug, Clone)]
pub struct ChainOptions {
    /// The chain's base link (default: the URDF root).
    pub base: Option<String>,
    /// The hand's link (required where the tree below the base branches).
    pub tip: Option<String>,
    /// The hand's task.
    pub task: Task,
    /// Positions of joints off the chain, in degrees (revolute) or metres (prismatic).
    pub lock: Vec<(String, f64)>,
    /// Gravity's magnitude along the base's −z, m/s².
    pub gravity: f64,
}

impl Default for ChainOptions {
    fn default() -> Self {
        ChainOptions {
            base: None,
            tip: None,
            task: Task::Position,
            lock: Vec::new(),
            gravity: 9.81,
        }
    }
}

/// Relative tolerance of the inertia checks (positive semi-definite, triangle inequality), for
/// the rounding of published numbers.
const INERTIA_TOL: f64 = 1e-6;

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

#[derive(Debug, Clone)]
struct UrdfJoint {
    name: String,
    line: u32,
    kind: UrdfType,
    parent: String,
    child: String,
    origin: Isometry3<f64>,
    axis: Vector3<f64>,
    limits: Option<[f64; 2]>,
    damping: f64,
    mimic: bool,
}

#[derive(Debug, Clone)]
struct UrdfLink {
    inertia: Inertia,
}

/// The parsed tree.
struct Tree {
    file: String,
    links: BTreeMap<String, UrdfLink>,
    joints: Vec<UrdfJoint>,
    /// The joint whose child each link is.
    parent_of: HashMap<String, usize>,
    /// The joints whose parent each link is, in file order.
    children_of: HashMap<String, Vec<usize>>,
}

/// Reads a URDF file and cuts the chain out of it.
pub fn load(path: &Path, opts: &ChainOptions) -> Result<Model> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, &path.display().to_string(), opts)
}

/// Parses URDF text; `file` names it in errors.
pub fn parse(text: &str, file: &str, opts: &ChainOptions) -> Result<Model> {
    let tree = Tree::parse(text, file)?;
    tree.chain(opts)
}

fn err(file: &str, line: Option<u32>, what: &str, message: impl std::fmt::Display) -> Error {
    Error::Urdf {
        file: file.to_string(),
        location: match line {
            Some(l) => format!("line {l}: {what}"),
            None => what.to_string(),
        },
        message: message.to_string(),
    }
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

impl Tree {
    fn parse(text: &str, file: &str) -> Result<Tree> {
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
        let mut joints = Vec::new();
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
                        Some(inertial) => Self::inertial(inertial, &fail)?,
                    };
                    links.insert(name.to_string(), UrdfLink { inertia });
                }
                "joint" => {
                    let joint = Self::joint(node, at, file)?;
                    if let Some(first) = joints.iter().find(|j: &&UrdfJoint| j.name == joint.name) {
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
        let tree = Tree::connect(file, links, joints)?;
        tree.check_acyclic()?;
        Ok(tree)
    }

    /// The tree of `links` and `joints`: every joint's links defined, every link one parent.
    fn connect(
        file: &str,
        links: BTreeMap<String, UrdfLink>,
        joints: Vec<UrdfJoint>,
    ) -> Result<Tree> {
        let mut parent_of = HashMap::new();
        let mut children_of: HashMap<String, Vec<usize>> = HashMap::new();
        for (k, j) in joints.iter().enumerate() {
            let what = format!("joint '{}'", j.name);
            for (role, link) in [("parent", &j.parent), ("child", &j.child)] {
                if !links.contains_key(link) {
                    return Err(err(
                        file,
                        Some(j.line),
                        &what,
                        format!("its {role} link '{link}' is not defined"),
                    ));
                }
            }
            if let Some(&other) = parent_of.get(&j.child) {
                let other: &UrdfJoint = &joints[other];
                return Err(err(
                    file,
                    Some(j.line),
                    &what,
                    format!(
                        "link '{}' has two parents: joint '{}' (line {}) and joint '{}'",
                        j.child, other.name, other.line, j.name
                    ),
                ));
            }
            parent_of.insert(j.child.clone(), k);
            children_of.entry(j.parent.clone()).or_default().push(k);
        }
        Ok(Tree {
            file: file.to_string(),
            links,
            joints,
            parent_of,
            children_of,
        })
    }

    /// Refuses a cycle: walking up from some link comes back to it.
    fn check_acyclic(&self) -> Result<()> {
        for start in self.links.keys() {
            let mut at = start.as_str();
            for _ in 0..=self.joints.len() {
                match self.parent_of.get(at) {
                    Some(&k) => at = &self.joints[k].parent,
                    None => break,
                }
                if at == start {
                    return Err(err(
                        &self.file,
                        None,
                        &format!("link '{start}'"),
                        "the joints form a cycle through this link",
                    ));
                }
            }
        }
        Ok(())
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

    fn joint(node: roxmltree::Node, at: u32, file: &str) -> Result<UrdfJoint> {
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
        Ok(UrdfJoint {
            name: name.to_string(),
            line: at,
            kind,
            parent,
            child: child_link,
            origin,
            axis,
            limits,
            damping,
            mimic: child(node, "mimic").is_some(),
        })
    }

    fn fail(&self, line: Option<u32>, what: &str, message: impl std::fmt::Display) -> Error {
        err(&self.file, line, what, message)
    }

    /// The links below `base` that have no children.
    fn leaves(&self, base: &str) -> Vec<String> {
        let mut out = Vec::new();
        let mut stack = vec![base.to_string()];
        while let Some(link) = stack.pop() {
            match self.children_of.get(&link) {
                Some(kids) if !kids.is_empty() => {
                    for &k in kids.iter().rev() {
                        stack.push(self.joints[k].child.clone());
                    }
                }
                _ => out.push(link),
            }
        }
        out
    }

    /// The chain's base link: `--base`, or the one root of the tree.
    fn base_link(&self, opts: &ChainOptions) -> Result<String> {
        if let Some(b) = &opts.base {
            if !self.links.contains_key(b) {
                return Err(self.fail(None, "--base", format!("no link named '{b}'")));
            }
            return Ok(b.clone());
        }
        let roots: Vec<&String> = self
            .links
            .keys()
            .filter(|l| !self.parent_of.contains_key(*l))
            .collect();
        match roots[..] {
            [root] => Ok(root.clone()),
            [] => Err(self.fail(None, "document", "no links")),
            _ => Err(self.fail(
                None,
                "document",
                format!(
                    "the links form {} separate trees (roots {}); choose one with --base",
                    roots.len(),
                    roots
                        .iter()
                        .map(|r| format!("'{r}'"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    }

    /// The hand's link: `--tip`, or the one leaf below `base`.
    fn tip_link(&self, base: &str, opts: &ChainOptions) -> Result<String> {
        if let Some(t) = &opts.tip {
            if !self.links.contains_key(t) {
                return Err(self.fail(None, "--tip", format!("no link named '{t}'")));
            }
            return Ok(t.clone());
        }
        let leaves = self.leaves(base);
        match &leaves[..] {
            [leaf] => Ok(leaf.clone()),
            _ => Err(self.fail(
                None,
                "--tip",
                format!(
                    "the tree below '{base}' branches; choose the hand's link with --tip, one \
                     of: {}",
                    leaves.join(", ")
                ),
            )),
        }
    }

    /// The joints from `base` to `tip`, base first.
    fn path(&self, base: &str, tip: &str) -> Result<Vec<usize>> {
        let mut path = Vec::new();
        let mut at = tip.to_string();
        while at != base {
            let Some(&k) = self.parent_of.get(&at) else {
                return Err(self.fail(
                    None,
                    "--tip",
                    format!("link '{tip}' is not below the base link '{base}'"),
                ));
            };
            path.push(k);
            at = self.joints[k].parent.clone();
        }
        path.reverse();
        Ok(path)
    }

    /// The `--lock` values by joint name, each checked: a joint off the chain that moves.
    fn locks<'o>(
        &self,
        opts: &'o ChainOptions,
        on_chain: &HashSet<usize>,
    ) -> Result<HashMap<&'o str, f64>> {
        let mut lock = HashMap::new();
        for (name, value) in &opts.lock {
            let Some(j) = self.joints.iter().position(|j| &j.name == name) else {
                return Err(self.fail(None, "--lock", format!("no joint named '{name}'")));
            };
            let joint = &self.joints[j];
            let refuse = |why: &str| self.fail(Some(joint.line), &format!("--lock {name}"), why);
            if on_chain.contains(&j) {
                return Err(refuse(
                    "this joint is on the chain (a coordinate, not locked)",
                ));
            }
            if !matches!(
                joint.kind,
                UrdfType::Revolute | UrdfType::Continuous | UrdfType::Prismatic
            ) {
                return Err(refuse(
                    "only revolute, continuous and prismatic joints can be locked",
                ));
            }
            if !value.is_finite() {
                return Err(self.fail(None, &format!("--lock {name}"), "value must be finite"));
            }
            lock.insert(name.as_str(), *value);
        }
        Ok(lock)
    }

    /// How joint `j` of the chain moves: `None` for a fixed joint; refused where it is not a
    /// coordinate drmap can use (floating, planar, mimic, a zero axis).
    fn chain_joint(&self, j: &UrdfJoint) -> Result<Option<JointKind>> {
        let what = format!("joint '{}'", j.name);
        let kind = match j.kind {
            UrdfType::Fixed => return Ok(None),
            UrdfType::Revolute | UrdfType::Continuous => JointKind::Revolute,
            UrdfType::Prismatic => JointKind::Prismatic,
            UrdfType::Floating | UrdfType::Planar => {
                return Err(self.fail(
                    Some(j.line),
                    &what,
                    format!(
                        "a {} joint on the chain: drmap handles serial chains of revolute and \
                         prismatic joints",
                        if j.kind == UrdfType::Floating {
                            "floating"
                        } else {
                            "planar"
                        }
                    ),
                ));
            }
        };
        if j.mimic {
            return Err(self.fail(
                Some(j.line),
                &what,
                "a mimic joint on the chain is not an independent coordinate; choose a chain \
                 without it",
            ));
        }
        let norm = j.axis.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(self.fail(
                Some(j.line),
                &what,
                format!("axis ({}, {}, {}) is zero", j.axis.x, j.axis.y, j.axis.z),
            ));
        }
        Ok(Some(kind))
    }

    fn chain(&self, opts: &ChainOptions) -> Result<Model> {
        let base = self.base_link(opts)?;
        let tip = self.tip_link(&base, opts)?;
        let path = self.path(&base, &tip)?;
        let on_chain: HashSet<usize> = path.iter().copied().collect();
        let lock = self.locks(opts, &on_chain)?;

        let mut joints: Vec<Joint> = Vec::new();
        let mut bodies: Vec<Inertia> = Vec::new();
        // Pose of the current link's frame in the current body's frame (the world before the
        // first movable joint).
        let mut acc = Isometry3::identity();
        let attach = |bodies: &mut Vec<Inertia>,
                      link: &str,
                      pose: &Isometry3<f64>,
                      skip: Option<usize>|
         -> Result<()> {
            // The link itself and everything off the chain below it, into the current body.
            let mut found = Vec::new();
            self.subtree(link, pose, skip, &on_chain, &lock, &mut found)?;
            if let Some(body) = bodies.last_mut() {
                for inertia in found {
                    *body = body.merged(&inertia);
                }
            }
            Ok(())
        };
        attach(&mut bodies, &base, &acc, path.first().copied())?;
        for (step, &k) in path.iter().enumerate() {
            let j = &self.joints[k];
            match self.chain_joint(j)? {
                None => acc *= j.origin,
                Some(kind) => {
                    joints.push(Joint {
                        name: j.name.clone(),
                        kind,
                        placement: acc * j.origin,
                        axis: Unit::new_normalize(j.axis),
                        limits: j.limits,
                        damping: j.damping,
                    });
                    bodies.push(Inertia::zero());
                    acc = Isometry3::identity();
                }
            }
            attach(&mut bodies, &j.child, &acc, path.get(step + 1).copied())?;
        }
        if joints.is_empty() {
            return Err(self.fail(
                None,
                "chain",
                format!("no movable joint between '{base}' and '{tip}'"),
            ));
        }
        let source = Source::Urdf {
            file: self.file.clone(),
            base: base.clone(),
            tip: tip.clone(),
        };
        Model::new(
            self.robot_name(),
            joints,
            bodies,
            acc,
            Vector3::new(0.0, 0.0, -opts.gravity),
            opts.task,
            source,
        )
        .and_then(super::check)
        .map_err(|e| match e {
            Error::Model(m) => self.fail(None, &format!("chain '{base}' → '{tip}'"), m),
            other => other,
        })
    }

    fn robot_name(&self) -> String {
        Path::new(&self.file)
            .file_stem()
            .map_or("urdf".into(), |s| s.to_string_lossy().into_owned())
    }

    /// The inertias of `link` (at `pose` in the body's frame) and of every link below it that is
    /// off the chain, at their locked positions. `skip` is the chain's next joint.
    fn subtree(
        &self,
        link: &str,
        pose: &Isometry3<f64>,
        skip: Option<usize>,
        on_chain: &std::collections::HashSet<usize>,
        lock: &HashMap<&str, f64>,
        out: &mut Vec<Inertia>,
    ) -> Result<()> {
        out.push(self.links[link].inertia.transformed(pose));
        for &k in self.children_of.get(link).map_or(&[][..], |v| &v[..]) {
            if Some(k) == skip || on_chain.contains(&k) {
                continue;
            }
            let j = &self.joints[k];
            let value = lock.get(j.name.as_str()).copied().unwrap_or(0.0);
            let axis = if j.axis.norm() > 0.0 {
                Unit::new_normalize(j.axis)
            } else {
                Vector3::x_axis()
            };
            let motion: Isometry3<f64> = match j.kind {
                UrdfType::Revolute | UrdfType::Continuous => {
                    Isometry3::rotation(axis.into_inner() * value.to_radians())
                }
                UrdfType::Prismatic => Translation3::from(axis.into_inner() * value).into(),
                _ => Isometry3::identity(),
            };
            self.subtree(
                &j.child,
                &(pose * j.origin * motion),
                None,
                on_chain,
                lock,
                out,
            )?;
        }
        Ok(())
    }
}

/// A body's inertia must be physical: finite, symmetric positive semi-definite with principal
/// moments that satisfy the triangle inequality, and zero for a body without mass.
fn check_inertia_tensor(mass: f64, rot: &Matrix3<f64>) -> std::result::Result<(), String> {
    if !rot.iter().all(|x| x.is_finite()) {
        return Err("the inertia has a non-finite entry".into());
    }
    if mass == 0.0 {
        if rot.iter().any(|&x| x != 0.0) {
            return Err("mass 0 with a non-zero inertia".into());
        }
        return Ok(());
    }
    let eig = rot.symmetric_eigen().eigenvalues;
    let tol = INERTIA_TOL * eig.abs().max().max(f64::MIN_POSITIVE);
    let [a, b, c] = [eig[0], eig[1], eig[2]];
    if a.min(b).min(c) < -tol {
        return Err(format!(
            "the inertia is not positive semi-definite (principal moments {a:.6e}, {b:.6e}, {c:.6e})"
        ));
    }
    if a + b < c - tol || b + c < a - tol || a + c < b - tol {
        return Err(format!(
            "the inertia breaks the triangle inequality (principal moments {a:.6e}, {b:.6e}, {c:.6e}: \
             each must be at most the sum of the other two)"
        ));
    }
    Ok(())
}
