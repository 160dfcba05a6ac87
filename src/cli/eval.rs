//! `drmap eval`: every index of SPEC §3 at the configurations of a CSV file.

use super::RobotArgs;
use anyhow::{Context, bail};
use drmap::csv::{self, ConfigTable};
use drmap::dynamics::mass_matrix;
use drmap::indices::{self, IndexOptions, Indices, RankRule};
use drmap::kinematics::Pose;
use drmap::robot::Robot;
use nalgebra::Vector2;
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `drmap eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Input CSV whose header names q1…qn (degrees); other columns are carried through unchanged.
    #[arg(long, value_name = "IN.csv")]
    configs: PathBuf,
    /// Output CSV: the input columns, then drmm_1…, rmm_1…, drmsi, manip_1…, dynmanip_1…,
    /// reach_1… at full precision (NaN where undefined). A file is replaced atomically (through a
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
    /// How many singular values the products take: `generic` is min(2, j, n−j) (SPEC §3);
    /// `numerical` counts those above --rank-tol times σ₁ of the unprojected matrix.
    #[arg(long, value_enum, default_value_t = Rank::Generic)]
    rank: Rank,
    /// Relative tolerance of `--rank numerical`.
    #[arg(long, value_name = "TOL", default_value_t = 1e-9)]
    rank_tol: f64,
    /// Direction (y, z) of the reach_j columns, normalised (default: z).
    #[arg(
        long,
        value_name = "Y,Z",
        default_value = "0,1",
        allow_hyphen_values = true
    )]
    reach_dir: String,
    /// Which implementation computes the indices: only `reference` (f64, nalgebra, SVD and
    /// pseudo-inverse, SPEC §8) for now.
    #[arg(long, value_name = "B", default_value = "reference")]
    backend: String,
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
/// [`index_header`] for each row, in row order.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Backend {
    /// `drmap::indices::reference` and `drmap::indices::reach`, in f64.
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
    let robot = args.robot.load()?;
    let n = robot.n();
    let backend = Backend::parse(&args.backend)?;
    let opts = index_options(&args, n)?;
    let dir = parse_dir(&args.reach_dir).context("--reach-dir")?;
    if let Some(out) = &args.out {
        csv::check_output(out)?;
    }
    let joints: Vec<String> = (1..=n).map(|k| format!("q{k}")).collect();
    let table = csv::read_configs(&args.configs, &joints)?;
    table.refuse_columns(&args.configs.display().to_string(), &index_header(n))?;
    let values = evaluate(backend, &robot, &table, &opts, dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.configs.display()))?;
    match &args.out {
        Some(path) => {
            let mut file = csv::create_output(path)?;
            write_table(&mut file, &table, &values, n).map_err(|e| drmap::Error::io(path, e))?;
            file.commit()?;
        }
        None => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            write_table(&mut out, &table, &values, n)
                .and_then(|()| out.flush())
                .context("writing to stdout")?;
        }
    }
    Ok(())
}

/// The DRMSI weights and scale and the rank rule, checked against the robot.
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
                    "--weights has {} values; this {n}-link arm has {} intermediate links",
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

/// A non-zero direction "Y,Z", normalised.
fn parse_dir(text: &str) -> anyhow::Result<Vector2<f64>> {
    let v = csv::parse_numbers(text).map_err(anyhow::Error::msg)?;
    let [y, z] = v[..] else {
        bail!("expected two numbers Y,Z, got {}", v.len());
    };
    let d = Vector2::new(y, z);
    let norm = d.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        bail!("({y}, {z}) is not a usable direction: it must be non-zero");
    }
    Ok(d / norm)
}

/// The index values of every row, in row order (parallel over rows).
fn evaluate(
    backend: Backend,
    robot: &Robot,
    table: &ConfigTable,
    opts: &IndexOptions,
    dir: Vector2<f64>,
) -> anyhow::Result<Vec<Vec<f64>>> {
    let n = robot.n();
    match backend {
        Backend::Reference => table
            .rows
            .par_iter()
            .map(|row| {
                let q: Vec<f64> = row.q_deg.iter().map(|d| d.to_radians()).collect();
                // The reference inverts M and would panic where it is singular (a link with
                // com = 0 and inertia = 0 at the end of the arm, or folded onto such a joint).
                if mass_matrix(robot, &Pose::new(robot, &q))
                    .cholesky()
                    .is_none()
                {
                    bail!(
                        "line {}: the inertia matrix is singular at this configuration \
                         (a link with com = 0 and inertia = 0?)",
                        row.line
                    );
                }
                let ind = indices::reference(robot, &q, opts);
                let reach: Vec<f64> = (1..n).map(|j| indices::reach(robot, &q, j, dir)).collect();
                Ok(index_row(&ind, &reach))
            })
            .collect(),
    }
}

/// Writes the header and the rows: the input fields unchanged, then the index values (`{}`,
/// which round-trips every f64).
fn write_table(
    w: &mut impl Write,
    table: &ConfigTable,
    values: &[Vec<f64>],
    n: usize,
) -> std::io::Result<()> {
    let header: Vec<String> = table
        .header
        .iter()
        .cloned()
        .chain(index_header(n))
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

/// The index columns that `eval` appends for an arm of `n` links, in order: `drmm_1…drmm_{n−1}`,
/// `rmm_1…`, `drmsi`, `manip_1…manip_n`, `dynmanip_1…dynmanip_n`, `reach_1…reach_{n−1}`.
fn index_header(n: usize) -> Vec<String> {
    fn links(prefix: &'static str, last: usize) -> impl Iterator<Item = String> {
        (1..=last).map(move |j| format!("{prefix}_{j}"))
    }
    links("drmm", n - 1)
        .chain(links("rmm", n - 1))
        .chain(std::iter::once("drmsi".to_string()))
        .chain(links("manip", n))
        .chain(links("dynmanip", n))
        .chain(links("reach", n - 1))
        .collect()
}

/// The values of the [`index_header`] columns: the indices and `reach` (links 1…n−1).
fn index_row(indices: &Indices, reach: &[f64]) -> Vec<f64> {
    let mut row = Vec::with_capacity(4 * indices.manip.len());
    row.extend(&indices.drmm);
    row.extend(&indices.rmm);
    row.push(indices.drmsi);
    row.extend(&indices.manip);
    row.extend(&indices.dynmanip);
    row.extend(reach);
    row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_every_index_in_order() {
        assert_eq!(
            index_header(3),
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
    }
}
