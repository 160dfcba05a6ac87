//! `drmap explore` (docs/explore.md): the maps in a browser. A local HTTP server ([`http`])
//! answers the page's API ([`api`]) with the very computations of `drmap map` and `drmap eval`
//! (`crate::run::explore`); the page, its script and styles are in the binary ([`page`]); a
//! self-contained snapshot of one view needs no server at all ([`snapshot`]). It is a face, like
//! the command line and the Python module, which both start it ([`Explorer::serve`]).

pub mod api;
pub mod http;
pub mod page;
pub mod snapshot;

use crate::error::{Error, Result};
use crate::indices::{IndexOptions, Kind};
use crate::model::{Model, Task};
use crate::run::select::{ArmSpec, BackendChoice, BackendSpec, JobSpec};
use crate::values::Precision;
use std::net::{IpAddr, SocketAddr, TcpListener};

/// The most cells of one map unless told otherwise (`--max-cells`): 2²².
pub const MAX_CELLS: u64 = 1 << 22;
/// The default port (`--port`).
pub const PORT: u16 = 8150;
/// The resolution of a starting view chosen by explore itself.
const START_STEPS: usize = 256;

/// Where the arm comes from: a spec (which can be loaded again with another task) or a model
/// as given (Python's `Arm`, whose task is its own).
#[derive(Debug, Clone)]
pub enum ArmOrigin {
    /// Loaded from this spec; the page may switch its task.
    Spec(ArmSpec),
    /// This model, with its own task only.
    Model(Model),
}

/// How the server is set up (`drmap explore`'s options, Python's keyword arguments).
#[derive(Debug, Clone)]
pub struct ExploreOptions {
    /// The starting view's job: slice (or none: explore chooses one), index, link, and the
    /// index options every map and evaluation uses (scale, weights, rank rule, reach direction,
    /// limits).
    pub job: JobSpec,
    /// The starting backend and precision, and the adapter every GPU map uses.
    pub backend: BackendSpec,
    /// The most cells of one map (larger requests get 413).
    pub max_cells: u64,
}

impl Default for ExploreOptions {
    fn default() -> ExploreOptions {
        ExploreOptions {
            job: JobSpec::default(),
            backend: BackendSpec {
                choice: BackendChoice::Auto,
                precision: Precision::F32,
                adapter: None,
            },
            max_cells: MAX_CELLS,
        }
    }
}

/// One swept joint of the starting view.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StartAxis {
    /// The joint, 0-based.
    pub joint: usize,
    /// First sample (degrees or metres).
    pub from: f64,
    /// Last sample.
    pub to: f64,
    /// Samples.
    pub steps: usize,
}

/// The view the page opens with.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Start {
    /// The two axes, the map's first dimension first (drawn left to right).
    pub axes: Vec<StartAxis>,
    /// For every joint that is not an axis, its setting as `--set` takes it (a number or an
    /// expression of the axes); `None` for the axes.
    pub set: Vec<Option<String>>,
    /// The index (`drmm`, …).
    pub index: String,
    /// Its link, for per-link indices.
    pub link: Option<usize>,
    /// `auto`, `gpu`, `cpu` or `reference`.
    pub backend: String,
    /// `f32` or `f64`.
    pub precision: String,
    /// The hand's task.
    pub task: Task,
}

impl Start {
    /// The view's map as `drmap map` takes it: its axes, settings, index and link, with
    /// `base`'s other options.
    pub fn job_spec(&self, base: &JobSpec) -> JobSpec {
        JobSpec {
            slice: None,
            axes: self
                .axes
                .iter()
                .map(|a| format!("q{}={}:{}:{}", a.joint + 1, a.from, a.to, a.steps))
                .collect(),
            set: self
                .set
                .iter()
                .enumerate()
                .filter_map(|(k, s)| s.as_ref().map(|s| format!("q{}={s}", k + 1)))
                .collect(),
            index: vec![self.index.clone()],
            links: self.link.into_iter().collect(),
            ..base.clone()
        }
    }
}

/// A prepared explorer: the arm, the starting view, the options.
pub struct Explorer {
    origin: ArmOrigin,
    /// The arm with its starting task.
    model: Model,
    /// The same arm under the other task, once asked for.
    other: Option<Model>,
    options: ExploreOptions,
    start: Start,
}

impl Explorer {
    /// Loads the arm and chooses the starting view: the options' slice, which must have two
    /// axes, or (without one) the paper's slice for a 4-link planar arm and, for other arms,
    /// the two joints the starting link's DRMM depends on most, as `drmap atlas` chooses them.
    pub fn new(origin: ArmOrigin, options: ExploreOptions) -> Result<Explorer> {
        let model = match &origin {
            ArmOrigin::Spec(spec) => spec.load()?,
            ArmOrigin::Model(model) => model.clone(),
        };
        let start = start(&model, &options)?;
        Ok(Explorer {
            origin,
            model,
            other: None,
            options,
            start,
        })
    }

    /// The starting view.
    pub fn start(&self) -> &Start {
        &self.start
    }

    /// The arm with its starting task.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The options.
    pub fn options(&self) -> &ExploreOptions {
        &self.options
    }

    /// The tasks the page may choose (a planar arm's and a given model's: its own only).
    pub fn tasks(&self) -> Vec<Task> {
        match &self.origin {
            ArmOrigin::Spec(_) if !self.model.is_planar() => vec![Task::Position, Task::Pose],
            _ => vec![self.model.task],
        }
    }

    /// The arm under `task` (its own where `None`), loaded again the first time it is asked for.
    pub fn model_for(&mut self, task: Option<&str>) -> Result<&Model> {
        let Some(task) = task else {
            return Ok(&self.model);
        };
        let task = Task::parse(task)?;
        if task == self.model.task {
            return Ok(&self.model);
        }
        if !self.tasks().contains(&task) {
            return Err(Error::Argument(format!(
                "--task {}: this arm's task is {} only ({})",
                task_name(task),
                task_name(self.model.task),
                if self.model.is_planar() {
                    "a planar arm holds its hand's position"
                } else {
                    "load the arm with the task wanted"
                }
            )));
        }
        if self.other.as_ref().is_none_or(|m| m.task != task)
            && let ArmOrigin::Spec(spec) = &self.origin
        {
            let spec = ArmSpec {
                task: Some(task_name(task).into()),
                ..spec.clone()
            };
            self.other = Some(spec.load()?);
        }
        Ok(self.other.as_ref().expect("loaded above"))
    }

    /// The index options of every map and evaluation, checked against `model`.
    pub fn index_options(&self, model: &Model) -> Result<IndexOptions> {
        let job = &self.options.job;
        let weights = job.weights.clone();
        crate::run::eval::index_options(job.scale, weights, job.rank, job.hand_axes, model)
    }

    /// Binds `bind:port` (port 0: a free one) and returns the listener and the URL to print.
    pub fn bind(bind: IpAddr, port: u16) -> Result<(TcpListener, String)> {
        let listener = TcpListener::bind(SocketAddr::new(bind, port)).map_err(|e| {
            Error::Argument(format!(
                "cannot listen on {}: {e}{}",
                SocketAddr::new(bind, port),
                if port != 0 {
                    " (give --port 0 for a free port)"
                } else {
                    ""
                }
            ))
        })?;
        let addr = listener
            .local_addr()
            .map_err(|e| Error::Argument(format!("cannot read the listening address: {e}")))?;
        Ok((listener, url_of(addr)))
    }

    /// Serves the page and its API on `listener` until `stop()` (asked every 100 ms or so).
    pub fn serve(self, listener: TcpListener, stop: &dyn Fn() -> bool) -> Result<()> {
        let addr = listener
            .local_addr()
            .map_err(|e| Error::Argument(format!("cannot read the listening address: {e}")))?;
        let mut api = api::Api::new(self, addr);
        http::serve(listener, &mut |request| api.answer(request), stop)
            .map_err(|e| Error::Argument(format!("the server stopped: {e}")))
    }
}

/// The URL of a server listening on `addr` (the loopback address where it listens on all).
pub fn url_of(addr: SocketAddr) -> String {
    let ip = match addr.ip() {
        IpAddr::V4(ip) if ip.is_unspecified() => IpAddr::V4(std::net::Ipv4Addr::LOCALHOST),
        IpAddr::V6(ip) if ip.is_unspecified() => IpAddr::V6(std::net::Ipv6Addr::LOCALHOST),
        ip => ip,
    };
    format!("http://{}/", SocketAddr::new(ip, addr.port()))
}

/// `position` or `pose`.
pub fn task_name(task: Task) -> &'static str {
    match task {
        Task::Position => "position",
        Task::Pose => "pose",
    }
}

/// The starting view of `model` under `options` ([`Explorer::new`]).
fn start(model: &Model, options: &ExploreOptions) -> Result<Start> {
    let job = &options.job;
    let kind = match job.index.as_slice() {
        [one] => Kind::parse(one.trim())?,
        more => {
            return Err(Error::Argument(format!(
                "--index {}: explore shows one index at a time",
                more.join(",")
            )));
        }
    };
    let link = if !kind.per_link() {
        None
    } else {
        match job.links.as_slice() {
            [] => {
                let links = model.ranks().links(kind);
                if links.is_empty() {
                    return Err(Error::Argument(format!(
                        "{}: no link of this arm has it",
                        kind.name()
                    )));
                }
                Some(links[(links.len() - 1) / 2])
            }
            [one] => Some(*one),
            more => {
                return Err(Error::Argument(format!(
                    "--link {more:?}: explore shows one link at a time"
                )));
            }
        }
    };
    let slice = if job.slice.is_some() || !job.axes.is_empty() {
        job.slice(&model.joint_names())?
    } else {
        default_slice(model, link.unwrap_or(1))?
    };
    if slice.axes.len() != 2 {
        return Err(Error::Argument(format!(
            "explore shows maps over two joints; this slice has {} axis(es): give two --axis",
            slice.axes.len()
        )));
    }
    let axes: Vec<StartAxis> = slice
        .axes
        .iter()
        .map(|a| StartAxis {
            joint: a.joint,
            from: a.from,
            to: a.to,
            steps: a.steps,
        })
        .collect();
    // Joints neither swept nor set start at the middle of their range (0 for continuous joints
    // and planar arms): 0 can lie outside a URDF joint's limits, where the map would be all NaN.
    let middle = crate::analysis::atlas::middle(model);
    let mut set: Vec<Option<String>> = middle.iter().map(|m| Some(format!("{m}"))).collect();
    for text in &slice.set {
        let (name, expr) = text
            .split_once('=')
            .ok_or_else(|| Error::Slice(format!("--set '{text}': expected qK=EXPR")))?;
        let k = model.joint_index(name.trim()).ok_or_else(|| {
            Error::Slice(format!("--set '{text}': '{}' is not a joint", name.trim()))
        })?;
        set[k] = Some(expr.trim().to_string());
    }
    for a in &axes {
        set[a.joint] = None;
    }
    let start = Start {
        axes,
        set,
        index: kind.name().into(),
        link,
        backend: BackendChoice::NAMES[options.backend.choice as usize].into(),
        precision: options.backend.precision.name().into(),
        task: model.task,
    };
    // The job must build as given: a bad link or index fails here, before anything is served.
    start.job_spec(job).job(model.clone())?;
    Ok(start)
}

/// The slice explore opens with when none is given: the paper's (q2, q4 over 1…179°, q1 = −q2/2,
/// q3 = −(q2+q4)/2) for a 4-link planar arm; otherwise the two joints `link`'s DRMM depends on
/// most (drmap atlas's choice), over their ranges, the other joints at the middle of theirs.
fn default_slice(model: &Model, link: usize) -> Result<crate::slice::Slice> {
    use crate::analysis::atlas::{choose_pair, middle, pair_slice, sensitivities};
    if model.is_planar() && model.n() == 4 {
        return crate::slice::Slice::named("paper", 4)?
            .with_axis(crate::slice::Axis::parse(
                &format!("q2=1:179:{START_STEPS}"),
                4,
            )?)?
            .with_axis(crate::slice::Axis::parse(
                &format!("q4=1:179:{START_STEPS}"),
                4,
            )?);
    }
    let sens = sensitivities(model, 256, 23)?;
    let pair = sens
        .links
        .iter()
        .find(|s| s.link == link)
        .and_then(|s| choose_pair(model, &s.per_joint))
        .unwrap_or([0, 1]);
    pair_slice(model, pair, &middle(model), START_STEPS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::select::ArmSource;

    fn explorer(arm: &str, job: JobSpec) -> Result<Explorer> {
        Explorer::new(
            ArmOrigin::Spec(ArmSpec::new(ArmSource::Preset(arm.into()))),
            ExploreOptions {
                job,
                ..ExploreOptions::default()
            },
        )
    }

    #[test]
    fn the_paper_arm_opens_on_the_papers_slice() {
        let e = explorer("paper", JobSpec::default()).unwrap();
        let s = e.start();
        assert_eq!(
            s.axes,
            [1, 3].map(|joint| StartAxis {
                joint,
                from: 1.0,
                to: 179.0,
                steps: 256
            })
        );
        assert_eq!(
            s.set,
            [Some("-q2/2".into()), None, Some("-(q2+q4)/2".into()), None]
        );
        assert_eq!((s.index.as_str(), s.link), ("drmm", Some(2)));
        assert_eq!(e.tasks(), [Task::Position]);
    }

    #[test]
    fn a_spatial_arm_opens_on_two_joints_within_its_limits_and_can_change_task() {
        let mut e = explorer("panda", JobSpec::default()).unwrap();
        let s = e.start().clone();
        assert_eq!(s.axes.len(), 2);
        for (k, set) in s.set.iter().enumerate() {
            let joint = &e.model().joints[k];
            match set {
                None => assert!(s.axes.iter().any(|a| a.joint == k)),
                Some(v) => {
                    let v: f64 = v.parse().unwrap();
                    let [lo, hi] = joint.limits.unwrap();
                    assert!((lo..=hi).contains(&joint.from_user(v)), "{k}: {v}");
                }
            }
        }
        assert_eq!(e.model_for(Some("pose")).unwrap().task, Task::Pose);
        assert!(e.model_for(Some("hover")).is_err());
    }

    #[test]
    fn views_explore_cannot_show_are_refused_with_the_reason() {
        let one_axis = JobSpec {
            axes: vec!["q2=1:179:10".into()],
            ..JobSpec::default()
        };
        let e = explorer("paper", one_axis).err().unwrap().to_string();
        assert!(e.contains("two joints"), "{e}");
        let two = JobSpec {
            index: vec!["drmm".into(), "rmm".into()],
            ..JobSpec::default()
        };
        let e = explorer("paper", two).err().unwrap().to_string();
        assert!(e.contains("one index at a time"), "{e}");
        let bad_link = JobSpec {
            links: vec![9],
            ..JobSpec::default()
        };
        assert!(explorer("paper", bad_link).is_err());
    }

    #[test]
    fn urls_name_the_loopback_address() {
        let a: SocketAddr = "0.0.0.0:81".parse().unwrap();
        assert_eq!(url_of(a), "http://127.0.0.1:81/");
        let b: SocketAddr = "[::1]:8150".parse().unwrap();
        assert_eq!(url_of(b), "http://[::1]:8150/");
    }
}
