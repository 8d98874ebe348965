//! The controllers from Python: TLACC (one controller per row of a batch, since it remembers its
//! last lane change) and PASAC (stateless, deterministic). Both read the float64 state vector of
//! `info["state"]` and return the hybrid action.

use std::path::Path;

use lanechange_eval::controllers::{Controller, PasacController, TlaccController};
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

impl PasacCore {
    fn from_parts(bytes: Vec<u8>, json: &str, learner_json: &str) -> PyResult<Self> {
        let cfg = read_env_config(Some(json), None, None)?;
        #[allow(deprecated)]
        let device = pasac::Device::ndarray();
        let agent =
            pasac::Agent::from_checkpoint_bytes(&bytes, device).map_err(|e| to_py(e.into()))?;
        let mut ctrl = PasacController::from_agent(agent, &cfg).map_err(to_py)?;
        if !learner_json.is_empty() {
            let learner: TrainConfig = serde_json::from_str(learner_json)
                .map_err(|e| value_error(format!("train_config.json: {e}")))?;
            // The environment config given here keeps its observation reading.
            let mut learner = learner;
            learner.env.obs = cfg.obs;
            ctrl = ctrl.with_learner(&learner);
        }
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
        let bytes = std::fs::read(Path::new(path))
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{path}: {e}")))?;
        let learner = lanechange_eval::train::trained_config(Path::new(path)).map_err(to_py)?;
        let learner_json = match learner {
            Some(l) => serde_json::to_string(&l).map_err(|e| value_error(e.to_string()))?,
            None => String::new(),
        };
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
            return Err(value_error(
                "this policy holds after a lane change, holds each decision over several \
                 steps or corrects the MPC (train_config.json's change_hold_s, decision_steps, \
                 action = mpc_residual), so it keeps state per episode: act on each \
                 environment with its own policy, calling reset() at every episode start",
            ));
        }
        let view = states.as_array();
        let obs = rows(&view)?;
        let ctrl = &mut self.ctrl;
        let acts = py
            .detach(|| {
                obs.iter()
                    .map(|o| ctrl.act(o))
                    .collect::<lanechange_eval::Result<Vec<_>>>()
            })
            .map_err(to_py)?;
        batch(py, &acts)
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
