//! Stopping a long run cleanly on Ctrl-C (SIGINT), SIGTERM or SIGHUP.
//!
//! The command line installs [`install`] for `map`, `merge`, `paper`, `bench` and `simulate`; the
//! signal only sets a flag, and the work polls it with [`check`] where it can stop without
//! leaving anything half written: as each map tile reaches its sink (so every backend stops after
//! the tile it is computing; tiles in flight are dropped), between simulation samples, between
//! `paper`'s figures and `bench`'s runs. The error [`Error::Interrupted`] then unwinds through the
//! writers, whose drops remove every temporary file, and `drmap` prints `Error: interrupted` and
//! exits with code 130. A second signal exits at once (130), without that clean-up.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Marks the run as interrupted, as the signal handler does. Returns whether it already was.
pub fn request() -> bool {
    INTERRUPTED.swap(true, Ordering::SeqCst)
}

/// Whether an interrupt was requested.
pub fn requested() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// `Err(Error::Interrupted)` once an interrupt was requested.
pub fn check() -> Result<()> {
    if requested() {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}

/// Installs the handler of SIGINT, SIGTERM and SIGHUP: the first sets the flag, the second exits
/// with code 130 at once.
pub fn install() -> Result<()> {
    ctrlc::set_handler(|| {
        if request() {
            std::process::exit(130);
        }
    })
    .map_err(|e| Error::Argument(format!("cannot install the signal handler: {e}")))
}
