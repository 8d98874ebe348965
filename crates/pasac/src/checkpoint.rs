//! Saving and loading a whole [`Agent`] in one file.
//!
//! Layout (format version 1), all integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `PASAC\0CK` |
//! | 4 | format version (`u32`) |
//! | 8 | header length `H` (`u64`) |
//! | 8 | networks length `N` (`u64`) |
//! | 8 | optimiser length `P` (`u64`, 0 when absent) |
//! | `H` | JSON header: crate version, config, observation width, action space, seed, counters, temperature |
//! | `N` | burn record (burnpack) of [`Networks`](crate::nets::Networks): actor, the Q ensemble, V, target V, averaged actor if any |
//! | `P` | Adam moments, `f32`, actor then critic then value, each tensor's first then second moment |
//! | 8 | FNV-1a 64 checksum of everything before it |
//!
//! Writes go to a temporary file in the same directory, which is synced and then renamed over
//! the destination, so a crash never leaves a half-written checkpoint under the real name.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};
use serde::{Deserialize, Serialize};

use crate::agent::Agent;
use crate::config::PasacConfig;
use crate::error::CheckpointError;
use crate::nets::Networks;
use crate::space::HybridActionSpace;

/// The eight bytes every checkpoint starts with.
pub const MAGIC: [u8; 8] = *b"PASAC\0CK";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const FIXED: usize = 8 + 4 + 8 + 8 + 8;

#[derive(Serialize, Deserialize)]
struct Header {
    crate_version: String,
    config: PasacConfig,
    obs_dim: usize,
    action_space: HybridActionSpace,
    seed: u64,
    env_steps: u64,
    updates: u64,
    log_alpha: f32,
    alpha_moments: (f32, f32, u64),
    adam_steps: [u64; 3],
    /// log of the discrete weights' own temperature and its Adam moments, only when
    /// `config.alpha_discrete` is set (absent in files written before the field existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    alpha_discrete: Option<(f32, (f32, f32, u64))>,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn read_u64(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

impl Agent {
    /// Writes the whole agent to `path` in one file: configuration, action space, all networks
    /// (actor, the Q ensemble, V and target V), Adam moments, temperature and counters. The
    /// replay buffer is not saved. The write is atomic (temporary file, sync, rename).
    ///
    /// # Errors
    /// [`CheckpointError::Io`] when the file cannot be written.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), CheckpointError> {
        let path = path.as_ref();
        crate::state::write_atomic(path, &self.to_checkpoint_bytes()?)
    }

    /// The checkpoint [`save`](Self::save) writes, as bytes.
    ///
    /// # Errors
    /// [`CheckpointError::Corrupt`] if burn cannot serialise the networks.
    pub fn to_checkpoint_bytes(&self) -> Result<Vec<u8>, CheckpointError> {
        let header = Header {
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            config: self.config.clone(),
            obs_dim: self.obs_dim,
            action_space: self.space.clone(),
            seed: self.seed,
            env_steps: self.env_steps,
            updates: self.updates,
            log_alpha: self.log_alpha,
            alpha_moments: self.alpha_moments,
            adam_steps: [
                self.adam_actor.steps(),
                self.adam_critic.steps(),
                self.adam_value.steps(),
            ],
            alpha_discrete: self
                .config
                .alpha_discrete
                .map(|_| (self.log_alpha_discrete, self.alpha_discrete_moments)),
        };
        let header = serde_json::to_vec(&header).expect("header serialises");
        let nets = self
            .nets
            .clone()
            .into_record()
            .into_bytes()
            .map_err(|e| CheckpointError::Corrupt(format!("serialising networks: {e}")))?;
        let mut opt = Vec::new();
        for adam in [&self.adam_actor, &self.adam_critic, &self.adam_value] {
            for x in adam.export_moments() {
                opt.extend_from_slice(&x.to_le_bytes());
            }
        }
        let mut out = Vec::with_capacity(FIXED + header.len() + nets.len() + opt.len() + 8);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u64).to_le_bytes());
        out.extend_from_slice(&(nets.len() as u64).to_le_bytes());
        out.extend_from_slice(&(opt.len() as u64).to_le_bytes());
        out.extend_from_slice(&header);
        out.extend_from_slice(&nets);
        out.extend_from_slice(&opt);
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Reads an agent written by [`save`](Self::save), placing it on `device`. Training can go on
    /// from it (its replay buffer starts empty and its random streams restart from the stored
    /// seed mixed with the stored counters).
    ///
    /// # Errors
    /// [`CheckpointError`]: `Io` when unreadable, `BadMagic` / `UnsupportedVersion` /
    /// `Corrupt` for files that are not intact version-1 checkpoints, `Invalid` when the stored
    /// configuration or space does not validate, `Mismatch` when the stored networks do not fit
    /// the stored description.
    pub fn load(path: impl AsRef<Path>, device: Device) -> Result<Agent, CheckpointError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(io_err(path))?;
        Self::from_checkpoint_bytes(&bytes, device)
    }

    /// [`load`](Self::load), then checks that the agent fits the caller's environment.
    ///
    /// # Errors
    /// As [`load`](Self::load), and [`CheckpointError::Mismatch`] when the observation width or
    /// the action space differ from the ones given.
    pub fn load_checked(
        path: impl AsRef<Path>,
        device: Device,
        obs_dim: usize,
        action_space: &HybridActionSpace,
    ) -> Result<Agent, CheckpointError> {
        let agent = Self::load(path, device)?;
        if agent.obs_dim != obs_dim {
            return Err(CheckpointError::Mismatch(format!(
                "observation width {} in the file, {obs_dim} expected",
                agent.obs_dim
            )));
        }
        if &agent.space != action_space {
            return Err(CheckpointError::Mismatch(format!(
                "action space {:?} in the file, {action_space:?} expected",
                agent.space
            )));
        }
        Ok(agent)
    }

    /// [`load`](Self::load) from bytes in memory.
    ///
    /// # Errors
    /// As [`load`](Self::load), without `Io`.
    pub fn from_checkpoint_bytes(bytes: &[u8], device: Device) -> Result<Agent, CheckpointError> {
        if bytes.len() < 8 || bytes[..8] != MAGIC {
            return Err(CheckpointError::BadMagic);
        }
        if bytes.len() < FIXED + 8 {
            return Err(CheckpointError::Corrupt("truncated header".into()));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(CheckpointError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let (h, n, p) = (
            read_u64(bytes, 12),
            read_u64(bytes, 20),
            read_u64(bytes, 28),
        );
        let total = (FIXED as u64)
            .checked_add(h)
            .and_then(|x| x.checked_add(n))
            .and_then(|x| x.checked_add(p))
            .and_then(|x| x.checked_add(8));
        if total != Some(bytes.len() as u64) {
            return Err(CheckpointError::Corrupt(format!(
                "section lengths {h} + {n} + {p} do not fit a file of {} bytes",
                bytes.len()
            )));
        }
        let body = bytes.len() - 8;
        if fnv1a(&bytes[..body]) != read_u64(bytes, body) {
            return Err(CheckpointError::Corrupt("checksum mismatch".into()));
        }
        let (h, n) = (h as usize, n as usize);
        let header: Header = serde_json::from_slice(&bytes[FIXED..FIXED + h])
            .map_err(|e| CheckpointError::Corrupt(format!("header: {e}")))?;
        header
            .config
            .validate()
            .map_err(|e| CheckpointError::Invalid(e.to_string()))?;
        header
            .action_space
            .validate()
            .map_err(|e| CheckpointError::Invalid(e.to_string()))?;
        // Bound what the header asks for by what the file holds before allocating anything:
        // every network parameter is at least 4 bytes of the networks section.
        let act_dim = header.action_space.actor_output_dim();
        let critic_act_dim =
            crate::critic_view::critic_action_dim(header.config.critic_input, &header.action_space);
        let actor_dim =
            crate::actor_heads::actor_dim(header.config.param_heads, &header.action_space);
        Networks::param_count(&crate::nets::NetworkSizes {
            obs_dim: header.obs_dim,
            actor_dim,
            critic_act_dim,
            hidden: &header.config.hidden,
            critics: header.config.critics,
            actor_average: header.config.actor_average_tau.is_some(),
        })
        .filter(|&c| c.checked_mul(4).is_some_and(|bytes| bytes <= n))
        .ok_or_else(|| {
            CheckpointError::Invalid(format!(
                "the header describes networks (obs_dim {}, actor output {act_dim} from \
                     {actor_dim} raw outputs, critic action input {critic_act_dim}, hidden {:?}) \
                     larger than the {n} bytes the file holds for them",
                header.obs_dim, header.config.hidden
            ))
        })?;
        if let Some((la, _)) = header.alpha_discrete
            && !la.is_finite()
        {
            return Err(CheckpointError::Invalid(format!(
                "log alpha of the discrete weights is not finite ({la})"
            )));
        }
        if !header.log_alpha.is_finite() {
            return Err(CheckpointError::Invalid(format!(
                "log alpha is not finite ({})",
                header.log_alpha
            )));
        }
        let mut agent = Agent::new(
            header.config,
            header.obs_dim,
            header.action_space,
            device,
            header.seed,
        )
        .map_err(|e| CheckpointError::Invalid(e.to_string()))?;
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(
            bytes[FIXED + h..FIXED + h + n].to_vec(),
        ))
        .map_err(|e| CheckpointError::Corrupt(format!("networks: {e}")))?;
        let nets = agent.nets.clone().try_load_record(record).map_err(|e| {
            CheckpointError::Mismatch(format!("networks do not fit the stored config: {e}"))
        })?;
        if let Some(name) = nets.first_non_finite() {
            return Err(CheckpointError::Invalid(format!(
                "the {name} network holds a non-finite weight"
            )));
        }
        agent.nets = nets;
        let opt = &bytes[FIXED + h + n..body];
        if !opt.len().is_multiple_of(4) {
            return Err(CheckpointError::Corrupt(
                "optimiser section not f32-aligned".into(),
            ));
        }
        let floats: Vec<f32> = opt
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect();
        if floats.iter().any(|x| !x.is_finite()) {
            return Err(CheckpointError::Invalid(
                "the optimiser section holds a non-finite moment".into(),
            ));
        }
        agent.restore_training_state(
            &floats,
            header.adam_steps,
            header.env_steps,
            header.updates,
            header.log_alpha,
            header.alpha_moments,
        )?;
        if let Some((la, m)) = header.alpha_discrete {
            agent.log_alpha_discrete = la;
            agent.alpha_discrete_moments = m;
        }
        Ok(agent)
    }
}
