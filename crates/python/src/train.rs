//! `lanechange.train`: the Rust training loop with the GIL released, a Python callback every N
//! steps.

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use lanechange_eval::train::{Progress, StateOptions, StepControl, TrainRun, resume_config};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::config::read_train_config;
use crate::errors::{to_py, value_error};

#[derive(Default, Clone, Copy)]
struct Window {
    episodes: u64,
    reward_sum: f64,
    collisions: u64,
    last: Option<Progress>,
}

fn metrics<'py>(
    py: Python<'py>,
    step: u64,
    total_episodes: u64,
    w: &Window,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", step)?;
    d.set_item("episodes", total_episodes)?;
    d.set_item("window_episodes", w.episodes)?;
    d.set_item(
        "mean_episode_reward",
        if w.episodes > 0 {
            Some(w.reward_sum / w.episodes as f64)
        } else {
            None
        },
    )?;
    d.set_item("window_collisions", w.collisions)?;
    if let Some(p) = &w.last {
        let r = &p.row;
        d.set_item("episode_reward", r.episode_reward)?;
        d.set_item("episode_steps", r.episode_steps)?;
        d.set_item("q_loss", r.q_loss)?;
        d.set_item("v_loss", r.v_loss)?;
        d.set_item("policy_loss", r.policy_loss)?;
        d.set_item("entropy", r.entropy)?;
        d.set_item("q_mean", r.q_mean)?;
    }
    Ok(d)
}

/// How often the loop looks for a pending Ctrl-C (`Python::check_signals`), in steps.
const SIGNAL_CHECK_EVERY: u64 = 200;

/// Trains PASAC (see `lanechange.train`); returns `{"checkpoint", "log", "episodes", "steps",
/// "stopped", "resumed_at", "state"}`.
#[pyfunction]
#[pyo3(signature = (config_json, toml, steps, seed, out_dir, callback = None, every = 1000,
                    resume = false, state_every = None))]
#[allow(clippy::too_many_arguments)]
pub fn train<'py>(
    py: Python<'py>,
    config_json: Option<&str>,
    toml: Option<&str>,
    steps: Option<u64>,
    seed: Option<u64>,
    out_dir: &str,
    callback: Option<Py<PyAny>>,
    every: u64,
    resume: bool,
    state_every: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = (config_json.is_some() || toml.is_some())
        .then(|| read_train_config(config_json, toml))
        .transpose()?;
    let out = Path::new(out_dir).to_path_buf();
    // A resume takes the run's own config from its folder (the one given, if any, must match);
    // a folder with no run in it starts one.
    let mut cfg = if resume && out.join("train_config.json").exists() {
        resume_config(&out, seed, given.as_ref(), steps).map_err(to_py)?
    } else {
        given.unwrap_or_default()
    };
    if let Some(s) = steps {
        cfg.steps = s;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    if cfg.steps == 0 {
        return Err(value_error("steps must be >= 1"));
    }
    if every == 0 {
        return Err(value_error("every must be >= 1"));
    }
    let opts = StateOptions {
        every: state_every,
        resume,
    };
    let prepared = TrainRun::prepare(&cfg, &out, opts).map_err(to_py)?;
    let resumed_at = prepared.resumed_at();
    let window = Mutex::new(Window::default());
    let total_episodes = AtomicU64::new(0);
    let mut py_err: Option<PyErr> = None;
    let mut last_step = 0u64;
    let mut interrupted: Option<PyErr> = None;
    let result = py.detach(|| {
        prepared.run(
            |step| {
                last_step = step;
                if interrupted.is_some() {
                    return StepControl::Suspend;
                }
                if step % SIGNAL_CHECK_EVERY == 0
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    // Ctrl-C (or any signal handler that raised): finish the episode, write
                    // the state, then raise it.
                    interrupted = Some(e);
                    return StepControl::Suspend;
                }
                let Some(cb) = &callback else {
                    return StepControl::Continue;
                };
                if step % every != 0 && step != cfg.steps {
                    return StepControl::Continue;
                }
                let w = std::mem::take(
                    &mut *window
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner),
                );
                Python::attach(|py| {
                    let outcome = metrics(py, step, total_episodes.load(Ordering::Relaxed), &w)
                        .and_then(|m| cb.call1(py, (m,)))
                        .and_then(|r| r.is_truthy(py).map(|t| r.is_none(py) || t));
                    match outcome {
                        Ok(true) => StepControl::Continue,
                        Ok(false) => StepControl::Stop,
                        Err(e) => {
                            py_err = Some(e);
                            StepControl::Stop
                        }
                    }
                })
            },
            |p| {
                total_episodes.fetch_add(1, Ordering::Relaxed);
                let mut w = window
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                w.episodes += 1;
                w.reward_sum += p.row.episode_reward;
                w.collisions += u64::from(p.row.collided);
                w.last = Some(p);
            },
        )
    });
    if let Some(e) = py_err {
        return Err(e);
    }
    let outcome = result.map_err(to_py)?;
    if let Some(e) = interrupted {
        if let Some(state) = &outcome.suspended {
            eprintln!(
                "training state written to {}; lanechange.train(..., resume=True) goes on from it",
                state.display()
            );
        }
        return Err(e);
    }
    let d = PyDict::new(py);
    d.set_item("checkpoint", outcome.checkpoint.display().to_string())?;
    d.set_item("log", outcome.log.display().to_string())?;
    d.set_item("episodes", outcome.episodes)?;
    d.set_item("steps", last_step)?;
    d.set_item("stopped", outcome.stopped_at.is_some())?;
    d.set_item("resumed_at", resumed_at)?;
    d.set_item(
        "state",
        outcome.suspended.as_ref().map(|p| p.display().to_string()),
    )?;
    Ok(d)
}
