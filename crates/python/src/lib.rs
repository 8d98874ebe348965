//! The Rust extension behind the `lanechange` Python package: the lane-change environment
//! ([`env::EnvCore`], [`vector::VecCore`]), the controllers ([`policy`]) and PASAC training
//! ([`train`]), and the hybrid-action benchmarks Platform and Hard Move ([`hybrid`]). The
//! Gymnasium classes are Python (`python/lanechange/`), since a Rust class
//! cannot subclass `gymnasium.Env`; they hold these cores.
//!
//! Built by maturin (`pip install ./crates/python`), tested by pytest (`crates/python/tests`).

pub mod config;
pub mod core;
pub mod env;
pub mod errors;
pub mod hybrid;
pub mod policy;
pub mod train;
pub mod vector;

use pyo3::prelude::*;

/// The seed of evaluation episode `index` at flow `density` under `base_seed` (as `compare`).
#[pyfunction]
fn episode_seed(base_seed: u64, density: f64, index: usize) -> u64 {
    lanechange_eval::runner::episode_seed(base_seed, density, index)
}

/// The seed of training episode `k` of a run seeded `seed` (and of the `k`-th unseeded reset).
#[pyfunction]
fn training_episode_seed(seed: u64, k: u64) -> u64 {
    lanechange_eval::train::training_episode_seed(seed, k)
}

/// The extension module.
#[pymodule]
fn _lanechange(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::EnvCore>()?;
    m.add_class::<vector::VecCore>()?;
    m.add_class::<policy::TlaccCore>()?;
    m.add_class::<policy::PasacCore>()?;
    m.add_class::<policy::EnsembleCore>()?;
    m.add_class::<hybrid::PlatformCore>()?;
    m.add_class::<hybrid::HardMoveCore>()?;
    m.add_function(wrap_pyfunction!(config::env_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(episode_seed, m)?)?;
    m.add_function(wrap_pyfunction!(training_episode_seed, m)?)?;
    m.add(
        "SimulationError",
        m.py().get_type::<errors::SimulationError>(),
    )?;
    m.add("STATE_DIM", core::STATE_DIM)?;
    m.add("OBS_DIM", lanechange_eval::env::OBS_DIM)?;
    Ok(())
}
