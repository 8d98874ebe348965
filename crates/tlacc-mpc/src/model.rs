//! The point-mass car-following model of the paper's eq. (21).
//!
//! # The speed-state erratum
//!
//! The paper names `x4` and `x5` the speed *differences* `v_p - v_ego` and
//! `v_ego - v_f`, but its matrix `A` propagates the gaps as
//! `d_p(k+1) = d_p(k) - Ts v_ego(k) + Ts x4(k)` and
//! `d_f(k+1) = d_f(k) + Ts v_ego(k) - Ts x5(k)`. With differences that would
//! count the ego speed twice (`d_p` would shrink by `Ts (2 v_ego - v_p)` per
//! step); the equations are only consistent if `x4 = v_p` and `x5 = v_f` are
//! the neighbours' *absolute* speeds, which is also what keeps rows 4 and 5 of
//! `A` (constant neighbour speed, section 4.3) meaningful. This crate uses
//! absolute speeds.

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, MpcError};

/// Number of state components.
pub const STATE_DIM: usize = 7;

/// Index of the gap to the preceding vehicle in the state vector.
pub const D_P: usize = 0;
/// Index of the gap to the following vehicle.
pub const D_F: usize = 1;
/// Index of the ego speed.
pub const V_EGO: usize = 2;
/// Index of the preceding vehicle's (absolute) speed.
pub const V_P: usize = 3;
/// Index of the following vehicle's (absolute) speed.
pub const V_F: usize = 4;
/// Index of the ego acceleration.
pub const ACCEL: usize = 5;
/// Index of the ego jerk.
pub const JERK: usize = 6;

/// Names of the state components, in vector order.
pub const STATE_NAMES: [&str; STATE_DIM] = ["d_p", "d_f", "v_ego", "v_p", "v_f", "a", "j"];

/// The model state `x = [d_p, d_f, v_ego, v_p, v_f, a, j]`.
///
/// Units are m, m/s, m/s^2 and m/s^3. Gaps are bumper to bumper as the
/// caller defines them; the model only differentiates them.
///
/// # Absent neighbours
///
/// The optimisation needs numbers, so a lane without a preceding (or
/// following) vehicle is encoded as a *far* vehicle: gap
/// [`State::FAR_GAP`] (1000 m) driving at the ego's speed, so that the gap
/// stays constant over the horizon and its tracking term is a large constant
/// that every plan pays equally. [`State::with_absent_preceding`] and
/// [`State::with_absent_following`] apply the convention. Do not use
/// infinity: non-finite states are rejected.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// Gap to the preceding vehicle, m.
    pub d_p: f64,
    /// Gap to the following vehicle, m.
    pub d_f: f64,
    /// Ego speed, m/s.
    pub v_ego: f64,
    /// Preceding vehicle's speed, m/s.
    pub v_p: f64,
    /// Following vehicle's speed, m/s.
    pub v_f: f64,
    /// Ego acceleration, m/s^2.
    pub a: f64,
    /// Ego jerk, m/s^3.
    pub j: f64,
}

impl State {
    /// Gap used for an absent neighbour, m.
    pub const FAR_GAP: f64 = 1000.0;

    /// Builds a state from `[d_p, d_f, v_ego, v_p, v_f, a, j]`.
    pub fn from_array(x: [f64; STATE_DIM]) -> Self {
        Self {
            d_p: x[D_P],
            d_f: x[D_F],
            v_ego: x[V_EGO],
            v_p: x[V_P],
            v_f: x[V_F],
            a: x[ACCEL],
            j: x[JERK],
        }
    }

    /// The state as `[d_p, d_f, v_ego, v_p, v_f, a, j]`.
    pub fn to_array(&self) -> [f64; STATE_DIM] {
        [
            self.d_p, self.d_f, self.v_ego, self.v_p, self.v_f, self.a, self.j,
        ]
    }

    /// Replaces the preceding vehicle by a far vehicle (gap
    /// [`State::FAR_GAP`] at the ego's speed).
    pub fn with_absent_preceding(mut self) -> Self {
        self.d_p = Self::FAR_GAP;
        self.v_p = self.v_ego;
        self
    }

    /// Replaces the following vehicle by a far vehicle (gap
    /// [`State::FAR_GAP`] at the ego's speed).
    pub fn with_absent_following(mut self) -> Self {
        self.d_f = Self::FAR_GAP;
        self.v_f = self.v_ego;
        self
    }

    /// Rejects NaN and infinite components, naming the first one found.
    pub fn validate(&self) -> Result<(), MpcError> {
        for (index, value) in self.to_array().into_iter().enumerate() {
            if !value.is_finite() {
                return Err(MpcError::NonFiniteState {
                    index,
                    name: STATE_NAMES[index],
                    value,
                });
            }
        }
        Ok(())
    }
}

impl From<[f64; STATE_DIM]> for State {
    fn from(x: [f64; STATE_DIM]) -> Self {
        Self::from_array(x)
    }
}

impl From<State> for [f64; STATE_DIM] {
    fn from(x: State) -> Self {
        x.to_array()
    }
}

/// The discrete-time model `x(k+1) = A x(k) + B u(k)` for a sampling time `Ts`.
///
/// Row by row: the gaps integrate the relative speeds, the ego speed
/// integrates the *current* acceleration, the neighbours keep their speeds
/// (section 4.3), the acceleration becomes the commanded one, and the jerk is
/// the backward difference of the acceleration. An input therefore reaches
/// the speed one step and the gaps two steps after it is applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    ts: f64,
}

impl Model {
    /// A model with sampling time `ts` seconds (finite and positive).
    pub fn new(ts: f64) -> Result<Self, ConfigError> {
        if !ts.is_finite() {
            return Err(ConfigError::NonFinite {
                field: "ts",
                value: ts,
            });
        }
        if ts <= 0.0 {
            return Err(ConfigError::NonPositiveTs(ts));
        }
        Ok(Self { ts })
    }

    /// The sampling time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// The 7 x 7 state matrix `A` of eq. (21).
    pub fn a_matrix(&self) -> Mat<f64> {
        let ts = self.ts;
        let mut a = Mat::<f64>::zeros(STATE_DIM, STATE_DIM);
        a[(D_P, D_P)] = 1.0;
        a[(D_P, V_EGO)] = -ts;
        a[(D_P, V_P)] = ts;
        a[(D_F, D_F)] = 1.0;
        a[(D_F, V_EGO)] = ts;
        a[(D_F, V_F)] = -ts;
        a[(V_EGO, V_EGO)] = 1.0;
        a[(V_EGO, ACCEL)] = ts;
        a[(V_P, V_P)] = 1.0;
        a[(V_F, V_F)] = 1.0;
        a[(JERK, ACCEL)] = -1.0 / ts;
        a
    }

    /// The 7 x 1 input matrix `B` of eq. (21).
    pub fn b_matrix(&self) -> Mat<f64> {
        let mut b = Mat::<f64>::zeros(STATE_DIM, 1);
        b[(ACCEL, 0)] = 1.0;
        b[(JERK, 0)] = 1.0 / self.ts;
        b
    }

    /// One step of the model, written out component by component so that it
    /// can serve as an independent check of the matrices.
    pub fn step(&self, x: &State, u: f64) -> State {
        let ts = self.ts;
        State {
            d_p: x.d_p + ts * (x.v_p - x.v_ego),
            d_f: x.d_f + ts * (x.v_ego - x.v_f),
            v_ego: x.v_ego + ts * x.a,
            v_p: x.v_p,
            v_f: x.v_f,
            a: u,
            j: (u - x.a) / ts,
        }
    }

    /// The predicted states `x(1), ..., x(len(u))` from `x0` under the inputs `u`.
    pub fn simulate(&self, x0: &State, u: &[f64]) -> Vec<State> {
        let mut out = Vec::with_capacity(u.len());
        let mut x = *x0;
        for &uk in u {
            x = self.step(&x, uk);
            out.push(x);
        }
        out
    }
}
