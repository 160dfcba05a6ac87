//! Equality constraints on the chain are refused: drmap's chain has none, so a `<connect>` or
//! `<weld>` naming a body of the chain (or a site on one), a `<joint>` coupling naming a joint of
//! the chain, or a `<tendon>` coupling of a tendon through one would be silently dropped. Those
//! between bodies off the chain (the Panda's two fingers) change nothing drmap computes: those
//! bodies are locked.

use super::bodies::Site;
use super::xml::Elem;
use crate::error::Result;
use crate::load::tree::{Motion, Tree};
use std::collections::{HashMap, HashSet};

/// Refuses an equality constraint of `root` on the chain `path` (joint indices of `tree`).
pub fn check(
    root: &Elem,
    tree: &Tree,
    path: &[usize],
    sites: &HashMap<String, Site>,
) -> Result<()> {
    let first = path
        .iter()
        .position(|&k| tree.joint(k).motion != Motion::Fixed);
    let Some(first) = first else {
        return Ok(()); // no movable joint: the tree refuses the chain
    };
    let joints: HashSet<&str> = path[first..]
        .iter()
        .map(|&k| tree.joint(k))
        .filter(|j| j.motion != Motion::Fixed)
        .map(|j| j.name.as_str())
        .collect();
    // The bodies the chain moves.
    let bodies: HashSet<&str> = path[first..]
        .iter()
        .map(|&k| tree.joint(k).child.as_str())
        .collect();
    let on_body = |site: &str| {
        sites
            .get(site)
            .is_some_and(|s| bodies.contains(s.link.as_str()))
    };
    let tendons = tendons(root);
    for equality in root.all("equality") {
        for c in &equality.children {
            let attr = |name: &str| c.attr(name).unwrap_or("");
            let hit = match c.tag.as_str() {
                "connect" | "weld" => ["body1", "body2"]
                    .into_iter()
                    .map(attr)
                    .find(|b| bodies.contains(b))
                    .map(|b| format!("body '{b}'"))
                    .or_else(|| {
                        ["site1", "site2"]
                            .into_iter()
                            .map(attr)
                            .find(|s| on_body(s))
                            .map(|s| format!("site '{s}'"))
                    }),
                "joint" => ["joint1", "joint2"]
                    .into_iter()
                    .map(attr)
                    .find(|j| joints.contains(j))
                    .map(|j| format!("joint '{j}'")),
                "tendon" => ["tendon1", "tendon2"].into_iter().map(attr).find_map(|t| {
                    let (js, ss) = tendons.get(t)?;
                    js.iter()
                        .find(|j| joints.contains(j.as_str()))
                        .map(|j| format!("joint '{j}' (through tendon '{t}')"))
                        .or_else(|| {
                            ss.iter()
                                .find(|s| on_body(s))
                                .map(|s| format!("site '{s}' (through tendon '{t}')"))
                        })
                }),
                _ => None,
            };
            if let Some(hit) = hit {
                return Err(c.error(
                    &format!("<equality><{}>", c.tag),
                    format!(
                        "constrains {hit} of the chain; drmap's chain is free of constraints: \
                         remove it or choose a chain without it"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Every named tendon: the joints (fixed tendons) and sites (spatial ones) it passes.
fn tendons(root: &Elem) -> HashMap<String, (Vec<String>, Vec<String>)> {
    let mut out = HashMap::new();
    for group in root.all("tendon") {
        for t in &group.children {
            let Some(name) = t.attr("name") else {
                continue;
            };
            let named = |tag: &str, attr: &str| -> Vec<String> {
                t.all(tag)
                    .filter_map(|e| e.attr(attr).map(str::to_string))
                    .collect()
            };
            out.insert(
                name.to_string(),
                (named("joint", "joint"), named("site", "site")),
            );
        }
    }
    out
}
