//! Every index of docs/indices.md at given configurations: the columns of `drmap eval` and of
//! Python's `Arm.eval`, their options and their values (the literal f64 reference,
//! [`crate::indices::Workspace`]), their gradients ([`Evaluation::gradients`]), and a job's
//! quantities at explicit configurations by the planar closed form ([`planar_closed_form`]).

use crate::error::{Error, Result};
use crate::indices::{IndexOptions, Kind, Quantity, RankRule, Workspace};
use crate::model::{HandAxes, Model};
use crate::run::Job;
use crate::run::gradient::Gradient;
use nalgebra::Vector3;
use rayon::prelude::*;

/// The columns `eval` appends: every index of every link that has it, in the order drmm, rmm,
/// drmsi, manip, dynmanip, reach, then `within_limits` for URDF arms.
pub struct Columns {
    /// The index columns.
    pub quantities: Vec<Quantity>,
    /// Joints of the arm.
    pub n: usize,
    /// Whether `within_limits` follows them.
    pub limits: bool,
    /// Whether the gradient columns `d_NAME_d_qK` follow (every index, every joint).
    pub gradient: bool,
}

impl Columns {
    /// The columns of an arm.
    pub fn of(model: &Model) -> Columns {
        let ranks = model.ranks();
        // Kind::ALL is the output order.
        let quantities = Kind::ALL
            .into_iter()
            .flat_map(|kind| {
                let links = if kind.per_link() {
                    ranks.links(kind)
                } else if ranks.has(kind, 0) {
                    vec![0]
                } else {
                    vec![]
                };
                links.into_iter().map(move |link| Quantity { kind, link })
            })
            .collect();
        Columns {
            quantities,
            n: model.n(),
            limits: !model.is_planar(),
            gradient: false,
        }
    }

    /// The names, in order.
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = self.quantities.iter().map(Quantity::name).collect();
        if self.limits {
            h.push("within_limits".into());
        }
        if self.gradient {
            for q in &self.quantities {
                h.extend((1..=self.n).map(|k| format!("d_{}_d_q{k}", q.name())));
            }
        }
        h
    }

    /// One line for stderr naming the links whose reconfiguration indices are left out.
    pub fn missing(&self, model: &Model) -> Option<String> {
        let ranks = model.ranks();
        let left_out: Vec<String> = (1..model.n())
            .filter(|&j| !ranks.has(Kind::Drmm, j) || !ranks.has(Kind::Rmm, j))
            .map(|j| j.to_string())
            .collect();
        (!left_out.is_empty()).then(|| {
            format!(
                "note: no drmm/rmm/reach columns for link(s) {}: their generic rank is 0 (the \
                 point cannot move while the hand holds its task)",
                left_out.join(", ")
            )
        })
    }
}

/// The DRMSI scale and weights, the rank rule and the hand's rows (`--axes`), checked against
/// the arm.
pub fn index_options(
    scale: f64,
    weights: Option<Vec<f64>>,
    rank: RankRule,
    hand_axes: HandAxes,
    model: &Model,
) -> Result<IndexOptions> {
    let n = model.n();
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::Argument(format!(
            "--scale must be a finite number > 0, got {scale}"
        )));
    }
    if let Some(w) = &weights
        && w.len() != n - 1
    {
        return Err(Error::Argument(format!(
            "--weights has {} values; this {n}-joint arm has {} intermediate links",
            w.len(),
            n - 1
        )));
    }
    if let RankRule::Numerical { tol } = rank
        && !(tol.is_finite() && tol >= 0.0)
    {
        return Err(Error::Argument(format!(
            "--rank-tol must be a finite number ≥ 0, got {tol}"
        )));
    }
    let opts = IndexOptions {
        rank,
        scale,
        weights,
        hand_axes,
    };
    opts.check_hand_axes(model.task)?;
    Ok(opts)
}

/// A non-zero direction "X,Y,Z" (or "Y,Z" in the plane of a planar arm), normalised.
pub fn parse_dir(text: &str, model: &Model) -> Result<Vector3<f64>> {
    let v = crate::export::csv::parse_numbers(text).map_err(Error::Argument)?;
    normalised(&v, model, text)
}

/// A non-zero direction of three numbers X, Y, Z (or two, Y, Z, in the plane of a planar arm),
/// normalised.
pub fn direction(v: &[f64], model: &Model) -> Result<Vector3<f64>> {
    let shown: Vec<String> = v.iter().map(f64::to_string).collect();
    normalised(v, model, &shown.join(","))
}

/// `v` as a unit vector; `shown` names it in the error.
fn normalised(v: &[f64], model: &Model, shown: &str) -> Result<Vector3<f64>> {
    let d = match *v {
        [x, y, z] => Vector3::new(x, y, z),
        [y, z] if model.is_planar() => Vector3::new(0.0, y, z),
        _ if model.is_planar() => {
            return Err(Error::Argument(format!(
                "expected two numbers Y,Z or three X,Y,Z, got {}",
                v.len()
            )));
        }
        _ => {
            return Err(Error::Argument(format!(
                "expected three numbers X,Y,Z, got {}",
                v.len()
            )));
        }
    };
    let norm = d.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return Err(Error::Argument(format!(
            "{shown} is not a usable direction: it must be non-zero"
        )));
    }
    Ok(d / norm)
}

/// What `eval` computes at each configuration: the [`Columns`] of an arm, with the index
/// options and the reach direction (a unit vector) they are computed with.
pub struct Evaluation<'a> {
    /// The arm.
    pub model: &'a Model,
    /// Its columns.
    pub columns: &'a Columns,
    /// The DRMSI weights and scale, the rank rule, the hand's rows.
    pub opts: &'a IndexOptions,
    /// The direction of `reach_j(u)`.
    pub dir: Vector3<f64>,
}

impl Evaluation<'_> {
    /// The values of the columns at each configuration of `rows` (positions in degrees or
    /// metres, q1 first), in row order, computed in parallel over rows: NaN where an index is
    /// undefined, and `within_limits` as 1 or 0. A row whose configuration cannot be evaluated
    /// gives its error.
    pub fn values(&self, rows: &[&[f64]]) -> Vec<Result<Vec<f64>>> {
        let (model, columns) = (self.model, self.columns);
        rows.par_iter()
            .map(|row| {
                let q = model.from_user(row);
                let ws = Workspace::new(model, &q)?;
                let ind = ws.indices(self.opts);
                let mut values: Vec<f64> = columns
                    .quantities
                    .iter()
                    .map(|&qty| ws.value(&ind, qty, &self.dir))
                    .collect();
                if columns.limits {
                    values.push(if model.within_limits(&q) { 1.0 } else { 0.0 });
                }
                Ok(values)
            })
            .collect()
    }

    /// The gradient columns of every row of `rows` (positions in degrees or metres, q1 first):
    /// ∂NAME/∂qK of every index of the columns and every joint, per degree (per metre for a
    /// prismatic joint), exact, by dual numbers through the closed form
    /// (docs/tracking.md#gradients). The generic rank rule only.
    pub fn gradients(&self, rows: &[&[f64]]) -> Result<Vec<Vec<f64>>> {
        let (model, columns, opts) = (self.model, self.columns, self.opts);
        check_gradient(opts)?;
        // What the closed form does not compute (the hand's minsv of a pose task's six rows)
        // has NaN gradients.
        let computed: Vec<bool> = columns
            .quantities
            .iter()
            .map(|&q| crate::engine::cpu::spatial::computes(model, q, opts))
            .collect();
        let kept: Vec<Quantity> = (columns.quantities.iter().zip(&computed))
            .filter_map(|(&q, &yes)| yes.then_some(q))
            .collect();
        let grad = Gradient::of(model, &kept, opts, self.dir.into())?;
        Ok(rows
            .par_iter()
            .map(|row| {
                let mut each = grad.all(&model.from_user(row)).into_iter();
                computed
                    .iter()
                    .flat_map(|&yes| {
                        let gradient = if yes { each.next() } else { None };
                        match gradient {
                            Some((_, g)) => g
                                .into_iter()
                                .zip(&model.joints)
                                // ∂w/∂q_user = ∂w/∂q · ∂q/∂q_user
                                .map(|(d, joint)| d * joint.from_user(1.0))
                                .collect::<Vec<_>>(),
                            None => vec![f64::NAN; model.n()],
                        }
                    })
                    .collect()
            })
            .collect())
    }
}

/// Refuses options whose indices have no gradient: `--gradient` differentiates the generic rank
/// rule's.
pub fn check_gradient(opts: &IndexOptions) -> Result<()> {
    match opts.rank {
        RankRule::Generic => Ok(()),
        RankRule::Numerical { .. } => Err(Error::Argument(
            "--gradient differentiates the generic rank rule's indices (leave out --rank numerical)"
                .into(),
        )),
    }
}

/// Every quantity of `job` (a planar arm) at explicit configurations (rad), quantity-major,
/// by the planar CPU twin of the map engine in f64: the same numbers as its maps.
pub fn planar_closed_form(job: &Job, configs: &[Vec<f64>]) -> Result<Vec<f64>> {
    crate::engine::cpu::planar::evaluate_configs::<f64>(job, configs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planar_arm_gets_every_index_of_every_link_in_order() {
        let model = crate::model::planar::Robot {
            name: "three".into(),
            gravity: 9.81,
            links: crate::model::planar::Robot::preset("paper").unwrap().links[..3].to_vec(),
        }
        .model()
        .unwrap();
        let mut columns = Columns::of(&model);
        assert!(!columns.limits);
        assert_eq!(
            columns.header(),
            [
                "drmm_1",
                "drmm_2",
                "rmm_1",
                "rmm_2",
                "drmsi",
                "manip_1",
                "manip_2",
                "manip_3",
                "dynmanip_1",
                "dynmanip_2",
                "dynmanip_3",
                "reach_1",
                "reach_2",
                "drmm_minsv_1",
                "drmm_minsv_2",
                "drmm_invcond_1",
                "drmm_invcond_2",
                "rmm_minsv_1",
                "rmm_minsv_2",
                "rmm_invcond_1",
                "rmm_invcond_2",
                "manip_minsv_1",
                "manip_minsv_2",
                "manip_minsv_3",
                "manip_invcond_1",
                "manip_invcond_2",
                "manip_invcond_3",
                "dynmanip_minsv_1",
                "dynmanip_minsv_2",
                "dynmanip_minsv_3",
                "dynmanip_invcond_1",
                "dynmanip_invcond_2",
                "dynmanip_invcond_3"
            ]
        );
        assert!(columns.missing(&model).is_none());
        columns.gradient = true;
        let h = columns.header();
        assert_eq!(h.len(), 33 + 33 * 3);
        assert_eq!(
            &h[33..36],
            ["d_drmm_1_d_q1", "d_drmm_1_d_q2", "d_drmm_1_d_q3"]
        );
        assert_eq!(h.last().unwrap(), "d_dynmanip_invcond_3_d_q3");
    }

    #[test]
    fn directions_are_normalised_and_zero_is_refused() {
        let model = crate::testing::preset("paper");
        assert_eq!(direction(&[3.0, 0.0], &model).unwrap(), Vector3::y());
        assert_eq!(direction(&[0.0, 3.0], &model).unwrap(), Vector3::z());
        assert_eq!(parse_dir("0,0,-2", &model).unwrap(), -Vector3::z());
        let e = parse_dir("0,0", &model).unwrap_err().to_string();
        assert_eq!(e, "0,0 is not a usable direction: it must be non-zero");
        assert!(direction(&[1.0], &model).is_err());
    }
}
