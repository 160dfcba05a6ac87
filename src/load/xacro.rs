//! xacro files given as URDF: expanded by the `xacro` program (PyPI's `xacro`, or ROS's) found on
//! the PATH, with `NAME:=VALUE` arguments, then read as URDF. drmap does not reimplement xacro
//! (its macros run Python expressions); without the program the error says how to get it.

use super::tree::{ChainOptions, Format, error};
use crate::error::{Error, Result};
use crate::model::Model;
use std::path::Path;
use std::process::Command;

/// The program that expands xacro files.
const PROGRAM: &str = "xacro";

/// Whether `path` (whose text is `text`) is a xacro file: its name ends in `.xacro`, or its root
/// element declares the xacro namespace and something in it is xacro's to expand (an element of
/// that namespace, or a `${…}` or `$(…)` in an attribute). A URDF that only keeps the declaration
/// (many expanded files do), or mentions xacro in a comment, is read as it is.
pub fn is_xacro(path: &Path, text: &str) -> bool {
    if path.extension().is_some_and(|e| e == "xacro") {
        return true;
    }
    let Ok(doc) = roxmltree::Document::parse(text) else {
        return false;
    };
    let Some(uri) = doc
        .root_element()
        .namespaces()
        .find(|ns| ns.name() == Some("xacro") || ns.uri().contains("xacro"))
        .map(|ns| ns.uri().to_string())
    else {
        return false;
    };
    doc.descendants().any(|n| {
        (n.is_element() && n.tag_name().namespace() == Some(uri.as_str()))
            || n.attributes()
                .any(|a| a.value().contains("${") || a.value().contains("$("))
    })
}

/// Parses one `--xacro-arg NAME:=VALUE`.
pub fn parse_arg(text: &str) -> Result<(String, String)> {
    match text.split_once(":=") {
        Some((name, value)) if !name.trim().is_empty() => {
            Ok((name.trim().to_string(), value.to_string()))
        }
        _ => Err(Error::Argument(format!(
            "--xacro-arg '{text}': expected NAME:=VALUE"
        ))),
    }
}

/// The URDF that `xacro` makes of `path` with `args`.
pub fn expand(path: &Path, args: &[(String, String)]) -> Result<String> {
    let file = path.display().to_string();
    let fail = |m: String| error(Format::Urdf, &file, None, "xacro", m);
    let output = Command::new(PROGRAM)
        .arg(path)
        .args(args.iter().map(|(k, v)| format!("{k}:={v}")))
        .output()
        .map_err(|e| {
            fail(if e.kind() == std::io::ErrorKind::NotFound {
                "this is a xacro file and the xacro program is not on the PATH: install it \
                 (pip install xacro, or ROS's xacro package) or expand the file yourself \
                 (xacro FILE > FILE.urdf)"
                    .to_string()
            } else {
                format!("cannot run xacro: {e}")
            })
        })?;
    if !output.status.success() {
        let said = String::from_utf8_lossy(&output.stderr);
        let said: Vec<&str> = said
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        return Err(fail(format!(
            "xacro failed ({}): {}",
            output.status,
            if said.is_empty() {
                "it gave no reason".to_string()
            } else {
                said.join(" | ")
            }
        )));
    }
    String::from_utf8(output.stdout).map_err(|_| fail("xacro's output is not UTF-8".into()))
}

/// Reads a URDF file, expanded by xacro first where it is a xacro file; `args` are refused for
/// a plain URDF.
pub fn load(path: &Path, args: &[(String, String)], opts: &ChainOptions) -> Result<Model> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file = path.display().to_string();
    if !is_xacro(path, &text) {
        if let Some((name, _)) = args.first() {
            return Err(error(
                Format::Urdf,
                &file,
                None,
                &format!("--xacro-arg {name}"),
                "this is a plain URDF (not a .xacro file, nothing in the xacro namespace): it takes \
                 no xacro arguments",
            ));
        }
        return super::urdf::parse(&text, &file, opts);
    }
    let urdf = expand(path, args)?;
    let mut model = super::urdf::parse(&urdf, &format!("{file} (expanded by xacro)"), opts)?;
    model.name = super::urdf::robot_name(&file);
    Ok(model)
}
