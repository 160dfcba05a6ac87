//! TRAJ.csv (docs/tracking.md#trajcsv): what `drmap track` writes and `simulate --policy
//! track` reads back — t (s), q1…qn (degrees, metres for prismatic joints), `objective` and
//! `hand_error` (m).

use super::Tracked;
use crate::error::{Error, Result};
use crate::model::Model;
use std::io::Write;
use std::path::Path;

/// The columns of a tracked trajectory.
pub fn header(model: &Model) -> Vec<String> {
    let mut h = vec!["t".to_string()];
    h.extend((1..=model.n()).map(|i| format!("q{i}")));
    h.extend(["objective".to_string(), "hand_error".to_string()]);
    h
}

/// Writes the trajectory, every number at full precision (`{}` round-trips).
pub fn write(w: &mut impl Write, model: &Model, tracked: &Tracked) -> std::io::Result<()> {
    writeln!(w, "{}", header(model).join(","))?;
    for k in 0..tracked.t.len() {
        write!(w, "{}", tracked.t[k])?;
        for (joint, x) in model.joints.iter().zip(&tracked.q[k]) {
            write!(w, ",{}", joint.to_user(*x))?;
        }
        writeln!(w, ",{},{}", tracked.objective[k], tracked.hand_error[k])?;
    }
    Ok(())
}

/// A trajectory read back: times and configurations (model units).
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Times, s, increasing at a fixed step.
    pub t: Vec<f64>,
    /// q at each time (rad or m).
    pub q: Vec<Vec<f64>>,
}

/// Reads the times and joint columns of a trajectory for `model` (joints named q1…qn or by
/// their URDF names; other columns ignored). The times must increase at a fixed step, as in
/// the path the trajectory followed.
pub fn read(file: &Path, model: &Model) -> Result<Samples> {
    let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
    parse(&text, &file.display().to_string(), model)
}

/// [`read`] from text; `source` names it in errors.
pub fn parse(text: &str, source: &str, model: &Model) -> Result<Samples> {
    let err = |message: String| Error::Csv {
        path: source.to_string(),
        message,
    };
    let table = crate::export::csv::parse_configs(text, source, &model.joint_names())?;
    let Some(tc) = table.names.iter().position(|n| n == "t") else {
        return Err(err(format!(
            "line {}: no column 't' (a trajectory of drmap track: t, q1…qn, …)",
            table.header_line
        )));
    };
    let mut t = Vec::with_capacity(table.rows.len());
    for row in &table.rows {
        let raw = row.raw[tc].trim().trim_matches('"');
        let x: f64 = raw
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite())
            .ok_or_else(|| {
                err(format!(
                    "line {}, column {} (t): '{raw}' is not a finite number",
                    row.line,
                    tc + 1
                ))
            })?;
        t.push(x);
    }
    if t.len() < 2 {
        return Err(err(format!(
            "{} sample(s); a trajectory needs at least 2",
            t.len()
        )));
    }
    let first = t[1] - t[0];
    for (k, row) in table.rows.iter().enumerate().skip(1) {
        let step = t[k] - t[k - 1];
        if first <= 0.0 || (step - first).abs() > super::path::UNIFORM_STEP * first {
            return Err(err(format!(
                "line {}: time step {step} s, the first is {first} s; a trajectory is sampled \
                 at a fixed step",
                row.line
            )));
        }
    }
    let q = table
        .rows
        .iter()
        .map(|row| model.from_user(&row.q_deg))
        .collect();
    Ok(Samples { t, q })
}
