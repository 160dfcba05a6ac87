//! MJCF's bodies as the shared tree's links and joints ([`crate::load::tree`]).
//!
//! A body's frame is placed by `pos` and its orientation in its parent's (through any `<frame>`
//! between them). MuJoCo turns a hinge about its `pos` (the anchor, in the body's frame) and
//! measures q from `ref`: the body's frame at q is B · T(p) · R(a, q − ref) · T(−p). The tree's
//! link of such a body therefore has its frame at the anchor, its joint's origin is
//! B · T(p) · R(a, −ref), and the body's own frame sits at T(−p) in it ([`TreeLink::frame`]);
//! slides likewise with a translation. So joint j+1's origin is MuJoCo's `xanchor` and the link
//! points of the chain are the anchors. A body with several joints becomes a run of frameless
//! links, one per joint (refused on the chain, locked off it); a body without joints is welded
//! to its parent.

use super::defaults::{Attrs, Defaults, MAIN};
use super::inertia;
use super::pose::{Compiler, FromGeom, choice, number, numbers, pose, refuse, vector, z_to};
use super::xml::Elem;
use crate::error::Result;
use crate::load::tree::{Motion, TreeJoint, TreeLink};
use crate::model::Inertia;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::{BTreeMap, HashMap};

/// The name of the world body, the root of every MJCF tree.
pub const WORLD: &str = "world";

/// A site: the link it is fixed to and its pose in that link's frame.
#[derive(Debug, Clone)]
pub struct Site {
    /// The link (its body's key).
    pub link: String,
    /// Its pose in the link's frame.
    pub pose: Isometry3<f64>,
}

/// What the walk over `<worldbody>` finds.
#[derive(Debug, Default)]
pub struct Walk {
    /// Every body's link (and the frameless links of bodies with several joints), by key.
    pub links: BTreeMap<String, TreeLink>,
    /// Every joint, and a weld for every body without one, in file order.
    pub joints: Vec<TreeJoint>,
    /// The bodies by name: their link's key.
    pub bodies: HashMap<String, String>,
    /// The sites by name.
    pub sites: HashMap<String, Site>,
}

/// An element of a body as the walk meets it: the class it takes, and where the `<frame>`s
/// around it put its parent in the body's frame.
struct Placed<'a> {
    elem: &'a Elem,
    class: &'a str,
    at: Isometry3<f64>,
}

/// What a body or a site hangs from: the link (its body's key), and where the body's own frame
/// sits in that link's frame.
struct Parent<'a> {
    link: &'a str,
    frame: Isometry3<f64>,
}

/// What a body holds, through the `<frame>`s inside it.
#[derive(Default)]
struct Content<'a> {
    joints: Vec<Placed<'a>>,
    geoms: Vec<Placed<'a>>,
    sites: Vec<Placed<'a>>,
    /// An `<inertial>` takes no class.
    inertials: Vec<(&'a Elem, Isometry3<f64>)>,
    bodies: Vec<Placed<'a>>,
}

/// One joint of a body as MuJoCo defines it, in the body's frame.
struct BodyJoint {
    name: String,
    elem_file: String,
    line: u32,
    kind: &'static str,
    /// The anchor, in the body's frame.
    pos: Vector3<f64>,
    axis: Vector3<f64>,
    limits: Option<[f64; 2]>,
    /// The position (rad or m) at which the body sits as written.
    reference: f64,
    damping: f64,
    armature: f64,
}

/// Walks the `<worldbody>` elements of `root`.
pub fn walk(root: &Elem, c: &Compiler, d: &Defaults) -> Result<Walk> {
    let mut w = Walker {
        c,
        d,
        out: Walk::default(),
        joint_count: 0,
    };
    w.out.links.insert(
        WORLD.into(),
        TreeLink {
            inertia: Inertia::zero(),
            frame: Isometry3::identity(),
        },
    );
    w.out.bodies.insert(WORLD.into(), WORLD.into());
    for world in root.all("worldbody") {
        let mut content = Content::default();
        w.content(world, &Isometry3::identity(), MAIN, &mut content)?;
        if let Some(Placed { elem: j, .. }) = content.joints.first() {
            return Err(j.error(&j.what(), "a joint of the world body (it cannot move)"));
        }
        let world = Parent {
            link: WORLD,
            frame: Isometry3::identity(),
        };
        for site in &content.sites {
            w.site(site, &world)?;
        }
        for body in &content.bodies {
            w.body(body, &world)?;
        }
    }
    Ok(w.out)
}

struct Walker<'c> {
    c: &'c Compiler,
    d: &'c Defaults,
    out: Walk,
    /// Joints met so far (MuJoCo's joint ids), to name the unnamed ones.
    joint_count: usize,
}

impl Walker<'_> {
    /// Sorts the elements of `elem` (a body, the world or a frame at `at` in the body's frame)
    /// into `out`, through nested frames.
    fn content<'a>(
        &self,
        elem: &'a Elem,
        at: &Isometry3<f64>,
        class: &'a str,
        out: &mut Content<'a>,
    ) -> Result<()> {
        for child in &elem.children {
            let placed = || Placed {
                elem: child,
                class,
                at: *at,
            };
            match child.tag.as_str() {
                "joint" | "freejoint" => out.joints.push(placed()),
                "geom" => out.geoms.push(placed()),
                "site" => out.sites.push(placed()),
                "inertial" => out.inertials.push((child, *at)),
                "body" => out.bodies.push(placed()),
                "frame" => {
                    let inner = self.child_class(child, class)?;
                    let attrs = self.d.attrs(child, inner);
                    let frame = at * pose(&attrs, self.c)?;
                    self.content(child, &frame, inner, out)?;
                }
                "replicate" | "attach" | "composite" | "flexcomp" => {
                    return Err(child.error(
                        &format!("<{}>", child.tag),
                        "is not read by drmap: expand it first (MuJoCo's compiler writes the \
                         expanded model with mj_saveLastXML)",
                    ));
                }
                // camera, light, plugin, …: no part in the dynamics.
                _ => {}
            }
        }
        Ok(())
    }

    /// The class an element's children take: its `childclass`, else `class`.
    fn child_class<'a>(&self, elem: &'a Elem, class: &'a str) -> Result<&'a str> {
        match elem.attr("childclass") {
            Some(c) => {
                self.d.check_class(elem, c)?;
                Ok(c)
            }
            None => Ok(class),
        }
    }

    /// An element's attributes, completed by its class (its own, else `class`).
    fn attrs<'a>(&'a self, elem: &'a Elem, class: &'a str) -> Result<Attrs<'a>> {
        let class = self.d.class_of(elem, class)?;
        Ok(self.d.attrs(elem, class))
    }

    /// A body, placed in its parent body, which hangs from `parent`.
    fn body(&mut self, body: &Placed, parent: &Parent) -> Result<()> {
        let Placed { elem, class, at } = *body;
        let key = match elem.attr("name") {
            Some(name) => name.to_string(),
            None => format!("(body on line {} of {})", elem.line, elem.file),
        };
        if self.out.bodies.contains_key(&key) {
            return Err(elem.error(
                &format!("body '{key}'"),
                "defined twice (body names must be unique)",
            ));
        }
        self.out.bodies.insert(key.clone(), key.clone());
        let inner = self.child_class(elem, class)?;
        let placed = at * pose(&self.d.attrs(elem, inner), self.c)?;
        let mut content = Content::default();
        self.content(elem, &Isometry3::identity(), inner, &mut content)?;

        let joints = content
            .joints
            .iter()
            .map(|j| self.joint(j))
            .collect::<Result<Vec<_>>>()?;
        let frame = self.joints(elem, &key, &joints, parent.link, &(parent.frame * placed));
        let inertia = self.inertia(&key, &content)?.transformed(&frame);
        self.out
            .links
            .insert(key.clone(), TreeLink { inertia, frame });
        let this = Parent { link: &key, frame };
        for site in &content.sites {
            self.site(site, &this)?;
        }
        for body in &content.bodies {
            self.body(body, &this)?;
        }
        Ok(())
    }

    /// The tree joints of body `key` (its `joints`, or a weld), whose frame is at `placed` in the
    /// link `parent`; returns the pose of the body's frame in its own link's frame.
    fn joints(
        &mut self,
        elem: &Elem,
        key: &str,
        joints: &[BodyJoint],
        parent: &str,
        placed: &Isometry3<f64>,
    ) -> Isometry3<f64> {
        if joints.is_empty() {
            self.out.joints.push(TreeJoint {
                name: String::new(),
                file: elem.file.to_string(),
                line: elem.line,
                motion: Motion::Fixed,
                refusal: None,
                parent: parent.to_string(),
                child: key.to_string(),
                origin: *placed,
                axis: Vector3::z(),
                limits: None,
                damping: 0.0,
                armature: 0.0,
            });
            return Isometry3::identity();
        }
        let several = (joints.len() > 1).then(|| {
            format!(
                "body '{key}' (line {}) has {} joints ({}): drmap expects one joint per body on \
                 the chain",
                elem.line,
                joints.len(),
                joints
                    .iter()
                    .map(|j| format!("'{}'", j.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        });
        // The body's frame (as the joints before moved it) in the current link's frame.
        let mut body = *placed;
        let mut link = parent.to_string();
        for (i, j) in joints.iter().enumerate() {
            let (motion, held) = match j.kind {
                "hinge" => (
                    Motion::Revolute,
                    Isometry3::rotation(j.axis.normalize() * -j.reference),
                ),
                "slide" => (
                    Motion::Prismatic,
                    Translation3::from(j.axis.normalize() * -j.reference).into(),
                ),
                _ => (Motion::Other, Isometry3::identity()),
            };
            let refusal = several.clone().or_else(|| {
                (motion == Motion::Other).then(|| {
                    format!(
                        "a {} joint on the chain: drmap handles serial chains of hinge and slide \
                         joints (a --base at or below its body leaves it out)",
                        j.kind
                    )
                })
            });
            let child = if i + 1 == joints.len() {
                key.to_string()
            } else {
                format!("{key}#{}", i + 1)
            };
            let anchor = Translation3::from(j.pos);
            self.out.joints.push(TreeJoint {
                name: j.name.clone(),
                file: j.elem_file.clone(),
                line: j.line,
                motion,
                refusal,
                parent: link,
                child: child.clone(),
                origin: body * anchor * held,
                axis: j.axis,
                limits: j.limits,
                damping: j.damping,
                armature: j.armature,
            });
            body = anchor.inverse().into();
            if i + 1 < joints.len() {
                self.out.links.insert(
                    child.clone(),
                    TreeLink {
                        inertia: Inertia::zero(),
                        frame: body,
                    },
                );
            }
            link = child;
        }
        body
    }

    /// One `<joint>` (or `<freejoint>`) of a body.
    fn joint(&mut self, joint: &Placed) -> Result<BodyJoint> {
        let Placed { elem, class, at } = *joint;
        let id = self.joint_count;
        self.joint_count += 1;
        let name = elem
            .attr("name")
            .map_or_else(|| format!("joint{id}"), str::to_string);
        let attrs = self.attrs(elem, class)?;
        let kind = if elem.tag == "freejoint" {
            "free"
        } else {
            match choice(&attrs, "type", "hinge", &["hinge", "slide", "ball", "free"])? {
                "hinge" => "hinge",
                "slide" => "slide",
                "ball" => "ball",
                _ => "free",
            }
        };
        let pos = at * nalgebra::Point3::from(vector(&attrs, "pos", Vector3::zeros())?);
        let axis = at.rotation * vector(&attrs, "axis", Vector3::z())?;
        let moves = matches!(kind, "hinge" | "slide");
        if moves && !(axis.norm() >= 1e-14 && axis.norm().is_finite()) {
            return Err(refuse(&attrs, "axis is zero"));
        }
        let angle = |v: f64| if kind == "hinge" { self.c.angle(v) } else { v };
        let non_negative = |name: &str| -> Result<f64> {
            let v = number(&attrs, name, 0.0)?;
            if v < 0.0 {
                return Err(refuse(&attrs, format!("{name} {v} is negative")));
            }
            Ok(v)
        };
        let limits = if moves {
            self.limits(&attrs, &angle)?
        } else {
            None
        };
        Ok(BodyJoint {
            name,
            elem_file: elem.file.to_string(),
            line: elem.line,
            kind,
            pos: pos.coords,
            axis: Unit::new_normalize(if moves { axis } else { Vector3::z() }).into_inner(),
            limits,
            reference: angle(number(&attrs, "ref", 0.0)?),
            damping: non_negative("damping")?,
            armature: non_negative("armature")?,
        })
    }

    /// A joint's position limits (rad or m) by MuJoCo's rule: `limited` true, or `auto` (the
    /// default) with a `range` under `autolimits`.
    fn limits(&self, attrs: &Attrs, angle: &dyn Fn(f64) -> f64) -> Result<Option<[f64; 2]>> {
        let range = numbers(attrs, "range", 2)?;
        let limited = match choice(attrs, "limited", "auto", &["true", "false", "auto"])? {
            "true" => true,
            "false" => false,
            _ if range.is_some() && !self.c.autolimits => {
                return Err(refuse(
                    attrs,
                    "has a range but no limited attribute, and <compiler autolimits=\"false\">: \
                     say limited=\"true\" or \"false\"",
                ));
            }
            _ => range.is_some(),
        };
        if !limited {
            return Ok(None);
        }
        let [lo, hi] = match range {
            Some(r) => [angle(r[0]), angle(r[1])],
            None => [0.0, 0.0],
        };
        if lo >= hi {
            return Err(refuse(
                attrs,
                format!("range [{lo}, {hi}] must have its lower end below its upper end"),
            ));
        }
        Ok(Some([lo, hi]))
    }

    /// Body `key`'s inertia in its own frame: its `<inertial>`, or its geoms', as
    /// `<compiler inertiafromgeom>` says.
    fn inertia(&self, key: &str, content: &Content) -> Result<Inertia> {
        if let [_, (second, _), ..] = content.inertials[..] {
            return Err(second.error("<inertial>", format!("body '{key}' has two <inertial>s")));
        }
        let written = match content.inertials.first() {
            Some((i, at)) => {
                let attrs = self.d.attrs(i, MAIN);
                Some(inertia::inertial(&attrs, self.c)?.transformed(at))
            }
            None => None,
        };
        let from_geoms = match (self.c.inertiafromgeom, &written) {
            (FromGeom::Always, _) | (FromGeom::Auto, None) => true,
            (FromGeom::Never, _) | (FromGeom::Auto, Some(_)) => false,
        };
        if !from_geoms {
            return Ok(written.unwrap_or_else(Inertia::zero));
        }
        let mut total = Inertia::zero();
        for geom in &content.geoms {
            let attrs = self.attrs(geom.elem, geom.class)?;
            if let Some(part) = inertia::geom(&attrs, self.c, key)? {
                total = total.merged(&part.transformed(&geom.at));
            }
        }
        Ok(total)
    }

    /// A site, placed in its body, which hangs from `parent`.
    fn site(&mut self, site: &Placed, parent: &Parent) -> Result<()> {
        let Placed { elem, class, at } = *site;
        let Some(name) = elem.attr("name") else {
            return Ok(());
        };
        let attrs = self.attrs(elem, class)?;
        let local = match numbers(&attrs, "fromto", 6)? {
            Some(ft) => {
                let (from, to) = (
                    Vector3::new(ft[0], ft[1], ft[2]),
                    Vector3::new(ft[3], ft[4], ft[5]),
                );
                let along = to - from;
                let turn = if along.norm() > 0.0 {
                    z_to(&along.normalize())
                } else {
                    UnitQuaternion::identity()
                };
                Isometry3::from_parts(Translation3::from((from + to) / 2.0), turn)
            }
            None => pose(&attrs, self.c)?,
        };
        if self.out.sites.contains_key(name) {
            return Err(elem.error(
                &format!("site '{name}'"),
                "defined twice (site names must be unique)",
            ));
        }
        self.out.sites.insert(
            name.to_string(),
            Site {
                link: parent.link.to_string(),
                pose: parent.frame * at * local,
            },
        );
        Ok(())
    }
}
