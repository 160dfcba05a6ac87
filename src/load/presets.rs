//! The built-in arms, in one list: the paper's planar arms and the spatial arms whose URDF or
//! MJCF the project ships (`assets/robots/`).

use super::mjcf;
use super::urdf::{self, ChainOptions};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::model::planar::{Link, Robot};

/// What a preset is made from.
#[derive(Debug, Clone, Copy)]
pub enum Make {
    /// A planar arm of the paper: four links of 0.3 m and 1 kg with this moment of inertia about
    /// each link's centre of mass.
    Planar {
        /// kg·m², about the centre of mass, normal to the plane.
        inertia: f64,
    },
    /// A URDF the project ships, and its hand's link.
    Urdf {
        /// The file's text.
        text: &'static str,
        /// The default `--tip`.
        tip: &'static str,
    },
    /// An MJCF the project ships (without includes), and its hand's body.
    Mjcf {
        /// The file's text.
        text: &'static str,
        /// The default `--tip`.
        tip: &'static str,
    },
}

/// Every preset: its name and what it is made from.
pub const PRESETS: [(&str, Make); 5] = [
    // m l² / 3: the only value that reproduces the paper's Fig. 5 peaks.
    (
        "paper",
        Make::Planar {
            inertia: 1.0 * 0.3 * 0.3 / 3.0,
        },
    ),
    // The uniform rod about its centre, m l² / 12.
    (
        "paper-rod",
        Make::Planar {
            inertia: 1.0 * 0.3 * 0.3 / 12.0,
        },
    ),
    (
        "pa10",
        Make::Urdf {
            text: include_str!("../../assets/robots/pa10.urdf"),
            tip: "pa10_flange",
        },
    ),
    (
        "panda",
        Make::Urdf {
            text: include_str!("../../assets/robots/panda.urdf"),
            tip: "panda_hand",
        },
    ),
    // MuJoCo Menagerie's Panda (Apache-2.0, its notice in the file): the same arm as `panda`
    // with Menagerie's joint armature (0.1) and damping (1); README.md says where they differ.
    (
        "panda-mjcf",
        Make::Mjcf {
            text: include_str!("../../assets/robots/menagerie/panda/panda.xml"),
            tip: "hand",
        },
    ),
];

/// Every preset's name, planar and spatial.
pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|p| p.0).collect()
}

/// The names of the planar presets (the paper's arms).
pub fn planar_names() -> Vec<&'static str> {
    PRESETS
        .iter()
        .filter(|p| matches!(p.1, Make::Planar { .. }))
        .map(|p| p.0)
        .collect()
}

/// The URDF text of a spatial preset.
pub fn preset_urdf(name: &str) -> Option<&'static str> {
    PRESETS.iter().find_map(|p| match p.1 {
        Make::Urdf { text, .. } if p.0 == name => Some(text),
        _ => None,
    })
}

impl Robot {
    /// A built-in planar robot by name (`paper`, `paper-rod`).
    pub fn preset(name: &str) -> Result<Robot> {
        let Some(inertia) = PRESETS.iter().find_map(|p| match p.1 {
            Make::Planar { inertia } if p.0 == name => Some(inertia),
            _ => None,
        }) else {
            return Err(Error::UnknownPreset {
                name: name.to_string(),
                known: planar_names().join(", "),
            });
        };
        let link = Link {
            length: 0.3,
            mass: 1.0,
            com: 0.15,
            inertia,
            friction: 2.0,
        };
        Ok(Robot {
            name: name.to_string(),
            gravity: 9.81,
            links: vec![link; 4],
        })
    }
}

impl Model {
    /// A preset by name: the planar arms of the paper, or a spatial arm from the URDF or MJCF the
    /// project ships (its default tip unless `opts.tip` names another link, body or site).
    pub fn preset(name: &str, opts: &ChainOptions) -> Result<Model> {
        match PRESETS.iter().find(|p| p.0 == name).map(|p| p.1) {
            Some(Make::Urdf { text, tip }) => {
                let mut opts = opts.clone();
                opts.tip.get_or_insert_with(|| tip.to_string());
                let mut model = urdf::parse(text, &format!("preset {name}"), &opts)?;
                model.name = name.to_string();
                Ok(model)
            }
            Some(Make::Mjcf { text, tip }) => {
                let mut opts = opts.clone();
                opts.tip.get_or_insert_with(|| tip.to_string());
                let mut model = mjcf::parse(text, &format!("preset {name}"), None, &opts)?;
                model.name = name.to_string();
                Ok(model)
            }
            Some(Make::Planar { .. }) => Robot::preset(name)?.model(),
            None => Err(Error::UnknownPreset {
                name: name.to_string(),
                known: preset_names().join(", "),
            }),
        }
    }
}
