//! `drmap eval`: every index of docs/indices.md at the configurations of a CSV file.

use super::RobotArgs;
use anyhow::{Context, bail};
use drmap::export::csv::{self, ConfigTable};
use drmap::indices::{IndexOptions, RankRule};
use drmap::run::eval::{Columns, Evaluation, check_gradient, parse_dir};
use nalgebra::Vector3;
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
    /// Under a pose task, which rows of the hand's Jacobian its own indices take: all, trans or
    /// rot (as `drmap map --axes`).
    #[arg(long = "axes", value_name = "all|trans|rot", default_value = "all", value_parser = super::select::parse_hand_axes)]
    hand_axes: drmap::model::HandAxes,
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
    let backend = Backend::parse(&args.backend)?;
    let opts = index_options(&args, &model)?;
    let dir = match &args.reach_dir {
        Some(text) => parse_dir(text, &model).context("--reach-dir")?,
        None => Vector3::z(),
    };
    if let Some(out) = &args.out {
        csv::check_output(out)?;
    }
    let mut columns = Columns::of(&model);
    columns.gradient = args.gradient;
    if args.gradient {
        // before the CSV is read
        check_gradient(&opts)?;
    }
    if let Some(note) = columns.missing(&model) {
        eprintln!("{note}");
    }
    let table = csv::read_configs(&args.configs, &model.joint_names())?;
    table.refuse_columns(&args.configs.display().to_string(), &columns.header())?;
    let evaluation = Evaluation {
        model: &model,
        columns: &columns,
        opts: &opts,
        dir,
    };
    let mut values = evaluate(backend, &evaluation, &table)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.configs.display()))?;
    if columns.gradient {
        let rows: Vec<&[f64]> = table.rows.iter().map(|r| r.q_deg.as_slice()).collect();
        let gradients = evaluation.gradients(&rows)?;
        for (v, g) in values.iter_mut().zip(gradients) {
            v.extend(g);
        }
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

/// The DRMSI weights and scale and the rank rule, checked against the arm.
fn index_options(args: &EvalArgs, model: &drmap::model::Model) -> anyhow::Result<IndexOptions> {
    let weights = match &args.weights {
        None => None,
        Some(text) => {
            Some(csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("--weights: {e}"))?)
        }
    };
    let rank = match args.rank {
        Rank::Generic => RankRule::Generic,
        Rank::Numerical => RankRule::Numerical { tol: args.rank_tol },
    };
    Ok(drmap::run::eval::index_options(
        args.scale,
        weights,
        rank,
        args.hand_axes,
        model,
    )?)
}

/// The values of every row (the [`Columns`]), in row order.
fn evaluate(
    backend: Backend,
    evaluation: &Evaluation,
    table: &ConfigTable,
) -> anyhow::Result<Vec<Vec<f64>>> {
    match backend {
        Backend::Reference => {
            let rows: Vec<&[f64]> = table.rows.iter().map(|r| r.q_deg.as_slice()).collect();
            evaluation
                .values(&rows)
                .into_iter()
                .zip(&table.rows)
                .map(|(values, row)| values.map_err(|e| anyhow::anyhow!("line {}: {e}", row.line)))
                .collect()
        }
    }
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
