//! The PASAC rows of a comparison: each row is a name ([`ControllerId`]) and the checkpoints
//! (one per training seed) evaluated under it. `compare --checkpoint NAME=GLOB` adds one; without
//! `--checkpoint`, every default row whose checkpoints exist is evaluated.

use std::path::{Path, PathBuf};

use crate::error::{Result, invalid};
use crate::keys::ControllerId;

/// One PASAC row: its name and its checkpoints, in path order.
#[derive(Debug, Clone, PartialEq)]
pub struct PasacRow {
    /// The row's name.
    pub id: ControllerId,
    /// One checkpoint per training seed.
    pub checkpoints: Vec<PathBuf>,
}

/// The default rows, relative to the directory `root` (the repository): `pasac` from
/// `checkpoints/seed*/final.pasac` (Table 2's runs) and `pasac-tuned` from
/// `checkpoints/tuned-r25/seed*/final.pasac` (issue 27's round 25: the learner correcting the
/// MPC's acceleration, the final checkpoints of seeds 2501-2505; round 2's row, the default
/// before it, is `pasac-tuned-r2=checkpoints/tuned-r2/seed*/selected.pasac`).
pub const DEFAULT_ROWS: [(&str, &str); 2] = [
    ("pasac", "checkpoints/seed*/final.pasac"),
    ("pasac-tuned", "checkpoints/tuned-r25/seed*/final.pasac"),
];

/// The default rows ([`DEFAULT_ROWS`]) under `root` (`""`: the current directory, paths kept
/// relative) whose patterns match at least one file.
pub fn default_rows(root: &Path) -> Result<Vec<PasacRow>> {
    let mut rows = Vec::new();
    for (name, pattern) in DEFAULT_ROWS {
        let checkpoints = glob(&root.join(pattern))?;
        if !checkpoints.is_empty() {
            rows.push(PasacRow {
                id: ControllerId::pasac(name)?,
                checkpoints,
            });
        }
    }
    Ok(rows)
}

/// Rows from `--checkpoint` arguments: `NAME=GLOB` (a row of its own) or a plain path or glob
/// (the `pasac` row). Arguments naming the same row add to it. A pattern that matches no file
/// is an error naming it. A matched `.toml` file is an ensemble's manifest
/// ([`crate::ensemble`]), one seed of the row like a checkpoint.
pub fn parse_rows(args: &[String]) -> Result<Vec<PasacRow>> {
    let mut rows: Vec<PasacRow> = Vec::new();
    for arg in args {
        let (id, pattern) = match arg.split_once('=') {
            Some((name, pattern)) => (ControllerId::pasac(name)?, pattern),
            None => (ControllerId::PASAC, arg.as_str()),
        };
        let found = glob(Path::new(pattern))?;
        if found.is_empty() {
            return Err(invalid(
                "checkpoint",
                format!("`{pattern}` matches no file (row {id})"),
            ));
        }
        match rows.iter_mut().find(|r| r.id == id) {
            Some(r) => r.checkpoints.extend(found),
            None => rows.push(PasacRow {
                id,
                checkpoints: found,
            }),
        }
    }
    rows.sort_by_key(|r| r.id);
    Ok(rows)
}

/// The files matching `pattern`, sorted: `*` matches any run of characters and `?` one
/// character within a path component; components without either are taken as they are.
pub fn glob(pattern: &Path) -> Result<Vec<PathBuf>> {
    let mut found = vec![PathBuf::new()];
    for comp in pattern.components() {
        let part = comp.as_os_str().to_string_lossy();
        if !part.contains(['*', '?']) {
            for p in &mut found {
                p.push(comp);
            }
            continue;
        }
        let mut next = Vec::new();
        for dir in &found {
            let read = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir.as_path()
            };
            let Ok(entries) = std::fs::read_dir(read) else {
                continue;
            };
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if wildcard(&part, &name) {
                    next.push(dir.join(&name));
                }
            }
        }
        found = next;
    }
    let mut files: Vec<PathBuf> = found.into_iter().filter(|p| p.is_file()).collect();
    files.sort();
    Ok(files)
}

/// Whether `name` matches `pattern` (`*` any run, `?` one character).
fn wildcard(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Classic two-pointer match with backtracking to the last `*`.
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wildcards_match_within_a_component() {
        assert!(wildcard("seed*", "seed12"));
        assert!(wildcard("seed*", "seed"));
        assert!(wildcard("s?ed*x", "seedabx"));
        assert!(!wildcard("seed*", "tuned"));
        assert!(!wildcard("seed?", "seed12"));
        assert!(wildcard("*.pasac", "final.pasac"));
        assert!(!wildcard("*.pasac", "final.pasac.tmp"));
    }

    #[test]
    fn rows_are_named_grouped_and_checked() {
        let root = std::env::temp_dir().join(format!("lanechange-rows-{}", std::process::id()));
        let dir = root.join("checkpoints");
        for s in ["seed1", "seed2", "tuned-r2/seed1", "tuned-r25/seed2501"] {
            std::fs::create_dir_all(dir.join(s)).unwrap();
            std::fs::write(dir.join(s).join("final.pasac"), b"x").unwrap();
        }
        // Round 2's chosen checkpoint is no longer a default row's.
        std::fs::write(dir.join("tuned-r2/seed1/selected.pasac"), b"x").unwrap();
        let d = dir.display();
        let rows = parse_rows(&[
            format!("pasac-x={d}/seed1/final.pasac"),
            format!("{d}/seed*/final.pasac"),
        ])
        .unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].id, ControllerId::PASAC);
        assert_eq!(rows[0].checkpoints.len(), 2);
        assert_eq!(rows[1].id.name(), "pasac-x");
        assert_eq!(rows[1].checkpoints, [dir.join("seed1/final.pasac")]);
        let e = parse_rows(&[format!("pasac-y={d}/none*/final.pasac")])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("matches no file") && e.contains("pasac-y"),
            "{e}"
        );
        let e = parse_rows(&[format!("Tuned={d}/seed1/final.pasac")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`Tuned`"), "{e}");
        let defaults = default_rows(&root).unwrap();
        let names: Vec<&str> = defaults.iter().map(|r| r.id.name()).collect();
        assert_eq!(names, ["pasac", "pasac-tuned"]);
        assert_eq!(
            defaults[1].checkpoints,
            [dir.join("tuned-r25/seed2501/final.pasac")]
        );
        std::fs::remove_dir_all(&root).unwrap();
    }
}
