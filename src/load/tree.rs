//! The step every robot format shares: a tree of links (rigid bodies, each with its inertia in
//! its own frame) joined by joints, cut into the chain [`Model`]. The joints on the path from the
//! base link to the tip link become q₁…qₙ, fixed joints are merged into their parent body, and
//! the bodies off the chain (fingers, tools) are locked at `--lock` values (default 0) and
//! counted in the body they hang from. The URDF reader ([`super::urdf`]) and the MJCF reader
//! ([`super::mjcf`]) each build a [`Tree`] and call [`Tree::chain`].

use crate::error::{Error, Result};
use crate::model::{Inertia, Joint, JointKind, Model, Source, Task};
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, Vector3};
use std::collections::{BTreeMap, HashMap, HashSet};

/// How the chain is cut out of the tree.
#[derive(Debug, Clone)]
pub struct ChainOptions {
    /// The chain's base link (default: the root).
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

/// Which format the tree was read from: it names the error type and the words of the messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// URDF: links and joints.
    Urdf,
    /// MJCF: bodies (a link each) and their joints.
    Mjcf,
}

impl Format {
    /// What the format calls a link.
    fn link(self) -> &'static str {
        match self {
            Format::Urdf => "link",
            Format::Mjcf => "body",
        }
    }
}

/// An error in a robot description: the file, where (a line and the element, or an option),
/// what is wrong.
pub fn error(
    format: Format,
    file: &str,
    line: Option<u32>,
    what: &str,
    message: impl std::fmt::Display,
) -> Error {
    let location = match line {
        Some(l) => format!("line {l}: {what}"),
        None => what.to_string(),
    };
    let (file, message) = (file.to_string(), message.to_string());
    match format {
        Format::Urdf => Error::Urdf {
            file,
            location,
            message,
        },
        Format::Mjcf => Error::Mjcf {
            file,
            location,
            message,
        },
    }
}

/// How a joint of the tree moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// Not at all: the child is welded to the parent.
    Fixed,
    /// A rotation about the axis (rad); off the chain it can be locked.
    Revolute,
    /// A translation along the axis (m); off the chain it can be locked.
    Prismatic,
    /// Some other motion (floating, planar, ball, free): never a coordinate; off the chain it is
    /// held at its zero pose and cannot be locked elsewhere.
    Other,
}

/// A joint of the tree: between two links, placed in the parent link's frame.
#[derive(Debug, Clone)]
pub struct TreeJoint {
    /// Its name (empty for a nameless weld, which `--lock` cannot name).
    pub name: String,
    /// The file it was written in.
    pub file: String,
    /// Its line there.
    pub line: u32,
    /// How it moves.
    pub motion: Motion,
    /// Why it cannot be a coordinate of the chain (a mimic joint, a free joint…): the message of
    /// the error if the chain passes it.
    pub refusal: Option<String>,
    /// The parent link.
    pub parent: String,
    /// The child link, whose frame is this joint's frame after its motion.
    pub child: String,
    /// The joint's frame at q = 0 in the parent link's frame.
    pub origin: Isometry3<f64>,
    /// Its axis in its own frame (checked on the chain only).
    pub axis: Vector3<f64>,
    /// Position limits (rad or m); `None` for none.
    pub limits: Option<[f64; 2]>,
    /// Viscous damping (N·m·s/rad or N·s/m), ≥ 0.
    pub damping: f64,
    /// Rotor inertia added to M's diagonal (kg·m² or kg), ≥ 0.
    pub armature: f64,
}

/// A link of the tree: its inertia in its frame, and the frame users name it by.
#[derive(Debug, Clone)]
pub struct TreeLink {
    /// Mass, centre and rotational inertia in the link's frame.
    pub inertia: Inertia,
    /// The pose, in the link's frame, of the frame `--base` and `--tip` mean by this link's name:
    /// the identity for URDF; an MJCF body's own frame where the link's frame sits at its joint.
    pub frame: Isometry3<f64>,
}

/// The tree of a description: its links by name and its joints in file order.
pub struct Tree {
    format: Format,
    file: String,
    links: BTreeMap<String, TreeLink>,
    joints: Vec<TreeJoint>,
    /// The joint whose child each link is.
    parent_of: HashMap<String, usize>,
    /// The joints whose parent each link is, in file order.
    children_of: HashMap<String, Vec<usize>>,
}

impl Tree {
    /// The tree of `links` and `joints`: every joint's links defined, every link one parent, no
    /// cycle. `file` names the description in errors.
    pub fn new(
        format: Format,
        file: &str,
        links: BTreeMap<String, TreeLink>,
        joints: Vec<TreeJoint>,
    ) -> Result<Tree> {
        let mut parent_of = HashMap::new();
        let mut children_of: HashMap<String, Vec<usize>> = HashMap::new();
        let noun = format.link();
        for (k, j) in joints.iter().enumerate() {
            let what = format!("joint '{}'", j.name);
            for (role, link) in [("parent", &j.parent), ("child", &j.child)] {
                if !links.contains_key(link) {
                    return Err(error(
                        format,
                        &j.file,
                        Some(j.line),
                        &what,
                        format!("its {role} {noun} '{link}' is not defined"),
                    ));
                }
            }
            if let Some(&other) = parent_of.get(&j.child) {
                let other: &TreeJoint = &joints[other];
                return Err(error(
                    format,
                    &j.file,
                    Some(j.line),
                    &what,
                    format!(
                        "{noun} '{}' has two parents: joint '{}' (line {}) and joint '{}'",
                        j.child, other.name, other.line, j.name
                    ),
                ));
            }
            parent_of.insert(j.child.clone(), k);
            children_of.entry(j.parent.clone()).or_default().push(k);
        }
        let tree = Tree {
            format,
            file: file.to_string(),
            links,
            joints,
            parent_of,
            children_of,
        };
        tree.check_acyclic()?;
        Ok(tree)
    }

    fn fail(&self, line: Option<u32>, what: &str, message: impl std::fmt::Display) -> Error {
        error(self.format, &self.file, line, what, message)
    }

    /// An error at joint `j`.
    fn fail_at(&self, j: &TreeJoint, what: &str, message: impl std::fmt::Display) -> Error {
        error(self.format, &j.file, Some(j.line), what, message)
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
                    return Err(self.fail(
                        None,
                        &format!("{} '{start}'", self.format.link()),
                        "the joints form a cycle through this link",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Whether a link of this name exists.
    pub fn has_link(&self, name: &str) -> bool {
        self.links.contains_key(name)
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

    /// The chain's base link: `base`, or the one root of the tree.
    pub fn base_link(&self, base: Option<&str>) -> Result<String> {
        let noun = self.format.link();
        if let Some(b) = base {
            if !self.links.contains_key(b) {
                return Err(self.fail(None, "--base", format!("no {noun} named '{b}'")));
            }
            return Ok(b.to_string());
        }
        let roots: Vec<&String> = self
            .links
            .keys()
            .filter(|l| !self.parent_of.contains_key(*l))
            .collect();
        match roots[..] {
            [root] => Ok(root.clone()),
            [] => Err(self.fail(None, "document", format!("no {noun}s"))),
            _ => Err(self.fail(
                None,
                "document",
                format!(
                    "the {noun}s form {} separate trees (roots {}); choose one with --base",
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

    /// The hand's link: `tip`, or the one leaf below `base`.
    pub fn tip_link(&self, base: &str, tip: Option<&str>) -> Result<String> {
        let noun = self.format.link();
        if let Some(t) = tip {
            if !self.links.contains_key(t) {
                return Err(self.fail(None, "--tip", format!("no {noun} named '{t}'")));
            }
            return Ok(t.to_string());
        }
        let leaves = self.leaves(base);
        match &leaves[..] {
            [leaf] => Ok(leaf.clone()),
            _ => Err(self.fail(
                None,
                "--tip",
                format!(
                    "the tree below '{base}' branches; choose the hand's {noun} with --tip, one \
                     of: {}",
                    leaves.join(", ")
                ),
            )),
        }
    }

    /// The joints from `base` to `tip`, base first.
    pub fn path(&self, base: &str, tip: &str) -> Result<Vec<usize>> {
        let mut path = Vec::new();
        let mut at = tip.to_string();
        while at != base {
            let Some(&k) = self.parent_of.get(&at) else {
                return Err(self.fail(
                    None,
                    "--tip",
                    format!(
                        "{} '{tip}' is not below the base {} '{base}'",
                        self.format.link(),
                        self.format.link()
                    ),
                ));
            };
            path.push(k);
            at = self.joints[k].parent.clone();
        }
        path.reverse();
        Ok(path)
    }

    /// The joint of index `k` (file order).
    pub fn joint(&self, k: usize) -> &TreeJoint {
        &self.joints[k]
    }

    /// The `--lock` values by joint name, each checked: a joint off the chain that moves.
    fn locks<'o>(
        &self,
        opts: &'o ChainOptions,
        on_chain: &HashSet<usize>,
    ) -> Result<HashMap<&'o str, f64>> {
        let mut lock = HashMap::new();
        for (name, value) in &opts.lock {
            let Some(j) = self
                .joints
                .iter()
                .position(|j| !j.name.is_empty() && &j.name == name)
            else {
                return Err(self.fail(None, "--lock", format!("no joint named '{name}'")));
            };
            let joint = &self.joints[j];
            let refuse = |why: &str| self.fail_at(joint, &format!("--lock {name}"), why);
            if on_chain.contains(&j) {
                return Err(refuse(
                    "this joint is on the chain (a coordinate, not locked)",
                ));
            }
            if !matches!(joint.motion, Motion::Revolute | Motion::Prismatic) {
                return Err(refuse(match self.format {
                    Format::Urdf => "only revolute, continuous and prismatic joints can be locked",
                    Format::Mjcf => "only hinge and slide joints can be locked",
                }));
            }
            if !value.is_finite() {
                return Err(self.fail(None, &format!("--lock {name}"), "value must be finite"));
            }
            lock.insert(name.as_str(), *value);
        }
        Ok(lock)
    }

    /// How joint `j` of the chain moves: `None` for a fixed joint; refused where it is not a
    /// coordinate drmap can use (its reader's refusal, or a zero axis).
    fn chain_joint(&self, j: &TreeJoint) -> Result<Option<JointKind>> {
        let what = format!("joint '{}'", j.name);
        if let Some(why) = &j.refusal {
            return Err(self.fail_at(j, &what, why));
        }
        let kind = match j.motion {
            Motion::Fixed => return Ok(None),
            Motion::Revolute => JointKind::Revolute,
            Motion::Prismatic => JointKind::Prismatic,
            Motion::Other => {
                return Err(self.fail_at(
                    j,
                    &what,
                    "drmap handles serial chains of revolute and prismatic joints",
                ));
            }
        };
        let norm = j.axis.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(self.fail_at(
                j,
                &what,
                format!("axis ({}, {}, {}) is zero", j.axis.x, j.axis.y, j.axis.z),
            ));
        }
        Ok(Some(kind))
    }

    /// The chain from `base` to `tip`, checked ([`super::check`]): `tip_pose` is the hand's frame
    /// in the tip link's frame; the world is the base link's named frame ([`TreeLink::frame`]).
    pub fn chain(
        &self,
        name: String,
        base: &str,
        tip: &str,
        tip_pose: &Isometry3<f64>,
        opts: &ChainOptions,
        source: Source,
    ) -> Result<Model> {
        let path = self.path(base, tip)?;
        let on_chain: HashSet<usize> = path.iter().copied().collect();
        let lock = self.locks(opts, &on_chain)?;

        let mut joints: Vec<Joint> = Vec::new();
        let mut bodies: Vec<Inertia> = Vec::new();
        // Pose of the current link's frame in the current body's frame (the world before the
        // first movable joint).
        let mut acc = self.links[base].frame.inverse();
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
        attach(&mut bodies, base, &acc, path.first().copied())?;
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
                        armature: j.armature,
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
        Model::new(
            name,
            joints,
            bodies,
            acc * tip_pose,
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

    /// The inertias of `link` (at `pose` in the body's frame) and of every link below it that is
    /// off the chain, at their locked positions. `skip` is the chain's next joint.
    fn subtree(
        &self,
        link: &str,
        pose: &Isometry3<f64>,
        skip: Option<usize>,
        on_chain: &HashSet<usize>,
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
            let motion: Isometry3<f64> = match j.motion {
                Motion::Revolute => Isometry3::rotation(axis.into_inner() * value.to_radians()),
                Motion::Prismatic => Translation3::from(axis.into_inner() * value).into(),
                Motion::Fixed | Motion::Other => Isometry3::identity(),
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
pub fn check_inertia_tensor(mass: f64, rot: &Matrix3<f64>) -> std::result::Result<(), String> {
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
