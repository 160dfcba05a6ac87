//! The hand path a tracker follows (docs/tracking.md#the-path-csv): samples of the hand's
//! position at a fixed time step, read from a CSV file.

use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::Vector3;
use std::path::Path;

/// How far the time step may vary between samples, relative to the first step.
pub const UNIFORM_STEP: f64 = 1e-9;

/// The hand's path: its position at times t₀, t₀ + Δt, … (world frame, m).
#[derive(Debug, Clone, PartialEq)]
pub struct HandPath {
    /// Sample times, s, increasing at a fixed step.
    pub t: Vec<f64>,
    /// The hand's position at each sample (x, y, z); x = 0 for a planar arm.
    pub points: Vec<Vector3<f64>>,
    /// The line of the file each sample came from (1-based), for errors; empty when built in code.
    pub lines: Vec<usize>,
    /// Where the path came from, for errors.
    pub source: String,
}

impl HandPath {
    /// A path built in code (tests, examples): samples at `t0 + k·dt`, checked like a file.
    pub fn new(t: Vec<f64>, points: Vec<Vector3<f64>>, source: &str) -> Result<HandPath> {
        let path = HandPath {
            lines: Vec::new(),
            t,
            points,
            source: source.to_string(),
        };
        path.check()?;
        Ok(path)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the path has no samples (never, once checked).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The fixed time step Δt, s.
    pub fn dt(&self) -> f64 {
        (self.t[self.len() - 1] - self.t[0]) / (self.len() - 1) as f64
    }

    /// `sample k (line L, t = T s)`: how errors name a sample.
    pub fn describe(&self, k: usize) -> String {
        match self.lines.get(k) {
            Some(line) => format!("sample {} (line {line}, t = {} s)", k + 1, self.t[k]),
            None => format!("sample {} (t = {} s)", k + 1, self.t[k]),
        }
    }

    fn err(&self, message: String) -> Error {
        Error::Csv {
            path: self.source.clone(),
            message,
        }
    }

    /// At least two samples, finite numbers, times increasing at a fixed step (within
    /// [`UNIFORM_STEP`] of the first step).
    fn check(&self) -> Result<()> {
        if self.t.len() != self.points.len() {
            return Err(self.err("as many times as points are needed".into()));
        }
        if self.len() < 2 {
            return Err(self.err(format!("{} sample(s); a path needs at least 2", self.len())));
        }
        if let Some(k) = (0..self.len())
            .find(|&k| !self.t[k].is_finite() || !self.points[k].iter().all(|x| x.is_finite()))
        {
            return Err(self.err(format!("{}: not a finite number", self.describe(k))));
        }
        let first = self.t[1] - self.t[0];
        if first <= 0.0 {
            return Err(self.err(format!(
                "{}: time does not increase (step {first} s); t must increase at a fixed step",
                self.describe(1)
            )));
        }
        for k in 1..self.len() {
            let step = self.t[k] - self.t[k - 1];
            if (step - first).abs() > UNIFORM_STEP * first {
                return Err(self.err(format!(
                    "{}: time step {step} s, the first step is {first} s; the path must be \
                     sampled at a fixed step (uniform within {UNIFORM_STEP:e} relative)",
                    self.describe(k)
                )));
            }
        }
        Ok(())
    }

    /// Reads a path for `model` from CSV text: a header naming `t` and the hand's coordinates
    /// (`y`, `z` for a planar arm; `x`, `y`, `z` for a spatial one), in any order; other columns
    /// are ignored. `source` names the text in errors.
    pub fn parse(text: &str, source: &str, model: &Model) -> Result<HandPath> {
        let err = |message: String| Error::Csv {
            path: source.to_string(),
            message,
        };
        let records = crate::export::csv::parse_records(text).map_err(err)?;
        let Some((head, body)) = records.split_first() else {
            return Err(err("empty file (expected a header t,y,z or t,x,y,z)".into()));
        };
        let names: Vec<String> = head
            .fields
            .iter()
            .map(|f| f.value.trim().to_string())
            .collect();
        let wanted: &[&str] = if model.is_planar() {
            &["t", "y", "z"]
        } else {
            &["t", "x", "y", "z"]
        };
        let mut cols = Vec::with_capacity(wanted.len());
        for w in wanted {
            let found: Vec<usize> = (0..names.len()).filter(|&c| names[c] == *w).collect();
            match found[..] {
                [c] => cols.push(c),
                [] => {
                    return Err(err(format!(
                        "line {}: no column '{w}' (the header must name {}: time in s, the \
                         hand's position in m)",
                        head.line,
                        wanted.join(", ")
                    )));
                }
                _ => {
                    return Err(err(format!(
                        "line {}: column '{w}' appears {} times",
                        head.line,
                        found.len()
                    )));
                }
            }
        }
        if model.is_planar() && names.iter().any(|n| n == "x") {
            return Err(err(format!(
                "line {}: column 'x': a planar arm moves in the y–z plane, the path gives t, y, z",
                head.line
            )));
        }
        let mut t = Vec::with_capacity(body.len());
        let mut points = Vec::with_capacity(body.len());
        let mut lines = Vec::with_capacity(body.len());
        for record in body {
            if let Some(message) = record.width_error(names.len()) {
                return Err(err(message));
            }
            let mut v = [0.0; 4];
            for (slot, &c) in cols.iter().enumerate() {
                let text = record.fields[c].value.trim();
                let x: f64 = text.parse().map_err(|_| {
                    err(format!(
                        "line {}, column {} ({}): '{text}' is not a number",
                        record.line,
                        c + 1,
                        names[c]
                    ))
                })?;
                if !x.is_finite() {
                    return Err(err(format!(
                        "line {}, column {} ({}): '{text}' is not a finite number",
                        record.line,
                        c + 1,
                        names[c]
                    )));
                }
                v[slot] = x;
            }
            t.push(v[0]);
            points.push(if model.is_planar() {
                Vector3::new(0.0, v[1], v[2])
            } else {
                Vector3::new(v[1], v[2], v[3])
            });
            lines.push(record.line);
        }
        let path = HandPath {
            t,
            points,
            lines,
            source: source.to_string(),
        };
        path.check()?;
        Ok(path)
    }

    /// Reads a path file for `model`.
    pub fn load(file: &Path, model: &Model) -> Result<HandPath> {
        let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
        HandPath::parse(&text, &file.display().to_string(), model)
    }

    /// For a planar arm: the first sample the arm cannot reach (farther from joint 1 than the
    /// stretched arm, or nearer than the folded arm can come), with why.
    pub fn unreachable_planar(&self, model: &Model) -> Option<(usize, String)> {
        let robot = model.as_planar()?;
        let lengths: Vec<f64> = robot.links.iter().map(|l| l.length).collect();
        let total: f64 = lengths.iter().sum();
        let longest = lengths.iter().copied().fold(0.0, f64::max);
        let inner = (2.0 * longest - total).max(0.0);
        let base = model.joints[0].placement.translation.vector;
        self.points.iter().enumerate().find_map(|(k, p)| {
            let d = (p - base).norm();
            (d > total || d < inner).then(|| {
                (
                    k,
                    format!(
                        "the path leaves the arm's reach at {}: the point (y, z) = ({}, {}) m is \
                         {d:.6} m from joint 1, the arm reaches from {inner:.6} to {total:.6} m",
                        self.describe(k),
                        p.y,
                        p.z
                    ),
                )
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::preset;

    #[test]
    fn a_planar_path_reads_in_any_column_order() {
        let p = HandPath::parse(
            "z, t,y,label\n0.5,0,0.1,a\n0.6,0.1,0.2,b\n",
            "p.csv",
            &preset("paper"),
        )
        .unwrap();
        assert_eq!(p.t, [0.0, 0.1]);
        assert_eq!(p.points[1], Vector3::new(0.0, 0.2, 0.6));
        assert_eq!(p.lines, [2, 3]);
        assert!((p.dt() - 0.1).abs() < 1e-15);
    }

    #[test]
    fn bad_paths_are_refused_with_the_line() {
        let cases = [
            ("", "empty file"),
            ("t,y\n0,1\n", "no column 'z'"),
            ("t,x,y,z\n0,0,0.1,0.2\n1,0,0.1,0.2\n", "column 'x'"),
            ("t,y,z\n0,0.1,0.2\n", "1 sample(s)"),
            (
                "t,y,z\n0,0.1,0.2\n0.1,abc,0.3\n",
                "line 3, column 2 (y): 'abc'",
            ),
            ("t,y,z\n0,0.1,0.2\n0.1,0.1,inf\n", "not a finite number"),
            (
                "t,y,z\n0,0.1,0.2\n0.1,0.1,0.3\n0.25,0.1,0.3\n",
                "sample 3 (line 4, t = 0.25 s): time step",
            ),
            ("t,y,z\n0,0.1,0.2\n0,0.1,0.3\n", "does not increase"),
            ("t,y,z\n0,0.1,0.2\n1,2\n", "line 3: 2 fields"),
        ];
        for (text, expected) in cases {
            let e = HandPath::parse(text, "p.csv", &preset("paper"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("p.csv: ") && e.contains(expected),
                "{text:?}: {e}"
            );
        }
        // steps equal to rounding are uniform
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let points = vec![Vector3::new(0.0, 0.1, 0.5); 100];
        assert!(HandPath::new(t, points, "code").is_ok());
    }

    #[test]
    fn reach_is_checked_against_the_stretched_and_folded_arm() {
        let model = preset("paper");
        let points = vec![Vector3::new(0.0, 0.0, 1.1), Vector3::new(0.0, 0.0, 1.3)];
        let p = HandPath::new(vec![0.0, 1.0], points, "code").unwrap();
        let (k, why) = p.unreachable_planar(&model).unwrap();
        assert_eq!(k, 1);
        assert!(
            why.contains("sample 2") && why.contains("1.300000 m"),
            "{why}"
        );
        // a 3-link arm with one long link cannot fold its hand onto the base
        let mut robot = crate::model::planar::Robot::preset("paper").unwrap();
        robot.links.truncate(3);
        robot.links[0].length = 1.0;
        let model = robot.model().unwrap();
        let points = vec![Vector3::new(0.0, 0.0, 0.5), Vector3::new(0.0, 0.0, 0.3)];
        let p = HandPath::new(vec![0.0, 1.0], points, "code").unwrap();
        assert_eq!(p.unreachable_planar(&model).unwrap().0, 1);
    }
}
