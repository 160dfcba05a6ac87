//! A map over a pair of joints of any arm, across their ranges, the other joints at a home
//! configuration: the home the atlas and `drmap bench` start from ([`middle`]), each joint's
//! span ([`axis_span`]) and the slice itself ([`pair_slice`]) (docs/atlas.md#atlas).

use crate::error::Result;
use crate::model::{JointKind, Model};
use crate::slice::Slice;

/// The middle of each joint's range in user units (degrees or metres): 0 for continuous
/// joints and for prismatic joints without limits.
pub fn middle(model: &Model) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| j.limits.map_or(0.0, |[lo, hi]| j.to_user(0.5 * (lo + hi))))
        .collect()
}

/// The span of joint k's map axis in user units: its range (the limits; ±180° for continuous
/// joints, ±0.5 m for unlimited prismatic ones), rounded inwards to 0.001° or 1 µm so that both
/// ends lie within the limits after the conversion to radians.
pub fn axis_span(model: &Model, k: usize) -> (f64, f64) {
    let joint = &model.joints[k];
    let [lo, hi] = joint.sample_range();
    let grid = match joint.kind {
        JointKind::Revolute => 1e3,
        JointKind::Prismatic => 1e6,
    };
    let mut from = (joint.to_user(lo) * grid).ceil() / grid;
    let mut to = (joint.to_user(hi) * grid).floor() / grid;
    while joint.from_user(from) < lo {
        from += 1.0 / grid;
    }
    while joint.from_user(to) > hi {
        to -= 1.0 / grid;
    }
    (from, to.max(from))
}

/// The slice of `pair` (joint indices) over their spans at `steps` each, every other joint at
/// `home` (user units). Joints are named by their own names, as a user would write it.
pub fn pair_slice(model: &Model, pair: [usize; 2], home: &[f64], steps: usize) -> Result<Slice> {
    let names = model.joint_names();
    let axes: Vec<String> = pair
        .iter()
        .map(|&k| {
            let (from, to) = axis_span(model, k);
            format!("{}={from}:{to}:{steps}", names[k])
        })
        .collect();
    let set: Vec<String> = (0..model.n())
        .filter(|k| !pair.contains(k))
        .map(|k| format!("{}={}", names[k], home[k]))
        .collect();
    Slice::parse_named(&names, &axes, &set)
}

/// The slice of the one cell at `home` (user units): every joint set, the first swept over a
/// single value.
pub fn cell_slice(model: &Model, home: &[f64]) -> Result<Slice> {
    let names = model.joint_names();
    Slice::parse_named(
        &names,
        &[format!("{}={}:{}:1", names[0], home[0], home[0])],
        &(1..model.n())
            .map(|k| format!("{}={}", names[k], home[k]))
            .collect::<Vec<_>>(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_lie_within_the_limits_and_home_is_the_middle() {
        for name in ["pa10", "panda"] {
            let model = crate::testing::preset(name);
            for k in 0..model.n() {
                let (from, to) = axis_span(&model, k);
                let joint = &model.joints[k];
                let [lo, hi] = joint.limits.unwrap();
                assert!(joint.from_user(from) >= lo && joint.from_user(to) <= hi);
                // inwards by less than the rounding grid
                assert!(joint.to_user(lo) > from - 1e-3 - 1e-9 && from - joint.to_user(lo) < 1e-3);
                assert!(joint.to_user(hi) - to < 1e-3);
            }
            let home = model.from_user(&middle(&model));
            assert!(model.within_limits(&home));
        }
        let panda = crate::testing::preset("panda");
        let home = middle(&panda);
        // panda_joint4: −176…−4°, panda_joint6: −1…215°
        assert!((home[3] - (-3.0718 - 0.0698) / 2.0 * 180.0 / std::f64::consts::PI).abs() < 1e-9);
        assert!(home[0].abs() < 1e-12);
        let cell = cell_slice(&panda, &home).unwrap();
        assert_eq!(cell.dims(), [1]);
        assert_eq!(cell.user_config(0), home);
    }
}
