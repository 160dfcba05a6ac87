//! What a tracker keeps high (docs/tracking.md#objectives): one index of docs/indices.md,
//! `drmm:J`, `rmm:J`, `drmsi` or `manip:J`, with the index options it is computed under.

use crate::error::{Error, Result};
use crate::indices::{IndexOptions, Kind, Quantity, Workspace};
use crate::model::Model;
use crate::run::gradient::Gradient;
use nalgebra::Vector3;

/// The index w(q) a tracker maximises along the path.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    /// The index and its link (0 for `drmsi`).
    pub quantity: Quantity,
    /// DRMSI scale and weights (the rank rule is the generic one).
    pub opts: IndexOptions,
}

impl Objective {
    /// Parses `drmm:2`, `rmm:1`, `drmsi`, `manip:4` for `model`, refusing a link the arm does not
    /// have or whose generic rank is 0 (by name, with why).
    pub fn parse(text: &str, model: &Model, opts: IndexOptions) -> Result<Objective> {
        let bad = |why: String| Error::Argument(format!("--objective '{text}': {why}"));
        let (kind, link) = match text.trim().split_once(':') {
            Some((k, l)) => {
                let link: usize = l
                    .trim()
                    .parse()
                    .map_err(|_| bad(format!("'{}' is not a link number", l.trim())))?;
                (k.trim(), Some(link))
            }
            None => (text.trim(), None),
        };
        let kind = match kind {
            "drmm" => Kind::Drmm,
            "rmm" => Kind::Rmm,
            "drmsi" => Kind::Drmsi,
            "manip" => Kind::Manip,
            other => {
                return Err(bad(format!(
                    "unknown objective '{other}' (known: drmm:J, rmm:J, drmsi, manip:J)"
                )));
            }
        };
        let ranks = model.ranks();
        let n = model.n();
        let link = match (kind, link) {
            (Kind::Drmsi, None) => 0,
            (Kind::Drmsi, Some(_)) => {
                return Err(bad(
                    "drmsi is of the whole arm: write it without a link".into()
                ));
            }
            (_, None) => {
                return Err(bad(format!(
                    "{} needs a link: {}:J with J in {}",
                    kind.name(),
                    kind.name(),
                    ranks
                        .links(kind)
                        .iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            (_, Some(l)) => l,
        };
        if kind == Kind::Drmsi && !ranks.has(kind, 0) {
            return Err(bad(
                "no link of this arm can reconfigure while the hand holds its task".into(),
            ));
        }
        if kind.per_link() && (link == 0 || link > n) {
            return Err(bad(format!(
                "link {link} does not exist: the arm has links 1…{n}"
            )));
        }
        if kind.per_link() && !ranks.has(kind, link) {
            return Err(bad(ranks.why_not(kind, link)));
        }
        opts.check_weights(n)?;
        Ok(Objective {
            quantity: Quantity { kind, link },
            opts,
        })
    }

    /// `drmm_2`, `drmsi`, …: the index's column name.
    pub fn name(&self) -> String {
        self.quantity.name()
    }

    /// The evaluator of w(q) and ∇w(q) on `model`, exact, through the closed form.
    pub fn gradient<'a>(&self, model: &'a Model) -> Result<Gradient<'a>> {
        Gradient::of(model, &[self.quantity], &self.opts, [0.0, 0.0, 1.0])
    }

    /// w(q) by the f64 reference (docs/indices.md): the yardstick of the trackers' values.
    pub fn reference(&self, model: &Model, q: &[f64]) -> Result<f64> {
        let ws = Workspace::new(model, q)?;
        let indices = ws.indices(&self.opts);
        Ok(ws.value(&indices, self.quantity, &Vector3::z()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::preset;

    #[test]
    fn objectives_parse_and_missing_links_are_named() {
        let model = preset("paper");
        let opts = IndexOptions::default();
        let o = Objective::parse("drmm:2", &model, opts.clone()).unwrap();
        assert_eq!(o.name(), "drmm_2");
        assert_eq!(
            Objective::parse("drmsi", &model, opts.clone())
                .unwrap()
                .name(),
            "drmsi"
        );
        assert_eq!(
            Objective::parse("manip:4", &model, opts.clone())
                .unwrap()
                .name(),
            "manip_4"
        );
        let cases = [
            ("drmm:4", "drmm_4 does not exist"),
            ("rmm:9", "link 9 does not exist: the arm has links 1…4"),
            ("manip:0", "link 0 does not exist"),
            ("drmm", "drmm needs a link"),
            ("drmsi:2", "whole arm"),
            ("reach:2", "unknown objective 'reach'"),
            ("drmm:x", "'x' is not a link number"),
        ];
        for (text, expected) in cases {
            let e = Objective::parse(text, &model, opts.clone())
                .unwrap_err()
                .to_string();
            assert!(e.contains(expected), "{text}: {e}");
        }
    }
}
