//! Per-seed training states for `hybrid_bench --resume`: a killed run redoes only the unfinished
//! seeds' remainder, bit for bit.
//!
//! Each seed keeps `<out>/resume/seed<k>/`: its newest two training states
//! (`train_state_<step>.pstate`, the agent with its replay and streams, and a [`SeedState`]) and,
//! once it has finished, `result.json`. States are written at episode boundaries, where the
//! training environment is described by its stream as it stood before the reset that began the
//! episode in progress.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use lanechange::pasac::{self, Environment, HybridAction, StepOutcome, UpdateStats};
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

use crate::{BenchEnv, CurvePoint, SeedResult};

/// The folder of seed `seed`'s states and result.
pub fn seed_dir(out: &Path, seed: u64) -> PathBuf {
    out.join("resume").join(format!("seed{seed}"))
}

/// What the training loop of one seed carries besides the agent.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeedState {
    /// Episodes finished.
    pub episodes: u64,
    /// The learning curve so far.
    pub curve: Vec<CurvePoint>,
    /// Sum and count of the training returns since the last curve point.
    pub return_sum: f64,
    pub returns: u64,
    /// The last update's statistics.
    pub last_update: Option<UpdateStats>,
    /// The training environment's stream before the reset that began the next episode.
    pub train_stream: ChaCha12Rng,
    /// The evaluation environment's stream.
    pub eval_stream: ChaCha12Rng,
    /// Wall time spent on the seed so far, s.
    pub wall_s: f64,
}

/// A finished seed's `result.json`: its result and its wall time.
#[derive(Serialize, Deserialize)]
struct Finished {
    result: SeedResult,
    wall_s: f64,
}

/// The finished seed's result, if `--resume` finds one.
pub fn finished(out: &Path, seed: u64) -> Result<Option<SeedResult>, String> {
    let path = seed_dir(out, seed).join("result.json");
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str::<Finished>(&text)
            .map(|f| {
                let mut r = f.result;
                r.wall_s = f.wall_s;
                Some(r)
            })
            .map_err(|e| format!("{}: {e}", path.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// Records a finished seed's result.
pub fn record_finished(out: &Path, result: &SeedResult) -> Result<(), String> {
    let dir = seed_dir(out, result.seed);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join("result.json");
    let json = serde_json::to_string(&Finished {
        result: result.clone(),
        wall_s: result.wall_s,
    })
    .map_err(|e| e.to_string())?;
    pasac::state::write_atomic(&path, json.as_bytes()).map_err(|e| e.to_string())
}

/// The training environment, remembering its stream before each reset.
pub struct Snapshotting<E> {
    pub inner: E,
    pub before_reset: Rc<RefCell<Option<ChaCha12Rng>>>,
}

impl<E: BenchEnv> Environment for Snapshotting<E> {
    type Error = E::Error;

    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), Self::Error> {
        *self.before_reset.borrow_mut() = Some(self.inner.stream());
        self.inner.reset(seed, obs)
    }

    fn step(
        &mut self,
        action: &HybridAction,
        next_obs: &mut [f32],
    ) -> Result<StepOutcome, Self::Error> {
        self.inner.step(action, next_obs)
    }
}
