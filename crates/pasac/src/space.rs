//! Hybrid (parameterised) action spaces: [`HybridActionSpace`] and [`HybridAction`].

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::error::{DataError, SpaceError, check_finite, check_len};

/// Closed interval `[low, high]` of one continuous action dimension.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// Lower end.
    pub low: f32,
    /// Upper end (strictly above `low`).
    pub high: f32,
}

impl Bound {
    /// The interval `[low, high]` (checked when the space is built).
    pub fn new(low: f32, high: f32) -> Self {
        Self { low, high }
    }

    /// Maps `u` in [-1, 1] affinely onto `[low, high]`.
    #[inline]
    pub fn from_unit(&self, u: f32) -> f32 {
        self.low + 0.5 * (u + 1.0) * (self.high - self.low)
    }

    /// Maps `x` in `[low, high]` back to [-1, 1] (clamped).
    #[inline]
    pub fn to_unit(&self, x: f32) -> f32 {
        (2.0 * (x - self.low) / (self.high - self.low) - 1.0).clamp(-1.0, 1.0)
    }
}

/// A parameterised action space: `K` discrete actions, continuous parameters shared by all of
/// them (the paper: one acceleration) and/or owned by each discrete action (as in P-DQN), each
/// continuous dimension with its own bounds.
///
/// The actor emits one value in [-1, 1] per continuous dimension and one per discrete action
/// (its weight). The flat continuous vector is laid out as the shared parameters first, then the
/// parameters of discrete action 0, 1, ..., `K - 1`; the discrete weights follow it in the
/// actor's output. The critics see the whole output, or its executed part
/// ([`CriticInput`](crate::CriticInput)).
///
/// ```
/// use pasac::{Bound, HybridActionSpace};
/// // The paper's space: an acceleration in [-3, 3] m/s^2 and {keep lane, change lane}.
/// let space = HybridActionSpace::new(2, vec![Bound::new(-3.0, 3.0)], vec![]).unwrap();
/// assert_eq!(space.num_continuous(), 1);
/// assert_eq!(space.actor_output_dim(), 3);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HybridActionSpace {
    num_discrete: usize,
    shared: Vec<Bound>,
    per_action: Vec<Vec<Bound>>,
    /// Optional description of each discrete action, see
    /// [`with_action_codes`](Self::with_action_codes). Omitted from serialised spaces when absent,
    /// so files written before the field existed read and write back unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    action_codes: Option<Vec<Vec<f32>>>,
}

impl HybridActionSpace {
    /// Builds a space of `num_discrete` discrete actions with the `shared` continuous parameters
    /// and, when `per_action` is non-empty, one list of parameters per discrete action
    /// (`per_action.len() == num_discrete`; a list may be empty).
    ///
    /// # Errors
    /// [`SpaceError`] when `num_discrete` is zero, `per_action` has the wrong length, or a bound
    /// is not finite with `low < high`.
    pub fn new(
        num_discrete: usize,
        shared: Vec<Bound>,
        per_action: Vec<Vec<Bound>>,
    ) -> Result<Self, SpaceError> {
        if num_discrete == 0 {
            return Err(SpaceError::NoDiscreteActions);
        }
        if !per_action.is_empty() && per_action.len() != num_discrete {
            return Err(SpaceError::PerActionLength {
                expected: num_discrete,
                got: per_action.len(),
            });
        }
        let space = Self {
            num_discrete,
            shared,
            per_action,
            action_codes: None,
        };
        for (index, b) in space.bounds().enumerate() {
            if !(b.low.is_finite() && b.high.is_finite() && b.low < b.high) {
                return Err(SpaceError::BadBound {
                    index,
                    low: b.low,
                    high: b.high,
                });
            }
        }
        Ok(space)
    }

    /// Attaches a code to every discrete action: a fixed vector describing it (for example which
    /// actuators it fires), row `k` for action `k`, all rows of one width.
    /// [`CriticInput::ExecutedCode`](crate::CriticInput::ExecutedCode) reads them in place of
    /// the one-hot of the executed action, so that the critics can generalise between actions
    /// that share parts of their description, and [`ParamHeads::Coded`](crate::ParamHeads::Coded)
    /// ties the actor's per-action parameter outputs to them; nothing else reads them.
    ///
    /// # Errors
    /// [`SpaceError::ActionCodes`] unless there is one row per discrete action, every row has
    /// the same non-zero width and every value is finite.
    pub fn with_action_codes(mut self, codes: Vec<Vec<f32>>) -> Result<Self, SpaceError> {
        check_codes(self.num_discrete, &codes)?;
        self.action_codes = Some(codes);
        Ok(self)
    }

    /// The discrete actions' codes, if the space has them (row `k` for action `k`).
    pub fn action_codes(&self) -> Option<&[Vec<f32>]> {
        self.action_codes.as_deref()
    }

    /// Checks a space that was deserialised rather than built with [`new`](Self::new).
    pub fn validate(&self) -> Result<(), SpaceError> {
        Self::new(
            self.num_discrete,
            self.shared.clone(),
            self.per_action.clone(),
        )?;
        match &self.action_codes {
            Some(codes) => check_codes(self.num_discrete, codes),
            None => Ok(()),
        }
    }

    /// The most parameters any one discrete action owns (0 without per-action parameters).
    pub fn max_params_per_action(&self) -> usize {
        self.per_action.iter().map(Vec::len).max().unwrap_or(0)
    }

    /// The number of discrete actions `K`.
    pub fn num_discrete(&self) -> usize {
        self.num_discrete
    }

    /// The number of shared continuous parameters.
    pub fn num_shared(&self) -> usize {
        self.shared.len()
    }

    /// The length of the flat continuous vector: shared plus all per-action parameters.
    pub fn num_continuous(&self) -> usize {
        self.shared.len() + self.per_action.iter().map(Vec::len).sum::<usize>()
    }

    /// The actor's output width: continuous parameters plus one weight per discrete action. The
    /// replay buffer stores actions at this width and the critics take them as input.
    pub fn actor_output_dim(&self) -> usize {
        self.num_continuous() + self.num_discrete
    }

    /// Bounds of every continuous dimension, in the flat vector's order.
    pub fn bounds(&self) -> impl Iterator<Item = &Bound> + '_ {
        self.shared.iter().chain(self.per_action.iter().flatten())
    }

    /// Where the shared parameters sit in the flat continuous vector.
    pub fn shared_range(&self) -> Range<usize> {
        0..self.shared.len()
    }

    /// Where discrete action `k`'s own parameters sit in the flat continuous vector (empty when
    /// the space has no per-action parameters).
    ///
    /// # Panics
    /// If `k >= num_discrete()`.
    pub fn param_range(&self, k: usize) -> Range<usize> {
        assert!(k < self.num_discrete, "discrete action {k} out of range");
        if self.per_action.is_empty() {
            return self.shared.len()..self.shared.len();
        }
        let start = self.shared.len() + self.per_action[..k].iter().map(Vec::len).sum::<usize>();
        start..start + self.per_action[k].len()
    }

    /// Fills `action` from an actor output `unit` in [-1, 1]^`actor_output_dim()`: continuous
    /// parameters mapped onto their bounds, weights mapped to [0, 1], discrete action the argmax
    /// of the weights (lowest index on ties).
    ///
    /// # Errors
    /// [`DataError`] if `unit` has the wrong width or holds a non-finite value (a NaN weight
    /// would otherwise lose every comparison and decode silently as action 0).
    pub fn decode_into(&self, unit: &[f32], action: &mut HybridAction) -> Result<(), DataError> {
        let nc = self.num_continuous();
        check_len("actor output", nc + self.num_discrete, unit.len())?;
        check_finite("actor output", unit)?;
        action.continuous.resize(nc, 0.0);
        action.weights.resize(self.num_discrete, 0.0);
        for ((dst, b), &u) in action.continuous.iter_mut().zip(self.bounds()).zip(unit) {
            *dst = b.from_unit(u);
        }
        let mut best = 0;
        for (k, (dst, &u)) in action.weights.iter_mut().zip(&unit[nc..]).enumerate() {
            *dst = 0.5 * (u + 1.0);
            if u > unit[nc + best] {
                best = k;
            }
        }
        action.discrete = best;
        Ok(())
    }

    /// Writes the actor-output form of `action` (each value in [-1, 1], clamped) into `unit`:
    /// what the replay buffer stores. The inverse of [`decode_into`](Self::decode_into).
    ///
    /// # Errors
    /// [`DataError`] if `action` or `unit` does not have this space's dimensions, the discrete
    /// index is out of range, or a value is not finite.
    pub fn encode_into(&self, action: &HybridAction, unit: &mut [f32]) -> Result<(), DataError> {
        let nc = self.num_continuous();
        check_len("action continuous", nc, action.continuous.len())?;
        check_len("action weights", self.num_discrete, action.weights.len())?;
        check_len("encoded action", nc + self.num_discrete, unit.len())?;
        if action.discrete >= self.num_discrete {
            return Err(DataError::DiscreteOutOfRange {
                index: action.discrete,
                count: self.num_discrete,
            });
        }
        check_finite("action continuous", &action.continuous)?;
        check_finite("action weights", &action.weights)?;
        for ((dst, b), &x) in unit.iter_mut().zip(self.bounds()).zip(&action.continuous) {
            *dst = b.to_unit(x);
        }
        for (dst, &w) in unit[nc..].iter_mut().zip(&action.weights) {
            *dst = (2.0 * w - 1.0).clamp(-1.0, 1.0);
        }
        Ok(())
    }
}

fn check_codes(num_discrete: usize, codes: &[Vec<f32>]) -> Result<(), SpaceError> {
    let bad = |reason: String| Err(SpaceError::ActionCodes { reason });
    if codes.len() != num_discrete {
        return bad(format!(
            "expected one code per discrete action ({num_discrete}), got {}",
            codes.len()
        ));
    }
    let width = codes.first().map_or(0, Vec::len);
    if width == 0 {
        return bad("codes must have at least one value".into());
    }
    for (k, c) in codes.iter().enumerate() {
        if c.len() != width {
            return bad(format!(
                "code {k} has {} values, code 0 has {width}",
                c.len()
            ));
        }
        if let Some(v) = c.iter().find(|v| !v.is_finite()) {
            return bad(format!("code {k} holds the non-finite value {v}"));
        }
    }
    Ok(())
}

/// One hybrid action: the discrete choice, every continuous parameter (in its bounds) and the
/// discrete weights (in [0, 1]) it was chosen from.
///
/// For per-action parameters the environment usually needs only the chosen action's own:
/// [`params`](Self::params). [`Agent::act_into`](crate::Agent::act_into) refills an existing
/// value without allocating.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct HybridAction {
    /// Index of the chosen discrete action: the argmax of [`weights`](Self::weights).
    pub discrete: usize,
    /// The flat continuous vector (shared parameters, then each discrete action's own), each
    /// within its [`Bound`].
    pub continuous: Vec<f32>,
    /// The discrete weights in [0, 1], one per discrete action.
    pub weights: Vec<f32>,
}

impl HybridAction {
    /// A zeroed action of `space`'s dimensions, to be filled by
    /// [`Agent::act_into`](crate::Agent::act_into).
    pub fn zeros(space: &HybridActionSpace) -> Self {
        Self {
            discrete: 0,
            continuous: vec![0.0; space.num_continuous()],
            weights: vec![0.0; space.num_discrete()],
        }
    }

    /// The shared continuous parameters.
    pub fn shared<'a>(&'a self, space: &HybridActionSpace) -> &'a [f32] {
        &self.continuous[space.shared_range()]
    }

    /// The chosen discrete action's own parameters (empty without per-action parameters).
    pub fn params<'a>(&'a self, space: &HybridActionSpace) -> &'a [f32] {
        &self.continuous[space.param_range(self.discrete)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_and_roundtrip() {
        let space = HybridActionSpace::new(
            3,
            vec![Bound::new(-3.0, 3.0)],
            vec![
                vec![Bound::new(0.0, 1.0)],
                vec![],
                vec![Bound::new(-1.0, 0.0); 2],
            ],
        )
        .unwrap();
        assert_eq!(space.num_continuous(), 4);
        assert_eq!(space.actor_output_dim(), 7);
        assert_eq!(space.param_range(0), 1..2);
        assert_eq!(space.param_range(1), 2..2);
        assert_eq!(space.param_range(2), 2..4);
        let unit = [0.0, 1.0, -1.0, 0.5, -0.2, 0.7, 0.1];
        let mut a = HybridAction::default();
        space.decode_into(&unit, &mut a).unwrap();
        assert_eq!(a.discrete, 1);
        assert_eq!(a.continuous, vec![0.0, 1.0, -1.0, -0.25]);
        assert_eq!(a.params(&space), &[] as &[f32]);
        let mut back = [0.0; 7];
        space.encode_into(&a, &mut back).unwrap();
        for (x, y) in back.iter().zip(unit) {
            assert!((x - y).abs() < 1e-6);
        }
    }

    #[test]
    fn rejects_bad_spaces() {
        assert_eq!(
            HybridActionSpace::new(0, vec![], vec![]),
            Err(SpaceError::NoDiscreteActions)
        );
        assert!(matches!(
            HybridActionSpace::new(2, vec![], vec![vec![]]),
            Err(SpaceError::PerActionLength {
                expected: 2,
                got: 1
            })
        ));
        assert!(matches!(
            HybridActionSpace::new(2, vec![Bound::new(1.0, 1.0)], vec![]),
            Err(SpaceError::BadBound { index: 0, .. })
        ));
        assert!(HybridActionSpace::new(2, vec![Bound::new(0.0, f32::NAN)], vec![]).is_err());
    }

    /// Regression: a NaN weight lost every `>` comparison, so a NaN actor output decoded
    /// silently as discrete action 0.
    #[test]
    fn regression_nan_weight_is_an_error_not_action_0() {
        let space = HybridActionSpace::new(3, vec![Bound::new(-1.0, 1.0)], vec![]).unwrap();
        let mut a = HybridAction::zeros(&space);
        let err = space.decode_into(&[0.0, f32::NAN, 0.5, 0.9], &mut a);
        assert!(matches!(
            err,
            Err(DataError::NonFinite { what: "actor output", index: 1, value }) if value.is_nan()
        ));
    }

    #[test]
    fn encode_rejects_actions_of_another_space() {
        let space = HybridActionSpace::new(2, vec![Bound::new(-1.0, 1.0)], vec![]).unwrap();
        let mut unit = [0.0; 3];
        let mut a = HybridAction::zeros(&space);
        a.discrete = 2;
        assert_eq!(
            space.encode_into(&a, &mut unit),
            Err(DataError::DiscreteOutOfRange { index: 2, count: 2 })
        );
        a.discrete = 0;
        a.weights.push(0.5);
        assert!(matches!(
            space.encode_into(&a, &mut unit),
            Err(DataError::Length {
                what: "action weights",
                expected: 2,
                got: 3
            })
        ));
        a.weights.pop();
        a.continuous[0] = f32::NAN;
        assert!(matches!(
            space.encode_into(&a, &mut unit),
            Err(DataError::NonFinite {
                what: "action continuous",
                index: 0,
                ..
            })
        ));
        assert!(matches!(
            space.decode_into(&[0.0, 0.1], &mut a),
            Err(DataError::Length {
                what: "actor output",
                expected: 3,
                got: 2
            })
        ));
    }

    #[test]
    fn action_codes_are_checked_and_serialised_only_when_present() {
        let space = HybridActionSpace::new(2, vec![Bound::new(-1.0, 1.0)], vec![]).unwrap();
        let plain = serde_json::to_string(&space).unwrap();
        assert!(!plain.contains("action_codes"));
        let coded = space
            .clone()
            .with_action_codes(vec![vec![0.0, 1.0], vec![1.0, 1.0]])
            .unwrap();
        assert_eq!(coded.action_codes().unwrap()[1], [1.0, 1.0]);
        let back: HybridActionSpace =
            serde_json::from_str(&serde_json::to_string(&coded).unwrap()).unwrap();
        assert_eq!(back, coded);
        assert_eq!(
            serde_json::from_str::<HybridActionSpace>(&plain).unwrap(),
            space
        );
        for bad in [
            vec![vec![1.0]],                 // one row for two actions
            vec![vec![], vec![]],            // no width
            vec![vec![1.0], vec![1.0, 0.0]], // ragged
            vec![vec![1.0], vec![f32::NAN]], // not finite
        ] {
            assert!(matches!(
                space.clone().with_action_codes(bad),
                Err(SpaceError::ActionCodes { .. })
            ));
        }
        // A deserialised space with bad codes fails validation.
        let mut broken = coded;
        broken.action_codes = Some(vec![vec![1.0]]);
        assert!(matches!(
            broken.validate(),
            Err(SpaceError::ActionCodes { .. })
        ));
    }
}
