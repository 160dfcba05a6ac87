//! An arm at a configuration as the faces report it: the point of every link, in the base
//! frame (`drmap simulate`'s columns, Python's `Arm.simulate` points).

use crate::algorithm::Frames;
use crate::model::Model;

/// The point of every link at `q` (radians or metres, q1 first), the hand last, in metres in
/// the base frame; x is 0 for a planar arm, which moves in the y–z plane.
pub fn link_points(model: &Model, q: &[f64]) -> Vec<[f64; 3]> {
    let planar = model.is_planar();
    Frames::new(model, q)
        .points(model)
        .into_iter()
        .map(|p| [if planar { 0.0 } else { p.x }, p.y, p.z])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hand_of_a_stretched_planar_arm_is_its_length_up() {
        let model = crate::testing::preset("paper");
        let points = link_points(&model, &[0.0; 4]);
        assert_eq!(points.len(), 4);
        let length: f64 = crate::model::planar::Robot::preset("paper")
            .unwrap()
            .links
            .iter()
            .map(|l| l.length)
            .sum();
        let hand = points[3];
        assert_eq!(hand[0], 0.0);
        assert!(
            hand[1].abs() < 1e-12 && (hand[2] - length).abs() < 1e-12,
            "{hand:?}"
        );
        // each point further from the base than the last
        assert!(points.windows(2).all(|w| w[1][2] > w[0][2]));
    }
}
