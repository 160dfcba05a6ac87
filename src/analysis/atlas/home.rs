//! The home configuration of an atlas ([`home`]) and configurations as the summary and the
//! pictures write them: joint values in user units, with the joints' own names.

use crate::error::{Error, Result};
use crate::export::pictures::sig;
use crate::model::{Joint, JointKind, Model};
use crate::run::pair::middle;
use serde::Serialize;

/// The home configuration in user units: `at` (checked: one finite value per joint, within the
/// limits unless `ignore_limits`) or the middle of each joint's range.
pub fn home(model: &Model, at: Option<&[f64]>, ignore_limits: bool) -> Result<Vec<f64>> {
    let Some(at) = at else {
        return Ok(middle(model));
    };
    let q = model.checked_from_user("--at", at)?;
    for (k, ((joint, &v), x)) in model.joints.iter().zip(at).zip(q).enumerate() {
        if let Some([lo, hi]) = joint.limits
            && !ignore_limits
            && !(lo..=hi).contains(&x)
        {
            return Err(Error::Argument(format!(
                "--at: q{} ({}) = {v} {} is outside its limits {} … {} {} (give --ignore-limits \
                 to map there anyway)",
                k + 1,
                joint.name,
                joint.unit(),
                sig(joint.to_user(lo), 6),
                sig(joint.to_user(hi), 6),
                joint.unit()
            )));
        }
    }
    Ok(at.to_vec())
}

/// A configuration as the summary gives it: each joint's name and value in user units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Configuration {
    /// Values, q1 first, in degrees or metres.
    pub q: Vec<f64>,
    /// `q1=0,q2=…` with the joints' own names: `S1=0, S2=30, …`.
    pub text: String,
}

impl Configuration {
    /// `q` (user units) of `model`, with its text.
    pub fn of(model: &Model, q: &[f64]) -> Configuration {
        Configuration {
            q: q.to_vec(),
            text: model
                .joints
                .iter()
                .zip(q)
                .map(|(j, v)| format!("{}={}", j.name, fmt_value(j, *v)))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

/// A joint's value for reading: degrees to 0.01°, metres to 0.1 mm, without trailing zeros
/// (`118`, `90.5`, `-166`); the JSON keeps every digit.
fn fmt_value(joint: &Joint, v: f64) -> String {
    let decimals = match joint.kind {
        JointKind::Revolute => 2,
        JointKind::Prismatic => 4,
    };
    let s = format!("{v:.decimals$}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// `S2 (q2) [deg]`, or `q2 [deg]` where the joint has no name of its own.
pub(super) fn axis_label(model: &Model, k: usize) -> String {
    let joint = &model.joints[k];
    let number = format!("q{}", k + 1);
    if joint.name == number {
        format!("{number} [{}]", joint.unit())
    } else {
        format!("{} ({number}) [{}]", joint.name, joint.unit())
    }
}

/// `30°` or `0.02 m`.
pub(super) fn with_unit(model: &Model, k: usize, v: f64) -> String {
    match model.joints[k].kind {
        JointKind::Revolute => format!("{}°", fmt_value(&model.joints[k], v)),
        JointKind::Prismatic => format!("{} m", fmt_value(&model.joints[k], v)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_is_the_middle_or_the_given_values_within_the_limits() {
        let panda = crate::testing::preset("panda");
        let middle_q = home(&panda, None, false).unwrap();
        assert_eq!(middle_q, middle(&panda));
        assert!(panda.within_limits(&panda.from_user(&middle_q)));
        assert!(super::home(&panda, Some(&[0.0; 7]), true).is_ok());
        let refused: [(&[f64], &str); 3] = [
            (&[0.0; 7], "q4 (panda_joint4) = 0 deg is outside its limits"),
            (&[0.0; 3], "--at has 3 values; the arm 'panda' has 7 joints"),
            (
                &[0.0, 0.0, 0.0, -90.0, f64::NAN, 90.0, 0.0],
                "q5 (panda_joint5) = NaN",
            ),
        ];
        for (at, needle) in refused {
            let e = super::home(&panda, Some(at), false)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        }
    }
}
