//! MJCF's default classes: nested `<default class="…">` elements, each inheriting its parent's
//! attributes, chosen per element by its `class`, else by the nearest `childclass` of the bodies
//! and frames around it, else `main` (the top-level `<default>`). An element's attributes are its
//! own, then its class's, then the class's ancestors'.

use super::xml::Elem;
use crate::error::Result;
use std::collections::HashMap;

/// The class every element falls back to.
pub const MAIN: &str = "main";

/// One class: its parent, and the attributes it gives each kind of element.
#[derive(Debug, Default)]
struct Class {
    parent: Option<String>,
    /// By element tag (`joint`, `geom`, `site`): the attributes written in the class.
    by_tag: HashMap<String, Vec<(String, String)>>,
}

/// Every class of a document.
#[derive(Debug)]
pub struct Defaults {
    classes: HashMap<String, Class>,
}

impl Defaults {
    /// The classes of the `<default>` elements under the root.
    pub fn read(root: &Elem) -> Result<Defaults> {
        let mut defaults = Defaults {
            classes: HashMap::new(),
        };
        defaults.classes.insert(MAIN.into(), Class::default());
        for top in root.all("default") {
            let name = top.attr("class").unwrap_or(MAIN);
            defaults.class(top, name, None)?;
        }
        Ok(defaults)
    }

    fn class(&mut self, elem: &Elem, name: &str, parent: Option<&str>) -> Result<()> {
        if parent.is_some() && self.classes.contains_key(name) {
            return Err(elem.error(
                &format!("default class '{name}'"),
                "defined twice (class names must be unique)",
            ));
        }
        let class = self.classes.entry(name.to_string()).or_default();
        if let Some(p) = parent {
            class.parent = Some(p.to_string());
        }
        for child in &elem.children {
            if child.tag == "default" {
                continue;
            }
            let attrs = class.by_tag.entry(child.tag.clone()).or_default();
            for (k, v) in &child.attrs {
                attrs.retain(|(key, _)| key != k);
                attrs.push((k.clone(), v.clone()));
            }
        }
        for nested in elem.all("default") {
            let Some(child_name) = nested.attr("class") else {
                return Err(nested.error("<default>", "a nested <default> needs a class attribute"));
            };
            self.class(nested, child_name, Some(name))?;
        }
        Ok(())
    }

    /// The class `elem` takes: its own `class`, else `inherited` (a `childclass` around it),
    /// checked to exist.
    pub fn class_of<'a>(&self, elem: &'a Elem, inherited: &'a str) -> Result<&'a str> {
        let class = elem.attr("class").unwrap_or(inherited);
        if !self.classes.contains_key(class) {
            return Err(elem.error(
                &elem.what(),
                format!("class '{class}' is not defined in any <default>"),
            ));
        }
        Ok(class)
    }

    /// Checks that a `childclass` names a class.
    pub fn check_class(&self, elem: &Elem, class: &str) -> Result<()> {
        if !self.classes.contains_key(class) {
            return Err(elem.error(
                &elem.what(),
                format!("childclass '{class}' is not defined in any <default>"),
            ));
        }
        Ok(())
    }

    /// `elem`'s attributes as its class `class` completes them.
    pub fn attrs<'a>(&'a self, elem: &'a Elem, class: &str) -> Attrs<'a> {
        let mut layers = Vec::new();
        let mut at = Some(class);
        while let Some(name) = at {
            let Some(c) = self.classes.get(name) else {
                break;
            };
            if let Some(a) = c.by_tag.get(&elem.tag) {
                layers.push(&a[..]);
            }
            at = c.parent.as_deref();
        }
        Attrs { elem, layers }
    }
}

/// An element's attributes with its class's defaults behind them.
pub struct Attrs<'a> {
    /// The element.
    pub elem: &'a Elem,
    /// The classes' attributes, the element's class first.
    layers: Vec<&'a [(String, String)]>,
}

impl<'a> Attrs<'a> {
    /// Attribute `name`: the element's own, else the nearest class's.
    pub fn get(&self, name: &str) -> Option<&'a str> {
        self.elem.attr(name).or_else(|| {
            self.layers.iter().find_map(|layer| {
                layer
                    .iter()
                    .find(|(k, _)| k == name)
                    .map(|(_, v)| v.as_str())
            })
        })
    }

    /// The attributes among `names` that one source gives: the element itself if it gives any
    /// of them, else the nearest class that does (an element's own orientation replaces its
    /// class's, whatever form either is written in).
    pub fn group(&self, names: &[&str]) -> Vec<(&'a str, &'a str)> {
        let pick = |attrs: &'a [(String, String)]| -> Vec<(&'a str, &'a str)> {
            attrs
                .iter()
                .filter(|(k, _)| names.contains(&k.as_str()))
                .map(|(k, v)| (k.as_str(), v.as_str()))
                .collect()
        };
        std::iter::once(&self.elem.attrs[..])
            .chain(self.layers.iter().copied())
            .map(pick)
            .find(|found| !found.is_empty())
            .unwrap_or_default()
    }
}
