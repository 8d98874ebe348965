//! Real SUMO as a second [`crate::Backend`], over TraCI (cargo feature `sumo`).
//!
//! [`SumoBackend::launch`] writes the scenario of a [`crate::SimConfig`] (one straight edge,
//! the traffic and ego vehicle types, the `probability` flow) into a temporary directory, starts
//! SUMO as a child process on a free loopback port and connects to it. SUMO is killed (and
//! reaped) when the backend is dropped, also on an error or a panic in the caller.
//!
//! Install SUMO 1.28 with `scripts/install-sumo.sh` (a Python venv `.venv-sumo` with the
//! `eclipse-sumo` wheel). [`SumoOptions::default`] finds the binary: the `SUMO_BINARY` environment
//! variable, else `<repo>/.venv-sumo/bin/sumo`, else `sumo` on `PATH`.
//!
//! What differs from the embedded simulator, by design:
//! - the traffic changes lanes with SUMO's LC2013, not MOBIL;
//! - SUMO has no cap on vehicles waiting at the entrance ([`crate::FlowConfig::max_pending`]);
//! - the inflow draws from SUMO's random streams, so the same seed gives other traffic than the
//!   embedded simulator (but the same traffic on every run of SUMO).
//!
//! ```no_run
//! use traffic_sim::sumo::{SumoBackend, SumoOptions};
//! use traffic_sim::{EgoEpisode, ScenarioConfig, SimConfig};
//!
//! let backend = SumoBackend::launch(SimConfig::default(), &SumoOptions::default(), 7)?;
//! let mut ep = EgoEpisode::with_backend(backend, ScenarioConfig::default(), 7)?;
//! let status = ep.step(1.0, None)?;
//! # Ok::<(), traffic_sim::SimError>(())
//! ```

mod backend;
pub mod files;
pub mod traci;

use std::path::{Path, PathBuf};
use std::time::Duration;

pub use backend::SumoBackend;

use crate::error::{Result, SimError};

/// The command that installs SUMO, named by [`SimError::SumoNotFound`].
pub const INSTALL_HINT: &str = "run scripts/install-sumo.sh (pip installs eclipse-sumo==1.28.0 into .venv-sumo), \
     or set SUMO_BINARY to a sumo 1.28 binary";

/// Where the install script puts the venv, relative to this crate at compile time.
const REPO_VENV_SUMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../.venv-sumo/bin/sumo");

/// How to start and talk to SUMO.
#[derive(Debug, Clone, PartialEq)]
pub struct SumoOptions {
    /// The `sumo` binary; `None` looks it up as [`SumoOptions::find_binary`] does.
    pub binary: Option<PathBuf>,
    /// How long to wait for SUMO to accept the TraCI connection.
    pub connect_timeout: Duration,
    /// How long to wait for any TraCI reply before [`SimError::Timeout`].
    pub read_timeout: Duration,
    /// Extra SUMO arguments, appended to the generated ones (and kept on every `load`).
    pub extra_args: Vec<String>,
}

impl Default for SumoOptions {
    fn default() -> Self {
        Self {
            binary: None,
            connect_timeout: Duration::from_secs(30),
            read_timeout: Duration::from_secs(60),
            extra_args: Vec::new(),
        }
    }
}

fn is_file(p: &Path) -> bool {
    p.is_file()
}

fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| is_file(p))
}

impl SumoOptions {
    /// The SUMO binary: [`SumoOptions::binary`] if set, else `SUMO_BINARY` (which must then
    /// exist), else `<repo>/.venv-sumo/bin/sumo`, else `sumo` on `PATH`;
    /// [`SimError::SumoNotFound`] (naming `scripts/install-sumo.sh`) when none exists.
    pub fn find_binary(&self) -> Result<PathBuf> {
        let mut tried = Vec::new();
        if let Some(b) = &self.binary {
            if is_file(b) {
                return Ok(b.clone());
            }
            tried.push(format!("SumoOptions::binary {}", b.display()));
        } else {
            if let Some(env) = std::env::var_os("SUMO_BINARY") {
                // An explicit choice that does not exist is an error, not a reason to run
                // another SUMO than the one asked for.
                let p = PathBuf::from(env);
                if is_file(&p) {
                    return Ok(p);
                }
                return Err(SimError::SumoNotFound {
                    hint: format!("SUMO_BINARY={} is not a file; {INSTALL_HINT}", p.display()),
                });
            }
            let venv = PathBuf::from(REPO_VENV_SUMO);
            if is_file(&venv) {
                return Ok(venv);
            }
            tried.push(venv.display().to_string());
            if let Some(p) = on_path("sumo") {
                return Ok(p);
            }
            tried.push("`sumo` on PATH".into());
        }
        Err(SimError::SumoNotFound {
            hint: format!("looked at {}; {INSTALL_HINT}", tried.join(", ")),
        })
    }
}

/// The executable to run and the `SUMO_HOME` to give it. The eclipse-sumo wheel's `bin/sumo` is a
/// Python launcher that runs the real binary as its own child, which killing the launcher would
/// orphan; it is replaced by the real binary inside the wheel (`site-packages/sumo/bin/sumo`), with
/// `SUMO_HOME` set to the wheel's `sumo` package as the launcher would.
fn resolve_binary(found: &Path) -> (PathBuf, Option<PathBuf>) {
    let is_script = std::fs::read(found)
        .map(|b| b.starts_with(b"#!"))
        .unwrap_or(false);
    if is_script {
        let venv = found.parent().and_then(Path::parent);
        if let Some(lib) = venv.map(|v| v.join("lib"))
            && let Ok(entries) = std::fs::read_dir(&lib)
        {
            for e in entries.flatten() {
                let home = e.path().join("site-packages").join("sumo");
                let bin = home.join("bin").join("sumo");
                if is_file(&bin) {
                    return (bin, Some(home));
                }
            }
        }
        return (found.to_path_buf(), None);
    }
    // A binary at <SUMO_HOME>/bin/sumo.
    let home = found
        .parent()
        .and_then(Path::parent)
        .filter(|h| h.join("data").is_dir())
        .map(Path::to_path_buf);
    (found.to_path_buf(), home)
}
