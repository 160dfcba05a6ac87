//! The one error type of the library.

use std::path::PathBuf;

/// Everything that can go wrong in drmap, each variant naming what is wrong and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A robot description (TOML) is invalid: which file, which link (if any), which field.
    #[error("{source_name}: {location}: {message}")]
    Robot {
        /// The file (or preset name) the description came from.
        source_name: String,
        /// `link 2 field 'mass'`, `field 'gravity'`, or `document`.
        location: String,
        /// What was expected.
        message: String,
    },
    /// A URDF file is invalid: which file, where (line, joint or link), what is wrong.
    #[error("{file}: {location}: {message}")]
    Urdf {
        /// The file.
        file: String,
        /// `line 12: joint 'elbow'`, `--tip`, ….
        location: String,
        /// What was expected.
        message: String,
    },
    /// An MJCF file is invalid or holds what drmap does not read: which file (the included one
    /// where it is), where (line, element), what is wrong.
    #[error("{file}: {location}: {message}")]
    Mjcf {
        /// The file.
        file: String,
        /// `line 12: body 'elbow'`, `--tip`, ….
        location: String,
        /// What was expected.
        message: String,
    },
    /// An arm model that drmap cannot analyse (too few or too many joints, singular inertia).
    #[error("{0}")]
    Model(String),
    /// A preset name that does not exist.
    #[error("unknown preset '{name}' (known: {known})")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The presets that exist, comma-separated.
        known: String,
    },
    /// A slice (axes, fixed joints, linear expressions) is invalid.
    #[error("slice: {0}")]
    Slice(String),
    /// A CSV input is invalid: which file, which line, what is wrong.
    #[error("{path}: {message}")]
    Csv {
        /// The CSV file.
        path: String,
        /// What is wrong (line and column included).
        message: String,
    },
    /// A command-line argument is invalid.
    #[error("{0}")]
    Argument(String),
    /// No GPU adapter could be found or none matches the request.
    #[error("no compatible GPU adapter: {0}")]
    NoAdapter(String),
    /// The GPU device could not be created, was lost, or ran out of memory.
    #[error("GPU device: {0}")]
    Device(String),
    /// The map's results disagree with the reference beyond the accuracy contract.
    #[error("accuracy check failed: {0}")]
    Accuracy(String),
    /// A simulation that cannot go on (the state diverged).
    #[error("simulation: {0}")]
    Simulation(String),
    /// Sharded map parts that cannot be merged.
    #[error("merge: {0}")]
    Merge(String),
    /// The run was stopped by a signal (Ctrl-C, SIGTERM); see [`crate::interrupt`].
    #[error("interrupted")]
    Interrupted,
    /// An I/O error on a named path. The message already names the underlying error, so it is
    /// not also reported as this error's source (which would print it twice in a chain).
    #[error("{}: {error}", shown(path))]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }
}

/// A path as errors name it: `-` is standard output.
fn shown(path: &std::path::Path) -> String {
    if path == std::path::Path::new("-") {
        "standard output (-)".to_string()
    } else {
        path.display().to_string()
    }
}

/// drmap's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
