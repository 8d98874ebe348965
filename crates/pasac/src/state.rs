//! Training states: everything a run needs to continue bit for bit after it was stopped or
//! killed.
//!
//! A [`.pasac` checkpoint](crate::checkpoint) keeps the networks, the Adam moments, the
//! temperatures and the counters, which is enough to act or to fine-tune. A training state adds
//! what a checkpoint leaves out: the replay buffer's contents and cursor, every random stream
//! (acting, updating, replay sampling) and the n-step queue, plus the trainer's own bytes (its
//! episode counter, its log, its environments' streams), which this crate stores without
//! reading.
//!
//! Layout (state format version 1), all integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `PASAC\0ST` |
//! | 4 | state format version (`u32`) |
//! | 8 | checkpoint length `C`, 8: header length `H`, 8: replay length `R`, 8: trainer length `T` |
//! | `C` | the agent's `.pasac` checkpoint bytes ([`Agent::to_checkpoint_bytes`]) |
//! | `H` | JSON header: the random streams, the replay buffer's shape and cursor, the n-step queue |
//! | `R` | the replay buffer's storage (see [`ReplayBuffer`](crate::ReplayBuffer)) |
//! | `T` | the trainer's bytes |
//! | 4 | CRC-32 of everything before it |
//!
//! [`StateDir`] keeps a folder's states: each is written atomically (temporary file, sync,
//! rename) as `train_state_<step>.pstate`, the newest two are kept, and loading falls back from
//! a corrupt or truncated newest state to the one before.
//!
//! ```
//! use pasac::{Agent, Bound, Device, HybridActionSpace, PasacConfig, state::StateDir};
//! let space = HybridActionSpace::new(2, vec![Bound::new(-1.0, 1.0)], vec![])?;
//! let cfg = PasacConfig { hidden: vec![8], batch_size: 4, buffer_size: 16, ..Default::default() };
//! #[allow(deprecated)]
//! let agent = Agent::new(cfg, 3, space, Device::ndarray(), 7)?;
//! let dir = std::env::temp_dir().join(format!("pasac-state-doc-{}", std::process::id()));
//! let states = StateDir::new(&dir);
//! states.write(0, &agent, b"my trainer's counters")?;
//! #[allow(deprecated)]
//! let loaded = states.load_latest(Device::ndarray())?.expect("one state");
//! assert_eq!(loaded.step, 0);
//! assert_eq!(loaded.state.extra, b"my trainer's counters");
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};

use burn::tensor::Device;
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

use crate::agent::Agent;
use crate::error::CheckpointError;
use crate::replay::{ReplayBuffer, ReplayShape};

/// The eight bytes every training state starts with.
pub const STATE_MAGIC: [u8; 8] = *b"PASAC\0ST";
/// The state format version this build writes and reads.
pub const STATE_FORMAT_VERSION: u32 = 1;
const FIXED: usize = 8 + 4 + 4 * 8;
const FILE_PREFIX: &str = "train_state_";
const FILE_SUFFIX: &str = ".pstate";

/// An agent with everything it needs to go on training, and the trainer's own bytes.
pub struct TrainingState {
    /// The agent, its replay buffer and random streams included.
    pub agent: Agent,
    /// What the trainer stored beside it ([`encode`]'s `extra`).
    pub extra: Vec<u8>,
}

#[derive(Serialize, Deserialize)]
struct Header {
    act_rng: ChaCha12Rng,
    update_rng: ChaCha12Rng,
    replay: ReplayShape,
    /// The n-step queue: `(obs, encoded action, reward)`, oldest first.
    pending: Vec<(Vec<f32>, Vec<f32>, f32)>,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn read_u64(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(w)
}

/// The training state of `agent` with the trainer's `extra` bytes, as one byte string.
///
/// # Errors
/// [`CheckpointError::Corrupt`] if the networks or the header cannot be serialised.
pub fn encode(agent: &Agent, extra: &[u8]) -> Result<Vec<u8>, CheckpointError> {
    let checkpoint = agent.to_checkpoint_bytes()?;
    let header = Header {
        act_rng: agent.act_rng.clone(),
        update_rng: agent.update_rng.clone(),
        replay: agent.buffer.shape(),
        pending: agent.pending.iter().cloned().collect(),
    };
    let header = serde_json::to_vec(&header)
        .map_err(|e| CheckpointError::Corrupt(format!("state header: {e}")))?;
    let replay_len = agent.buffer.contents_len();
    let mut out =
        Vec::with_capacity(FIXED + checkpoint.len() + header.len() + replay_len + extra.len() + 4);
    out.extend_from_slice(&STATE_MAGIC);
    out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
    for len in [checkpoint.len(), header.len(), replay_len, extra.len()] {
        out.extend_from_slice(&(len as u64).to_le_bytes());
    }
    out.extend_from_slice(&checkpoint);
    out.extend_from_slice(&header);
    agent.buffer.write_contents(&mut out);
    out.extend_from_slice(extra);
    let sum = crc32fast::hash(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    Ok(out)
}

/// Reads a state written by [`encode`], placing the agent on `device`.
///
/// # Errors
/// [`CheckpointError`]: `BadMagic` for bytes that are not a training state,
/// `UnsupportedVersion` for another state format version, `Corrupt` for a truncated state or a
/// checksum mismatch, and the checkpoint's own errors for the agent inside.
pub fn decode(bytes: &[u8], device: Device) -> Result<TrainingState, CheckpointError> {
    if bytes.len() < 8 || bytes[..8] != STATE_MAGIC {
        return Err(CheckpointError::BadMagic);
    }
    if bytes.len() < FIXED + 4 {
        return Err(CheckpointError::Corrupt("truncated training state".into()));
    }
    let mut v = [0u8; 4];
    v.copy_from_slice(&bytes[8..12]);
    let version = u32::from_le_bytes(v);
    if version != STATE_FORMAT_VERSION {
        return Err(CheckpointError::UnsupportedVersion {
            found: version,
            supported: STATE_FORMAT_VERSION,
        });
    }
    let lens = [12, 20, 28, 36].map(|at| read_u64(bytes, at));
    let total = lens
        .iter()
        .try_fold(FIXED as u64 + 4, |acc, &l| acc.checked_add(l));
    if total != Some(bytes.len() as u64) {
        return Err(CheckpointError::Corrupt(format!(
            "training state sections {lens:?} do not fit a file of {} bytes",
            bytes.len()
        )));
    }
    let body = bytes.len() - 4;
    v.copy_from_slice(&bytes[body..]);
    if crc32fast::hash(&bytes[..body]) != u32::from_le_bytes(v) {
        return Err(CheckpointError::Corrupt(
            "training state checksum mismatch".into(),
        ));
    }
    let [c, h, r, _] = lens.map(|l| l as usize);
    let (checkpoint, rest) = bytes[FIXED..body].split_at(c);
    let (header, rest) = rest.split_at(h);
    let (replay, extra) = rest.split_at(r);
    let mut agent = Agent::from_checkpoint_bytes(checkpoint, device)?;
    let header: Header = serde_json::from_slice(header)
        .map_err(|e| CheckpointError::Corrupt(format!("training state header: {e}")))?;
    let (obs_dim, act_dim) = (agent.obs_dim, agent.act_dim);
    if header.replay.obs_dim != obs_dim || header.replay.act_dim != act_dim {
        return Err(CheckpointError::Mismatch(format!(
            "the replay buffer holds {} + {} wide transitions, the agent's are {obs_dim} + {act_dim}",
            header.replay.obs_dim, header.replay.act_dim
        )));
    }
    if header
        .pending
        .iter()
        .any(|(o, a, _)| o.len() != obs_dim || a.len() != act_dim)
    {
        return Err(CheckpointError::Mismatch(
            "the n-step queue holds a step of the wrong width".into(),
        ));
    }
    agent.buffer = ReplayBuffer::from_contents(header.replay, replay)?;
    agent.act_rng = header.act_rng;
    agent.update_rng = header.update_rng;
    agent.pending = header.pending.into();
    Ok(TrainingState {
        agent,
        extra: extra.to_vec(),
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, synced, then
/// renamed over `path`.
///
/// # Errors
/// [`CheckpointError::Io`] naming `path` when any step fails (the temporary file is removed).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "state".into());
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    };
    if let Err(e) = write() {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(path)(e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path)(e)
    })
}

/// A state [`StateDir::load_latest`] found.
pub struct Loaded {
    /// The agent and the trainer's bytes.
    pub state: TrainingState,
    /// The environment step the state was written at (from its file name).
    pub step: u64,
    /// The file it came from.
    pub path: PathBuf,
    /// Newer states that could not be read, and why (a corrupt or truncated file).
    pub skipped: Vec<(PathBuf, CheckpointError)>,
}

/// A folder of training states, `train_state_<step>.pstate`, of which the newest two are kept.
#[derive(Debug, Clone)]
pub struct StateDir {
    dir: PathBuf,
}

impl StateDir {
    /// The states in `dir` (the folder is created by the first [`write`](Self::write)).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the state of step `step` goes.
    pub fn path_for(&self, step: u64) -> PathBuf {
        self.dir
            .join(format!("{FILE_PREFIX}{step:012}{FILE_SUFFIX}"))
    }

    /// Writes the state of `agent` at `step` with the trainer's `extra` bytes, then removes all
    /// but the newest two states. Returns the file written.
    ///
    /// # Errors
    /// [`CheckpointError::Io`] when the folder or the file cannot be written.
    pub fn write(
        &self,
        step: u64,
        agent: &Agent,
        extra: &[u8],
    ) -> Result<PathBuf, CheckpointError> {
        std::fs::create_dir_all(&self.dir).map_err(io_err(&self.dir))?;
        let path = self.path_for(step);
        write_atomic(&path, &encode(agent, extra)?)?;
        for (_, old) in self.list()?.into_iter().skip(2) {
            std::fs::remove_file(&old).map_err(io_err(&old))?;
        }
        Ok(path)
    }

    /// The states present, newest first, as `(step, path)`; none for a missing folder.
    ///
    /// # Errors
    /// [`CheckpointError::Io`] when the folder cannot be listed.
    pub fn list(&self) -> Result<Vec<(u64, PathBuf)>, CheckpointError> {
        let entries = match std::fs::read_dir(&self.dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(io_err(&self.dir)(e)),
        };
        let mut found = Vec::new();
        for entry in entries {
            let entry = entry.map_err(io_err(&self.dir))?;
            let name = entry.file_name();
            let step = name
                .to_str()
                .and_then(|n| n.strip_prefix(FILE_PREFIX))
                .and_then(|n| n.strip_suffix(FILE_SUFFIX))
                .and_then(|n| n.parse::<u64>().ok());
            if let Some(step) = step {
                found.push((step, entry.path()));
            }
        }
        found.sort_by_key(|f| std::cmp::Reverse(f.0));
        Ok(found)
    }

    /// Removes every state in the folder (a run that starts over), and every temporary file a
    /// killed writer left ([`Self::remove_temporaries`]).
    ///
    /// # Errors
    /// [`CheckpointError::Io`] when a state cannot be removed.
    pub fn clear(&self) -> Result<(), CheckpointError> {
        for (_, path) in self.list()? {
            std::fs::remove_file(&path).map_err(io_err(&path))?;
        }
        self.remove_temporaries()
    }

    /// Removes the temporary files of states whose writer was killed before its rename
    /// (`.train_state_<step>.pstate.<pid>.tmp`, [`write_atomic`]): they are never read, and a
    /// resumed run would otherwise keep them for ever. Call it only while no other process
    /// writes states into the folder. A missing folder has none.
    ///
    /// # Errors
    /// [`CheckpointError::Io`] when the folder cannot be listed or a file removed.
    pub fn remove_temporaries(&self) -> Result<(), CheckpointError> {
        let entries = match std::fs::read_dir(&self.dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(io_err(&self.dir)(e)),
        };
        for entry in entries {
            let entry = entry.map_err(io_err(&self.dir))?;
            let name = entry.file_name();
            let stale = name.to_str().is_some_and(|n| {
                n.strip_prefix('.')
                    .is_some_and(|n| n.starts_with(FILE_PREFIX) && n.ends_with(".tmp"))
            });
            if stale {
                let path = entry.path();
                std::fs::remove_file(&path).map_err(io_err(&path))?;
            }
        }
        Ok(())
    }

    /// The newest state that reads back intact, or `None` when the folder holds none. A
    /// corrupt, truncated or unreadable newer state is skipped (and named in
    /// [`Loaded::skipped`]).
    ///
    /// # Errors
    /// [`CheckpointError::UnsupportedVersion`] for a state of another format version (never
    /// skipped: it is not damage), a state's own error for an agent that does not validate, and
    /// the newest state's error when every state present is damaged.
    pub fn load_latest(&self, device: Device) -> Result<Option<Loaded>, CheckpointError> {
        let mut skipped = Vec::new();
        for (step, path) in self.list()? {
            let read = std::fs::read(&path)
                .map_err(io_err(&path))
                .and_then(|bytes| decode(&bytes, device.clone()));
            match read {
                Ok(state) => {
                    return Ok(Some(Loaded {
                        state,
                        step,
                        path,
                        skipped,
                    }));
                }
                Err(
                    e @ (CheckpointError::Corrupt(_)
                    | CheckpointError::BadMagic
                    | CheckpointError::Io { .. }),
                ) => skipped.push((path, e)),
                Err(e) => return Err(e),
            }
        }
        match skipped.into_iter().next() {
            None => Ok(None),
            Some((path, e)) => Err(CheckpointError::Corrupt(format!(
                "no training state in {} reads back intact; the newest, {}: {e}",
                self.dir.display(),
                path.display()
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Bound, HybridActionSpace, PasacConfig, Transition};

    fn agent_with_replay() -> Agent {
        let space = HybridActionSpace::new(2, vec![Bound::new(-1.0, 1.0)], vec![]).unwrap();
        let cfg = PasacConfig {
            hidden: vec![8],
            batch_size: 4,
            buffer_size: 16,
            learning_starts: 4,
            ..Default::default()
        };
        let device = crate::backend::device("default").unwrap();
        let mut agent = Agent::new(cfg, 3, space, device, 11).unwrap();
        let mut obs = [0.1f32, -0.2, 0.3];
        for i in 0..20 {
            let action = agent.act(&obs).unwrap();
            let next = [obs[1], obs[2], i as f32 * 0.01];
            agent
                .observe(Transition {
                    obs: &obs,
                    action: &action,
                    reward: -0.5,
                    next_obs: &next,
                    terminated: false,
                    truncated: i % 7 == 6,
                })
                .unwrap();
            agent.update().unwrap();
            obs = next;
        }
        agent
    }

    #[test]
    fn a_decoded_state_goes_on_exactly_as_the_agent_it_came_from() {
        let mut a = agent_with_replay();
        let device = a.device().clone();
        let mut b = decode(&encode(&a, b"x").unwrap(), device).unwrap().agent;
        let obs = [0.3f32, 0.1, -0.1];
        for _ in 0..5 {
            assert_eq!(a.act(&obs).unwrap(), b.act(&obs).unwrap());
            let (sa, sb) = (a.update().unwrap().unwrap(), b.update().unwrap().unwrap());
            assert_eq!(sa.q_loss.to_bits(), sb.q_loss.to_bits());
        }
        assert_eq!(
            a.to_checkpoint_bytes().unwrap(),
            b.to_checkpoint_bytes().unwrap()
        );
    }

    #[test]
    fn another_version_is_a_typed_error_and_damage_is_corrupt() {
        let a = agent_with_replay();
        let device = a.device().clone();
        let bytes = encode(&a, b"").unwrap();
        let mut other = bytes.clone();
        other[8..12].copy_from_slice(&2u32.to_le_bytes());
        assert!(matches!(
            decode(&other, device.clone()),
            Err(CheckpointError::UnsupportedVersion {
                found: 2,
                supported: 1
            })
        ));
        let truncated = &bytes[..bytes.len() - 10];
        assert!(matches!(
            decode(truncated, device.clone()),
            Err(CheckpointError::Corrupt(_))
        ));
        let mut flipped = bytes;
        let at = flipped.len() - 20;
        flipped[at] ^= 1;
        assert!(matches!(
            decode(&flipped, device),
            Err(CheckpointError::Corrupt(_))
        ));
    }

    #[test]
    fn std_rng_and_chacha12_give_the_same_streams() {
        // The committed checkpoints were trained with rand's StdRng; the states name its
        // generator so that they can serialise it.
        use rand::{Rng, SeedableRng};
        let mut a = rand::rngs::StdRng::seed_from_u64(42);
        let mut b = ChaCha12Rng::seed_from_u64(42);
        for _ in 0..1000 {
            assert_eq!(a.random::<u64>(), b.random::<u64>());
            assert_eq!(a.random_range(0..977usize), b.random_range(0..977usize));
        }
    }
}
