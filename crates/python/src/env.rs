//! `EnvCore`: one environment behind `lanechange.LaneChangeEnv` (the Gymnasium class is Python,
//! since a Rust class cannot subclass `gymnasium.Env`). `step` returns Gymnasium's 5-tuple built
//! in Rust, so a step costs one call.

use lanechange_eval::env::{Action, EnvConfig, Observation};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::exceptions::PyRuntimeError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySequence, PyTuple};

use crate::config::EnvSettings;
use crate::core::{ActionMode, Exclusive, InfoRow, ObsMode, SeededEnv, raw_obs, state_vector};
use crate::errors::{to_py, value_error};
use lanechange_eval::render::{Layout, Scene, render};

/// One lane-change environment (the Rust side of `lanechange.LaneChangeEnv`).
#[pyclass(module = "lanechange._lanechange", name = "EnvCore")]
pub struct EnvCore {
    inner: Exclusive<SeededEnv>,
    settings: EnvSettings,
    /// The action of the last step, for the frame's lane-change decision and readout.
    last_action: Option<Action>,
}

/// The observation array of `obs` under `mode`.
pub fn obs_array<'py>(
    py: Python<'py>,
    mode: ObsMode,
    cfg: &EnvConfig,
    obs: &Observation,
) -> Bound<'py, PyAny> {
    match mode {
        ObsMode::Normalized => PyArray1::from_slice(py, &obs.normalized(&cfg.obs)).into_any(),
        ObsMode::Raw => PyArray1::from_slice(py, &raw_obs(obs)).into_any(),
    }
}

/// The `info` dict of one environment.
fn info_dict<'py>(
    py: Python<'py>,
    row: &InfoRow,
    obs: &Observation,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "r_lane_change"), row.r_lane_change)?;
    d.set_item(intern!(py, "r_tracking"), row.r_tracking)?;
    d.set_item(intern!(py, "r_jerk"), row.r_jerk)?;
    d.set_item(intern!(py, "r_collision"), row.r_collision)?;
    d.set_item(intern!(py, "lane_changed"), row.lane_changed)?;
    d.set_item(intern!(py, "collision"), row.collision)?;
    d.set_item(intern!(py, "cap_intervened"), row.cap_intervened)?;
    d.set_item(intern!(py, "time"), row.time)?;
    d.set_item(intern!(py, "episode_seed"), row.episode_seed)?;
    d.set_item(
        intern!(py, "state"),
        PyArray1::from_slice(py, &state_vector(obs)),
    )?;
    Ok(d)
}

/// A float from a numpy array of one element (any float dtype), a Python float or a one-element
/// sequence.
fn one_float(x: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    let v = if let Ok(a) = x.extract::<PyReadonlyArray1<f64>>() {
        let s = a
            .as_slice()
            .map_err(|e| value_error(format!("{what}: {e}")))?;
        one(s.iter().copied(), what)?
    } else if let Ok(a) = x.extract::<PyReadonlyArray1<f32>>() {
        let s = a
            .as_slice()
            .map_err(|e| value_error(format!("{what}: {e}")))?;
        one(s.iter().map(|&v| f64::from(v)), what)?
    } else if let Ok(v) = x.extract::<f64>() {
        v
    } else if let Ok(v) = x.extract::<Vec<f64>>() {
        one(v.into_iter(), what)?
    } else {
        return Err(value_error(format!(
            "{what} must be a float array of shape (1,), got {}",
            type_name(x)
        )));
    };
    if !v.is_finite() {
        return Err(value_error(format!("{what} must be finite, got {v}")));
    }
    Ok(v)
}

fn one(mut it: impl ExactSizeIterator<Item = f64>, what: &str) -> PyResult<f64> {
    if it.len() != 1 {
        return Err(value_error(format!(
            "{what} must have shape (1,), got {} elements",
            it.len()
        )));
    }
    Ok(it.next().unwrap_or(f64::NAN))
}

/// An integer from a Python or numpy integer, or an integer array of one element (what SB3's
/// `predict` returns for a single discrete observation). Floats are refused, not truncated.
fn one_int(x: &Bound<'_, PyAny>, what: &str) -> PyResult<i64> {
    if x.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(value_error(format!(
            "{what} must be an integer, got the float {x}"
        )));
    }
    if let Ok(v) = x.extract::<i64>() {
        return Ok(v);
    }
    if let Ok(a) = x.extract::<PyReadonlyArrayDyn<i64>>()
        && a.as_array().len() == 1
    {
        return Ok(*a.as_array().iter().next().unwrap_or(&0));
    }
    Err(value_error(format!(
        "{what} must be an integer, got {}",
        type_name(x)
    )))
}

fn type_name(x: &Bound<'_, PyAny>) -> String {
    let ty = x
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    match x.getattr("dtype") {
        Ok(dt) => format!(
            "{ty} of dtype {dt} and shape {:?}",
            x.getattr("shape").ok().map(|s| s.to_string())
        ),
        Err(_) => ty,
    }
}

/// Decodes one action of `mode`.
pub fn decode_action(x: &Bound<'_, PyAny>, mode: ActionMode, cfg: &EnvConfig) -> PyResult<Action> {
    let (a_min, a_max) = (cfg.sim.ego.a_min, cfg.sim.ego.a_max);
    match mode {
        ActionMode::Hybrid => {
            let seq = x
                .cast::<PySequence>()
                .ok()
                .filter(|s| s.len().ok() == Some(2))
                .ok_or_else(|| {
                    value_error(format!(
                        "a hybrid action is a pair (k in {{0, 1}}, array([accel])), got {}",
                        type_name(x)
                    ))
                })?;
            let k = one_int(&seq.get_item(0)?, "the action's discrete part")?;
            if !(0..=1).contains(&k) {
                return Err(value_error(format!(
                    "the action's discrete part must be 0 (keep) or 1 (change), got {k}"
                )));
            }
            let accel = one_float(&seq.get_item(1)?, "the action's acceleration")?;
            Ok(Action {
                accel,
                change_lane: k == 1,
            })
        }
        ActionMode::Box => {
            let v: Vec<f64> = if let Ok(a) = x.extract::<PyReadonlyArray1<f32>>() {
                a.as_array().iter().map(|&v| f64::from(v)).collect()
            } else if let Ok(a) = x.extract::<PyReadonlyArray1<f64>>() {
                a.as_array().to_vec()
            } else if let Ok(v) = x.extract::<Vec<f64>>() {
                v
            } else {
                return Err(value_error(format!(
                    "a box action is a float array of shape (2,), got {}",
                    type_name(x)
                )));
            };
            if v.len() != 2 {
                return Err(value_error(format!(
                    "a box action has shape (2,), got {} elements",
                    v.len()
                )));
            }
            ActionMode::decode_box([v[0], v[1]], a_min, a_max)
                .ok_or_else(|| value_error(format!("a box action must be finite, got {v:?}")))
        }
        ActionMode::Discrete { bins } => {
            let k = one_int(x, "a discrete action")?;
            ActionMode::decode_discrete(bins, k, a_min, a_max).ok_or_else(|| {
                value_error(format!(
                    "a discrete action must lie in [0, {}), got {k}",
                    2 * bins
                ))
            })
        }
    }
}

#[pymethods]
impl EnvCore {
    /// Builds the environment from a validated config (see `lanechange.LaneChangeEnv`).
    #[new]
    #[pyo3(signature = (config_json, action_mode = "hybrid", accel_bins = 9, observation = "normalized", seed = 0))]
    fn new(
        config_json: &str,
        action_mode: &str,
        accel_bins: usize,
        observation: &str,
        seed: u64,
    ) -> PyResult<Self> {
        let settings = EnvSettings::new(config_json, action_mode, accel_bins, observation)?;
        let inner = SeededEnv::new(settings.cfg, seed).map_err(to_py)?;
        Ok(Self {
            inner: Exclusive::new(inner),
            settings,
            last_action: None,
        })
    }

    /// Starts an episode (`seed`: traffic seed; `None`: the next of the sequence) and returns
    /// `(obs, info)`.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let obs = self.inner.get().reset(seed).map_err(to_py)?;
        self.last_action = None;
        let info = info_dict(py, &InfoRow::of_reset(self.inner.get().episode_seed), &obs)?;
        Ok((
            obs_array(py, self.settings.obs_mode, &self.settings.cfg, &obs),
            info,
        ))
    }

    /// Applies `action` and returns `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        if let Some(msg) = self.inner.get().not_running() {
            return Err(PyRuntimeError::new_err(msg));
        }
        let action = decode_action(action, self.settings.mode, &self.settings.cfg)?;
        let step = self.inner.get().step(action).map_err(to_py)?;
        self.last_action = Some(action);
        let info = info_dict(
            py,
            &InfoRow::of_step(&step, self.inner.get().episode_seed),
            &step.obs,
        )?;
        (
            obs_array(py, self.settings.obs_mode, &self.settings.cfg, &step.obs),
            step.reward,
            step.terminated,
            step.truncated,
            info,
        )
            .into_pyobject(py)
    }

    /// The full config as JSON (every field, defaults filled in).
    #[getter]
    fn config_json(&self) -> String {
        self.settings.json.clone()
    }

    /// `(low, high)` of the observation space.
    fn obs_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.settings.obs_bounds()
    }

    /// `(a_min, a_max)` of the ego, m/s².
    fn accel_bounds(&self) -> (f64, f64) {
        (
            self.settings.cfg.sim.ego.a_min,
            self.settings.cfg.sim.ego.a_max,
        )
    }

    /// The traffic seed of the running episode.
    #[getter]
    fn episode_seed(&mut self) -> u64 {
        self.inner.get().episode_seed
    }

    /// The top-down frame of the road around the ego (`lanechange_eval::render`, the default
    /// layout) as a `height x width x 3` uint8 array, with the last step's action in its readout.
    fn frame<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let action = self.last_action;
        let env = &mut self.inner.get().env;
        let scene = Scene::capture(env, action).map_err(to_py)?;
        let frame = render(&scene, &Layout::default());
        let (h, w) = (frame.height as usize, frame.width as usize);
        Ok(PyArray1::from_vec(py, frame.rgb())
            .reshape([h, w, 3])?
            .into_any())
    }

    /// The ego and the vehicles it senses as rows `(position relative to the ego in m, lane,
    /// length in m, is_ego)`, for a custom drawing.
    fn scene(&mut self) -> PyResult<Vec<(f64, usize, f64, bool)>> {
        let ep = self.inner.get().env.episode();
        let ego = ep.ego().map_err(|e| to_py(e.into()))?;
        let n = ep.neighbours().map_err(|e| to_py(e.into()))?;
        let mut rows = vec![(0.0, ego.lane, ego.length, true)];
        let len = self.settings.cfg.sim.traffic.length;
        let range = self.settings.cfg.sim.sensing_range;
        for lane in std::iter::once(&n.own)
            .chain(n.left.iter())
            .chain(n.right.iter())
        {
            if lane.leader.id.is_some() && lane.leader.gap < range {
                rows.push((lane.leader.gap + len, lane.lane, len, false));
            }
            if lane.follower.id.is_some() && lane.follower.gap < range {
                rows.push((-(lane.follower.gap + ego.length), lane.lane, len, false));
            }
        }
        Ok(rows)
    }

    /// Pickling: the config and modes; the episode restarts on `reset`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.borrow();
        let s = &me.settings;
        let args = (
            s.json.clone(),
            s.mode_name(),
            s.bins(),
            s.obs_mode_name(),
            me.inner.peek(|e| e.base_seed),
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args))
    }
}
