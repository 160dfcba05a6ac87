//! Reading an MJCF file (MuJoCo's XML) into the chain [`Model`]: its bodies become the links of
//! the shared tree ([`crate::load::tree`]), which cuts the chain as it does for URDF.
//!
//! Read: `<compiler>` (`angle`, `eulerseq`, `autolimits`, `inertiafromgeom`,
//! `inertiagrouprange`; `meshdir` and the rest have no part in the dynamics), nested `<default>`
//! classes and `childclass`, `<include>` (relative to the main file, as MuJoCo resolves it),
//! `<frame>`, bodies placed by `pos` and any orientation form, `hinge` and `slide` joints (`pos`,
//! `axis`, `range`, `limited`, `ref`, `damping`, `armature`; `frictionloss` and `stiffness` are
//! ignored), `<inertial>` (`diaginertia` or `fullinertia`), inertias from primitive geoms, sites
//! (a `--tip` may name one). Refused, with the file, the line and the element: a mesh-derived
//! inertia, a `free` or `ball` joint on the chain, an equality constraint on the chain, a body
//! with several joints on the chain, the compiler settings that rescale inertias, and
//! everything the tree refuses for URDF too. Meshes are never opened.

mod bodies;
mod defaults;
mod equality;
mod inertia;
mod pose;
mod xml;

use super::tree::{self, ChainOptions, Format, Tree};
use crate::error::{Error, Result};
use crate::model::{Model, Source};
use std::path::Path;

/// An MJCF error: the file (the included one where the element came from one), where, what.
fn fail(file: &str, line: Option<u32>, what: &str, message: impl std::fmt::Display) -> Error {
    tree::error(Format::Mjcf, file, line, what, message)
}

/// Reads an MJCF file (its includes relative to its directory) and cuts the chain out of it.
pub fn load(path: &Path, opts: &ChainOptions) -> Result<Model> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(
        &text,
        &path.display().to_string(),
        Some(path.parent().unwrap_or(Path::new("."))),
        opts,
    )
}

/// Parses MJCF text; `file` names it in errors, `dir` is where its includes are (`None`: it may
/// have none).
pub fn parse(text: &str, file: &str, dir: Option<&Path>, opts: &ChainOptions) -> Result<Model> {
    let root = xml::Reader::new(dir).read(text, file)?;
    let compiler = pose::Compiler::read(&root)?;
    let defaults = defaults::Defaults::read(&root)?;
    let walk = bodies::walk(&root, &compiler, &defaults)?;
    let body = |name: &str, flag: &str| -> Result<String> {
        walk.bodies
            .get(name)
            .cloned()
            .ok_or_else(|| fail(file, None, flag, format!("no body named '{name}'")))
    };
    let base = match &opts.base {
        Some(b) => body(b, "--base")?,
        None => bodies::WORLD.to_string(),
    };
    // The hand: a body's own frame, or a site's.
    let frames: std::collections::HashMap<String, nalgebra::Isometry3<f64>> = walk
        .links
        .iter()
        .map(|(k, l)| (k.clone(), l.frame))
        .collect();
    let (tip_link, tip_pose, tip_name) = match &opts.tip {
        Some(t) => match (walk.bodies.get(t), walk.sites.get(t)) {
            (Some(key), _) => (key.clone(), frames[key], t.clone()),
            (None, Some(site)) => (site.link.clone(), site.pose, t.clone()),
            (None, None) => {
                return Err(fail(
                    file,
                    None,
                    "--tip",
                    format!("no body or site named '{t}'"),
                ));
            }
        },
        None => (
            String::new(),
            nalgebra::Isometry3::identity(),
            String::new(),
        ),
    };
    let tree = Tree::new(Format::Mjcf, file, walk.links, walk.joints)?;
    let (tip_link, tip_pose, tip_name) = if tip_name.is_empty() {
        let leaf = tree.tip_link(&base, None)?;
        (leaf.clone(), frames[&leaf], leaf)
    } else {
        (tip_link, tip_pose, tip_name)
    };
    let path = tree.path(&base, &tip_link)?;
    equality::check(&root, &tree, &path, &walk.sites)?;
    let source = Source::Mjcf {
        file: file.to_string(),
        base: base.clone(),
        tip: tip_name,
    };
    tree.chain(
        super::urdf::robot_name(file),
        &base,
        &tip_link,
        &tip_pose,
        opts,
        source,
    )
}
