//! The cost of a plan, evaluated by forward simulation of the model.
//!
//! This is the definition the optimisation problem must reproduce; it is
//! written directly from the cost function (eq. 22 plus the soft minimum
//! gap) and shares no code with the problem construction, so comparing the
//! two checks the construction.

use crate::config::{CostForm, LaneKind, MpcConfig};
use crate::error::MpcError;
use crate::model::{Model, State};

/// The cost `J` of applying `u` (one input per step of the horizon) from `x0`
/// in `lane`, over the predicted steps `k = 1..N`:
///
/// `sum_k w1 |d_p - d_safe| + w2 |d_f - d_safe| + w3 |v_ego - v_safe| + w4 |j|
///  + rho max(0, d_min - d_p) [+ rho max(0, d_min - d_f) in the target lane]`,
///
/// with squares instead of absolute values for [`CostForm::Quadratic`], `max(0, d_safe - d)` for
/// the gaps under [`GapCost::ShortfallOnly`](crate::GapCost::ShortfallOnly), and
/// `w2` replaced by [`MpcConfig::current_lane_w2`] in the current lane, plus the terminal term
/// of [`MpcConfig::terminal_lookahead_s`].
/// Inputs are used as given (not clamped to the bounds).
pub fn plan_cost(
    config: &MpcConfig,
    lane: LaneKind,
    x0: &State,
    u: &[f64],
) -> Result<f64, MpcError> {
    config.validate()?;
    x0.validate()?;
    if u.len() != config.horizon {
        return Err(MpcError::InputLength {
            got: u.len(),
            expected: config.horizon,
        });
    }
    if let Some((index, &value)) = u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(MpcError::NonFiniteInput { index, value });
    }
    let model = Model::new(config.ts)?;
    Ok(trajectory_cost(config, lane, &model.simulate(x0, u)))
}

/// Cost of an already simulated trajectory `x(1..=N)`; no validation.
pub(crate) fn trajectory_cost(config: &MpcConfig, lane: LaneKind, xs: &[State]) -> f64 {
    let w = &config.weights;
    let w2 = config.follower_weight(lane);
    let track = |weight: f64, e: f64| match config.cost_form {
        CostForm::Absolute => weight * e.abs(),
        CostForm::Quadratic => weight * e * e,
    };
    let shortfall = |d: f64| config.rho * (config.d_min - d).max(0.0);
    let terminal = match (config.terminal_term(), xs.last()) {
        (Some((weight, half)), Some(x)) => {
            config.gap_term(weight, x.d_p + half * (x.v_p - x.v_ego))
        }
        _ => 0.0,
    };
    terminal
        + xs.iter()
            .map(|x| {
                let mut c = config.gap_term(w.w1, x.d_p)
                    + config.gap_term(w2, x.d_f)
                    + track(w.w3, x.v_ego - w.v_safe)
                    + track(w.w4, x.j)
                    + shortfall(x.d_p);
                if lane == LaneKind::Target {
                    c += shortfall(x.d_f);
                }
                c
            })
            .sum::<f64>()
}
