//! A policy ensemble: several PASAC checkpoints acting as one controller, on the median (or
//! mean) of their commanded accelerations and the majority of their lane decisions.
//!
//! A config's training seeds spread far more than its tuning gains (issue 27, round 19): some
//! seeds dither at the set speed, others do not. An ensemble is one controller built from
//! several members, so the unit of replication becomes the ensemble, and a median over three
//! members leaves out one member's outlying command at every step.
//!
//! An ensemble is a TOML manifest, read wherever a checkpoint is ([`crate::controllers::build`],
//! `compare --checkpoint NAME=FILE.toml`):
//!
//! ```toml
//! # Paths relative to this file's folder.
//! members = ["seed101/final.pasac", "seed102/final.pasac", "seed103/final.pasac"]
//! accel = "median"   # or "mean"
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::controllers::{Controller, PasacController};
use crate::env::{Action, EnvConfig, Observation};
use crate::error::{EvalError, Result, invalid};
use crate::keys::ControllerKind;

/// How an ensemble combines its members' commanded accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// The median (the default): with an odd number of members one member's command; with an
    /// even number the mean of the middle two. Each member's command is monotone in its
    /// action, so the median command is the command of the median action.
    #[default]
    Median,
    /// The mean of the members' commands.
    Mean,
}

/// An ensemble's manifest file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleManifest {
    /// The members' checkpoints, relative to the manifest's folder (or absolute).
    pub members: Vec<PathBuf>,
    /// How the members' accelerations are combined.
    #[serde(default)]
    pub accel: Combine,
}

/// Whether `path` names an ensemble manifest (a `.toml` file) rather than a checkpoint.
pub fn is_manifest(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "toml")
}

impl EnsembleManifest {
    /// Writes the manifest to `path` (atomically); relative members stay relative to its folder.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text =
            toml::to_string(self).map_err(|e| invalid("ensemble manifest", e.to_string()))?;
        pasac::state::write_atomic(path, text.as_bytes())?;
        Ok(())
    }

    /// Reads a manifest; its members' paths are resolved against its folder.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| EvalError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut manifest: Self = toml::from_str(&text).map_err(|e| EvalError::Config {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        if manifest.members.is_empty() {
            return Err(invalid(
                "ensemble members",
                format!("{}: an ensemble needs at least one member", path.display()),
            ));
        }
        let dir = path.parent().unwrap_or(Path::new(""));
        for m in &mut manifest.members {
            if m.is_relative() {
                *m = dir.join(&*m);
            }
        }
        Ok(manifest)
    }
}

/// Several PASAC policies acting as one: each member decides on the same observation, the
/// command is the members' [`Combine`] of their commanded accelerations, and the lane is
/// changed when more than half of them ask for it (an even split keeps the lane).
pub struct EnsembleController {
    members: Vec<PasacController>,
    combine: Combine,
    /// The members' commands at the current step (kept to avoid an allocation a step).
    accels: Vec<f64>,
    last_decided: bool,
}

impl EnsembleController {
    /// Loads the manifest at `path` and every member it names ([`PasacController::load`]).
    pub fn load(path: &Path, env: &EnvConfig) -> Result<Self> {
        let manifest = EnsembleManifest::read(path)?;
        let members = manifest
            .members
            .iter()
            .map(|m| PasacController::load(m, env))
            .collect::<Result<Vec<_>>>()?;
        Self::new(members, manifest.accel)
    }

    /// An ensemble of `members`, which must decide on the same steps (the same
    /// [`PasacController::decision_steps`]).
    pub fn new(members: Vec<PasacController>, combine: Combine) -> Result<Self> {
        let Some(first) = members.first() else {
            return Err(invalid(
                "ensemble members",
                "an ensemble needs at least one member",
            ));
        };
        let steps = first.decision_steps();
        if let Some((i, m)) = members
            .iter()
            .enumerate()
            .find(|(_, m)| m.decision_steps() != steps)
        {
            return Err(invalid(
                "ensemble members",
                format!(
                    "member {i} decides every {} steps, member 0 every {steps}: the members \
                     must decide on the same steps",
                    m.decision_steps()
                ),
            ));
        }
        let accels = Vec::with_capacity(members.len());
        Ok(Self {
            members,
            combine,
            accels,
            last_decided: true,
        })
    }

    /// The number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether the ensemble has no member (never: [`Self::new`] refuses it).
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }
}

/// The median of `xs` (not empty; sorted in place).
fn median(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

impl Controller for EnsembleController {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Pasac
    }
    fn reset(&mut self) {
        for m in &mut self.members {
            m.reset();
        }
    }
    fn act(&mut self, obs: &Observation) -> Result<Action> {
        self.accels.clear();
        let mut votes = 0;
        for m in &mut self.members {
            let a = m.act(obs)?;
            self.accels.push(a.accel);
            votes += usize::from(a.change_lane);
        }
        // Members share their decision steps (checked in `new`), so the first one speaks for all.
        self.last_decided = self.members[0].decided();
        let accel = match self.combine {
            Combine::Median => median(&mut self.accels),
            Combine::Mean => self.accels.iter().sum::<f64>() / self.accels.len() as f64,
        };
        Ok(Action {
            accel,
            change_lane: 2 * votes > self.members.len(),
        })
    }
    fn decided(&self) -> bool {
        self.last_decided
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_is_the_middle_member_or_the_mean_of_the_middle_two() {
        assert_eq!(median(&mut [0.3, -1.2, 0.1]), 0.1);
        assert_eq!(median(&mut [2.0]), 2.0);
        assert_eq!(median(&mut [1.0, -1.0, 0.5, 0.0]), 0.25);
    }

    #[test]
    fn a_manifest_resolves_its_members_against_its_folder_and_refuses_none() {
        let dir = std::env::temp_dir().join(format!("lanechange-ensemble-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("ensemble.toml");
        std::fs::write(&path, "members = [\"a/final.pasac\", \"/abs/b.pasac\"]\n").unwrap();
        let m = EnsembleManifest::read(&path).unwrap();
        assert_eq!(
            m.members,
            vec![dir.join("a/final.pasac"), PathBuf::from("/abs/b.pasac")]
        );
        assert_eq!(m.accel, Combine::Median);
        std::fs::write(&path, "members = []\n").unwrap();
        let err = EnsembleManifest::read(&path).unwrap_err().to_string();
        assert!(err.contains("at least one member"), "{err}");
        std::fs::write(&path, "members = [\"a.pasac\"]\naccel = \"mode\"\n").unwrap();
        let err = EnsembleManifest::read(&path).unwrap_err().to_string();
        assert!(err.contains("ensemble.toml"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(is_manifest(&path) && !is_manifest(Path::new("final.pasac")));
    }
}
