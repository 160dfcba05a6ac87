//! `drmap eval`: every index of docs/indices.md at the configurations of a CSV file.

use super::RobotArgs;
use anyhow::{Context, bail};
use drmap::csv::{self, ConfigTable};
use drmap::indices::{IndexOptions, Kind, Quantity, RankRule, Workspace};
use drmap::model::Model;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `drmap eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Input CSV whose header names q1…qn or the joints' URDF names (degrees, metres for
    /// prismatic joints); other columns are carried through unchanged.
    #[arg(long, value_name = "IN.csv")]
    configs: PathBuf,
    /// Output CSV: the input columns, then drmm_j…, rmm_j…, drmsi, manip_j…, dynmanip_j…,
    /// reach_j… for every link that has each index, at full precision (NaN where undefined),
    /// and for URDF arms `within_limits` (1 or 0). A file is replaced atomically (through a
    /// symbolic link, its target); `-`, a FIFO or a device is written directly; stdout if omitted.
    #[arg(long, value_name = "OUT.csv")]
    out: Option<PathBuf>,
    /// Singular-value scale s of the DRMSI (the paper uses 100).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    scale: f64,
    /// DRMSI weights a1,…,a(n−1), one per intermediate link (default: all 1).
    #[arg(long, value_name = "A1,A2,..", allow_hyphen_values = true)]
    weights: Option<String>,
    /// How many singular values the products take: `generic` is the generic rank (min(2, j, n−j)
    /// on planar arms);
    /// `numerical` counts those above --rank-tol times σ₁ of the unprojected matrix.
    #[arg(long, value_enum, default_value_t = Rank::Generic)]
    rank: Rank,
    /// Relative tolerance of `--rank numerical`.
    #[arg(long, value_name = "TOL", default_value_t = 1e-9)]
    rank_tol: f64,
    /// Direction of the reach_j columns, X,Y,Z (or Y,Z for a planar arm), normalised [default: z].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    reach_dir: Option<String>,
    /// Which implementation computes the indices: only `reference` (f64, nalgebra, SVD and
    /// pseudo-inverse, docs/indices.md) for now.
    #[arg(long, value_name = "B", default_value = "reference")]
    backend: String,
    /// Also write the exact gradient of every index: a column d_NAME_d_qK per index and joint,
    /// ∂NAME/∂qK per degree (per metre for a prismatic joint), by dual numbers through the
    /// closed form (docs/tracking.md#gradients).
    #[arg(long)]
    gradient: bool,
}

/// The rank rule on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Rank {
    /// min(2, j, n − j).
    Generic,
    /// The paper-literal count of singular values above a tolerance.
    Numerical,
}

/// The implementations `eval` can use. To add one (e.g. the CPU fast path `cpu`): a variant
/// here, its name in [`Backend::parse`], and an arm in [`evaluate`] that returns the values of
/// the [`Columns`] for each row, in row order.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Backend {
    /// `drmap::indices::Workspace`: the literal formulas, in f64.
    Reference,
}

impl Backend {
    fn parse(name: &str) -> anyhow::Result<Backend> {
        match name {
            "reference" => Ok(Backend::Reference),
            other => bail!("--backend '{other}' is not available for eval (available: reference)"),
        }
    }
}

/// Runs `drmap eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let model = args.robot.load()?;
    let n = model.n();
    let backend = Backend::parse(&args.backend)?;
    let opts = index_options(&args, n)?;
    let dir = match &args.reach_dir {
        Some(text) => parse_dir(text, &model).context("--reach-dir")?,
        None => Vector3::z(),
    };
    if let Some(out) = &args.out {
        csv::check_output(out)?;
    }
    let mut columns = Columns::of(&model);
    columns.gradient = args.gradient;
    if args.gradient && !matches!(opts.rank, RankRule::Generic) {
        bail!(
            "--gradient differentiates the generic rank rule's indices (leave out --rank numerical)"
        );
    }
    if let Some(note) = columns.missing(&model) {
        eprintln!("{note}");
    }
    let table = csv::read_configs(&args.configs, &model.joint_names())?;
    table.refuse_columns(&args.configs.display().to_string(), &columns.header())?;
    let mut values = evaluate(backend, &model, &columns, &table, &opts, &dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.configs.display()))?;
    if columns.gradient {
        gradients(&model, &columns, &table, &opts, &dir, &mut values)?;
    }
    match &args.out {
        Some(path) => {
            let mut file = csv::create_output(path)?;
            write_table(&mut file, &table, &columns, &values)
                .map_err(|e| drmap::Error::io(path, e))?;
            file.commit()?;
        }
        None => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            write_table(&mut out, &table, &columns, &values)
                .and_then(|()| out.flush())
                .context("writing to stdout")?;
        }
    }
    Ok(())
}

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
            limits: !model.is_planar(),
            n: model.n(),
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

/// The DRMSI weights and scale and the rank rule, checked against the arm.
fn index_options(args: &EvalArgs, n: usize) -> anyhow::Result<IndexOptions> {
    if !(args.scale.is_finite() && args.scale > 0.0) {
        bail!("--scale must be a finite number > 0, got {}", args.scale);
    }
    let weights = match &args.weights {
        None => None,
        Some(text) => {
            let w = csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("--weights: {e}"))?;
            if w.len() != n - 1 {
                bail!(
                    "--weights has {} values; this {n}-joint arm has {} intermediate links",
                    w.len(),
                    n - 1
                );
            }
            Some(w)
        }
    };
    let rank = match args.rank {
        Rank::Generic => RankRule::Generic,
        Rank::Numerical => {
            if !(args.rank_tol.is_finite() && args.rank_tol >= 0.0) {
                bail!(
                    "--rank-tol must be a finite number ≥ 0, got {}",
                    args.rank_tol
                );
            }
            RankRule::Numerical { tol: args.rank_tol }
        }
    };
    Ok(IndexOptions {
        rank,
        scale: args.scale,
        weights,
    })
}

/// A non-zero direction "X,Y,Z" (or "Y,Z" in the plane of a planar arm), normalised.
pub fn parse_dir(text: &str, model: &Model) -> anyhow::Result<Vector3<f64>> {
    let v = csv::parse_numbers(text).map_err(anyhow::Error::msg)?;
    let d = match v[..] {
        [x, y, z] => Vector3::new(x, y, z),
        [y, z] if model.is_planar() => Vector3::new(0.0, y, z),
        _ if model.is_planar() => bail!("expected two numbers Y,Z or three X,Y,Z, got {}", v.len()),
        _ => bail!("expected three numbers X,Y,Z, got {}", v.len()),
    };
    let norm = d.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        bail!("{text} is not a usable direction: it must be non-zero");
    }
    Ok(d / norm)
}

/// The values of every row (the [`Columns`]), in row order (parallel over rows).
fn evaluate(
    backend: Backend,
    model: &Model,
    columns: &Columns,
    table: &ConfigTable,
    opts: &IndexOptions,
    dir: &Vector3<f64>,
) -> anyhow::Result<Vec<Vec<f64>>> {
    match backend {
        Backend::Reference => table
            .rows
            .par_iter()
            .map(|row| {
                let q: Vec<f64> = row
                    .q_deg
                    .iter()
                    .zip(&model.joints)
                    .map(|(&v, joint)| joint.from_user(v))
                    .collect();
                let ws = Workspace::new(model, &q)
                    .map_err(|e| anyhow::anyhow!("line {}: {e}", row.line))?;
                let ind = ws.indices(opts);
                let mut values: Vec<f64> = columns
                    .quantities
                    .iter()
                    .map(|&qty| ws.value(&ind, qty, dir))
                    .collect();
                if columns.limits {
                    values.push(if model.within_limits(&q) { 1.0 } else { 0.0 });
                }
                Ok(values)
            })
            .collect(),
    }
}

/// Appends to every row's values the gradient of every index (per degree, or per metre for a
/// prismatic joint), by dual numbers through the closed form.
fn gradients(
    model: &Model,
    columns: &Columns,
    table: &ConfigTable,
    opts: &IndexOptions,
    dir: &Vector3<f64>,
    values: &mut [Vec<f64>],
) -> anyhow::Result<()> {
    let grad = drmap::track::Gradient::of(model, &columns.quantities, opts, (*dir).into())?;
    let rows: Vec<Vec<f64>> = table
        .rows
        .par_iter()
        .map(|row| {
            let q: Vec<f64> = row
                .q_deg
                .iter()
                .zip(&model.joints)
                .map(|(&v, joint)| joint.from_user(v))
                .collect();
            grad.all(&q)
                .into_iter()
                .flat_map(|(_, g)| {
                    g.into_iter()
                        .zip(&model.joints)
                        // ∂w/∂q_user = ∂w/∂q · ∂q/∂q_user
                        .map(|(d, joint)| d * joint.from_user(1.0))
                        .collect::<Vec<_>>()
                })
                .collect()
        })
        .collect();
    for (v, g) in values.iter_mut().zip(rows) {
        v.extend(g);
    }
    Ok(())
}

/// Writes the header and the rows: the input fields unchanged, then the values (`{}`, which
/// round-trips every f64).
fn write_table(
    w: &mut impl Write,
    table: &ConfigTable,
    columns: &Columns,
    values: &[Vec<f64>],
) -> std::io::Result<()> {
    let header: Vec<String> = table
        .header
        .iter()
        .cloned()
        .chain(columns.header())
        .collect();
    writeln!(w, "{}", header.join(","))?;
    for (row, vals) in table.rows.iter().zip(values) {
        w.write_all(row.raw.join(",").as_bytes())?;
        for v in vals {
            write!(w, ",{v}")?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planar_arm_gets_every_index_of_every_link_in_order() {
        let model = drmap::robot::Robot {
            name: "three".into(),
            gravity: 9.81,
            links: drmap::robot::Robot::preset("paper").unwrap().links[..3].to_vec(),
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
                "reach_2"
            ]
        );
        assert!(columns.missing(&model).is_none());
        columns.gradient = true;
        let h = columns.header();
        assert_eq!(h.len(), 13 + 13 * 3);
        assert_eq!(
            &h[13..16],
            ["d_drmm_1_d_q1", "d_drmm_1_d_q2", "d_drmm_1_d_q3"]
        );
        assert_eq!(h.last().unwrap(), "d_reach_2_d_q3");
    }
}
