//! The safe action to apply when no optimised plan is available.

use crate::config::MpcConfig;
use crate::model::State;

/// A conservative acceleration computed from the state alone, for use when a
/// solve fails (it is what [`MpcError::SolveFailed`](crate::MpcError::SolveFailed)
/// carries).
///
/// * Gap at or below `d_min` (or a non-finite state): brake with `a_min`.
/// * Closing in on the preceding vehicle (`v_ego > v_p`): the constant
///   deceleration that matches the leader's speed exactly when the gap has
///   shrunk to `d_min`, `-(v_ego - v_p)^2 / (2 (d_p - d_min))`, limited to
///   `a_min` (the leader is assumed to keep its speed, as in the prediction).
/// * Otherwise: hold the current speed (0).
///
/// The result never accelerates beyond 0 unless `a_min > 0` forces it, and
/// always lies in `[a_min, a_max]`. It ignores the follower: when no plan can
/// be trusted, not hitting the vehicle ahead comes first.
pub fn fallback_accel(state: &State, config: &MpcConfig) -> f64 {
    let clamp = |a: f64| a.max(config.a_min).min(config.a_max);
    if state.validate().is_err() {
        return clamp(config.a_min);
    }
    let margin = state.d_p - config.d_min;
    if margin <= 0.0 {
        return clamp(config.a_min);
    }
    let closing = state.v_ego - state.v_p;
    if closing > 0.0 {
        clamp(-(closing * closing) / (2.0 * margin))
    } else {
        clamp(0.0)
    }
}
