//! An MJCF document as a tree of elements with its `<include>`s expanded: each element keeps the
//! file and the line it was written on, so that every error names them (the included file where
//! the element came from one).

use super::fail;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// How deep includes may nest (MuJoCo refuses a file that includes itself; this catches it).
const MAX_INCLUDE_DEPTH: usize = 16;

/// One element: its tag, attributes and children, and where it was written.
#[derive(Debug, Clone)]
pub struct Elem {
    /// The tag (`body`, `joint`, …).
    pub tag: String,
    /// The attributes, in the order written.
    pub attrs: Vec<(String, String)>,
    /// The child elements (an `<include>` replaced by the included file's elements).
    pub children: Vec<Elem>,
    /// The file it was written in.
    pub file: Rc<str>,
    /// Its line there.
    pub line: u32,
}

impl Elem {
    /// Attribute `name`, as written on the element itself.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The child elements of tag `tag`.
    pub fn all<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = &'a Elem> + 'a {
        self.children.iter().filter(move |c| c.tag == tag)
    }

    /// An error at this element: `what` names it (`body 'link3'`, `<inertial>`).
    pub fn error(&self, what: &str, message: impl std::fmt::Display) -> Error {
        fail(&self.file, Some(self.line), what, message)
    }

    /// How errors name the element: `<tag name='…'>` or `<tag>`.
    pub fn what(&self) -> String {
        match self.attr("name") {
            Some(name) => format!("{} '{name}'", self.tag),
            None => format!("<{}>", self.tag),
        }
    }
}

/// Where included files are looked for: MuJoCo resolves every `<include file>`, however deeply
/// nested, against the directory of the main file.
pub struct Reader {
    dir: Option<PathBuf>,
}

impl Reader {
    /// A reader of the main file in `dir` (`None` for text that has no file, a preset's:
    /// includes are then refused).
    pub fn new(dir: Option<&Path>) -> Reader {
        Reader {
            dir: dir.map(Path::to_path_buf),
        }
    }

    /// The `<mujoco>` root of `text` (from `file`), its includes expanded.
    pub fn read(&self, text: &str, file: &str) -> Result<Elem> {
        self.document(text, Rc::from(file), &mut vec![file.to_string()])
    }

    fn document(&self, text: &str, file: Rc<str>, stack: &mut Vec<String>) -> Result<Elem> {
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| fail(&file, None, "XML", e.to_string()))?;
        let root = doc.root_element();
        let line = doc.text_pos_at(root.range().start).row;
        if root.tag_name().name() != "mujoco" {
            return Err(fail(
                &file,
                Some(line),
                "document",
                format!(
                    "the root element is <{}>, expected <mujoco>",
                    root.tag_name().name()
                ),
            ));
        }
        self.element(&doc, root, &file, stack)
    }

    fn element(
        &self,
        doc: &roxmltree::Document,
        node: roxmltree::Node,
        file: &Rc<str>,
        stack: &mut Vec<String>,
    ) -> Result<Elem> {
        let mut children = Vec::new();
        for child in node.children().filter(|n| n.is_element()) {
            if child.tag_name().name() == "include" {
                let line = doc.text_pos_at(child.range().start).row;
                children.extend(self.include(child, file, line, stack)?);
            } else {
                children.push(self.element(doc, child, file, stack)?);
            }
        }
        Ok(Elem {
            tag: node.tag_name().name().to_string(),
            attrs: node
                .attributes()
                .map(|a| (a.name().to_string(), a.value().to_string()))
                .collect(),
            children,
            file: file.clone(),
            line: doc.text_pos_at(node.range().start).row,
        })
    }

    /// The elements of the `<mujoco>` root of the file an `<include>` names.
    fn include(
        &self,
        node: roxmltree::Node,
        file: &Rc<str>,
        line: u32,
        stack: &mut Vec<String>,
    ) -> Result<Vec<Elem>> {
        let refuse = |m: String| fail(file, Some(line), "<include>", m);
        let name = node
            .attribute("file")
            .ok_or_else(|| refuse("has no file attribute".into()))?;
        let Some(dir) = &self.dir else {
            return Err(refuse(format!(
                "includes '{name}', but this text has no directory to find it in"
            )));
        };
        let path = dir.join(name);
        let shown = path.display().to_string();
        if stack.contains(&shown) || stack.len() > MAX_INCLUDE_DEPTH {
            return Err(refuse(format!(
                "'{name}' includes itself (through {})",
                stack.join(" → ")
            )));
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| refuse(format!("cannot read '{shown}': {e}")))?;
        stack.push(shown.clone());
        let root = self.document(&text, Rc::from(shown.as_str()), stack)?;
        stack.pop();
        Ok(root.children)
    }
}
