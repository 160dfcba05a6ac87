//! Affine slices of configuration space (docs/conventions.md#slices): q = q₀ + Σₐ uₐ·dₐ over 1, 2 or 3 axes.
//!
//! An axis is `qK=from:to:steps`, sampled like numpy.linspace (both ends included). Every other
//! joint is fixed or a linear expression of the axes (`q1=-q2/2`, `q3=-(q2+q4)/2`, `q3=30`).
//! Joints that are neither default to 0°. Angles are in degrees here; [`Slice::config`] gives radians.
//!
//! A joint is named by its number (`q4`) or, given the arm's joint names ([`Slice::parse_named`]),
//! by its own name (`panda_joint4`), in axes, settings and expressions alike; a name that is a
//! joint's own name wins over the `qK` reading.

use crate::error::{Error, Result};
use std::path::Path;

/// The names of the built-in slices.
pub const NAMED: [&str; 1] = ["paper"];

/// The most axes a slice may have.
pub const MAX_AXES: usize = 3;

/// One swept joint.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Axis {
    /// Joint index, 0-based (q1 is 0).
    pub joint: usize,
    /// First sample, degrees.
    pub from: f64,
    /// Last sample, degrees.
    pub to: f64,
    /// Number of samples (≥ 1).
    pub steps: usize,
}

impl Axis {
    /// `q2`, `q4`, ….
    pub fn name(&self) -> String {
        format!("q{}", self.joint + 1)
    }

    /// Spacing between samples, degrees (0 for a single step).
    pub fn spacing(&self) -> f64 {
        if self.steps > 1 {
            (self.to - self.from) / (self.steps - 1) as f64
        } else {
            0.0
        }
    }

    /// The k-th sample, degrees, as numpy.linspace computes it.
    pub fn value(&self, k: usize) -> f64 {
        if k + 1 == self.steps && self.steps > 1 {
            self.to
        } else {
            self.from + k as f64 * self.spacing()
        }
    }

    /// Parses `q2=1:179:179` for an arm of n joints named q1…qn.
    pub fn parse(text: &str, n: usize) -> Result<Axis> {
        Axis::parse_named(text, &numbered(n))
    }

    /// Parses `q2=1:179:179` or `panda_joint2=-100:100:201` for an arm whose joints have these
    /// names (q1 first).
    pub fn parse_named(text: &str, names: &[String]) -> Result<Axis> {
        let bad =
            |why: &str| Error::Slice(format!("axis '{text}': {why} (expected qK=from:to:steps)"));
        let (name, range) = text.split_once('=').ok_or_else(|| bad("no '='"))?;
        let joint = joint_index(name.trim(), names)?;
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let [from, to, steps] = parts[..] else {
            return Err(bad("not three fields"));
        };
        let num = |s: &str, what: &str| -> Result<f64> {
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(&format!("{what} '{s}' is not a finite number")))
        };
        let (from, to) = (num(from, "from")?, num(to, "to")?);
        let steps: usize = steps
            .parse()
            .map_err(|_| bad(&format!("steps '{steps}' is not a whole number")))?;
        if steps == 0 {
            return Err(bad("steps must be ≥ 1"));
        }
        if steps > 1 && from == to {
            return Err(bad(
                "from = to with more than one step samples one point repeatedly",
            ));
        }
        Ok(Axis {
            joint,
            from,
            to,
            steps,
        })
    }
}

/// The names q1…qn.
pub fn numbered(n: usize) -> Vec<String> {
    (1..=n).map(|k| format!("q{k}")).collect()
}

/// The joints an arm has, for error messages: `q1…q4`, or `q1…q7 (panda_joint1, …)` where the
/// joints have names of their own.
fn known_joints(names: &[String]) -> String {
    let n = names.len();
    if names
        .iter()
        .enumerate()
        .all(|(k, name)| *name == format!("q{}", k + 1))
    {
        format!("q1…q{n}")
    } else {
        format!("q1…q{n} ({})", names.join(", "))
    }
}

/// A joint's name (`panda_joint4`) or `qK` → its 0-based index.
fn joint_index(name: &str, names: &[String]) -> Result<usize> {
    if let Some(k) = names.iter().position(|j| j == name) {
        return Ok(k);
    }
    let n = names.len();
    let k: usize = name
        .strip_prefix('q')
        .and_then(|d| d.parse().ok())
        .ok_or_else(|| {
            Error::Slice(format!(
                "'{name}' is not a joint of this arm (known: {})",
                known_joints(names)
            ))
        })?;
    if k == 0 || k > n {
        return Err(Error::Slice(format!(
            "unknown joint '{name}': the arm has joints {}",
            known_joints(names)
        )));
    }
    Ok(k - 1)
}

/// A joint angle as an affine function of the axis values: c + Σₐ kₐ uₐ (degrees).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Affine {
    /// Constant term, degrees.
    pub constant: f64,
    /// Coefficient of each axis.
    pub gain: [f64; MAX_AXES],
}

/// A slice of configuration space.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Slice {
    /// Number of joints.
    pub n: usize,
    /// The swept axes, in declaration order (the order of the output's dimensions).
    pub axes: Vec<Axis>,
    /// Every joint as an affine function of the axes.
    pub joints: Vec<Affine>,
    /// The expressions as given, for metadata (`q1=-q2/2`).
    pub set: Vec<String>,
}

impl Slice {
    /// A slice of an n-joint arm from axis specs (`q2=1:179:179`) and joint settings (`q1=-q2/2`).
    pub fn parse(n: usize, axes: &[String], set: &[String]) -> Result<Slice> {
        Slice::parse_named(&numbered(n), axes, set)
    }

    /// A slice of an arm whose joints have these names (q1 first): axes and settings may name
    /// a joint by its name or by `qK` (`panda_joint4=-170:-10:161`, `q1=-panda_joint2/2`).
    pub fn parse_named(names: &[String], axes: &[String], set: &[String]) -> Result<Slice> {
        let n = names.len();
        if axes.is_empty() || axes.len() > MAX_AXES {
            return Err(Error::Slice(format!(
                "{} axes given; a slice has 1 to {MAX_AXES}",
                axes.len()
            )));
        }
        let axes: Vec<Axis> = axes
            .iter()
            .map(|a| Axis::parse_named(a, names))
            .collect::<Result<_>>()?;
        let mut joints = vec![Affine::default(); n];
        for (a, axis) in axes.iter().enumerate() {
            if axes[..a].iter().any(|b| b.joint == axis.joint) {
                return Err(Error::Slice(format!("{} is swept twice", axis.name())));
            }
            joints[axis.joint].gain[a] = 1.0;
        }
        if axes
            .iter()
            .try_fold(1u64, |total, a| total.checked_mul(a.steps as u64))
            .is_none_or(|total| total > 1 << 53)
        {
            return Err(Error::Slice(format!(
                "{} configurations is more than any map can hold (2^53)",
                axes.iter()
                    .map(|a| a.steps.to_string())
                    .collect::<Vec<_>>()
                    .join(" × ")
            )));
        }
        let mut done = vec![false; n];
        for text in set {
            let (name, expr) = text
                .split_once('=')
                .ok_or_else(|| Error::Slice(format!("'{text}': expected qK=expression")))?;
            let j = joint_index(name.trim(), names)?;
            if axes.iter().any(|a| a.joint == j) {
                return Err(Error::Slice(format!(
                    "'{text}': q{} is an axis and cannot also be set",
                    j + 1
                )));
            }
            if done[j] {
                return Err(Error::Slice(format!("'{text}': q{} is set twice", j + 1)));
            }
            done[j] = true;
            joints[j] = expr::parse(expr, &axes, names)
                .map_err(|why| Error::Slice(format!("'{text}': {why}")))?;
        }
        Ok(Slice {
            n,
            axes,
            joints,
            set: set.to_vec(),
        })
    }

    /// The paper's slice (§3): axes q2, q4 with q1 = −q2/2, q3 = −(q2+q4)/2, keeping the tips of
    /// links 2 and 4 on the z axis; `steps` samples per axis over 1…179° (179 is the 1° grid).
    pub fn paper(steps: usize) -> Slice {
        Slice::parse(
            4,
            &[format!("q2=1:179:{steps}"), format!("q4=1:179:{steps}")],
            &["q1=-q2/2".into(), "q3=-(q2+q4)/2".into()],
        )
        .expect("the paper slice is valid")
    }

    /// A named slice: `paper` (needs a 4-joint arm).
    pub fn named(name: &str, n: usize) -> Result<Slice> {
        match name {
            "paper" if n == 4 => Ok(Slice::paper(179)),
            "paper" => Err(Error::Slice(format!(
                "the paper slice needs a 4-link arm, this one has {n}"
            ))),
            _ => Err(Error::Slice(format!(
                "unknown slice '{name}' (known: paper)"
            ))),
        }
    }

    /// Reads a slice file: `axes = ["q2=1:179:179", …]` and optional `set = ["q1=-q2/2", …]`.
    pub fn load(path: &Path, n: usize) -> Result<Slice> {
        Slice::load_named(path, &numbered(n))
    }

    /// [`Slice::load`] for an arm whose joints have these names (q1 first).
    pub fn load_named(path: &Path, names: &[String]) -> Result<Slice> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            axes: Vec<String>,
            #[serde(default)]
            set: Vec<String>,
        }
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let file: File = toml::from_str(&text)
            .map_err(|e| Error::Slice(format!("{}: {}", path.display(), e.message())))?;
        Slice::parse_named(names, &file.axes, &file.set)
            .map_err(|e| Error::Slice(format!("{}: {e}", path.display())))
    }

    /// Replaces the axis of the same joint (to change a named slice's resolution or range).
    pub fn with_axis(mut self, axis: Axis) -> Result<Slice> {
        let a = self
            .axes
            .iter()
            .position(|b| b.joint == axis.joint)
            .ok_or_else(|| Error::Slice(format!("{} is not an axis of this slice", axis.name())))?;
        self.axes[a] = axis;
        Ok(self)
    }

    /// Samples along each axis, in declaration order.
    pub fn dims(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.steps).collect()
    }

    /// Number of configurations.
    pub fn len(&self) -> u64 {
        self.axes.iter().map(|a| a.steps as u64).product()
    }

    /// Whether the slice is empty (never, once parsed).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid index of each axis for a flat (C-order) index.
    pub fn unravel(&self, mut flat: u64) -> [usize; MAX_AXES] {
        let mut idx = [0; MAX_AXES];
        for a in (0..self.axes.len()).rev() {
            let s = self.axes[a].steps as u64;
            idx[a] = (flat % s) as usize;
            flat /= s;
        }
        idx
    }

    /// Axis values (degrees) at a flat index.
    pub fn coords(&self, flat: u64) -> Vec<f64> {
        let idx = self.unravel(flat);
        self.axes
            .iter()
            .enumerate()
            .map(|(a, axis)| axis.value(idx[a]))
            .collect()
    }

    /// Joint positions as the user gives them (degrees, or metres for prismatic joints) at a
    /// flat index.
    pub fn user_config(&self, flat: u64) -> Vec<f64> {
        let mut q = vec![0.0; self.joints.len()];
        self.user_config_into(flat, &mut q);
        q
    }

    /// [`Slice::user_config`] into `q` (one entry per joint), allocating nothing.
    pub fn user_config_into(&self, flat: u64, q: &mut [f64]) {
        let idx = self.unravel(flat);
        let mut u = [0.0; MAX_AXES];
        for (a, axis) in self.axes.iter().enumerate() {
            u[a] = axis.value(idx[a]);
        }
        let u = &u[..self.axes.len()];
        for (value, j) in q.iter_mut().zip(&self.joints) {
            *value = j.constant + u.iter().zip(&j.gain).map(|(x, k)| x * k).sum::<f64>();
        }
    }

    /// Joint angles (radians) at a flat index, for arms of revolute joints.
    pub fn config(&self, flat: u64) -> Vec<f64> {
        self.user_config(flat)
            .into_iter()
            .map(f64::to_radians)
            .collect()
    }
}

/// Linear expressions of the axes: numbers, axis names, + − * / and parentheses, where * and /
/// need a constant on one side.
mod expr {
    use super::{Affine, Axis, MAX_AXES, joint_index};

    struct Parser<'a> {
        s: &'a [u8],
        pos: usize,
        axes: &'a [Axis],
        names: &'a [String],
    }

    pub(super) fn parse(text: &str, axes: &[Axis], names: &[String]) -> Result<Affine, String> {
        let mut p = Parser {
            s: text.as_bytes(),
            pos: 0,
            axes,
            names,
        };
        let v = p.sum()?;
        p.skip();
        if p.pos != p.s.len() {
            return Err(format!(
                "unexpected '{}' at position {}",
                &text[p.pos..],
                p.pos + 1
            ));
        }
        if !v.constant.is_finite() || v.gain.iter().any(|g| !g.is_finite()) {
            return Err("the expression is not finite".into());
        }
        Ok(v)
    }

    fn is_const(a: &Affine) -> bool {
        a.gain.iter().all(|&g| g == 0.0)
    }

    fn scale(a: Affine, k: f64) -> Affine {
        Affine {
            constant: a.constant * k,
            gain: a.gain.map(|g| g * k),
        }
    }

    fn add(a: Affine, b: Affine, sign: f64) -> Affine {
        let mut gain = [0.0; MAX_AXES];
        for i in 0..MAX_AXES {
            gain[i] = a.gain[i] + sign * b.gain[i];
        }
        Affine {
            constant: a.constant + sign * b.constant,
            gain,
        }
    }

    impl Parser<'_> {
        fn skip(&mut self) {
            while self.pos < self.s.len() && self.s[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
        }

        fn peek(&mut self) -> Option<u8> {
            self.skip();
            self.s.get(self.pos).copied()
        }

        fn sum(&mut self) -> Result<Affine, String> {
            let mut v = self.product()?;
            while let Some(op @ (b'+' | b'-')) = self.peek() {
                self.pos += 1;
                let w = self.product()?;
                v = add(v, w, if op == b'+' { 1.0 } else { -1.0 });
            }
            Ok(v)
        }

        fn product(&mut self) -> Result<Affine, String> {
            let mut v = self.unary()?;
            while let Some(op @ (b'*' | b'/')) = self.peek() {
                self.pos += 1;
                let w = self.unary()?;
                v = if op == b'*' {
                    if is_const(&w) {
                        scale(v, w.constant)
                    } else if is_const(&v) {
                        scale(w, v.constant)
                    } else {
                        return Err("a product of two axes is not linear".into());
                    }
                } else if !is_const(&w) {
                    return Err("dividing by an axis is not linear".into());
                } else if w.constant == 0.0 {
                    return Err("division by zero".into());
                } else {
                    scale(v, 1.0 / w.constant)
                };
            }
            Ok(v)
        }

        fn unary(&mut self) -> Result<Affine, String> {
            match self.peek() {
                Some(b'-') => {
                    self.pos += 1;
                    Ok(scale(self.unary()?, -1.0))
                }
                Some(b'+') => {
                    self.pos += 1;
                    self.unary()
                }
                _ => self.atom(),
            }
        }

        fn atom(&mut self) -> Result<Affine, String> {
            let start = self.pos;
            match self.peek() {
                Some(b'(') => {
                    self.pos += 1;
                    let v = self.sum()?;
                    if self.peek() != Some(b')') {
                        return Err("missing ')'".into());
                    }
                    self.pos += 1;
                    Ok(v)
                }
                Some(c) if c.is_ascii_digit() || c == b'.' => {
                    while self.pos < self.s.len()
                        && (self.s[self.pos].is_ascii_digit()
                            || matches!(self.s[self.pos], b'.' | b'e' | b'E')
                            || (matches!(self.s[self.pos], b'+' | b'-')
                                && matches!(self.s[self.pos - 1], b'e' | b'E')))
                    {
                        self.pos += 1;
                    }
                    let text = std::str::from_utf8(&self.s[start..self.pos]).expect("ASCII");
                    let x: f64 = text
                        .parse()
                        .map_err(|_| format!("'{text}' is not a number"))?;
                    Ok(Affine {
                        constant: x,
                        gain: [0.0; MAX_AXES],
                    })
                }
                Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                    let first = self.pos;
                    while self.pos < self.s.len()
                        && (self.s[self.pos].is_ascii_alphanumeric() || self.s[self.pos] == b'_')
                    {
                        self.pos += 1;
                    }
                    let name = std::str::from_utf8(&self.s[first..self.pos]).expect("ASCII");
                    if self.peek() == Some(b'(') {
                        return Err(format!("function '{name}' is not linear"));
                    }
                    let j = joint_index(name, self.names).map_err(|e| e.to_string())?;
                    let a = self.axes.iter().position(|x| x.joint == j).ok_or_else(|| {
                        format!("'{name}' is not an axis (expressions use axes only)")
                    })?;
                    let mut gain = [0.0; MAX_AXES];
                    gain[a] = 1.0;
                    Ok(Affine {
                        constant: 0.0,
                        gain,
                    })
                }
                Some(c) => Err(format!("unexpected '{}'", c as char)),
                None => Err("expression ends early".into()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_slice_keeps_tips_of_links_2_and_4_on_the_z_axis() {
        let model = crate::testing::preset("paper");
        let slice = Slice::paper(7);
        assert_eq!(slice.len(), 49);
        for flat in 0..slice.len() {
            let frames = crate::algorithm::Frames::new(&model, &slice.config(flat));
            assert!(
                frames.point(&model, 2).y.abs() < 1e-15 && frames.point(&model, 4).y.abs() < 1e-15
            );
        }
        let q = Slice::paper(179).config(59); // q2 = 1°, q4 = 60°
        let deg: Vec<f64> = q.iter().map(|x| x.to_degrees()).collect();
        for (a, b) in deg.iter().zip([-0.5, 1.0, -30.5, 60.0]) {
            assert!((a - b).abs() < 1e-12, "{deg:?}");
        }
    }

    #[test]
    fn linspace_and_c_order() {
        let a = Axis::parse("q1=0:1:5", 2).unwrap();
        assert_eq!(
            (0..5).map(|k| a.value(k)).collect::<Vec<_>>(),
            [0.0, 0.25, 0.5, 0.75, 1.0]
        );
        let s = Slice::parse(
            3,
            &["q3=0:2:3".into(), "q1=10:20:2".into()],
            &["q2=2*q3+q1/10-1".into()],
        )
        .unwrap();
        assert_eq!(s.dims(), [3, 2]);
        assert_eq!(s.coords(3), [1.0, 20.0]);
        let deg: Vec<f64> = s.config(3).iter().map(|x| x.to_degrees()).collect();
        assert!(
            (deg[0] - 20.0).abs() < 1e-12
                && (deg[1] - 3.0).abs() < 1e-12
                && (deg[2] - 1.0).abs() < 1e-12
        );
    }

    #[test]
    fn joints_are_named_by_number_or_by_their_own_names() {
        let names: Vec<String> = ["shoulder", "elbow_2", "q1", "wrist"]
            .map(String::from)
            .to_vec();
        let by_name = Slice::parse_named(
            &names,
            &["elbow_2=-10:10:3".into(), "wrist=0:90:4".into()],
            &["shoulder=-elbow_2/2 + 2*wrist".into()],
        )
        .unwrap();
        let by_number = Slice::parse(
            4,
            &["q2=-10:10:3".into(), "q4=0:90:4".into()],
            &["q1=-q2/2 + 2*q4".into()],
        )
        .unwrap();
        assert_eq!(by_name.axes, by_number.axes);
        assert_eq!(by_name.joints, by_number.joints);
        // a joint's own name wins over the qK reading: "q1" here is the third joint
        let s = Slice::parse_named(&names, &["q1=0:1:2".into()], &["q2=5".into()]).unwrap();
        assert_eq!(s.axes[0].joint, 2);
        assert_eq!(s.joints[1].constant, 5.0);
        let e = Slice::parse_named(&names, &["knee=0:1:2".into()], &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'knee' is not a joint") && e.contains("shoulder, elbow_2, q1, wrist"),
            "{e}"
        );
        let e = Slice::parse_named(
            &names,
            &["wrist=0:1:2".into()],
            &["shoulder=elbow_2".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("'elbow_2' is not an axis"), "{e}");
    }

    #[test]
    fn bad_slices_are_refused_with_the_reason() {
        let cases: [(&[&str], &[&str], &str); 12] = [
            (&["q5=0:1:2"], &[], "unknown joint 'q5'"),
            (&["q2=0:1:0"], &[], "steps must be ≥ 1"),
            (&["q2=1:1:4"], &[], "from = to"),
            (&["q2=0:1"], &[], "not three fields"),
            (&["q2=a:1:3"], &[], "from 'a'"),
            (&["q2=0:1:3", "q2=0:1:3"], &[], "swept twice"),
            (&["q2=0:1:3"], &["q2=4"], "is an axis"),
            (&["q2=0:1:3"], &["q1=q2*q2"], "not linear"),
            (&["q2=0:1:3"], &["q1=sin(q2)"], "not linear"),
            (&["q2=0:1:3"], &["q1=1/q2"], "not linear"),
            (&["q2=0:1:3"], &["q1=q3"], "not an axis"),
            (&[], &[], "0 axes"),
        ];
        for (axes, set, expected) in cases {
            let axes: Vec<String> = axes.iter().map(|s| s.to_string()).collect();
            let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
            let e = Slice::parse(4, &axes, &set).unwrap_err().to_string();
            assert!(e.contains(expected), "{axes:?} {set:?}: {e}");
        }
    }
}
