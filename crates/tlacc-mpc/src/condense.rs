//! Condensing: the whole predicted trajectory as an affine map of `x0` and `U`.
//!
//! `X = Phi x0 + Gamma U` with `X = [x(1); ...; x(N)]` (7N rows),
//! `Phi = [A; A^2; ...; A^N]` and block `(k, i)` of `Gamma` equal to
//! `A^(k-i) B` for `i <= k` (zero above the block diagonal, which is
//! causality). The optimisation problem is written entirely in terms of rows
//! of these two matrices.

use faer::Mat;

use crate::error::{ConfigError, MpcError};
use crate::model::{Model, STATE_DIM, State};

/// The condensed prediction matrices for one model and horizon.
#[derive(Debug, Clone)]
pub struct Condensed {
    horizon: usize,
    phi: Mat<f64>,
    gamma: Mat<f64>,
}

impl Condensed {
    /// Builds `Phi` and `Gamma` for `model` over `horizon` steps (at least one).
    pub fn new(model: &Model, horizon: usize) -> Result<Self, ConfigError> {
        if horizon == 0 {
            return Err(ConfigError::ZeroHorizon);
        }
        let a = model.a_matrix();
        let b = model.b_matrix();
        let mut phi = Mat::<f64>::zeros(STATE_DIM * horizon, STATE_DIM);
        let mut gamma = Mat::<f64>::zeros(STATE_DIM * horizon, horizon);

        // powers[m] = A^m B, so block (k, i) of Gamma (0-based rows k for
        // x(k+1)) is powers[k - i]; computing the powers once keeps the build
        // O(N) matrix products instead of O(N^2).
        let mut powers: Vec<Mat<f64>> = Vec::with_capacity(horizon);
        let mut a_pow = a.clone();
        let mut ab = b.clone();
        for k in 0..horizon {
            phi.submatrix_mut(k * STATE_DIM, 0, STATE_DIM, STATE_DIM)
                .copy_from(&a_pow);
            powers.push(ab.clone());
            a_pow = &a * &a_pow;
            ab = &a * &ab;
        }
        for k in 0..horizon {
            for i in 0..=k {
                gamma
                    .submatrix_mut(k * STATE_DIM, i, STATE_DIM, 1)
                    .copy_from(&powers[k - i]);
            }
        }
        Ok(Self {
            horizon,
            phi,
            gamma,
        })
    }

    /// The horizon `N`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// `Phi`, 7N x 7.
    pub fn phi(&self) -> &Mat<f64> {
        &self.phi
    }

    /// `Gamma`, 7N x N.
    pub fn gamma(&self) -> &Mat<f64> {
        &self.gamma
    }

    /// Row of `Phi` that predicts component `comp` of `x(k)`, `k` in `1..=N`.
    pub(crate) fn phi_row(&self, k: usize, comp: usize) -> [f64; STATE_DIM] {
        let r = (k - 1) * STATE_DIM + comp;
        std::array::from_fn(|c| self.phi[(r, c)])
    }

    /// Row of `Gamma` that predicts component `comp` of `x(k)`.
    pub(crate) fn gamma_row(&self, k: usize, comp: usize) -> Vec<f64> {
        let r = (k - 1) * STATE_DIM + comp;
        (0..self.horizon).map(|i| self.gamma[(r, i)]).collect()
    }

    /// The predicted trajectory `x(1), ..., x(N)` as `Phi x0 + Gamma U`.
    pub fn predict(&self, x0: &State, u: &[f64]) -> Result<Vec<State>, MpcError> {
        if u.len() != self.horizon {
            return Err(MpcError::InputLength {
                got: u.len(),
                expected: self.horizon,
            });
        }
        let x0v = Mat::<f64>::from_fn(STATE_DIM, 1, |i, _| x0.to_array()[i]);
        let uv = Mat::<f64>::from_fn(self.horizon, 1, |i, _| u[i]);
        let xs = &self.phi * &x0v + &self.gamma * &uv;
        Ok((0..self.horizon)
            .map(|k| State::from_array(std::array::from_fn(|c| xs[(k * STATE_DIM + c, 0)])))
            .collect())
    }
}
