//! Where `compare` writes, and how: every file goes first to a staging folder inside `--out`
//! and is renamed into place when the run is done, `results.json` last, so a kill mid-write
//! never leaves a torn file and never a `results.json` newer than the files beside it. A run
//! whose settings differ from the `results.json` already in its folder is refused before any
//! work, unless `--overwrite` is given: one run's results never replace another's by accident.

use std::path::{Path, PathBuf};

use serde_json::Value;

/// The staging folder of a run into `out`, and the files to move from it.
pub struct Staging {
    out: PathBuf,
    dir: PathBuf,
}

impl Staging {
    /// Makes `out` and a fresh staging folder in it; fails (naming the folder) when either
    /// cannot be written, before any work.
    pub fn new(out: &Path) -> Result<Self, String> {
        let dir = out.join(format!(".compare-staging.{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(Self {
            out: out.to_path_buf(),
            dir,
        })
    }

    /// The folder the run writes into.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Moves every staged file into `out`, `results.json` last, and removes the staging folder.
    pub fn commit(self) -> Result<(), String> {
        let err = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
        let mut names: Vec<String> = std::fs::read_dir(&self.dir)
            .map_err(|e| err(&self.dir, e))?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .collect();
        // Sorted, with results.json moved to the end: the order is the same on every run.
        names.sort_by_key(|n| (n == "results.json", n.clone()));
        for name in names {
            let (from, to) = (self.dir.join(&name), self.out.join(&name));
            let file = std::fs::File::open(&from).map_err(|e| err(&from, e))?;
            file.sync_all().map_err(|e| err(&from, e))?;
            std::fs::rename(&from, &to).map_err(|e| err(&to, e))?;
        }
        std::fs::remove_dir(&self.dir).map_err(|e| err(&self.dir, e))
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        // A run that failed leaves nothing half-done behind (a committed one removed it).
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// What identifies a run's results, as `results.json`'s `settings` records it, known before the
/// run: the episodes, densities, controllers, traffic backend, safety checks, environment, the
/// first evaluation seed and the checkpoint paths.
pub fn identity(settings: &Value) -> Value {
    let first_seed = settings
        .pointer("/eval_seeds/0/seeds/0")
        .cloned()
        .unwrap_or(Value::Null);
    let checkpoints: Vec<Value> = settings
        .get("checkpoints")
        .and_then(Value::as_array)
        .map(|cs| cs.iter().filter_map(|c| c.get("path").cloned()).collect())
        .unwrap_or_default();
    let pick = |k: &str| settings.get(k).cloned().unwrap_or(Value::Null);
    serde_json::json!({
        "episodes": pick("episodes"),
        "densities": pick("densities"),
        "controllers": pick("controllers"),
        "traffic_backend": pick("traffic_backend"),
        "safety_checks": pick("safety_checks"),
        "env": pick("env"),
        "first_eval_seed": first_seed,
        "checkpoints": checkpoints,
    })
}

/// Errs, naming the settings that differ, when `out/results.json` holds a run whose
/// [`identity`] is not `ours`.
pub fn refuse_other_run(out: &Path, ours: &Value) -> Result<(), String> {
    let path = out.join("results.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let theirs = serde_json::from_str::<Value>(&text)
        .ok()
        .and_then(|v| v.get("settings").map(identity));
    let Some(theirs) = theirs else {
        return Err(format!(
            "{} is not a compare results file; give another --out, or --overwrite",
            path.display()
        ));
    };
    let differ: Vec<String> = ["episodes", "densities", "controllers", "traffic_backend"]
        .into_iter()
        .chain(["safety_checks", "env", "first_eval_seed", "checkpoints"])
        .filter(|k| theirs.get(k) != ours.get(k))
        .map(String::from)
        .collect();
    if differ.is_empty() {
        return Ok(());
    }
    Err(format!(
        "{} holds a run with other settings ({} differ); write this one elsewhere with --out DIR, \
         or replace it with --overwrite",
        path.display(),
        differ.join(", ")
    ))
}
