//! The controllers from Python: TLACC (one controller per row of a batch, since it remembers its
//! last lane change), PASAC (deterministic) and an ensemble of PASAC checkpoints. All read the
//! float64 state vector of `info["state"]` and return the hybrid action.

use std::path::Path;

use lanechange_eval::controllers::{Controller, PasacController, TlaccController};
use lanechange_eval::ensemble::{Combine, EnsembleController, EnsembleManifest};
use lanechange_eval::env::{Action, EnvConfig, Observation};
use lanechange_eval::train::TrainConfig;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};

use crate::config::read_env_config;
use crate::core::{STATE_DIM, observation_from_state};
use crate::errors::{to_py, value_error};

fn state_row(s: &[f64], row: Option<usize>) -> PyResult<Observation> {
    observation_from_state(s).map_err(|e| match row {
        Some(i) => value_error(format!("row {i}: {e}")),
        None => value_error(e),
    })
}

/// The single action as Python sees it: `(k, array([accel]))`.
fn single<'py>(py: Python<'py>, a: Action) -> PyResult<Bound<'py, PyTuple>> {
    (
        i64::from(a.change_lane),
        PyArray1::from_slice(py, &[a.accel]),
    )
        .into_pyobject(py)
}

/// A batch of actions: `(k (N,) int64, accel (N, 1) float64)`.
fn batch<'py>(py: Python<'py>, acts: &[Action]) -> PyResult<Bound<'py, PyTuple>> {
    let k: Vec<i64> = acts.iter().map(|a| i64::from(a.change_lane)).collect();
    let a: Vec<f64> = acts.iter().map(|a| a.accel).collect();
    let n = acts.len();
    let a = Array2::from_shape_vec((n, 1), a).map_err(|e| value_error(e.to_string()))?;
    (k.into_pyarray(py), a.into_pyarray(py)).into_pyobject(py)
}

fn rows<'a>(states: &'a numpy::ndarray::ArrayView2<'a, f64>) -> PyResult<Vec<Observation>> {
    if states.ncols() != STATE_DIM {
        return Err(value_error(format!(
            "states have shape (N, {STATE_DIM}), got (N, {})",
            states.ncols()
        )));
    }
    states
        .rows()
        .into_iter()
        .enumerate()
        .map(|(i, r)| state_row(&r.to_vec(), Some(i)))
        .collect()
}

/// TLACC (the Rust side of `lanechange.TlaccPolicy`).
#[pyclass(module = "lanechange._lanechange", name = "TlaccCore")]
pub struct TlaccCore {
    cfg: EnvConfig,
    json: String,
    single: TlaccController,
    batch: Vec<TlaccController>,
}

#[pymethods]
impl TlaccCore {
    /// TLACC for the environment config `config_json`.
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg = read_env_config(Some(config_json), None, None)?;
        Ok(Self {
            single: TlaccController::new(&cfg).map_err(to_py)?,
            json: serde_json::to_string(&cfg).map_err(|e| value_error(e.to_string()))?,
            cfg,
            batch: Vec::new(),
        })
    }

    /// Forgets the last lane change (call at the start of every episode).
    fn reset(&mut self) {
        self.single.reset();
    }

    /// The action for one state vector.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        state: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let obs = state_row(&state.as_array().to_vec(), None)?;
        let a = self.single.act(&obs).map_err(to_py)?;
        single(py, a)
    }

    /// The actions for a batch of state vectors; rows with `episode_start` set start afresh.
    #[pyo3(signature = (states, episode_start = None))]
    fn act_batch<'py>(
        &mut self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
        episode_start: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let view = states.as_array();
        let obs = rows(&view)?;
        let n = obs.len();
        if let Some(m) = &episode_start
            && m.len()? != n
        {
            return Err(value_error(format!(
                "episode_start has {} rows for {n} states",
                m.len()?
            )));
        }
        if self.batch.len() != n {
            self.batch = (0..n)
                .map(|_| TlaccController::new(&self.cfg))
                .collect::<lanechange_eval::Result<_>>()
                .map_err(to_py)?;
        }
        let starts: Option<Vec<bool>> = episode_start.map(|m| m.as_array().to_vec());
        let ctrls = &mut self.batch;
        let acts = py
            .detach(|| {
                ctrls
                    .iter_mut()
                    .zip(obs.iter())
                    .enumerate()
                    .map(|(i, (c, o))| {
                        if starts.as_ref().is_some_and(|s| s[i]) {
                            c.reset();
                        }
                        c.act(o)
                    })
                    .collect::<lanechange_eval::Result<Vec<Action>>>()
            })
            .map_err(to_py)?;
        batch(py, &acts)
    }

    /// The config as JSON.
    #[getter]
    fn config_json(&self) -> String {
        self.json.clone()
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let args = (slf.borrow().json.clone(),).into_pyobject(slf.py())?;
        Ok((slf.get_type().into_any(), args))
    }
}

/// A trained PASAC policy (the Rust side of `lanechange.PasacPolicy`).
#[pyclass(module = "lanechange._lanechange", name = "PasacCore")]
pub struct PasacCore {
    ctrl: PasacController,
    bytes: Vec<u8>,
    json: String,
    /// The `train_config.json` the checkpoint was trained with, as JSON ("" without one): what
    /// only the learner sees (its action reading, its hold after a lane change) travels in it.
    learner_json: String,
}

/// A policy from checkpoint bytes and the `train_config.json` it was trained with (as JSON, ""
/// without one) in the environment `cfg`, fed as `compare` feeds it
/// ([`PasacController::load`]): with a learner config, its own observation reading, action
/// reading, hold and steps per decision; without one, `cfg`'s observation reading.
fn pasac_controller(
    bytes: &[u8],
    cfg: &EnvConfig,
    learner_json: &str,
) -> PyResult<PasacController> {
    #[allow(deprecated)]
    let device = pasac::Device::ndarray();
    let agent = pasac::Agent::from_checkpoint_bytes(bytes, device).map_err(|e| to_py(e.into()))?;
    let ctrl = PasacController::from_agent(agent, cfg).map_err(to_py)?;
    if learner_json.is_empty() {
        return Ok(ctrl);
    }
    let learner: TrainConfig = serde_json::from_str(learner_json)
        .map_err(|e| value_error(format!("train_config.json: {e}")))?;
    Ok(ctrl.with_learner(&learner))
}

/// The `train_config.json` beside the checkpoint at `path`, as JSON ("" without one).
fn learner_json_beside(path: &Path) -> PyResult<String> {
    match lanechange_eval::train::trained_config(path).map_err(to_py)? {
        Some(l) => serde_json::to_string(&l).map_err(|e| value_error(e.to_string())),
        None => Ok(String::new()),
    }
}

fn read_bytes(path: &Path) -> PyResult<Vec<u8>> {
    std::fs::read(path)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display())))
}

/// The actions of `ctrl`, a policy that keeps no state within an episode, for a batch of state
/// vectors, decided one after another with the GIL released.
fn act_rows<'py, C: Controller + Send>(
    py: Python<'py>,
    ctrl: &mut C,
    states: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    let view = states.as_array();
    let obs = rows(&view)?;
    let acts = py
        .detach(|| {
            obs.iter()
                .map(|o| ctrl.act(o))
                .collect::<lanechange_eval::Result<Vec<_>>>()
        })
        .map_err(to_py)?;
    batch(py, &acts)
}

/// The error of `act_batch` on a policy that keeps state within an episode.
fn stateful_batch_error() -> PyErr {
    value_error(
        "this policy holds after a lane change, holds each decision over several \
         steps or corrects the MPC (train_config.json's change_hold_s, decision_steps, \
         action = mpc_residual), so it keeps state per episode: act on each \
         environment with its own policy, calling reset() at every episode start",
    )
}

impl PasacCore {
    fn from_parts(bytes: Vec<u8>, json: &str, learner_json: &str) -> PyResult<Self> {
        let cfg = read_env_config(Some(json), None, None)?;
        let ctrl = pasac_controller(&bytes, &cfg, learner_json)?;
        Ok(Self {
            ctrl,
            bytes,
            json: serde_json::to_string(&cfg).map_err(|e| value_error(e.to_string()))?,
            learner_json: learner_json.to_string(),
        })
    }
}

#[pymethods]
impl PasacCore {
    /// Loads the checkpoint at `path` for the environment config `config_json`, fed as the
    /// `train_config.json` beside it says (its action reading and hold), if there is one.
    #[staticmethod]
    fn load(path: &str, config_json: &str) -> PyResult<Self> {
        let bytes = read_bytes(Path::new(path))?;
        let learner_json = learner_json_beside(Path::new(path))?;
        Self::from_parts(bytes, config_json, &learner_json)
    }

    /// Rebuilds a policy from checkpoint bytes and its learner config (what pickling stores).
    #[staticmethod]
    #[pyo3(signature = (data, config_json, learner_json = ""))]
    fn from_bytes(data: &[u8], config_json: &str, learner_json: &str) -> PyResult<Self> {
        Self::from_parts(data.to_vec(), config_json, learner_json)
    }

    /// Forgets the episode (the hold after a lane change, when the policy has one).
    fn reset(&mut self) {
        self.ctrl.reset();
    }

    /// The learner config the policy was trained with, as JSON ("" without one).
    #[getter]
    fn learner_json(&self) -> String {
        self.learner_json.clone()
    }

    /// The deterministic action for one state vector.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        state: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let obs = state_row(&state.as_array().to_vec(), None)?;
        let a = self.ctrl.act(&obs).map_err(to_py)?;
        single(py, a)
    }

    /// The deterministic actions for a batch of state vectors.
    fn act_batch<'py>(
        &mut self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        if self.ctrl.is_stateful() {
            return Err(stateful_batch_error());
        }
        act_rows(py, &mut self.ctrl, states)
    }

    /// The checkpoint's bytes.
    fn checkpoint_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.bytes)
    }

    /// The config as JSON.
    #[getter]
    fn config_json(&self) -> String {
        self.json.clone()
    }
}

/// Several PASAC checkpoints acting as one (the Rust side of `lanechange.EnsemblePolicy`): an
/// ensemble manifest, as `compare --checkpoint NAME=FILE.toml` reads it
/// ([`lanechange_eval::ensemble`]).
#[pyclass(module = "lanechange._lanechange", name = "EnsembleCore")]
pub struct EnsembleCore {
    ctrl: EnsembleController,
    /// Each member's checkpoint bytes and learner config (what pickling stores).
    members: Vec<(Vec<u8>, String)>,
    combine: Combine,
    json: String,
    stateful: bool,
}

impl EnsembleCore {
    fn from_members(
        members: Vec<(Vec<u8>, String)>,
        cfg: &EnvConfig,
        combine: Combine,
    ) -> PyResult<Self> {
        let ctrls = members
            .iter()
            .map(|(bytes, learner)| pasac_controller(bytes, cfg, learner))
            .collect::<PyResult<Vec<_>>>()?;
        let stateful = ctrls.iter().any(PasacController::is_stateful);
        Ok(Self {
            ctrl: EnsembleController::new(ctrls, combine).map_err(to_py)?,
            members,
            combine,
            json: serde_json::to_string(cfg).map_err(|e| value_error(e.to_string()))?,
            stateful,
        })
    }
}

fn combine_name(c: Combine) -> &'static str {
    match c {
        Combine::Median => "median",
        Combine::Mean => "mean",
    }
}

#[pymethods]
impl EnsembleCore {
    /// Loads the manifest at `path` and its members, each fed as the `train_config.json` beside
    /// it says, in the environment `config_json` (without it, the first member's training
    /// environment, or the default without a `train_config.json`).
    #[staticmethod]
    #[pyo3(signature = (path, config_json = None))]
    fn load(path: &str, config_json: Option<&str>) -> PyResult<Self> {
        let manifest = EnsembleManifest::read(Path::new(path)).map_err(to_py)?;
        let members = manifest
            .members
            .iter()
            .map(|m| Ok((read_bytes(m)?, learner_json_beside(m)?)))
            .collect::<PyResult<Vec<_>>>()?;
        let cfg = match config_json {
            Some(j) => read_env_config(Some(j), None, None)?,
            None => {
                match lanechange_eval::train::trained_config(&manifest.members[0]).map_err(to_py)? {
                    Some(learner) => {
                        learner.env.validate().map_err(to_py)?;
                        learner.env
                    }
                    None => read_env_config(None, None, None)?,
                }
            }
        };
        Self::from_members(members, &cfg, manifest.accel)
    }

    /// Rebuilds an ensemble from its members' `(checkpoint bytes, learner config JSON)`, the
    /// environment config and `"median"` or `"mean"` (what pickling stores).
    #[staticmethod]
    fn from_parts(
        members: Vec<(Vec<u8>, String)>,
        config_json: &str,
        combine: &str,
    ) -> PyResult<Self> {
        let cfg = read_env_config(Some(config_json), None, None)?;
        let combine = match combine {
            "median" => Combine::Median,
            "mean" => Combine::Mean,
            other => {
                return Err(value_error(format!(
                    "combine must be \"median\" or \"mean\", got {other:?}"
                )));
            }
        };
        Self::from_members(members, &cfg, combine)
    }

    /// Forgets the episode (every member's hold and decision in progress).
    fn reset(&mut self) {
        self.ctrl.reset();
    }

    /// The ensemble's deterministic action for one state vector.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        state: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let obs = state_row(&state.as_array().to_vec(), None)?;
        let a = self.ctrl.act(&obs).map_err(to_py)?;
        single(py, a)
    }

    /// The ensemble's deterministic actions for a batch of state vectors (members that keep no
    /// state within an episode only).
    fn act_batch<'py>(
        &mut self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        if self.stateful {
            return Err(stateful_batch_error());
        }
        act_rows(py, &mut self.ctrl, states)
    }

    /// Each member's `(checkpoint bytes, learner config JSON)`.
    fn member_parts<'py>(&self, py: Python<'py>) -> Vec<(Bound<'py, PyBytes>, String)> {
        self.members
            .iter()
            .map(|(b, l)| (PyBytes::new(py, b), l.clone()))
            .collect()
    }

    /// The number of members.
    fn __len__(&self) -> usize {
        self.members.len()
    }

    /// How the members' accelerations are combined: `"median"` or `"mean"`.
    #[getter]
    fn combine(&self) -> &'static str {
        combine_name(self.combine)
    }

    /// The config as JSON.
    #[getter]
    fn config_json(&self) -> String {
        self.json.clone()
    }
}
