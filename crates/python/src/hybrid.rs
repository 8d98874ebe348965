//! Platform and Hard Move for `lanechange.PlatformEnv` / `lanechange.HardMoveEnv`: the Rust ports
//! of `crates/hybrid-envs` behind the Gymnasium classes of `python/lanechange/hybrid.py`.

use hybrid_envs::EnvError;
use hybrid_envs::hard_move::HardMove;
use hybrid_envs::noise::{NormalSource, Recorded, SeededNormal};
use hybrid_envs::platform::{OBS_DIM, PARAMETER_MAX, PARAMETER_MIN, Platform, PlatformAction};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::errors::value_error;

fn env_err(e: EnvError) -> PyErr {
    value_error(e.to_string())
}

/// Platform's normal draws: seeded (the default), or a recording injected draw by draw (the
/// hook the reference replay uses).
enum Noise {
    Seeded(Box<SeededNormal>),
    Recorded(Recorded),
}

impl NormalSource for Noise {
    fn normal(&mut self, mean: f64, std: f64) -> hybrid_envs::Result<f64> {
        match self {
            Self::Seeded(s) => s.normal(mean, std),
            Self::Recorded(r) => r.normal(mean, std),
        }
    }
}

/// What `PlatformCore.step` returns: `(obs, reward, terminal, truncated, substeps)`.
type PlatformStepTuple<'py> = (Bound<'py, PyArray1<f64>>, f64, bool, bool, usize);

/// Platform (Masson et al. 2016, the gym-platform dynamics), as the Rust port runs it.
#[pyclass(module = "lanechange._lanechange", name = "PlatformCore")]
pub struct PlatformCore {
    env: Platform<Noise>,
}

#[pymethods]
impl PlatformCore {
    /// Platform with its draws seeded by `seed`, episodes truncated after `max_steps` actions.
    #[new]
    #[pyo3(signature = (seed = 0, max_steps = None))]
    fn new(seed: u64, max_steps: Option<usize>) -> Self {
        Self {
            env: Platform::with_noise(Noise::Seeded(Box::new(SeededNormal::new(seed))))
                .with_max_steps(max_steps),
        }
    }

    /// Starts an episode; `seed` reseeds the draws, `recorded` switches them to injected draws
    /// ([`inject_noise`](Self::inject_noise)).
    #[pyo3(signature = (seed = None, recorded = false))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        recorded: bool,
    ) -> Bound<'py, PyArray1<f64>> {
        if recorded {
            *self.env.noise_mut() = Noise::Recorded(Recorded::default());
        } else if let Some(s) = seed {
            *self.env.noise_mut() = Noise::Seeded(Box::new(SeededNormal::new(s)));
        }
        PyArray1::from_slice(py, &self.env.restart())
    }

    /// Appends draws to a recorded source: the next normal draws of the dynamics, in order.
    fn inject_noise(&mut self, draws: Vec<f64>) -> PyResult<()> {
        match self.env.noise_mut() {
            Noise::Recorded(r) => {
                r.extend(draws);
                Ok(())
            }
            Noise::Seeded(_) => Err(value_error(
                "inject_noise needs an episode started with recorded noise \
                 (reset(options={'recorded_noise': True}))",
            )),
        }
    }

    /// Applies action `k` (0 run, 1 hop, 2 leap) with parameter `param`: `(obs, reward,
    /// terminal, truncated, substeps)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        k: usize,
        param: f64,
    ) -> PyResult<PlatformStepTuple<'py>> {
        let action = PlatformAction::from_index(k).map_err(env_err)?;
        let s = self.env.step(action, param).map_err(env_err)?;
        Ok((
            PyArray1::from_slice(py, &s.obs),
            s.reward,
            s.terminal,
            s.truncated,
            s.substeps,
        ))
    }

    /// Observation width.
    #[staticmethod]
    fn obs_dim() -> usize {
        OBS_DIM
    }

    /// `(low, high)` of each action's parameter.
    #[staticmethod]
    fn parameter_bounds() -> (Vec<f64>, Vec<f64>) {
        (PARAMETER_MIN.to_vec(), PARAMETER_MAX.to_vec())
    }
}

/// Hard Move (HyAR, ICLR 2022) with `n` actuators, as the Rust port runs it.
#[pyclass(module = "lanechange._lanechange", name = "HardMoveCore")]
pub struct HardMoveCore {
    env: HardMove,
}

#[pymethods]
impl HardMoveCore {
    /// Hard Move with `n` actuators (`2^n` actions), resets drawn from `seed`.
    #[new]
    #[pyo3(signature = (n = 4, seed = 0))]
    fn new(n: usize, seed: u64) -> PyResult<Self> {
        Ok(Self {
            env: HardMove::new(n, seed).map_err(env_err)?,
        })
    }

    /// Starts an episode at drawn positions (`seed` reseeds the draws first), or at `agent` and
    /// `target` when both are given.
    #[pyo3(signature = (seed = None, agent = None, target = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        agent: Option<[f64; 2]>,
        target: Option<[f64; 2]>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let obs = match (agent, target) {
            (Some(a), Some(t)) => {
                if a.iter().chain(&t).any(|x| !x.is_finite()) {
                    return Err(value_error("agent and target must be finite"));
                }
                self.env.reset_to(a, t)
            }
            (None, None) => self.env.reset(seed),
            _ => return Err(value_error("give both agent and target, or neither")),
        };
        Ok(PyArray1::from_slice(py, &obs))
    }

    /// Applies pattern `k` with parameter `param`: `(obs, reward, success, truncated)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        k: usize,
        param: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, bool)> {
        let s = self.env.step(k, param).map_err(env_err)?;
        Ok((
            PyArray1::from_slice(py, &s.obs),
            s.reward,
            s.success,
            s.truncated,
        ))
    }

    /// Number of discrete actions, `2^n`.
    #[getter]
    fn num_actions(&self) -> usize {
        self.env.num_actions()
    }

    /// The agent's position.
    #[getter]
    fn agent_pos(&self) -> [f64; 2] {
        self.env.agent_pos()
    }

    /// The agent's velocity.
    #[getter]
    fn agent_vel(&self) -> [f64; 2] {
        self.env.agent_vel()
    }

    /// The target's position.
    #[getter]
    fn target_pos(&self) -> [f64; 2] {
        self.env.target_pos()
    }
}
