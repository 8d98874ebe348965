//! TLACC, the two-lane adaptive-cruise decision of Algorithm 2.

use crate::config::{LaneKind, TlaccConfig};
use crate::error::MpcError;
use crate::model::State;
use crate::problem::{LaneMpc, Plan};

/// Outcome of one TLACC step.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// `true` to change to the target lane now (`l_sw = 1`).
    pub change: bool,
    /// `J_c`, the optimal cost of staying in the current lane.
    pub cost_current: f64,
    /// `J_t`, the optimal cost in the target lane; `None` when `J_c <= J_th`
    /// made solving it unnecessary.
    pub cost_target: Option<f64>,
    /// The acceleration to apply now: `u(0)` of the chosen lane's plan.
    pub accel: f64,
    /// The chosen lane's full plan.
    pub plan: Plan,
}

/// The TLACC controller: one prebuilt problem per lane kind.
///
/// ```
/// use tlacc_mpc::{State, Tlacc, TlaccConfig};
///
/// let mut tlacc = Tlacc::new(&TlaccConfig::default())?;
/// // Slow leader close ahead in the current lane, free target lane.
/// let current = State::from_array([12.0, 30.0, 13.0, 9.0, 13.0, 0.0, 0.0]);
/// let target = State::from_array([25.0, 25.0, 13.0, 13.0, 13.0, 0.0, 0.0]);
/// let d = tlacc.decide(&current, &target)?;
/// assert!(d.change);
/// assert!((1.0 + 0.1) * d.cost_target.unwrap() <= d.cost_current);
/// # Ok::<(), tlacc_mpc::MpcError>(())
/// ```
#[derive(Debug)]
pub struct Tlacc {
    config: TlaccConfig,
    current: LaneMpc,
    target: LaneMpc,
}

impl Tlacc {
    /// Validates `config` and builds both lane problems.
    pub fn new(config: &TlaccConfig) -> Result<Self, MpcError> {
        config.validate()?;
        Ok(Self {
            config: *config,
            current: LaneMpc::new(&config.mpc, LaneKind::Current)?,
            target: LaneMpc::new(&config.mpc, LaneKind::Target)?,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &TlaccConfig {
        &self.config
    }

    /// The current-lane problem, e.g. for single-lane use.
    pub fn current_lane(&mut self) -> &mut LaneMpc {
        &mut self.current
    }

    /// The target-lane problem.
    pub fn target_lane(&mut self) -> &mut LaneMpc {
        &mut self.target
    }

    /// Algorithm 2: solve the current lane; keep it if `J_c <= J_th`; else
    /// solve the target lane and change iff `(1 + k_p) J_t <= J_c`.
    ///
    /// `x_current` and `x_target` hold the ego's state with the neighbours
    /// of the respective lane (absent neighbours as far vehicles, see
    /// [`State`]). Both are validated up front, so a bad target state is an
    /// error even when the target lane would not have been solved.
    ///
    /// A solve failure in either lane is returned as
    /// [`MpcError::SolveFailed`] naming the lane; its fallback acceleration
    /// is computed from the current-lane state, because that is the lane the
    /// vehicle is still in.
    pub fn decide(&mut self, x_current: &State, x_target: &State) -> Result<Decision, MpcError> {
        self.decide_bounded(x_current, x_target, None)
    }

    /// [`Tlacc::decide`] with the first input of both lanes' plans bounded above by `u0_max`
    /// (see [`LaneMpc::solve_bounded`]). Both lanes get the same bound: a change happens at the
    /// end of the step, so the step itself is driven behind the current lane's leader.
    pub fn decide_bounded(
        &mut self,
        x_current: &State,
        x_target: &State,
        u0_max: Option<f64>,
    ) -> Result<Decision, MpcError> {
        x_current.validate()?;
        x_target.validate()?;
        let plan_c = self.current.solve_bounded(x_current, u0_max)?;
        let cost_current = plan_c.cost;
        if cost_current <= self.config.j_th {
            return Ok(Decision {
                change: false,
                cost_current,
                cost_target: None,
                accel: plan_c.first(),
                plan: plan_c,
            });
        }
        let plan_t = self
            .target
            .solve_bounded(x_target, u0_max)
            .map_err(|err| match err {
                MpcError::SolveFailed { lane, status, .. } => MpcError::SolveFailed {
                    lane,
                    status,
                    fallback_accel: crate::fallback_accel(x_current, &self.config.mpc),
                },
                MpcError::NonFiniteCost { lane, cost, .. } => MpcError::NonFiniteCost {
                    lane,
                    cost,
                    fallback_accel: crate::fallback_accel(x_current, &self.config.mpc),
                },
                other => other,
            })?;
        let cost_target = plan_t.cost;
        let change = (1.0 + self.config.k_p) * cost_target <= cost_current;
        let plan = if change { plan_t } else { plan_c };
        Ok(Decision {
            change,
            cost_current,
            cost_target: Some(cost_target),
            accel: plan.first(),
            plan,
        })
    }
}
